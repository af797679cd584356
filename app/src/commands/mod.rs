//! One module per subcommand.

pub mod demo;
pub mod doctor;
pub mod export;
pub mod export_rrd;
pub mod graph;
pub mod qc;
pub mod report;
pub mod scan;

/// `text` as one printable line: every control character (a newline or an ESC in a hostile
/// file name, a multi-line cause) written as its escape, so a message stays one line of a
/// CI log and cannot drive the terminal.
pub fn one_line(text: impl std::fmt::Display) -> String {
    text.to_string().chars().fold(String::new(), |mut line, c| {
        if c.is_control() {
            line.extend(c.escape_default());
        } else {
            line.push(c);
        }
        line
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn control_characters_are_escaped_and_the_rest_kept() {
        assert_eq!(
            super::one_line("a/ep\n1.parquet: \x1b[2Jbad\ttab — ü"),
            "a/ep\\n1.parquet: \\u{1b}[2Jbad\\ttab — ü"
        );
        assert_eq!(super::one_line("plain `text`"), "plain `text`");
    }
}

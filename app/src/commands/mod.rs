//! One module per subcommand.

pub mod demo;
pub mod doctor;
pub mod export;
pub mod export_rrd;
pub mod graph;
pub mod qc;
pub mod report;
pub mod scan;

/// The sources `--source` names, by index: a name the mixture lacks is an error naming the
/// ones it has (checked before a scan, so a typo never quietly selects nothing).
pub fn sources_named(
    mixture: &acego_loaders::mixture::Mixture,
    names: &[String],
) -> anyhow::Result<Vec<usize>> {
    let known = || mixture.sources.iter().map(|s| s.config.name.as_str()).collect::<Vec<_>>().join(", ");
    names
        .iter()
        .map(|name| {
            mixture
                .sources
                .iter()
                .position(|s| s.config.name == *name)
                .ok_or_else(|| anyhow::anyhow!("--source {name}: no such source (sources: {})", known()))
        })
        .collect()
}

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

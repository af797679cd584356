//! One module per subcommand.

pub mod demo;
pub mod doctor;
pub mod export;
pub mod export_rrd;
pub mod graph;
pub mod qc;
pub mod report;
pub mod scan;

use anyhow::Context;

/// The sources `--source` names, by index: a name the mixture lacks is an error naming the
/// ones it has (checked before a scan, so a typo never quietly selects nothing).
pub fn sources_named(
    mixture: &acego_loaders::mixture::Mixture,
    names: &[String],
) -> anyhow::Result<Vec<usize>> {
    names.iter().map(|name| source_index(mixture, name).with_context(|| format!("--source {name}"))).collect()
}

/// The index of source `name`, or an error listing the sources there are.
fn source_index(mixture: &acego_loaders::mixture::Mixture, name: &str) -> anyhow::Result<usize> {
    mixture.sources.iter().position(|s| s.config.name == name).ok_or_else(|| {
        let known: Vec<&str> = mixture.sources.iter().map(|s| s.config.name.as_str()).collect();
        anyhow::anyhow!("no such source (sources: {})", known.join(", "))
    })
}

/// `--episodes`: `SOURCE:I,J-K` items separated by spaces (`ego_demo:3,7-9 robot_demo:2`),
/// or plain indices for every source (`report` and `export-rrd`); checked before any work.
#[derive(Debug)]
pub struct EpisodeSpec(Vec<(Option<String>, Vec<std::ops::RangeInclusive<u32>>)>);

impl EpisodeSpec {
    pub fn parse(spec: &str, mixture: &acego_loaders::mixture::Mixture) -> anyhow::Result<Self> {
        let bad = |item: &str| anyhow::anyhow!("--episodes {spec}: `{item}` is not I,J-K or SOURCE:I,J-K");
        let mut items = Vec::new();
        for item in spec.split_whitespace() {
            let (source, list) = item.split_once(':').map_or((None, item), |(s, l)| (Some(s), l));
            if let Some(name) = source {
                source_index(mixture, name).with_context(|| format!("--episodes {spec}: `{name}`"))?;
            }
            let ranges = list
                .split(',')
                .map(|r| {
                    let (a, b) = r.split_once('-').unwrap_or((r, r));
                    match (a.parse::<u32>(), b.parse::<u32>()) {
                        (Ok(a), Ok(b)) if a <= b => Ok(a..=b),
                        _ => Err(bad(item)),
                    }
                })
                .collect::<anyhow::Result<_>>()?;
            items.push((source.map(str::to_owned), ranges));
        }
        if items.is_empty() {
            return Err(bad(spec));
        }
        Ok(Self(items))
    }

    pub fn holds(&self, source: &str, index: u32) -> bool {
        self.0.iter().any(|(s, ranges)| {
            s.as_deref().is_none_or(|s| s == source) && ranges.iter().any(|r| r.contains(&index))
        })
    }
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

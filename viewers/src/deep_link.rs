//! Deep links: what a URL fragment (`#source=ego&episode=12&frame=87&view=heatmap`) says to
//! show — also a layout preset (`layout=robot`) and a compare set
//! (`compare=ego:3,robot:1&align=phase&at=0.5`). Parsing is forgiving — unknown keys and
//! bad values are dropped, so an old or hand-edited link still opens what it can.

use acego_session::{Alignment, MAX_COMPARED};

use crate::layout::{Preset, View};

/// What a link shows; every part is optional.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DeepLink {
    /// The source's name in the mixture.
    pub source: Option<String>,
    /// The dataset's `episode_index` (as LeRobot numbers episodes), not a list position.
    pub episode: Option<usize>,
    pub frame: Option<usize>,
    /// The view brought to the front.
    pub view: Option<View>,
    /// The layout preset, where the user chose one (else it follows the source kind).
    pub layout: Option<Preset>,
    /// Compared episodes as (source name, `episode_index`), at most [`MAX_COMPARED`].
    pub compare: Vec<(String, usize)>,
    pub align: Option<Alignment>,
    /// The compare clock (a step, seconds or φ, as `align` says).
    pub at: Option<f64>,
}

impl DeepLink {
    /// Parse a fragment, with or without its leading `#`.
    pub fn parse(fragment: &str) -> Self {
        let mut link = Self::default();
        for pair in fragment.trim_start_matches('#').split('&') {
            let Some((key, value)) = pair.split_once('=') else { continue };
            let value = decode(value);
            match key {
                "source" if !value.is_empty() => link.source = Some(value),
                "episode" => link.episode = value.parse().ok(),
                "frame" => link.frame = value.parse().ok(),
                "view" => link.view = View::from_key(&value),
                "layout" => link.layout = Preset::from_key(&value),
                "compare" => link.compare = parse_compare(pair.split_once('=').map_or("", |p| p.1)),
                "align" => link.align = Alignment::from_key(&value),
                "at" => link.at = value.parse().ok().filter(|v: &f64| v.is_finite() && *v >= 0.0),
                _ => {}
            }
        }
        link
    }

    /// The fragment, without `#`, keys in a fixed order.
    pub fn fragment(&self) -> String {
        let mut parts = Vec::new();
        if let Some(s) = &self.source {
            parts.push(format!("source={}", encode(s)));
        }
        if let Some(e) = self.episode {
            parts.push(format!("episode={e}"));
        }
        if let Some(f) = self.frame {
            parts.push(format!("frame={f}"));
        }
        if let Some(v) = self.view {
            parts.push(format!("view={}", v.key()));
        }
        if let Some(l) = self.layout {
            parts.push(format!("layout={}", l.key()));
        }
        if !self.compare.is_empty() {
            let set: Vec<String> = self.compare.iter().map(|(s, e)| format!("{}:{e}", encode(s))).collect();
            parts.push(format!("compare={}", set.join(",")));
        }
        if let Some(a) = self.align {
            parts.push(format!("align={}", a.key()));
        }
        if let Some(at) = self.at {
            parts.push(format!("at={at}"));
        }
        parts.join("&")
    }
}

/// `name:index,name:index` (names percent-encoded, so `:` and `,` inside them are escaped);
/// bad entries are dropped, duplicates and entries past [`MAX_COMPARED`] too.
fn parse_compare(raw: &str) -> Vec<(String, usize)> {
    let mut set: Vec<(String, usize)> = Vec::new();
    for entry in raw.split(',') {
        let Some((name, index)) = entry.rsplit_once(':') else { continue };
        let (name, Ok(index)) = (decode(name), index.parse::<usize>()) else { continue };
        if !name.is_empty() && set.len() < MAX_COMPARED && !set.iter().any(|(n, i)| *n == name && *i == index)
        {
            set.push((name, index));
        }
    }
    set
}

/// Percent-encode everything but unreserved URL characters.
pub fn encode(s: &str) -> String {
    s.bytes()
        .map(|b| match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'_' | b'.' | b'~' => (b as char).to_string(),
            b => format!("%{b:02X}"),
        })
        .collect()
}

/// Undo [`encode`] (and `+` for space, as forms write it).
pub fn decode(s: &str) -> String {
    acego_loaders::http_source::percent_decode(&s.replace('+', " "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_forgiving_parse() {
        let link = DeepLink {
            source: Some("ego demo/α".into()),
            episode: Some(12),
            frame: Some(87),
            view: Some(View::Scene3d),
            ..Default::default()
        };
        let f = link.fragment();
        assert_eq!(f, "source=ego%20demo%2F%CE%B1&episode=12&frame=87&view=3d");
        assert_eq!(DeepLink::parse(&format!("#{f}")), link);
        let odd = DeepLink::parse("#frame=x&episode=3&zoom=2&view=nope&source=&junk");
        assert_eq!(odd, DeepLink { episode: Some(3), ..Default::default() });
        assert_eq!(DeepLink::parse("source=ego&episode=12&frame=87&view=heatmap").view, Some(View::Heatmap));
    }

    #[test]
    fn compare_sets_and_layouts_round_trip() {
        let link = DeepLink {
            view: Some(View::CompareDiff),
            layout: Some(Preset::Compare),
            compare: vec![("ego, demo:1".into(), 3), ("robot_demo".into(), 0)],
            align: Some(Alignment::Phase),
            at: Some(0.25),
            ..Default::default()
        };
        let f = link.fragment();
        assert_eq!(
            f,
            "view=compare-diff&layout=compare&compare=ego%2C%20demo%3A1:3,robot_demo:0&align=phase&at=0.25"
        );
        assert_eq!(DeepLink::parse(&f), link);
        let odd =
            DeepLink::parse("compare=a:1,junk,b:x,a:1,:2,c:3,d:4,e:5,f:6&align=sideways&at=-1&layout=grid");
        let names: Vec<&str> = odd.compare.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["a", "c", "d", "e"], "bad, repeated and excess entries dropped");
        assert_eq!((odd.align, odd.at, odd.layout), (None, None, None));
    }
}

//! Deep links: what a URL fragment (`#source=ego&episode=12&frame=87&view=heatmap`) says to
//! show. Parsing is forgiving — unknown keys and bad values are dropped, so an old or
//! hand-edited link still opens what it can.

/// The views under the timeline, as a link names them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum BottomTab {
    Heatmap,
    Plots,
    Coverage,
    Morphology,
    Scene3d,
}

impl BottomTab {
    pub const ALL: [Self; 5] = [Self::Heatmap, Self::Plots, Self::Coverage, Self::Morphology, Self::Scene3d];

    /// The name in links.
    pub fn key(self) -> &'static str {
        match self {
            Self::Heatmap => "heatmap",
            Self::Plots => "plots",
            Self::Coverage => "coverage",
            Self::Morphology => "morphology",
            Self::Scene3d => "3d",
        }
    }

    /// The tab's label.
    pub fn label(self) -> &'static str {
        match self {
            Self::Heatmap => "reliability heatmap",
            Self::Plots => "action plots",
            Self::Coverage => "coverage",
            Self::Morphology => "morphology",
            Self::Scene3d => "3D",
        }
    }

    pub fn from_key(key: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.key() == key)
    }
}

/// What a link shows; every part is optional.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct DeepLink {
    /// The source's name in the mixture.
    pub source: Option<String>,
    /// The dataset's `episode_index` (as LeRobot numbers episodes), not a list position.
    pub episode: Option<usize>,
    pub frame: Option<usize>,
    pub view: Option<BottomTab>,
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
                "view" => link.view = BottomTab::from_key(&value),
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
        parts.join("&")
    }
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
            view: Some(BottomTab::Scene3d),
        };
        let f = link.fragment();
        assert_eq!(f, "source=ego%20demo%2F%CE%B1&episode=12&frame=87&view=3d");
        assert_eq!(DeepLink::parse(&format!("#{f}")), link);
        let odd = DeepLink::parse("#frame=x&episode=3&zoom=2&view=nope&source=&junk");
        assert_eq!(odd, DeepLink { episode: Some(3), ..Default::default() });
        assert_eq!(
            DeepLink::parse("source=ego&episode=12&frame=87&view=heatmap").view,
            Some(BottomTab::Heatmap)
        );
    }
}

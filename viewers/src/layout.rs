//! The workbench's dockable layout: views as tiles the user splits, resizes, moves and
//! closes (egui_tiles, as Rerun lays out its viewer). One tree per preset — robot episodes,
//! human episodes, compare mode — each with a default and each kept between runs.

use egui_tiles::{Container, Tile, TileId, Tiles, Tree};

/// A view the layout can hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum View {
    /// The camera image with the projected trajectories.
    Camera,
    Scene3d,
    Heatmap,
    Plots,
    Coverage,
    Morphology,
    /// The compared episodes' cameras side by side.
    Compare,
    /// The compared episodes' trajectories overlaid in the canonical camera frame.
    CompareTrajectories,
    /// The compared episodes' QC verdicts rule by rule, and pairing suggestions.
    CompareDiff,
    /// The projection doctor and the source's video-window findings.
    Doctor,
}

impl View {
    pub const ALL: [Self; 10] = [
        Self::Camera,
        Self::Scene3d,
        Self::Heatmap,
        Self::Plots,
        Self::Coverage,
        Self::Morphology,
        Self::Compare,
        Self::CompareTrajectories,
        Self::CompareDiff,
        Self::Doctor,
    ];

    /// The name in links.
    pub fn key(self) -> &'static str {
        match self {
            Self::Camera => "camera",
            Self::Scene3d => "3d",
            Self::Heatmap => "heatmap",
            Self::Plots => "plots",
            Self::Coverage => "coverage",
            Self::Morphology => "morphology",
            Self::Compare => "compare",
            Self::CompareTrajectories => "compare-trajectories",
            Self::CompareDiff => "compare-diff",
            Self::Doctor => "doctor",
        }
    }

    /// The tab's title.
    pub fn label(self) -> &'static str {
        match self {
            Self::Camera => "camera",
            Self::Scene3d => "3D",
            Self::Heatmap => "reliability heatmap",
            Self::Plots => "action plots",
            Self::Coverage => "coverage",
            Self::Morphology => "morphology",
            Self::Compare => "compare: cameras",
            Self::CompareTrajectories => "compare: trajectories",
            Self::CompareDiff => "compare: verdicts",
            Self::Doctor => "doctor",
        }
    }

    pub fn from_key(key: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|v| v.key() == key)
    }
}

/// A named layout: which tree is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Preset {
    /// Camera and 3D side by side over the data views.
    Robot,
    /// Camera and heatmap side by side over the data views.
    Human,
    /// The compared episodes over their trajectories and verdicts.
    Compare,
}

impl Preset {
    pub const ALL: [Self; 3] = [Self::Robot, Self::Human, Self::Compare];

    pub fn key(self) -> &'static str {
        match self {
            Self::Robot => "robot",
            Self::Human => "human",
            Self::Compare => "compare",
        }
    }

    pub fn from_key(key: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.key() == key)
    }

    /// The default arrangement: a main row (`share` of the height) over a row or tab group.
    pub fn default_tree(self) -> Tree<View> {
        use View::*;
        let (top, bottom, share): (&[View], &[View], f32) = match self {
            Self::Robot => (&[Camera, Scene3d], &[Heatmap, Plots, Morphology, Coverage, Doctor], 0.66),
            Self::Human => (&[Camera, Heatmap], &[Plots, Coverage, Scene3d, Morphology, Doctor], 0.66),
            Self::Compare => (&[Compare], &[CompareTrajectories, CompareDiff], 0.55),
        };
        let mut tiles = Tiles::default();
        let top: Vec<TileId> = top.iter().map(|v| tiles.insert_pane(*v)).collect();
        let bottom: Vec<TileId> = bottom.iter().map(|v| tiles.insert_pane(*v)).collect();
        let top = tiles.insert_horizontal_tile(top);
        let bottom = if self == Self::Compare {
            tiles.insert_horizontal_tile(bottom)
        } else {
            tiles.insert_tab_tile(bottom)
        };
        let mut root = egui_tiles::Linear::new(egui_tiles::LinearDir::Vertical, vec![top, bottom]);
        root.shares.set_share(top, share);
        root.shares.set_share(bottom, 1.0 - share);
        let root = tiles.insert_new(Tile::Container(Container::Linear(root)));
        Tree::new(egui::Id::unique(("acego-layout", self.key())), root, tiles)
    }
}

/// The trees of every preset, as the user arranged them.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Layouts {
    robot: Tree<View>,
    human: Tree<View>,
    compare: Tree<View>,
}

impl Default for Layouts {
    fn default() -> Self {
        Self {
            robot: Preset::Robot.default_tree(),
            human: Preset::Human.default_tree(),
            compare: Preset::Compare.default_tree(),
        }
    }
}

impl Layouts {
    pub fn tree(&self, preset: Preset) -> &Tree<View> {
        match preset {
            Preset::Robot => &self.robot,
            Preset::Human => &self.human,
            Preset::Compare => &self.compare,
        }
    }

    pub fn tree_mut(&mut self, preset: Preset) -> &mut Tree<View> {
        match preset {
            Preset::Robot => &mut self.robot,
            Preset::Human => &mut self.human,
            Preset::Compare => &mut self.compare,
        }
    }

    /// Back to the preset's default arrangement.
    pub fn reset(&mut self, preset: Preset) {
        *self.tree_mut(preset) = preset.default_tree();
    }

    /// Whether the preset's tree holds `view`.
    pub fn contains(&self, preset: Preset, view: View) -> bool {
        self.tree(preset).tiles.find_pane(&view).is_some()
    }

    /// Bring `view` to the front (the active tab of its group); a view the user had closed
    /// comes back as a tab of the last tab group (the data views under the main row).
    pub fn show(&mut self, preset: Preset, view: View) {
        let tree = self.tree_mut(preset);
        if tree.tiles.find_pane(&view).is_none() {
            let pane = tree.tiles.insert_pane(view);
            let group = tree
                .tiles
                .iter()
                .filter(|(_, t)| matches!(t, Tile::Container(Container::Tabs(_))))
                .map(|(id, _)| *id)
                .filter(|id| tree.tiles.is_visible(*id))
                // The lowest, then rightmost, drawn group; by id before anything is drawn.
                .max_by_key(|id| {
                    (tree.tiles.rect(*id).map_or(0, |r| (r.bottom() * 4.0 + r.right()) as i64), id.0)
                });
            match (group, tree.root) {
                (Some(g), _) => {
                    if let Some(Tile::Container(c)) = tree.tiles.get_mut(g) {
                        c.add_child(pane);
                    }
                }
                (None, Some(root)) => tree.root = Some(tree.tiles.insert_tab_tile(vec![root, pane])),
                (None, None) => tree.root = Some(pane),
            }
        }
        tree.make_active(|_, tile| matches!(tile, Tile::Pane(v) if *v == view));
    }

    /// Close `view` in the preset's tree (if it is there).
    pub fn close(&mut self, preset: Preset, view: View) {
        let tree = self.tree_mut(preset);
        if let Some(id) = tree.tiles.find_pane(&view) {
            tree.remove_recursively(id);
        }
    }

    /// The views visible now in the preset's tree (every active tab, every split).
    pub fn visible(&self, preset: Preset) -> Vec<View> {
        let tree = self.tree(preset);
        tree.active_tiles().into_iter().filter_map(|id| tree.tiles.get_pane(&id).copied()).collect()
    }

    /// Where the children of the preset's root split were drawn last frame (tests drag the
    /// divider between them).
    pub fn split_rects(&self, preset: Preset) -> Vec<egui::Rect> {
        let tree = self.tree(preset);
        let Some(Tile::Container(c)) = tree.root.and_then(|r| tree.tiles.get(r)) else { return Vec::new() };
        c.children().filter_map(|id| tree.tiles.rect(*id)).collect()
    }

    /// Where a view was drawn last frame.
    pub fn rect(&self, preset: Preset, view: View) -> Option<egui::Rect> {
        let tree = self.tree(preset);
        tree.tiles.rect(tree.tiles.find_pane(&view)?)
    }

    /// The share of the first child of the preset's root split (what a drag of the divider
    /// between the main row and the rest changes).
    pub fn root_share(&self, preset: Preset) -> Option<f32> {
        let tree = self.tree(preset);
        let Some(Tile::Container(Container::Linear(l))) = tree.root.and_then(|r| tree.tiles.get(r)) else {
            return None;
        };
        let first = *l.children.first()?;
        let total: f32 = l.children.iter().map(|c| l.shares[*c]).sum();
        Some(l.shares[first] / total)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_show_the_main_views_side_by_side() {
        let l = Layouts::default();
        assert_eq!(l.visible(Preset::Robot), [View::Camera, View::Scene3d, View::Heatmap]);
        assert_eq!(l.visible(Preset::Human), [View::Camera, View::Heatmap, View::Plots]);
        assert_eq!(l.visible(Preset::Compare), [View::Compare, View::CompareTrajectories, View::CompareDiff]);
        assert!((l.root_share(Preset::Robot).unwrap() - 0.66).abs() < 1e-6);
        for v in View::ALL {
            assert_eq!(View::from_key(v.key()), Some(v));
        }
    }

    #[test]
    fn closed_views_come_back_and_reset_restores() {
        let mut l = Layouts::default();
        l.close(Preset::Robot, View::Scene3d);
        assert!(!l.contains(Preset::Robot, View::Scene3d));
        l.show(Preset::Robot, View::Scene3d);
        assert!(l.visible(Preset::Robot).contains(&View::Scene3d));
        assert!(l.visible(Preset::Robot).contains(&View::Camera), "back as a tab, the rest stays in view");
        l.show(Preset::Robot, View::Coverage);
        assert!(l.visible(Preset::Robot).contains(&View::Coverage), "a tab made active");
        l.reset(Preset::Robot);
        assert_eq!(l, Layouts::default());
        let json = serde_json::to_string(&l).unwrap();
        assert_eq!(serde_json::from_str::<Layouts>(&json).unwrap(), l);
    }
}

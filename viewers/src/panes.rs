//! What each tile of the layout draws: the workbench lends its state for one frame and the
//! tile tree calls back per visible view.

use egui_tiles::{TileId, Tiles, UiResponse};

use acego_session::{Episode, Session};

use crate::compare_view::{self, CompareAction, CompareState};
use crate::doctor_view::{self, DoctorAction, DoctorState};
use crate::episode_view::{self, ImageView};
use crate::layout::View;
use crate::plots::PlotSelection;
use crate::scene3d::panel::ScenePanel;
use crate::{coverage_view, heatmap, morphology_view, plots};

/// The workbench's state as the views need it for one frame.
pub struct Panes<'a> {
    pub session: &'a Session,
    pub episode: Option<&'a Episode>,
    pub frame: usize,
    /// Camera names with their decoded pictures at the playhead.
    pub cameras: &'a [(String, Option<egui::TextureHandle>)],
    pub all_cameras: &'a mut bool,
    pub image_view: &'a mut ImageView,
    pub heatmap_texture: &'a mut Option<egui::TextureHandle>,
    pub plot_selection: &'a mut PlotSelection,
    pub render_state: Option<&'a egui_wgpu::RenderState>,
    pub scene: &'a mut Option<ScenePanel>,
    pub compare: &'a mut CompareState,
    /// Per pinned episode, its main camera's picture at the step the clock gives it.
    pub compare_textures: &'a [Option<egui::TextureHandle>],
    pub actions: Vec<CompareAction>,
    pub doctor: &'a mut DoctorState,
    pub doctor_action: Option<DoctorAction>,
}

impl std::fmt::Debug for Panes<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Panes").field("frame", &self.frame).finish_non_exhaustive()
    }
}

impl Panes<'_> {
    fn episode_view(&mut self, ui: &mut egui::Ui, view: View) {
        let Some(ep) = self.episode else {
            ui.label("select an episode");
            return;
        };
        let session = self.session;
        match view {
            View::Camera => self.camera(ui, ep),
            View::Heatmap => {
                let w_data = session.summary().sources[ep.reference.source]
                    .reliability
                    .as_ref()
                    .map_or([1.0; 2], |r| r.w_data);
                let params = &session.mixture().config.reliability;
                heatmap::show(ui, ep, self.frame, self.heatmap_texture, w_data, params);
            }
            View::Plots => plots::show(ui, ep, self.frame, self.plot_selection),
            View::Scene3d => match (crate::scene3d::nothing_to_draw(session, ep), self.render_state) {
                (Some(why), _) => {
                    ui.weak(why);
                }
                (None, Some(rs)) => {
                    let scene = self.scene.get_or_insert_with(|| ScenePanel::new(&rs.device));
                    scene.show(ui, rs, session, ep, self.frame);
                }
                (None, None) => {
                    ui.label("the 3D view needs the window's wgpu renderer");
                }
            },
            View::Morphology => {
                let s = ep.reference.source;
                let name = session.source_name(s);
                match session.robot(s) {
                    Some(Ok(robot)) => morphology_view::show(ui, name, Some(&robot.graph)),
                    Some(Err(e)) => {
                        ui.label(format!("robot of `{name}` did not load: {e}"));
                    }
                    None => morphology_view::show(ui, name, None),
                }
            }
            View::Doctor => {
                let main = ep.main_camera.as_ref();
                let texture =
                    self.cameras.iter().find(|(n, _)| Some(n) == main).and_then(|(_, t)| t.as_ref());
                let action = doctor_view::show(ui, session, self.doctor, ep, self.frame, texture);
                self.doctor_action = self.doctor_action.take().or(action);
            }
            View::Coverage | View::Compare | View::CompareTrajectories | View::CompareDiff => {}
        }
    }

    /// The overlay camera, or every camera side by side (in sync).
    fn camera(&mut self, ui: &mut egui::Ui, ep: &Episode) {
        if ep.cameras.len() > 1 {
            ui.checkbox(self.all_cameras, format!("all {} cameras side by side", ep.cameras.len()));
        }
        if self.cameras.len() <= 1 {
            let tex = self.cameras.first().and_then(|(_, t)| t.as_ref());
            episode_view::show(ui, ep, self.frame, tex, self.image_view);
            return;
        }
        let (frame, view) = (self.frame, &mut *self.image_view);
        ui.columns(self.cameras.len(), |cols| {
            for (col, (name, tex)) in cols.iter_mut().zip(self.cameras) {
                col.label(name);
                if Some(name) == ep.main_camera.as_ref() {
                    episode_view::show(col, ep, frame, tex.as_ref(), view);
                } else if let Some(t) = tex {
                    col.add(egui::Image::new(t).shrink_to_fit());
                }
            }
        });
    }

    fn compare_view(&mut self, ui: &mut egui::Ui, view: View) {
        if !self.compare.is_active() {
            ui.label("pin two to four episodes to compare them (V pins the selected one, or \"compare\" beside a suggestion)");
            return;
        }
        let action = match view {
            View::Compare => {
                compare_view::cameras(ui, self.session, self.compare, self.compare_textures);
                None
            }
            View::CompareTrajectories => {
                compare_view::trajectories(ui, self.session, self.compare);
                None
            }
            _ => compare_view::verdicts(ui, self.session, self.compare),
        };
        self.actions.extend(action);
    }
}

impl egui_tiles::Behavior<View> for Panes<'_> {
    fn pane_ui(&mut self, ui: &mut egui::Ui, _tile_id: TileId, view: &mut View) -> UiResponse {
        // A margin inside each tile, and nothing drawn outside it.
        let rect = ui.max_rect().shrink(4.0);
        let mut ui = ui.new_child(egui::UiBuilder::new().max_rect(rect));
        ui.set_clip_rect(rect);
        match *view {
            View::Coverage => coverage_view::show(&mut ui, self.session),
            View::Compare | View::CompareTrajectories | View::CompareDiff => {
                self.compare_view(&mut ui, *view);
            }
            v => self.episode_view(&mut ui, v),
        }
        UiResponse::None
    }

    fn tab_title_for_pane(&mut self, view: &View) -> egui::WidgetText {
        view.label().into()
    }

    fn is_tab_closable(&self, _tiles: &Tiles<View>, _tile_id: TileId) -> bool {
        true
    }

    fn simplification_options(&self) -> egui_tiles::SimplificationOptions {
        egui_tiles::SimplificationOptions { all_panes_must_have_tabs: true, ..Default::default() }
    }
}

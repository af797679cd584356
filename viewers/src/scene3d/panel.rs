//! The 3D view inside an egui panel: rendered offscreen on the window's own wgpu device
//! (native or WebGL2/WebGPU) and shown as an egui texture; drag orbits, right-drag pans,
//! scroll zooms.

use egui_wgpu::wgpu;

use crate::scene3d::{OrbitCamera, Primitives, SceneRenderer, episode_scene};
use acego_session::{Episode, EpisodeRef, Session};

/// The renderer, its egui texture and the orbit camera, kept between frames.
pub struct ScenePanel {
    renderer: SceneRenderer,
    texture: Option<egui::TextureId>,
    camera: Option<OrbitCamera>,
    primitives: Primitives,
    /// The episode the camera was framed for.
    framed: Option<EpisodeRef>,
}

impl ScenePanel {
    pub fn new(device: &wgpu::Device) -> Self {
        Self {
            renderer: SceneRenderer::new(device),
            texture: None,
            camera: None,
            primitives: Primitives::default(),
            framed: None,
        }
    }

    /// Draw the episode's scene at `frame` into the rest of `ui`.
    pub fn show(
        &mut self,
        ui: &mut egui::Ui,
        rs: &egui_wgpu::RenderState,
        session: &Session,
        ep: &Episode,
        frame: usize,
    ) {
        let (scene, up) = episode_scene(session, ep, frame, &self.primitives);
        if self.framed != Some(ep.reference) || self.camera.is_none() {
            self.camera = Some(OrbitCamera::framing(&scene, up));
            self.framed = Some(ep.reference);
        }
        let size = ui.available_size().max(egui::vec2(64.0, 64.0));
        let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
        let camera = self.camera.as_mut().expect("framed above");
        camera.interact(&response, ui);
        let ppp = ui.ctx().pixels_per_point();
        let px = [(rect.width() * ppp) as u32, (rect.height() * ppp) as u32];
        let view = self.renderer.render(&rs.device, &rs.queue, &scene, camera, px);
        let mut renderer = rs.renderer.write();
        let filter = wgpu::FilterMode::Linear;
        let id = match self.texture {
            Some(id) => {
                renderer.update_egui_texture_from_wgpu_texture(&rs.device, &view, filter, id);
                id
            }
            None => *self.texture.insert(renderer.register_native_texture(&rs.device, &view, filter)),
        };
        let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
        ui.painter().image(id, rect, uv, egui::Color32::WHITE);
    }
}

impl std::fmt::Debug for ScenePanel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ScenePanel").field("framed", &self.framed).finish_non_exhaustive()
    }
}

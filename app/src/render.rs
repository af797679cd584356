//! Who draws offscreen pictures (the headless report, the GUI tests): the GPU through wgpu
//! where an adapter exists, else the CPU rasterisers of `acego-viewers` (egui's tessellated
//! output and the 3D scene), so a machine without any graphics driver still gets every view.
//! The GUI itself always runs on wgpu.

use acego_viewers::egui_raster::EguiRaster;
use acego_viewers::scene3d::{OrbitCamera, Scene, SceneRenderer};
use image::RgbaImage;

/// `--renderer`: what the user asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum RendererChoice {
    /// The GPU when a wgpu adapter exists, else the CPU (with a one-line notice).
    #[default]
    Auto,
    Gpu,
    Cpu,
}

/// The renderer in use.
#[derive(Clone)]
pub enum Renderer {
    Gpu(egui_wgpu::RenderState),
    Cpu,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A wgpu device for offscreen work, preferring software adapters like the test harness
/// does (the pictures then match across machines); `Err` says why there is none.
pub fn gpu() -> Result<egui_wgpu::RenderState, String> {
    let mut setup = egui_kittest::wgpu::default_wgpu_setup();
    // Offscreen work needs no GL: its EGL probing only prints noise (XDG_RUNTIME_DIR) on
    // headless machines. WGPU_BACKEND still chooses.
    if let egui_wgpu::WgpuSetup::CreateNew(new) = &mut setup
        && std::env::var_os("WGPU_BACKEND").is_none()
    {
        new.instance_descriptor.backends = egui_wgpu::wgpu::Backends::PRIMARY;
    }
    let instance = pollster::block_on(setup.new_instance());
    let config = egui_wgpu::WgpuConfiguration { wgpu_setup: setup, ..Default::default() };
    pollster::block_on(egui_wgpu::RenderState::create(
        &config,
        &instance,
        None,
        egui_wgpu::RendererOptions::PREDICTABLE,
    ))
    .map_err(|e| e.to_string())
}

impl Renderer {
    /// Resolve a choice; `Auto` without an adapter prints one line and uses the CPU.
    pub fn select(choice: RendererChoice) -> Result<Self, String> {
        match choice {
            RendererChoice::Cpu => Ok(Renderer::Cpu),
            RendererChoice::Gpu => gpu().map(Renderer::Gpu).map_err(|e| {
                format!("--renderer gpu: no wgpu adapter ({e}); use --renderer cpu, or install a Vulkan/GL driver (Debian: mesa-vulkan-drivers)")
            }),
            RendererChoice::Auto => Ok(gpu().map_or_else(
                |e| {
                    eprintln!("note: no GPU adapter ({e}): rendering on the CPU");
                    Renderer::Cpu
                },
                Renderer::Gpu,
            )),
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Renderer::Gpu(_) => "gpu",
            Renderer::Cpu => "cpu",
        }
    }

    /// A harness that draws egui's output this way (one harness per GPU render state).
    pub fn harness<S>(&self, builder: egui_kittest::HarnessBuilder<S>) -> egui_kittest::HarnessBuilder<S> {
        match self {
            Renderer::Gpu(rs) => {
                builder.renderer(egui_kittest::wgpu::WgpuTestRenderer::from_render_state(rs.clone()))
            }
            Renderer::Cpu => builder.renderer(CpuRenderer::default()),
        }
    }

    /// The 3D scene from `camera` at `size` pixels.
    pub fn scene(
        &self,
        gpu_scene: &mut Option<SceneRenderer>,
        scene: &Scene,
        camera: &OrbitCamera,
        size: [u32; 2],
    ) -> Option<RgbaImage> {
        match self {
            Renderer::Gpu(rs) => {
                let r = gpu_scene.get_or_insert_with(|| SceneRenderer::new(&rs.device));
                r.render(&rs.device, &rs.queue, scene, camera, size);
                let (w, h, rgba) = r.read_back(&rs.device, &rs.queue)?;
                RgbaImage::from_raw(w, h, rgba)
            }
            Renderer::Cpu => {
                let rgba = acego_viewers::scene3d::soft::render(scene, camera, size);
                RgbaImage::from_raw(size[0].max(1), size[1].max(1), rgba)
            }
        }
    }
}

/// egui_kittest's renderer interface over the CPU rasteriser.
#[derive(Debug, Default)]
pub struct CpuRenderer {
    raster: EguiRaster,
}

impl egui_kittest::TestRenderer for CpuRenderer {
    fn handle_delta(&mut self, delta: &mut egui::TexturesDelta) {
        self.raster.update_textures(delta);
    }

    fn render(&mut self, ctx: &egui::Context, output: &egui::FullOutput) -> Result<RgbaImage, String> {
        let ppp = ctx.pixels_per_point();
        let size = ctx.content_rect().size() * ppp;
        let size = [size.x.round() as u32, size.y.round() as u32];
        let primitives = ctx.tessellate(output.shapes.clone(), ppp);
        let rgba = self.raster.paint(&primitives, ppp, size);
        RgbaImage::from_raw(size[0], size[1], rgba).ok_or_else(|| "empty picture".to_owned())
    }
}

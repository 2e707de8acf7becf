//! The 3D view inside egui, after egui's `custom3d_wgpu` example: the view's GPU objects
//! live in egui's callback resources, and each frame a paint callback over the view's
//! rectangle draws the scene into an offscreen [`Canvas`] with its own depth buffer
//! (`prepare`, recorded into egui's encoder before egui's pass) and copies it into egui's
//! pass texel for texel (`paint`). egui's pass needs no depth buffer, which on a software
//! rasteriser costs more than the whole 3D view. The same code runs in the window and
//! headless; only the owner of the render pass differs. There are two views, each with
//! its own renderer and canvas: the main one and the tip camera's picture-in-picture
//! (made the first time it is drawn).

use crate::render::canvas::{COLOR_FORMAT, CanvasBlit};
use crate::render::{Camera, Canvas, Renderer, SceneData, ViewOptions};

/// One view's renderer, canvas and blit.
struct ViewTarget {
    renderer: Renderer,
    canvas: Option<Canvas>,
    blit: CanvasBlit,
}

impl ViewTarget {
    fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        Self {
            renderer: Renderer::new(device, COLOR_FORMAT),
            canvas: None,
            blit: CanvasBlit::new(device, format),
        }
    }
}

/// Which view a callback draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewSlot {
    /// The scene camera's view (or the tip camera's, when it is the main view).
    Main,
    /// The tip camera's picture-in-picture.
    Tip,
}

/// The views' GPU objects, kept in egui's callback resources.
pub struct ViewResources {
    main: ViewTarget,
    tip: Option<ViewTarget>,
    format: wgpu::TextureFormat,
}

impl ViewResources {
    /// The last drawn canvas of the main view (the 3D view alone).
    pub fn canvas(&self) -> Option<&Canvas> {
        self.main.canvas.as_ref()
    }

    /// The last drawn canvas of the tip camera's picture-in-picture.
    pub fn tip_canvas(&self) -> Option<&Canvas> {
        self.tip.as_ref().and_then(|t| t.canvas.as_ref())
    }
}

/// Makes sure egui's renderer holds the view's resources for target `format`.
pub fn install(
    device: &wgpu::Device,
    egui_renderer: &mut egui_wgpu::Renderer,
    format: wgpu::TextureFormat,
) {
    let resources = &mut egui_renderer.callback_resources;
    if resources
        .get::<ViewResources>()
        .is_none_or(|r| r.format != format)
    {
        resources.insert(ViewResources {
            main: ViewTarget::new(device, format),
            tip: None,
            format,
        });
    }
}

/// One frame of the 3D view: what to draw and the view's size in pixels.
pub struct ViewCallback {
    /// The scene.
    pub scene: SceneData,
    /// The camera.
    pub camera: Camera,
    /// Drawing options.
    pub options: ViewOptions,
    /// Size of the view (physical pixels).
    pub size_px: [u32; 2],
    /// Which view.
    pub slot: ViewSlot,
}

impl egui_wgpu::CallbackTrait for ViewCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        let Some(views) = resources.get_mut::<ViewResources>() else {
            return Vec::new();
        };
        let format = views.format;
        let view = match self.slot {
            ViewSlot::Main => &mut views.main,
            ViewSlot::Tip => views
                .tip
                .get_or_insert_with(|| ViewTarget::new(device, format)),
        };
        let size = self.size_px.map(|v| v.clamp(1, 8192));
        if view.canvas.as_ref().is_none_or(|c| c.size != size) {
            let canvas = Canvas::new(device, size[0], size[1]);
            view.blit.set_source(device, &canvas);
            view.canvas = Some(canvas);
        }
        if let Some(canvas) = &view.canvas {
            view.renderer.draw(
                device,
                queue,
                encoder,
                canvas,
                &self.scene,
                &self.camera,
                &self.options,
            );
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        let Some(views) = resources.get::<ViewResources>() else {
            return;
        };
        let view = match self.slot {
            ViewSlot::Main => Some(&views.main),
            ViewSlot::Tip => views.tip.as_ref(),
        };
        if let Some(view) = view {
            view.blit.paint(pass);
        }
    }
}

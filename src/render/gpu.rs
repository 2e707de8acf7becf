//! The GPU half of drawing: pipelines for lit triangles and lines, a few growable vertex
//! buffers, and the wall kept on the GPU while it stays the same. It takes a device, a
//! queue and a render target, never a window: [`Renderer::prepare`] uploads a frame and
//! [`Renderer::paint`] records its draw calls into any render pass with a
//! [`DEPTH_FORMAT`] depth attachment (the app paints inside egui's pass, so the view costs
//! no extra copy); [`Renderer::draw`] does both into a [`Canvas`] for tests and
//! `endonav render`, which read it back.

use super::camera::Camera;
use super::canvas::{Canvas, DEPTH_FORMAT};
use super::geometry::{self, DrawList, LineVertex, MeshVertex, ViewOptions};
use super::scene::{SceneData, WallMesh};
use super::shaders;
use std::sync::Arc;

/// Background colour (gamma-encoded RGB, as stored).
pub const BACKGROUND: [f64; 3] = [0.10, 0.11, 0.13];

/// Mirrors `Globals` of the shaders.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    light: [f32; 4],
    /// x: 1 for the endoscope's lamp at the eye (0: the key light), y: the distance (mm)
    /// at which the lamp's light has fallen to half.
    lamp: [f32; 4],
}

/// The distance (mm) at which the tip camera's lamp has fallen to half: about the size of
/// a stomach's cavity, so its far wall is dim and the near wall bright.
pub const LAMP_HALF_MM: f32 = 60.0;

/// A vertex buffer that grows (doubling) when a frame needs more.
#[derive(Default)]
struct GrowingBuffer {
    buffer: Option<wgpu::Buffer>,
    capacity: u64,
    count: u32,
    /// Draw through this index buffer and count instead.
    indices: Option<(wgpu::Buffer, u32)>,
}

impl GrowingBuffer {
    fn upload<T: bytemuck::Pod>(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        label: &str,
        data: &[T],
    ) {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        self.count = data.len() as u32;
        if bytes.is_empty() {
            return;
        }
        if self.buffer.is_none() || (bytes.len() as u64) > self.capacity {
            self.capacity = (bytes.len() as u64).next_power_of_two().max(4096);
            self.buffer = Some(device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: self.capacity,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }));
        }
        if let Some(b) = &self.buffer {
            queue.write_buffer(b, 0, bytes);
        }
    }

    fn draw(&self, pass: &mut wgpu::RenderPass<'_>, pipeline: &wgpu::RenderPipeline) {
        if let (Some(b), true) = (&self.buffer, self.count > 0) {
            pass.set_pipeline(pipeline);
            pass.set_vertex_buffer(0, b.slice(..));
            match &self.indices {
                Some((indices, n)) => {
                    pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
                    pass.draw_indexed(0..*n, 0, 0..1);
                }
                None => pass.draw(0..self.count, 0..1),
            }
        }
    }

    /// Makes the buffer draw through `indices` (triangle corners).
    fn set_indices(&mut self, device: &wgpu::Device, label: &str, indices: &[u32]) {
        use wgpu::util::DeviceExt;
        let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytemuck::cast_slice(indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        self.indices = Some((buffer, indices.len() as u32));
    }
}

/// Pipelines and buffers; one per device and target format.
pub struct Renderer {
    format: wgpu::TextureFormat,
    opaque_pipeline: wgpu::RenderPipeline,
    translucent_pipeline: wgpu::RenderPipeline,
    wall_far_pipeline: wgpu::RenderPipeline,
    wall_near_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    overlay_pipeline: wgpu::RenderPipeline,
    globals: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    opaque: GrowingBuffer,
    lines: GrowingBuffer,
    translucent: GrowingBuffer,
    overlay: GrowingBuffer,
    wall_far: GrowingBuffer,
    wall_near: GrowingBuffer,
    wall_source: Option<Arc<WallMesh>>,
    /// The prepared frame is drawn as the endoscope sees it (opaque wall).
    endoscope: bool,
}

impl Renderer {
    /// Creates the pipelines on `device` for colour targets of `format` (with a
    /// [`DEPTH_FORMAT`] depth attachment). An sRGB format gets linear output.
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let fragment_entry = if format.is_srgb() {
            "fs_linear"
        } else {
            "fs_main"
        };
        let module = |name: &str, src: &str| {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(name),
                source: wgpu::ShaderSource::Wgsl(src.into()),
            })
        };
        let mesh = module(shaders::MESH.0, shaders::MESH.1);
        let line = module(shaders::LINE.0, shaders::LINE.1);
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("endonav globals layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("endonav globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("endonav globals"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("endonav pipeline layout"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let mesh_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<MeshVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4],
        };
        let line_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<LineVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4],
        };
        let make = |label: &str,
                    shader: &wgpu::ShaderModule,
                    buffers: wgpu::VertexBufferLayout,
                    kind: Pass| {
            let target = Target {
                layout: &pipeline_layout,
                format,
                fragment_entry,
            };
            pipeline(device, &target, label, shader, buffers, kind)
        };
        Self {
            format,
            opaque_pipeline: make("endonav opaque", &mesh, mesh_layout.clone(), Pass::Opaque),
            translucent_pipeline: make(
                "endonav translucent",
                &mesh,
                mesh_layout.clone(),
                Pass::Translucent,
            ),
            wall_far_pipeline: make(
                "endonav wall far",
                &mesh,
                mesh_layout.clone(),
                Pass::WallFar,
            ),
            wall_near_pipeline: make("endonav wall near", &mesh, mesh_layout, Pass::WallNear),
            line_pipeline: make("endonav lines", &line, line_layout.clone(), Pass::Lines),
            overlay_pipeline: make("endonav overlay", &line, line_layout, Pass::Overlay),
            globals,
            bind_group,
            opaque: GrowingBuffer::default(),
            lines: GrowingBuffer::default(),
            translucent: GrowingBuffer::default(),
            overlay: GrowingBuffer::default(),
            wall_far: GrowingBuffer::default(),
            wall_near: GrowingBuffer::default(),
            wall_source: None,
            endoscope: false,
        }
    }

    /// The colour format it draws to.
    pub fn format(&self) -> wgpu::TextureFormat {
        self.format
    }

    /// Uploads the frame: `scene` seen by `camera` in a viewport of `size` pixels.
    /// Returns the frame's geometry (for statistics).
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        size: [u32; 2],
        scene: &SceneData,
        camera: &Camera,
        options: &ViewOptions,
    ) -> DrawList {
        let [w, h] = size.map(|v| v.max(1));
        let eye = camera.eye();
        let light =
            (eye - camera.focus_mm).normalize_or(glam::Vec3::Z) + glam::Vec3::new(0.3, 0.2, 0.8);
        let globals = Globals {
            view_proj: camera.view_proj(w as f32 / h as f32).to_cols_array_2d(),
            eye: eye.extend(1.0).to_array(),
            light: light.normalize().extend(0.28).to_array(),
            lamp: [
                f32::from(u8::from(options.endoscope)),
                LAMP_HALF_MM,
                0.0,
                0.0,
            ],
        };
        self.endoscope = options.endoscope;
        queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
        let list = geometry::build(scene, options, eye, camera.focus_mm);
        self.opaque
            .upload(device, queue, "endonav opaque vertices", &list.opaque);
        self.lines
            .upload(device, queue, "endonav line vertices", &list.lines);
        self.translucent.upload(
            device,
            queue,
            "endonav translucent vertices",
            &list.translucent,
        );
        self.overlay
            .upload(device, queue, "endonav overlay vertices", &list.overlay);
        self.update_wall(
            device,
            queue,
            scene.wall.as_ref().filter(|_| options.show_wall),
        );
        list
    }

    /// Records the prepared frame's draw calls (the pass's viewport is the view).
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_bind_group(0, &self.bind_group, &[]);
        self.opaque.draw(pass, &self.opaque_pipeline);
        self.lines.draw(pass, &self.line_pipeline);
        if self.endoscope {
            // Inside the cavity the wall is all there is to see: opaque, both sides. The
            // force arrows and the tendons inside the robot are not in a camera's picture.
            self.wall_far.draw(pass, &self.opaque_pipeline);
            self.translucent.draw(pass, &self.translucent_pipeline);
            return;
        }
        // The far side of the wall (its inside, seen through the cavity), then the other
        // translucent things, then the near side over them.
        self.wall_far.draw(pass, &self.wall_far_pipeline);
        self.translucent.draw(pass, &self.translucent_pipeline);
        self.wall_near.draw(pass, &self.wall_near_pipeline);
        self.overlay.draw(pass, &self.overlay_pipeline);
    }

    /// Draws `scene` seen by `camera` into `canvas` (cleared to [`BACKGROUND`] first),
    /// recording into `encoder`. The renderer must have been made for
    /// [`COLOR_FORMAT`](super::canvas::COLOR_FORMAT).
    #[allow(clippy::too_many_arguments)]
    pub fn draw(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        canvas: &Canvas,
        scene: &SceneData,
        camera: &Camera,
        options: &ViewOptions,
    ) -> DrawList {
        let list = self.prepare(device, queue, canvas.size, scene, camera, options);
        let [r, g, b] = BACKGROUND;
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("endonav scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &canvas.color_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a: 1.0 }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &canvas.depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        self.paint(&mut pass);
        drop(pass);
        list
    }

    /// Uploads the wall when it changed (by identity) and drops it when it is gone.
    fn update_wall(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        wall: Option<&Arc<WallMesh>>,
    ) {
        let same = match (wall, &self.wall_source) {
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            (None, None) => true,
            _ => false,
        };
        if same {
            return;
        }
        match wall {
            Some(w) => {
                let indices: Vec<u32> = w.triangles.iter().flatten().copied().collect();
                let far = geometry::wall_vertices(w, geometry::WALL_FAR_ALPHA);
                self.wall_far
                    .upload(device, queue, "endonav wall far", &far);
                self.wall_far
                    .set_indices(device, "endonav wall indices", &indices);
                let near = geometry::wall_vertices(w, geometry::WALL_NEAR_ALPHA);
                self.wall_near
                    .upload(device, queue, "endonav wall near", &near);
                self.wall_near
                    .set_indices(device, "endonav wall indices", &indices);
            }
            None => {
                self.wall_far.count = 0;
                self.wall_near.count = 0;
            }
        }
        self.wall_source = wall.cloned();
    }
}

/// The kinds of draw a frame makes, in the order [`Renderer::paint`] records them.
#[derive(Clone, Copy)]
enum Pass {
    Opaque,
    Translucent,
    WallFar,
    WallNear,
    Lines,
    Overlay,
}

impl Pass {
    /// Which faces are dropped: the wall is drawn twice, its far side then its near side.
    fn cull_mode(self) -> Option<wgpu::Face> {
        match self {
            // Outward (counter-clockwise) faces toward the camera are the near side.
            Pass::WallFar => Some(wgpu::Face::Front),
            Pass::WallNear => Some(wgpu::Face::Back),
            _ => None,
        }
    }

    /// Topology, blending, depth writes and the depth test of the pass.
    fn state(
        self,
    ) -> (
        wgpu::PrimitiveTopology,
        Option<wgpu::BlendState>,
        bool,
        wgpu::CompareFunction,
    ) {
        match self {
            Pass::Opaque => (
                wgpu::PrimitiveTopology::TriangleList,
                None,
                true,
                wgpu::CompareFunction::Less,
            ),
            Pass::Translucent | Pass::WallFar | Pass::WallNear => (
                wgpu::PrimitiveTopology::TriangleList,
                Some(wgpu::BlendState::ALPHA_BLENDING),
                false,
                wgpu::CompareFunction::Less,
            ),
            Pass::Lines => (
                wgpu::PrimitiveTopology::LineList,
                None,
                true,
                wgpu::CompareFunction::LessEqual,
            ),
            Pass::Overlay => (
                wgpu::PrimitiveTopology::LineList,
                Some(wgpu::BlendState::ALPHA_BLENDING),
                false,
                wgpu::CompareFunction::Always,
            ),
        }
    }
}

/// What every pipeline of a renderer shares: its layout and its colour target.
struct Target<'a> {
    layout: &'a wgpu::PipelineLayout,
    format: wgpu::TextureFormat,
    fragment_entry: &'static str,
}

/// One pipeline: `shader` with vertices of `buffers`, drawn as `kind` says into `target`
/// with a [`DEPTH_FORMAT`] depth attachment.
fn pipeline(
    device: &wgpu::Device,
    target: &Target<'_>,
    label: &str,
    shader: &wgpu::ShaderModule,
    buffers: wgpu::VertexBufferLayout,
    kind: Pass,
) -> wgpu::RenderPipeline {
    let (topology, blend, depth_write, depth_compare) = kind.state();
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(target.layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[Some(buffers)],
        },
        primitive: wgpu::PrimitiveState {
            topology,
            cull_mode: kind.cull_mode(),
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(depth_write),
            depth_compare: Some(depth_compare),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: shader,
            entry_point: Some(target.fragment_entry),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: target.format,
                blend,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

//! The GPU half of drawing: pipelines for lit triangles and lines, a few growable vertex
//! buffers, and the wall kept on the GPU while it stays the same. It takes a device, a
//! queue and a render target, never a window: [`Renderer::prepare`] uploads a frame and
//! [`Renderer::paint`] records its draw calls into any render pass with a
//! [`DEPTH_FORMAT`] depth attachment (the app paints inside egui's pass, so the view costs
//! no extra copy); [`Renderer::draw`] does both into a [`Canvas`] for tests and
//! `endonav render`, which read it back.

use super::camera::Camera;
use super::geometry::{self, DrawList, LineVertex, MeshVertex, ViewOptions};
use super::scene::{SceneData, WallMesh};
use std::sync::Arc;

/// Colour format of a canvas (what egui expects of a native texture).
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// Depth format of a canvas.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Background colour (gamma-encoded RGB, as stored).
pub const BACKGROUND: [f64; 3] = [0.10, 0.11, 0.13];

/// Mirrors `Globals` of the shaders.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    light: [f32; 4],
}

/// The colour and depth textures a frame is drawn into.
pub struct Canvas {
    /// Colour texture ([`COLOR_FORMAT`]); can be sampled, copied and drawn into.
    pub color: wgpu::Texture,
    /// View of `color`.
    pub color_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    /// Width and height (pixels).
    pub size: [u32; 2],
}

/// A plain 2D texture of `size` pixels (one mip level, no multisampling).
pub fn texture_2d(
    device: &wgpu::Device,
    label: &str,
    size: [u32; 2],
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

impl Canvas {
    /// A canvas of `width`×`height` pixels (at least 1×1).
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Self {
        let size = [width.max(1), height.max(1)];
        let texture = |label, format, usage| texture_2d(device, label, size, format, usage);
        use wgpu::TextureUsages as U;
        let color = texture(
            "endonav canvas colour",
            COLOR_FORMAT,
            U::RENDER_ATTACHMENT | U::TEXTURE_BINDING | U::COPY_SRC,
        );
        let depth = texture("endonav canvas depth", DEPTH_FORMAT, U::RENDER_ATTACHMENT);
        Self {
            color_view: color.create_view(&wgpu::TextureViewDescriptor::default()),
            depth_view: depth.create_view(&wgpu::TextureViewDescriptor::default()),
            color,
            size,
        }
    }

    /// Copies the colour texture back to the CPU as tightly packed RGBA8 rows, top row first.
    pub fn read_rgba(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Vec<u8>, String> {
        read_texture(device, queue, &self.color, self.size)
    }
}

/// Copies an RGBA8 texture of `size` back to the CPU (tightly packed rows, top first).
pub fn read_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    size: [u32; 2],
) -> Result<Vec<u8>, String> {
    let [w, h] = size;
    let row = 4 * w;
    let padded =
        row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("endonav readback"),
        size: u64::from(padded) * u64::from(h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("endonav readback"),
    });
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    queue.submit([encoder.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: None,
        })
        .map_err(|e| format!("waiting for the GPU: {e}"))?;
    rx.recv()
        .map_err(|e| format!("readback: {e}"))?
        .map_err(|e| format!("readback: {e}"))?;
    let view = buffer
        .get_mapped_range(..)
        .map_err(|e| format!("readback: {e:?}"))?;
    let mut out = Vec::with_capacity((row * h) as usize);
    for y in 0..h as usize {
        let start = y * padded as usize;
        out.extend_from_slice(&view[start..start + row as usize]);
    }
    drop(view);
    buffer.unmap();
    Ok(out)
}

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
}

/// The WGSL sources, by file name (for the renderer and the naga test).
pub const SHADERS: [(&str, &str); 3] = [
    ("mesh.wgsl", include_str!("../../shaders/mesh.wgsl")),
    ("line.wgsl", include_str!("../../shaders/line.wgsl")),
    ("blit.wgsl", include_str!("../../shaders/blit.wgsl")),
];

/// Copies a [`Canvas`] into another render pass (egui's) over the pass's viewport.
pub struct CanvasBlit {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    bind_group: Option<wgpu::BindGroup>,
}

impl CanvasBlit {
    /// A blit into targets of `format` (no depth attachment).
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("blit.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADERS[2].1.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("endonav blit layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("endonav blit"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("endonav blit"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some(if format.is_srgb() {
                    "fs_linear"
                } else {
                    "fs_main"
                }),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        Self {
            pipeline,
            layout,
            bind_group: None,
        }
    }

    /// Points the blit at `canvas` (after the canvas was created or resized).
    pub fn set_source(&mut self, device: &wgpu::Device, canvas: &Canvas) {
        self.bind_group = Some(device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("endonav blit source"),
            layout: &self.layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&canvas.color_view),
            }],
        }));
    }

    /// Draws the canvas over the pass's viewport.
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        if let Some(group) = &self.bind_group {
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.draw(0..3, 0..1);
        }
    }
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
        let mesh = module(SHADERS[0].0, SHADERS[0].1);
        let line = module(SHADERS[1].0, SHADERS[1].1);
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
            let cull_mode = match kind {
                // Outward (counter-clockwise) faces toward the camera are the near side.
                Pass::WallFar => Some(wgpu::Face::Front),
                Pass::WallNear => Some(wgpu::Face::Back),
                _ => None,
            };
            let (topology, blend, depth_write, depth_compare) = match kind {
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
            };
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: shader,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(buffers)],
                },
                primitive: wgpu::PrimitiveState {
                    topology,
                    cull_mode,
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
                    entry_point: Some(fragment_entry),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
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
        };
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
        // The far side of the wall (its inside, seen through the cavity), then the other
        // translucent things, then the near side over them.
        self.wall_far.draw(pass, &self.wall_far_pipeline);
        self.translucent.draw(pass, &self.translucent_pipeline);
        self.wall_near.draw(pass, &self.wall_near_pipeline);
        self.overlay.draw(pass, &self.overlay_pipeline);
    }

    /// Draws `scene` seen by `camera` into `canvas` (cleared to [`BACKGROUND`] first),
    /// recording into `encoder`. The renderer must have been made for [`COLOR_FORMAT`].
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

#[derive(Clone, Copy)]
enum Pass {
    Opaque,
    Translucent,
    WallFar,
    WallNear,
    Lines,
    Overlay,
}

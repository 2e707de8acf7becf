//! What a frame is drawn into and how it leaves: the [`Canvas`] (colour and depth
//! textures), the copy of a texture back to the CPU ([`read_texture`], for tests,
//! `endonav render` and screenshots) and the [`CanvasBlit`] that copies a canvas into
//! another render pass (egui's), texel for texel.

use super::error::RenderError;
use super::shaders;

/// Colour format of a canvas (what egui expects of a native texture).
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// Depth format of a canvas.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The colour and depth textures a frame is drawn into.
pub struct Canvas {
    /// Colour texture ([`COLOR_FORMAT`]); can be sampled, copied and drawn into.
    pub color: wgpu::Texture,
    /// View of `color`.
    pub color_view: wgpu::TextureView,
    /// View of the depth texture ([`DEPTH_FORMAT`]), for the renderer's own pass.
    pub(super) depth_view: wgpu::TextureView,
    /// Width and height (pixels).
    pub size: [u32; 2],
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
    pub fn read_rgba(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<Vec<u8>, RenderError> {
        read_texture(device, queue, &self.color, self.size)
    }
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

/// Copies an RGBA8 texture of `size` back to the CPU (tightly packed rows, top first).
pub fn read_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    size: [u32; 2],
) -> Result<Vec<u8>, RenderError> {
    let [w, h] = size;
    // Buffer rows are padded to wgpu's copy alignment; the result is not.
    let row = 4 * w;
    let padded =
        row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = copy_to_buffer(device, queue, texture, size, padded);
    map_and_wait(device, &buffer)?;
    let view = buffer
        .get_mapped_range(..)
        .map_err(|e| RenderError::Readback(format!("{e:?}")))?;
    let mut out = Vec::with_capacity((row * h) as usize);
    for y in 0..h as usize {
        let start = y * padded as usize;
        out.extend_from_slice(&view[start..start + row as usize]);
    }
    drop(view);
    buffer.unmap();
    Ok(out)
}

/// Submits the copy of `texture` into a new mappable buffer with rows of `padded` bytes.
fn copy_to_buffer(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    [w, h]: [u32; 2],
    padded: u32,
) -> wgpu::Buffer {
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
    buffer
}

/// Maps `buffer` for reading and blocks until the GPU has finished with it.
fn map_and_wait(device: &wgpu::Device, buffer: &wgpu::Buffer) -> Result<(), RenderError> {
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    device.poll(wgpu::PollType::Wait {
        submission_index: None,
        timeout: None,
    })?;
    rx.recv()
        .map_err(|e| RenderError::Readback(e.to_string()))?
        .map_err(|e| RenderError::Readback(e.to_string()))
}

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
            label: Some(shaders::BLIT.0),
            source: wgpu::ShaderSource::Wgsl(shaders::BLIT.1.into()),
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
        let pipeline = blit_pipeline(device, &module, &layout, format);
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

/// The blit's pipeline: one full-screen triangle, no depth, linear output for sRGB targets.
fn blit_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    layout: &wgpu::BindGroupLayout,
    format: wgpu::TextureFormat,
) -> wgpu::RenderPipeline {
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("endonav blit"),
        bind_group_layouts: &[Some(layout)],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("endonav blit"),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module,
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
    })
}

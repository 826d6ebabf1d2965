//! The GPU relighter: the LRGB display kernel as a wgpu compute pass (shaders/relight.wgsl),
//! the coefficient bytes uploaded once per artwork, the weights and display tables per
//! frame.

use std::borrow::Cow;

use wgpu::util::DeviceExt;

use crate::relight::fast::LrgbKernel;
use crate::relight::tone::LUT_SIZE;
use crate::rti::Ptm;

/// Why a GPU path could not run.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// wgpu found no adapter; the message carries wgpu's reason: `no GPU adapter (…):
    /// install a Vulkan or GL driver (on Linux: mesa-vulkan-drivers)`.
    #[error("no GPU adapter ({0}): install a Vulkan or GL driver (on Linux: mesa-vulkan-drivers)")]
    NoAdapter(String),
    /// The adapter refused to open a device with its own limits; wgpu's message.
    #[error("GPU device: {0}")]
    Device(String),
    /// The artwork cannot go to this relighter: not an LRGB PTM, or its coefficients or
    /// output exceed the adapter's largest storage binding, given in MiB.
    #[error("GPU relight needs an LRGB PTM of at most {0} MiB of coefficients on this adapter")]
    TooLarge(u64),
    /// One storage buffer the per-light paths need is larger than the adapter binds
    /// (`max_storage_buffer_binding_size`), or the adapter has too few storage buffers per
    /// stage: "the per-light lights need 512 MiB in one GPU buffer; this adapter binds at
    /// most 128 MiB".
    #[error(
        "{what} need {need_mib} MiB in one GPU buffer; this adapter binds at most {max_mib} MiB"
    )]
    Binding {
        /// What would not fit: "the per-light lights", "the artwork's coefficients".
        what: String,
        /// Its size, MiB (rounded up).
        need_mib: u64,
        /// The adapter's `max_storage_buffer_binding_size`, MiB.
        max_mib: u64,
    },
    /// The artwork's layout has no GPU path (a web model of more than 16 terms a
    /// channel): it is relit on the CPU.
    #[error("{0} has more terms a channel than the GPU paths hold (16); relight it on the CPU")]
    Layout(String),
    /// Mapping the result buffer back to the CPU failed (device lost, map error).
    #[error("GPU read-back: {0}")]
    Readback(String),
}

/// An adapter, its device and queue (clones share them).
#[derive(Clone)]
pub struct GpuContext {
    /// The device, opened with the adapter's own limits (not wgpu's defaults).
    pub device: wgpu::Device,
    /// The device's queue.
    pub queue: wgpu::Queue,
    /// "name (backend)".
    pub adapter: String,
    /// Whether the adapter is a CPU implementation (lavapipe, llvmpipe, WARP): its
    /// timings are not a GPU's.
    pub software: bool,
}

impl GpuContext {
    /// The first adapter wgpu finds (`WGPU_BACKEND` chooses among them).
    pub fn new() -> Result<Self, GpuError> {
        let instance = wgpu::Instance::default();
        let adapter =
            pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
                .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
        let info = adapter.get_info();
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("vitrine"),
            required_limits: limits,
            ..Default::default()
        }))
        .map_err(|e| GpuError::Device(e.to_string()))?;
        Ok(Self {
            device,
            queue,
            adapter: format!("{} ({:?})", info.name, info.backend),
            software: info.device_type == wgpu::DeviceType::Cpu,
        })
    }
}

/// The uniform block of relight.wgsl (`Params`): 144 bytes, its layout checked against
/// naga's in tests/gpu.rs.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ParamsGpu {
    /// `w[j] = (w_jr, w_jg, w_jb, 0)`: the weight of coefficient byte j (raw 0..255, the
    /// PTM's scale and bias folded in) in each channel's sum t_c.
    pub w: [[f32; 4]; 6],
    /// The offsets c0_c of the sums `t_c = c0_c + Σ_j a_j w_jc` (RGB, fourth lane 0).
    pub c0: [f32; 4],
    /// Per channel the display-table scale, the colour byte's 1/255 included: the table
    /// index is `√(t_c · rgb_c · inv_c)`.
    pub inv: [f32; 4],
    /// Image width in texels (the shader's bound on `global_invocation_id.x`).
    pub width: u32,
    /// Image height in texels, rows top-down.
    pub height: u32,
    /// WGSL's `pad0`, `pad1`: zero, rounding the block up to 16 bytes.
    pub pad: [u32; 2],
}

impl ParamsGpu {
    /// Size of the WGSL `Params` block, bytes: 6 × 16 + 16 + 16 + 16.
    pub const SIZE: usize = 144;

    fn bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(Self::SIZE);
        for v in self.w.iter().flatten().chain(&self.c0).chain(&self.inv) {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for v in [self.width, self.height, self.pad[0], self.pad[1]] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }
}

/// Bytes padded to whole u32 words (how the shaders read bytes).
pub(crate) fn words(bytes: &[u8]) -> Vec<u8> {
    let mut v = bytes.to_vec();
    v.resize(bytes.len().div_ceil(4).max(1) * 4, 0);
    v
}

/// The compute relighter of one LRGB PTM: its bytes live on the GPU; each
/// [`GpuRelighter::render`] uploads 144 bytes of parameters and three display tables and
/// reads back RGBA8.
pub struct GpuRelighter {
    ctx: GpuContext,
    pipeline: wgpu::ComputePipeline,
    params: wgpu::Buffer,
    tables: wgpu::Buffer,
    pixels: wgpu::Buffer,
    readback: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    width: usize,
    height: usize,
}

impl GpuRelighter {
    /// Upload an LRGB PTM's bytes and build the pipeline.
    pub fn new(ctx: GpuContext, ptm: &Ptm) -> Result<Self, GpuError> {
        let d = &ctx.device;
        let max = d.limits().max_storage_buffer_binding_size;
        let (w, h) = (ptm.width, ptm.height);
        if !ptm.format.has_rgb() || ptm.coeffs.len() as u64 > max || (w * h * 4) as u64 > max {
            return Err(GpuError::TooLarge(max / (1 << 20)));
        }
        let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("relight.wgsl"),
            source: wgpu::ShaderSource::Wgsl(Cow::Borrowed(super::shaders::RELIGHT)),
        });
        let pipeline = d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("relight"),
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        let storage = |label: &str, bytes: &[u8]| {
            d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: &words(bytes),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            })
        };
        let coeffs = storage("coeffs", &ptm.coeffs);
        let colours = storage("colours", &ptm.rgb);
        let tables = storage("tables", &vec![0u8; 3 * LUT_SIZE]);
        let params = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("params"),
            size: ParamsGpu::SIZE as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let out_size = (w * h * 4) as u64;
        let pixels = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("pixels"),
            size: out_size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: out_size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let layout = pipeline.get_bind_group_layout(0);
        fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry { binding, resource: buffer.as_entire_binding() }
        }
        let bind_group = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("relight"),
            layout: &layout,
            entries: &[
                entry(0, &params),
                entry(1, &coeffs),
                entry(2, &colours),
                entry(3, &tables),
                entry(4, &pixels),
            ],
        });
        Ok(Self {
            ctx,
            pipeline,
            params,
            tables,
            pixels,
            readback,
            bind_group,
            width: w,
            height: h,
        })
    }

    /// The adapter it runs on, "name (backend)".
    pub fn adapter(&self) -> &str {
        &self.ctx.adapter
    }

    /// Relight with the kernel's weights and tables; RGBA8, rows top-down.
    pub fn render(&self, k: &LrgbKernel) -> Result<Vec<u8>, GpuError> {
        let mut p = ParamsGpu {
            width: self.width as u32,
            height: self.height as u32,
            ..Default::default()
        };
        for j in 0..6 {
            p.w[j] = [k.w8[0][j], k.w8[1][j], k.w8[2][j], 0.0];
        }
        p.c0 = k.c0;
        p.inv = k.inv;
        let q = &self.ctx.queue;
        q.write_buffer(&self.params, 0, &p.bytes());
        q.write_buffer(&self.tables, 0, &k.lut.concat());
        let mut encoder = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("relight") });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("relight"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.dispatch_workgroups((self.width as u32).div_ceil(64), self.height as u32, 1);
        }
        let size = (self.width * self.height * 4) as u64;
        encoder.copy_buffer_to_buffer(&self.pixels, 0, &self.readback, 0, size);
        q.submit([encoder.finish()]);
        read_back(&self.ctx.device, &self.readback, <[u8]>::to_vec)
    }
}

/// Map a read-back buffer once the submitted work is done, hand its bytes to `take`, and
/// unmap it.
pub(crate) fn read_back(
    device: &wgpu::Device,
    buffer: &wgpu::Buffer,
    take: impl FnOnce(&[u8]) -> Vec<u8>,
) -> Result<Vec<u8>, GpuError> {
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| GpuError::Readback(e.to_string()))?;
    rx.recv()
        .map_err(|e| GpuError::Readback(e.to_string()))?
        .map_err(|e| GpuError::Readback(e.to_string()))?;
    let out = take(&buffer.get_mapped_range(..).map_err(|e| GpuError::Readback(e.to_string()))?);
    buffer.unmap();
    Ok(out)
}

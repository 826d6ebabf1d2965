//! `per-light` on the GPU: every light of a K × K grid of nodes evaluated per pixel, clamped
//! and decoded before it is weighted and summed, as `relight::per_light` does on the CPU.
//!
//! The lights are packed on the CPU ([`LightPacker`]: each light's basis values `φ` in f32,
//! its `rgb / E_c`, per node an offset and a count, and the artwork's dequantisation) and
//! read by one WGSL function, `relit_per_light` (shaders/preview.wgsl), which serves both
//! the app's preview (per fragment, [`super::preview::PerLightLighting`]) and stills
//! ([`PerLightRelighter`], the compute entry `cs_per_light` writing linear RGB in bands of
//! rows). Its Rust twin is `relight::per_light::per_light_grid`.
//!
//! [`node_lights`] turns a grid of environments into the nodes' lights exactly as
//! `relight::relight`'s per-light branch does, so a caller can hand them to the GPU without
//! computing the CPU image; [`stand_in`] lets such a caller go through
//! `relight::pipeline::light_preset` for everything else at no cost.

use std::borrow::Cow;
use std::sync::Arc;
use std::time::Instant;

use glam::DVec3;

use super::preview::{
    artwork_buffers, view_block, web_plane, Layout, ViewGpu, ViewState, MAX_TERMS,
};
use super::relight::{read_back, GpuContext};
use super::GpuError;
use crate::relight::frame::ArtworkFrame;
use crate::rti::basis::Basis;
use crate::rti::web::{dot_weights, WebModel};
use crate::rti::{Encoding, Rti};

/// One light as per-light takes it: (direction toward the light in the artwork frame,
/// `rgb / E_c`, its illuminance at normal incidence over the capture's).
pub type NodeLight = (DVec3, DVec3);

/// The largest lights buffer the app's lighting thread packs for the preview: 128 MiB, the
/// `max_storage_buffer_binding_size` of wgpu's default and downlevel limits, so every
/// adapter the preview runs on binds it (about 2.7 million PTM lights); past it the
/// lighting thread draws on the CPU.
pub const PREVIEW_LIGHTS_MAX_BYTES: u64 = 128 << 20;

/// vec4s before the node table in the lights buffer: the dequantisation's `sub`, `mul` and
/// `add`, four vec4s (16 terms) each (WGSL `LIGHTS_HEADER`).
pub const LIGHTS_HEADER: usize = 12;

/// Turns lights into the shader's `lights` buffer for one artwork: its basis, and its
/// bytes' dequantisation `a_k = (byte_k − sub_k) · mul_k + add_k` on the file's 0..255
/// scale (PTM: `(byte − bias) · scale`, exactly `Ptm::coefficients`; HSH:
/// `byte · scale + 255 · bias`, `255 · Hsh::coefficient`).
///
/// Relight's web format has no basis shared by its channels: each light carries each
/// channel's weights of the pixel's bytes as uploaded and a constant
/// ([`crate::rti::web::WebModel::weights`], the dequantisation folded in; the header
/// passes the bytes through).
#[derive(Debug, Clone, PartialEq)]
pub struct LightPacker {
    basis: Basis,
    header: [[f32; 4]; LIGHTS_HEADER],
    /// The web model and its terms a channel as the shader reads them.
    web: Option<(Arc<WebModel>, usize)>,
}

impl LightPacker {
    /// The packer of `rti`'s basis and bytes.
    pub fn of(rti: &Rti) -> Self {
        let mut sub = [0f32; MAX_TERMS];
        let mut mul = [0f32; MAX_TERMS];
        let mut add = [0f32; MAX_TERMS];
        match rti {
            Rti::Ptm(p) => {
                for k in 0..6 {
                    sub[k] = p.bias[k] as f32;
                    mul[k] = p.scale[k];
                }
            }
            Rti::Hsh(h) => {
                for k in 0..h.terms.min(MAX_TERMS) {
                    mul[k] = h.scale.get(k).copied().unwrap_or(0.0);
                    add[k] = 255.0 * h.bias.get(k).copied().unwrap_or(0.0);
                }
            }
            Rti::Web(_) => {
                let terms = Layout::of(rti).map_or(0, |l| l.terms as usize);
                mul[..terms.min(MAX_TERMS)].fill(1.0);
            }
        }
        let mut header = [[0f32; 4]; LIGHTS_HEADER];
        for (i, v) in sub.iter().chain(&mul).chain(&add).enumerate() {
            header[i / 4][i % 4] = *v;
        }
        let web = match rti {
            Rti::Web(r) => Some((r.model.clone(), Layout::of(rti).map_or(0, |l| l.terms as usize))),
            _ => None,
        };
        Self { basis: rti.basis(), header, web }
    }

    /// vec4s per light record: ⌈terms / 4⌉ of basis values, one of colour; for the web
    /// format three sets of weights, one of constants, one of colour.
    pub fn record_len(&self) -> usize {
        match &self.web {
            Some((_, t)) => 3 * t.div_ceil(4) + 2,
            None => self.basis.terms().div_ceil(4) + 1,
        }
    }

    /// Pack the lights of `nodes` (side A's K² nodes, then side B's if any; rows from the
    /// top): lights behind the artwork (`z ≤ 0`) or of no colour are left out, as
    /// `per_light_image` leaves them; `φ` is evaluated in f64 at the f32 direction and
    /// stored in f32, as there.
    pub fn pack(&self, k: usize, nodes: &[Vec<NodeLight>]) -> PackedLights {
        let rec = self.record_len();
        let terms = self.basis.terms();
        let mut data: Vec<[f32; 4]> = self.header.to_vec();
        let table = data.len();
        data.resize(table + nodes.len().max(1), [0.0; 4]);
        let mut phi = vec![0f64; terms];
        let mut lights = 0;
        for (n, node) in nodes.iter().enumerate() {
            let first = data.len();
            let mut count = 0u32;
            for (d, rgb) in node.iter().filter(|(d, rgb)| d.z > 0.0 && *rgb != DVec3::ZERO) {
                let at = data.len();
                data.resize(at + rec, [0.0; 4]);
                let r = &mut data[at..];
                if let Some((model, t)) = &self.web {
                    // As `relight::per_light::grid_web` weighs them, by channel.
                    let (c0, w) = dot_weights(&model.weights(d.as_vec3()), DVec3::ONE);
                    let nq = t.div_ceil(4);
                    for c in 0..3 {
                        for i in 0..*t {
                            let v = w[c].get(web_plane(model, c, i)).copied().unwrap_or(0.0);
                            r[c * nq + i / 4][i % 4] = v;
                        }
                    }
                    r[3 * nq] = [c0[0], c0[1], c0[2], 0.0];
                } else {
                    self.basis.eval(d.as_vec3(), &mut phi);
                    for (i, v) in phi.iter().enumerate() {
                        r[i / 4][i % 4] = *v as f32;
                    }
                }
                let c = rgb.as_vec3();
                r[rec - 1] = [c.x, c.y, c.z, 0.0];
                count += 1;
            }
            lights += count as usize;
            debug_assert!(first <= u32::MAX as usize);
            data[table + n] = [f32::from_bits(first as u32), f32::from_bits(count), 0.0, 0.0];
        }
        PackedLights { k: k.max(1), nodes: nodes.len(), lights, data }
    }
}

/// Every node's lights packed as the shader's `lights` buffer reads them ([`LightPacker`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PackedLights {
    k: usize,
    nodes: usize,
    lights: usize,
    data: Vec<[f32; 4]>,
}

impl PackedLights {
    /// The lights of `nodes` for `rti` ([`LightPacker::pack`]).
    pub fn new(rti: &Rti, k: usize, nodes: &[Vec<NodeLight>]) -> Self {
        LightPacker::of(rti).pack(k, nodes)
    }

    /// No lights (one empty node): what the preview holds before lighting arrives.
    pub fn empty(rti: &Rti) -> Self {
        Self::new(rti, 1, &[Vec::new()])
    }

    /// K of the K × K grid.
    pub fn k(&self) -> usize {
        self.k
    }

    /// Lighting states held: 1, or 2 for an A/B split.
    pub fn sides(&self) -> usize {
        (self.nodes / (self.k * self.k)).clamp(1, 2)
    }

    /// Lights packed, over every node (those behind the artwork or of no colour left out).
    pub fn lights(&self) -> usize {
        self.lights
    }

    /// Size of the buffer, bytes.
    pub fn byte_len(&self) -> u64 {
        self.data.len() as u64 * 16
    }

    /// The buffer's bytes, little-endian.
    pub fn bytes(&self) -> Vec<u8> {
        self.data.iter().flatten().flat_map(|v| v.to_le_bytes()).collect()
    }
}

/// Bytes of linear output a band of rows may take (smaller bands also keep each dispatch
/// short on GPUs with a watchdog).
const BAND_BYTES: u64 = 16 << 20;

/// The per-light relighter of one artwork for stills: its bytes live on the GPU, each
/// [`PerLightRelighter::linear`] uploads the nodes' lights and reads back linear RGB, the
/// image `relight::per_light::per_light_grid` makes.
pub struct PerLightRelighter {
    ctx: GpuContext,
    pipeline: wgpu::ComputePipeline,
    view: wgpu::Buffer,
    coeffs: wgpu::Buffer,
    colours: wgpu::Buffer,
    out: wgpu::Buffer,
    readback: wgpu::Buffer,
    art: Layout,
    packer: LightPacker,
    band_rows: u32,
}

impl PerLightRelighter {
    /// Upload `rti`'s bytes and build the compute pipeline; refused (an error, not a
    /// panic) where the adapter cannot bind the artwork or one row of output.
    pub fn new(ctx: GpuContext, rti: &Rti) -> Result<Self, GpuError> {
        let d = &ctx.device;
        let limits = d.limits();
        let max = limits.max_storage_buffer_binding_size;
        if limits.max_storage_buffers_per_shader_stage < 4 {
            return Err(GpuError::Device(format!(
                "per-light needs 4 storage buffers in a compute shader; this adapter allows {}",
                limits.max_storage_buffers_per_shader_stage
            )));
        }
        let (art, coeffs, colours) = artwork_buffers(d, rti)?;
        let row_bytes = art.width as u64 * 12;
        let band_bytes = BAND_BYTES.min(max);
        if row_bytes > band_bytes
            || art.width.div_ceil(64) > limits.max_compute_workgroups_per_dimension
        {
            return Err(GpuError::Binding {
                what: "a row of linear output".into(),
                need_mib: row_bytes.div_ceil(1 << 20),
                max_mib: max / (1 << 20),
            });
        }
        let band_rows = ((band_bytes / row_bytes) as u32)
            .min(art.height)
            .min(limits.max_compute_workgroups_per_dimension)
            .max(1);
        let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("preview.wgsl"),
            source: wgpu::ShaderSource::Wgsl(Cow::Borrowed(super::shaders::PREVIEW)),
        });
        let pipeline = d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("per-light"),
            layout: None,
            module: &module,
            entry_point: Some("cs_per_light"),
            compilation_options: Default::default(),
            cache: None,
        });
        let view = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("per-light view"),
            size: super::preview::VIEW_SIZE as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let band = band_rows as u64 * row_bytes;
        let out = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("per-light linear"),
            size: band,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("per-light readback"),
            size: band,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(Self {
            packer: LightPacker::of(rti),
            ctx,
            pipeline,
            view,
            coeffs,
            colours,
            out,
            readback,
            art,
            band_rows,
        })
    }

    /// The adapter it runs on, "name (backend)".
    pub fn adapter(&self) -> &str {
        &self.ctx.adapter
    }

    /// The linear image (RGB, rows top-down) of `nodes` — a K × K grid, rows from the top,
    /// each node's lights — on an artwork of values `encoding`: what
    /// `relight::per_light::per_light_grid(rti, nodes, encoding)` returns (K = 1, or a
    /// count that is no square, is the first node alone; no node is black). Refused where
    /// the lights exceed one storage binding of the adapter.
    pub fn linear(
        &self,
        nodes: &[Vec<NodeLight>],
        encoding: Encoding,
    ) -> Result<Vec<f32>, GpuError> {
        let (w, h) = (self.art.width as usize, self.art.height as usize);
        let k = (nodes.len() as f64).sqrt().round() as usize;
        let grid = k > 1 && k * k == nodes.len();
        let Some(first) = nodes.first() else { return Ok(vec![0f32; w * h * 3]) };
        let packed = if grid {
            self.packer.pack(k, nodes)
        } else {
            self.packer.pack(1, std::slice::from_ref(first))
        };
        let d = &self.ctx.device;
        let max = d.limits().max_storage_buffer_binding_size;
        if packed.byte_len() > max {
            return Err(GpuError::Binding {
                what: "the per-light lights".into(),
                need_mib: packed.byte_len().div_ceil(1 << 20),
                max_mib: max / (1 << 20),
            });
        }
        let lights = wgpu::util::DeviceExt::create_buffer_init(
            d,
            &wgpu::util::BufferInitDescriptor {
                label: Some("per-light lights"),
                contents: &packed.bytes(),
                usage: wgpu::BufferUsages::STORAGE,
            },
        );
        fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry { binding, resource: buffer.as_entire_binding() }
        }
        let bind_group = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("per-light"),
            layout: &self.pipeline.get_bind_group_layout(0),
            entries: &[
                entry(0, &self.view),
                entry(1, &self.coeffs),
                entry(2, &self.colours),
                entry(5, &lights),
                entry(6, &self.out),
            ],
        });
        let mut st = ViewState {
            srgb: encoding == Encoding::Srgb,
            k: packed.k() as u32,
            sides: 1,
            lux_grid: 1,
            target_srgb: false,
            per_light: true,
            row0: 0,
            regions: [
                super::preview::RegionGpu::whole(self.art.width, self.art.height),
                super::preview::RegionGpu::default(),
            ],
        };
        let mut image = Vec::with_capacity(w * h * 3);
        let q = &self.ctx.queue;
        while (st.row0 as usize) < h {
            let rows = self.band_rows.min(self.art.height - st.row0);
            q.write_buffer(&self.view, 0, &view_block(&self.art, &st, &ViewGpu::default()));
            let mut encoder = d.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("per-light"),
            });
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("per-light"),
                    timestamp_writes: None,
                });
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, &bind_group, &[]);
                pass.dispatch_workgroups(self.art.width.div_ceil(64), rows, 1);
            }
            let size = rows as u64 * w as u64 * 12;
            encoder.copy_buffer_to_buffer(&self.out, 0, &self.readback, 0, size);
            q.submit([encoder.finish()]);
            let n = size as usize;
            let bytes = read_back(d, &self.readback, |m| m[..n].to_vec())?;
            image.extend(
                bytes.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            );
            st.row0 += rows;
        }
        Ok(image)
    }
}

/// `vitrine bench per-light`'s GPU figure: one preview frame (1280 × 800, the whole artwork
/// in view, as `vitrine bench app`'s preview figure) of a 2048 × 2048 LRGB sRGB PTM
/// (`bench::relight_workload`) lit per light by a 3 × 3 grid of 256 median-cut lights per
/// node (`bench::sample_workload_small`, in the frame of an artwork facing +Z, as `vitrine
/// bench app`'s preview takes it, which has all 256 in front), timed from the
/// submit to its completion (a poll that waits), the median of `repeats` (at least 1)
/// after one frame unmeasured. Returns (median ms, the adapter's name), `None` without an
/// adapter. Slow on a CPU adapter (lavapipe): seconds a frame.
pub fn bench_per_light_frame(repeats: usize) -> Option<(f64, String)> {
    let rti = crate::bench::relight_workload(2048, 2048);
    let map = crate::bench::sample_workload_small();
    let lights = crate::sampling::median_cut::median_cut(&map, 256);
    let frame = ArtworkFrame::facing(DVec3::Z, DVec3::Y)?;
    let node: Vec<NodeLight> =
        lights.iter().map(|l| (frame.to_artwork(l.direction), l.rgb)).collect();
    let nodes = vec![node; 9];
    per_light_frame_ms(&rti, 3, &nodes, [1280, 800], repeats)
}

/// [`bench_per_light_frame`] of any artwork, grid and frame size.
pub(crate) fn per_light_frame_ms(
    rti: &Rti,
    k: usize,
    nodes: &[Vec<NodeLight>],
    size: [u32; 2],
    repeats: usize,
) -> Option<(f64, String)> {
    let ctx = GpuContext::new().ok()?;
    let adapter = ctx.adapter.clone();
    let timer = PreviewFrameTimer::new(ctx, rti, Encoding::Srgb, size)?;
    Some((timer.per_light_ms(k, nodes, repeats)?, adapter))
}

/// Times the app's preview frame of one artwork lit per light: the preview's render
/// pipeline (`gpu::preview`) drawing the whole artwork into a target of a given size,
/// from the submit to its completion (a poll that waits). `vitrine bench per-light` and
/// the report's live budget on a GPU (`report::GpuFrameTimer`) time with it.
pub struct PreviewFrameTimer {
    ctx: GpuContext,
    renderer: std::sync::Mutex<super::preview::PreviewRenderer>,
    rti: Rti,
    target: wgpu::TextureView,
}

impl PreviewFrameTimer {
    /// The renderer of `rti` (values `encoding`) on `ctx`, drawing into `size` pixels;
    /// `None` where the adapter cannot draw it.
    pub fn new(ctx: GpuContext, rti: &Rti, encoding: Encoding, size: [u32; 2]) -> Option<Self> {
        use super::preview::PreviewRenderer;
        let format = wgpu::TextureFormat::Rgba8Unorm;
        let r = PreviewRenderer::new(&ctx.device, format, rti, encoding).ok()?;
        let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("per-light frame timer"),
            size: wgpu::Extent3d {
                width: size[0].max(1),
                height: size[1].max(1),
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        let target = texture.create_view(&Default::default());
        Some(Self { ctx, renderer: std::sync::Mutex::new(r), rti: rti.clone(), target })
    }

    /// The adapter it runs on, "name (backend)".
    pub fn adapter(&self) -> &str {
        &self.ctx.adapter
    }

    /// One frame lit by `nodes` (a K × K grid, each node's lights in the artwork's frame),
    /// milliseconds: the median of `repeats` (at least 1) after one frame unmeasured, the
    /// lights uploaded once before. `None` where the adapter refuses the lights.
    pub fn per_light_ms(&self, k: usize, nodes: &[Vec<NodeLight>], repeats: usize) -> Option<f64> {
        use super::preview::PerLightLighting;
        let ctx = &self.ctx;
        let mut r = self.renderer.lock().ok()?;
        let lighting = PerLightLighting {
            lights: PackedLights::new(&self.rti, k, nodes),
            lux_grid: 1,
            lux: vec![0.0],
        };
        r.set_per_light_lighting(&ctx.device, &ctx.queue, &lighting).ok()?;
        r.set_view(&ctx.queue, &ViewGpu { exposure: [2.0; 2], ..ViewGpu::default() });
        let mut times = Vec::new();
        for i in 0..=repeats.max(1) {
            let mut encoder = ctx.device.create_command_encoder(&Default::default());
            {
                let mut pass =
                    super::preview::clear_pass(&mut encoder, &self.target, "per-light frame timer");
                r.paint(&mut pass);
            }
            let buffer = encoder.finish();
            let t = Instant::now();
            ctx.queue.submit([buffer]);
            ctx.device.poll(wgpu::PollType::wait_indefinitely()).ok()?;
            if i > 0 {
                times.push(t.elapsed().as_secs_f64() * 1e3);
            }
        }
        Some(crate::stats::median(&mut times))
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::rti::{Hsh, Ptm};

    fn ptm(format: crate::rti::PtmFormat) -> Rti {
        let n = if format == crate::rti::PtmFormat::Rgb { 18 } else { 6 };
        Rti::Ptm(Ptm {
            version: crate::rti::ptm::PtmVersion::V1_2,
            format,
            width: 2,
            height: 1,
            scale: [0.5, 0.5, 0.25, 0.5, 0.25, 1.0],
            bias: [167, 97, 0, 0, 0, 0],
            coeffs: vec![7; 2 * n],
            rgb: if format.has_rgb() { vec![9; 6] } else { Vec::new() },
        })
    }

    /// The packed buffer holds what the shader's comment says: the dequantisation, the node
    /// table, then φ and rgb of each light in front with some colour, and nothing else.
    #[test]
    fn packing_follows_the_shaders_layout() {
        let rti = ptm(crate::rti::PtmFormat::Lrgb);
        let d = DVec3::new(0.3, -0.2, 0.9).normalize();
        let nodes = vec![
            vec![
                (d, DVec3::new(1.0, 2.0, 3.0)),
                (DVec3::new(0.0, 0.6, -0.8), DVec3::ONE), // behind
                (DVec3::Z, DVec3::ZERO),                  // no colour
            ],
            vec![],
            vec![(DVec3::Z, DVec3::splat(0.5))],
            vec![(d, DVec3::ONE), (d, DVec3::ONE)],
        ];
        let p = PackedLights::new(&rti, 2, &nodes);
        assert_eq!((p.k(), p.sides(), p.lights()), (2, 1, 4));
        let rec = 3; // 6 PTM terms: two vec4s of φ, one of colour
        assert_eq!(p.data.len(), LIGHTS_HEADER + 4 + 4 * rec);
        assert_eq!(p.byte_len() as usize, p.bytes().len());
        // sub = bias, mul = scale, add = 0.
        assert_eq!(p.data[0], [167.0, 97.0, 0.0, 0.0]);
        assert_eq!(p.data[4], [0.5, 0.5, 0.25, 0.5]);
        assert_eq!(p.data[5], [0.25, 1.0, 0.0, 0.0]);
        assert_eq!(p.data[8], [0.0; 4]);
        let range = |n: usize| {
            (p.data[LIGHTS_HEADER + n][0].to_bits(), p.data[LIGHTS_HEADER + n][1].to_bits())
        };
        let first = LIGHTS_HEADER as u32 + 4;
        assert_eq!(range(0), (first, 1));
        assert_eq!(range(1), (first + rec as u32, 0));
        assert_eq!(range(2), (first + rec as u32, 1));
        assert_eq!(range(3), (first + 2 * rec as u32, 2));
        let mut phi = [0f64; 6];
        Basis::Ptm.eval(d.as_vec3(), &mut phi);
        let r = first as usize;
        assert_eq!(p.data[r], [phi[0] as f32, phi[1] as f32, phi[2] as f32, phi[3] as f32]);
        assert_eq!(p.data[r + 1], [phi[4] as f32, phi[5] as f32, 0.0, 0.0]);
        assert_eq!(p.data[r + 2], [1.0, 2.0, 3.0, 0.0]);
    }

    #[test]
    fn hsh_dequantisation_is_the_coefficients_on_the_byte_scale() {
        let h = Hsh {
            width: 1,
            height: 1,
            terms: 9,
            basis_type: 2,
            scale: (0..9).map(|k| 0.1 + k as f32 * 0.05).collect(),
            bias: (0..9).map(|k| -0.2 + k as f32 * 0.01).collect(),
            data: (0..27).map(|i| (i * 9) as u8).collect(),
        };
        let p = LightPacker::of(&Rti::Hsh(h.clone()));
        assert_eq!(p.record_len(), 4);
        let get = |q: usize, k: usize| p.header[q * 4 + k / 4][k % 4];
        for c in 0..3 {
            for k in 0..9 {
                let b = h.data[c * 9 + k] as f32;
                let a = (b - get(0, k)) * get(1, k) + get(2, k);
                let want = 255.0 * h.coefficient(0, 0, c, k);
                assert!((a - want).abs() <= 1e-4 * want.abs().max(1.0), "{c} {k}: {a} {want}");
            }
        }
        assert_eq!(get(1, 9), 0.0);
    }

    /// The bench's frame timing on a tiny workload (the real one takes seconds on lavapipe).
    #[test]
    fn a_per_light_frame_is_timed() {
        let rti = crate::bench::relight_workload(16, 16);
        let node = vec![(DVec3::new(0.2, 0.1, 0.97), DVec3::ONE)];
        match per_light_frame_ms(&rti, 2, &vec![node; 4], [32, 24], 2) {
            Some((ms, adapter)) => {
                assert!(ms.is_finite() && ms >= 0.0, "{ms}");
                eprintln!("tiny per-light frame: {ms:.3} ms on {adapter}");
            }
            None if std::env::var_os("VITRINE_REQUIRE_GPU").is_none() => {
                eprintln!("SKIP: no GPU adapter");
            }
            None => panic!("VITRINE_REQUIRE_GPU is set but the per-light frame did not run"),
        }
    }
}

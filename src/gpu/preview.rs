//! The app's live preview as a wgpu render pipeline (shaders/preview.wgsl): the RTI's bytes
//! uploaded once per artwork, the lighting (and the lux grid for the overlay) whenever it
//! changes — the K × K grid of sums, or for `per-light` every light of the grid's nodes
//! ([`PerLightLighting`], relit per fragment light by light) — and a small uniform (zoom,
//! pan, exposure, split) every frame. It draws into whatever render pass it is given:
//! egui's, through the app's paint callback, or an offscreen texture
//! ([`PreviewRenderer::render_offscreen`]) for tests and benchmarks.

use std::borrow::Cow;

use wgpu::util::DeviceExt;

use super::per_light::PackedLights;
use super::relight::words;
use super::GpuError;
use crate::color::adapt::Cat;
use crate::relight::sums::Sums;
use crate::relight::weights::Weights;
use crate::rti::pyramid::{Pyramid, Window};
use crate::rti::web::{WebColour, WebModel};
use crate::rti::{Encoding, PtmFormat, Rti};

/// Terms per channel the shader holds (HSH of order 4).
pub const MAX_TERMS: usize = 16;

/// One grid node as the shader's `Node`: unnormalised weights `u` and offset `c0` (linear in
/// the sums, so nodes blend bilinearly) and the sRGB normaliser `W`. 288 bytes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeGpu {
    /// `u[i] = (u_ri, u_gi, u_bi, 0)`: the weight of coefficient byte i (0..255 file
    /// scale) in each channel's sum `t_c = (c0_c + Σ_i byte_i u_ci) / W_c`; terms past the
    /// RTI's are zero.
    pub u: [[f32; 4]; MAX_TERMS],
    /// The offsets c0_c of the sums, RGB (fourth lane 0).
    pub c0: [f32; 4],
    /// The normaliser W_c per channel (the sums' `weight`), RGB (fourth lane 0).
    pub weight: [f32; 4],
}

impl NodeGpu {
    /// Size of the WGSL `Node`, bytes: 16 × 16 + 16 + 16.
    pub const SIZE: usize = 288;

    /// The node for one environment's sums.
    pub fn new(rti: &Rti, sums: &Sums) -> Self {
        let wt = Weights::new(rti, sums, Encoding::Linear);
        let mut u = [[0f32; 4]; MAX_TERMS];
        for (c, w) in wt.w.iter().enumerate() {
            if let Rti::Web(r) = rti {
                // Weights by plane; the shader's terms by channel (`web_plane`).
                for (i, ui) in u.iter_mut().enumerate().take(web_terms(&r.model)) {
                    ui[c] = w.get(web_plane(&r.model, c, i)).copied().unwrap_or(0.0);
                }
                continue;
            }
            for (i, v) in w.iter().take(MAX_TERMS).enumerate() {
                u[i][c] = *v;
            }
        }
        let wgt = sums.weight.as_vec3().to_array();
        Self { u, c0: [wt.c0[0], wt.c0[1], wt.c0[2], 0.0], weight: [wgt[0], wgt[1], wgt[2], 0.0] }
    }

    fn push_bytes(&self, out: &mut Vec<u8>) {
        for v in self.u.iter().flatten().chain(&self.c0).chain(&self.weight) {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
}

/// The layout of an artwork's bytes, as the shader reads them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// Artwork width in texels.
    pub width: u32,
    /// Artwork height in texels (rows top-down, as uploaded).
    pub height: u32,
    /// Coefficient bytes per pixel: 6 (PTM LRGB, LUM), 18 (PTM RGB), 3 × terms (HSH), the
    /// planes (web).
    pub stride: u32,
    /// Terms per channel: 6 for PTM, 4, 9 or 16 for HSH, 1 to 16 for the web format.
    pub terms: u32,
    /// Byte offset of each channel's terms within a pixel (all equal when one set of
    /// bytes serves every channel: PTM LRGB and LUM, web lrgb, mrgb and mycc).
    pub channel_offset: [u32; 3],
    /// Whether a per-pixel RGB colour plane multiplies the sums (PTM LRGB, web `lrgb`).
    pub has_rgb: bool,
    /// Whether that colour is the pixel's first three coefficient bytes (web `lrgb`)
    /// rather than the colour buffer's (PTM LRGB).
    pub colour_inline: bool,
    /// Whether per-light records carry weights per channel and a constant (the web
    /// format: its dequantisation and colour space folded into each light's weights)
    /// rather than one set of basis values `φ` for every channel (PTM, HSH).
    pub channel_phi: bool,
}

impl Layout {
    /// The layout of `rti`; `None` for an HSH, or a web model, of more than [`MAX_TERMS`]
    /// terms a channel (relit on the CPU).
    pub fn of(rti: &Rti) -> Option<Self> {
        let (width, height) = (rti.width() as u32, rti.height() as u32);
        Some(match rti {
            Rti::Ptm(p) => match p.format {
                PtmFormat::Lrgb | PtmFormat::JpegLrgb => Self {
                    width,
                    height,
                    stride: 6,
                    terms: 6,
                    channel_offset: [0; 3],
                    has_rgb: true,
                    colour_inline: false,
                    channel_phi: false,
                },
                PtmFormat::Lum => Self {
                    width,
                    height,
                    stride: 6,
                    terms: 6,
                    channel_offset: [0; 3],
                    has_rgb: false,
                    colour_inline: false,
                    channel_phi: false,
                },
                PtmFormat::Rgb => Self {
                    width,
                    height,
                    stride: 18,
                    terms: 6,
                    channel_offset: [0, 6, 12],
                    has_rgb: false,
                    colour_inline: false,
                    channel_phi: false,
                },
            },
            Rti::Hsh(h) if h.terms <= MAX_TERMS => {
                let t = h.terms as u32;
                Self {
                    width,
                    height,
                    stride: 3 * t,
                    terms: t,
                    channel_offset: [0, t, 2 * t],
                    has_rgb: false,
                    colour_inline: false,
                    channel_phi: false,
                }
            }
            Rti::Web(r) => {
                let m = &r.model;
                let t = web_terms(m);
                if t == 0 || t > MAX_TERMS || (m.colour == WebColour::Rgb && m.planes % 3 != 0) {
                    return None;
                }
                let t32 = t as u32;
                Self {
                    width,
                    height,
                    stride: m.planes as u32,
                    terms: t32,
                    channel_offset: match m.colour {
                        WebColour::Rgb => [0, t32, 2 * t32],
                        WebColour::Lrgb => [3; 3],
                        _ => [0; 3],
                    },
                    has_rgb: m.has_rgb(),
                    colour_inline: m.has_rgb(),
                    channel_phi: true,
                }
            }
            Rti::Hsh(_) => return None,
        })
    }
}

/// Terms per channel of a web model as the shader reads its bytes: a third of the planes
/// for `rgb` (each channel its own), the planes after the colour for `lrgb`, else every
/// plane (one set of coefficients every channel weighs its own way).
fn web_terms(m: &WebModel) -> usize {
    match m.colour {
        WebColour::Rgb => m.planes / 3,
        WebColour::Lrgb => m.planes.saturating_sub(3),
        _ => m.planes,
    }
}

/// The plane of a web model that channel `c`'s term `i` reads on the GPU (its byte at
/// `channel_offset[c] + i` of the pixel as uploaded, [`byte_arrays`]).
pub(crate) fn web_plane(m: &WebModel, c: usize, i: usize) -> usize {
    match m.colour {
        WebColour::Rgb => 3 * i + c,
        WebColour::Lrgb => 3 + i,
        _ => i,
    }
}

/// Per-frame settings of the preview, in the shader's `View` uniform.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewGpu {
    /// Artwork uv (0..1, rows from the top) at the panel's top-left, and per unit of panel.
    pub offset: [f32; 2],
    /// Artwork uv per unit of panel uv: 1 shows the whole artwork, 0.5 zooms in twice.
    pub scale: [f32; 2],
    /// Exposure factor on the linear image per side.
    pub exposure: [f32; 2],
    /// Chromatic adaptation per side, before the exposure: [`Cat::columns`] (the identity
    /// for none).
    pub adapt: [[[f32; 4]; 3]; 2],
    /// Panel x (0..1) where side B begins.
    pub split: f32,
    /// False-colour lux overlay, full scale in lux (the limit shows at half scale).
    pub overlay: Option<f32>,
    /// How the capture hangs ([`crate::relight::frame::Hang::code`]): `offset` and `scale`
    /// are then in the hung picture's uv, which the shader turns back to the capture's.
    pub hang: u32,
}

impl Default for ViewGpu {
    fn default() -> Self {
        Self {
            offset: [0.0; 2],
            scale: [1.0; 2],
            exposure: [1.0; 2],
            adapt: [Cat::IDENTITY.columns(); 2],
            split: 2.0,
            overlay: None,
            hang: 0,
        }
    }
}

/// Size of the WGSL `View` uniform, bytes, as [`PreviewRenderer`] writes it.
pub const VIEW_SIZE: usize = 272;

/// The preview's residency budget: at most this many bytes of one byte array of the
/// artwork's pyramid (coefficients, colours) are held on the GPU at once, in one buffer,
/// besides the adapter's own limits (`max_storage_buffer_binding_size`, `max_buffer_size`).
pub const RESIDENT_BYTES: u64 = 256 << 20;

/// Where one pyramid level's bytes lie in the preview's buffers: the shader's `Region`
/// (32 bytes). Region 0 is a level whole; region 1 a window of a finer level (none where
/// its width is 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RegionGpu {
    /// Byte offset of its first pixel's coefficients in the coefficient buffer.
    pub coeff_start: u32,
    /// Byte offset of its first pixel's colour in the colour buffer.
    pub colour_start: u32,
    /// The window's first column and row in its level, its size, and the level's size.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// Width (0: no region).
    pub w: u32,
    /// Height.
    pub h: u32,
    /// Level width.
    pub lw: u32,
    /// Level height.
    pub lh: u32,
}

impl RegionGpu {
    /// A whole level of `width × height` pixels from the buffers' start.
    pub fn whole(width: u32, height: u32) -> Self {
        Self { w: width, h: height, lw: width, lh: height, ..Self::default() }
    }

    /// The window `w`, its bytes from `coeff_start` and `colour_start`.
    fn window(w: &Window, coeff_start: u32, colour_start: u32) -> Self {
        Self {
            coeff_start,
            colour_start,
            x0: w.x0 as u32,
            y0: w.y0 as u32,
            w: w.width as u32,
            h: w.height as u32,
            lw: w.level_width as u32,
            lh: w.level_height as u32,
        }
    }
}

/// What the `View` uniform says besides the per-frame [`ViewGpu`]: the lighting's shape
/// and mode and the target, as [`view_block`] writes them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ViewState {
    /// The file's values are sRGB-encoded.
    pub srgb: bool,
    /// K of the K × K grid.
    pub k: u32,
    /// Lighting states present (1, or 2 for an A/B split).
    pub sides: u32,
    /// Cells per side of the lux grid.
    pub lux_grid: u32,
    /// The target is an sRGB format.
    pub target_srgb: bool,
    /// The lighting is per light (`lights`), not sums (`nodes`).
    pub per_light: bool,
    /// `cs_per_light`: the first image row of the dispatch.
    pub row0: u32,
    /// The level held whole and the finer window ([`RegionGpu`]).
    pub regions: [RegionGpu; 2],
}

/// The `View` uniform's bytes (layout checked against naga in tests/gpu.rs).
pub(crate) fn view_block(a: &Layout, st: &ViewState, v: &ViewGpu) -> Vec<u8> {
    let mut out = Vec::with_capacity(VIEW_SIZE);
    let f = |out: &mut Vec<u8>, x: f32| out.extend_from_slice(&x.to_le_bytes());
    let u = |out: &mut Vec<u8>, x: u32| out.extend_from_slice(&x.to_le_bytes());
    for x in v.offset.iter().chain(&v.scale) {
        f(&mut out, *x);
    }
    for x in [a.width, a.height, a.stride, a.terms] {
        u(&mut out, x);
    }
    for x in a.channel_offset.iter().chain(&[0]) {
        u(&mut out, *x);
    }
    for x in [a.has_rgb as u32, st.srgb as u32, st.k, st.sides] {
        u(&mut out, x);
    }
    f(&mut out, v.exposure[0]);
    f(&mut out, v.exposure[1]);
    f(&mut out, v.split);
    u(&mut out, v.overlay.is_some() as u32);
    u(&mut out, st.lux_grid);
    f(&mut out, v.overlay.unwrap_or(1.0).max(1e-6));
    for x in [
        st.target_srgb as u32,
        st.per_light as u32,
        st.row0,
        a.channel_phi as u32,
        a.colour_inline as u32,
        v.hang,
    ] {
        u(&mut out, x);
    }
    for r in &st.regions {
        for x in [r.coeff_start, r.colour_start, r.x0, r.y0, r.w, r.h, r.lw, r.lh] {
            u(&mut out, x);
        }
    }
    for column in v.adapt.iter().flatten() {
        for x in column {
            f(&mut out, *x);
        }
    }
    debug_assert_eq!(out.len(), VIEW_SIZE);
    out
}

/// An artwork's layout and its bytes on the GPU (coefficients, and the colour plane of
/// LRGB PTMs), refused where the adapter cannot bind them.
pub(crate) fn artwork_buffers(
    device: &wgpu::Device,
    rti: &Rti,
) -> Result<(Layout, wgpu::Buffer, wgpu::Buffer), GpuError> {
    let max = device.limits().max_storage_buffer_binding_size;
    let art = layout_of(rti, max)?;
    let (bytes, colours) = byte_arrays(rti);
    for (what, b) in [("the artwork's coefficients", &*bytes), ("the artwork's colours", colours)] {
        if b.len() as u64 > max {
            return Err(GpuError::Binding {
                what: what.into(),
                need_mib: (b.len() as u64).div_ceil(1 << 20),
                max_mib: max / (1 << 20),
            });
        }
    }
    let storage = |label: &str, bytes: &[u8]| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: &words(bytes),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        })
    };
    Ok((art, storage("artwork coeffs", &bytes), storage("artwork colours", colours)))
}

/// The shader's layout of `rti`, or why it has none (`max`: the binding limit, for the
/// message).
fn layout_of(rti: &Rti, max: u64) -> Result<Layout, GpuError> {
    match rti {
        Rti::Web(r) => Layout::of(rti).ok_or_else(|| GpuError::Layout(r.kind())),
        _ => Layout::of(rti).ok_or(GpuError::TooLarge(max / (1 << 20))),
    }
}

/// The byte arrays the shader reads: coefficients, and colours (empty but for PTM LRGB).
/// A web `rgb` model's planes are interleaved by channel (`3j + c`); they are uploaded
/// channel by channel, each channel's terms together as PTM RGB's are ([`web_plane`]).
fn byte_arrays(rti: &Rti) -> (Cow<'_, [u8]>, &[u8]) {
    match rti {
        Rti::Ptm(p) => (Cow::Borrowed(&p.coeffs), &p.rgb),
        Rti::Hsh(h) => (Cow::Borrowed(&h.data), &[]),
        Rti::Web(r) if r.model.colour == WebColour::Rgb => {
            let (p, t) = (r.model.planes, web_terms(&r.model));
            let order: Vec<usize> = (0..3).flat_map(|c| (0..t).map(move |i| 3 * i + c)).collect();
            let mut out = Vec::with_capacity(r.data.len());
            for px in r.data.chunks_exact(p.max(1)) {
                out.extend(order.iter().map(|&j| px[j]));
            }
            (Cow::Owned(out), &[])
        }
        Rti::Web(r) => (Cow::Borrowed(&r.data), &[]),
    }
}

/// The lengths of [`byte_arrays`] without making them.
fn byte_lens(rti: &Rti) -> (usize, usize) {
    match rti {
        Rti::Ptm(p) => (p.coeffs.len(), p.rgb.len()),
        Rti::Hsh(h) => (h.data.len(), 0),
        Rti::Web(r) => (r.data.len(), 0),
    }
}

/// How the preview holds an artwork's pyramid in its two buffers: the finest level that
/// fits whole in the binding limit, and where it does not (a capture larger than the
/// adapter binds), room after it for a window of a finer level over the view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Residency {
    /// Bytes one buffer may hold: the least of the adapter's `max_storage_buffer_binding_size`
    /// and `max_buffer_size` and the budget ([`RESIDENT_BYTES`], or a test's).
    pub limit: u64,
    /// The level held whole (region 0).
    pub base_level: usize,
    /// Bytes of the base level's coefficients and colours, each padded to a word.
    pub base_bytes: (u64, u64),
    /// Room after them for the finer window's coefficients and colours (0: the artwork is
    /// held whole at level 0 and needs no window).
    pub window_bytes: (u64, u64),
}

impl Residency {
    /// The residency of `rti` with its `levels` under `limit` bytes a buffer: level 0
    /// whole where it fits; else the finest level taking at most half the limit, the rest
    /// left to the window.
    pub fn plan(rti: &Rti, levels: &Pyramid, limit: u64) -> Result<Self, GpuError> {
        // Buffers are sized in words.
        let limit = limit / 4 * 4;
        let padded = |n: usize| (n.div_ceil(4) * 4) as u64;
        let sizes = |r: &Rti| {
            let (c, o) = byte_lens(r);
            (padded(c), padded(o))
        };
        let (c0, o0) = sizes(rti);
        if c0.max(o0) <= limit {
            return Ok(Self { limit, base_level: 0, base_bytes: (c0, o0), window_bytes: (0, 0) });
        }
        for l in 1..levels.levels() {
            let (c, o) = sizes(levels.level(rti, l));
            if c.max(o) <= limit / 2 {
                return Ok(Self {
                    limit,
                    base_level: l,
                    base_bytes: (c, o),
                    window_bytes: (limit - c, if o0 == 0 { 0 } else { limit - o }),
                });
            }
        }
        let (c, o) = byte_lens(rti);
        let what = if c >= o { "coefficients" } else { "colours" };
        Err(GpuError::Binding {
            what: format!("the artwork's {what}"),
            need_mib: (c.max(o) as u64).div_ceil(1 << 20),
            max_mib: limit / (1 << 20),
        })
    }

    /// Pixels of a window of `rti`'s layout that fit in the room left for one.
    pub fn window_pixels(&self, rti: &Rti) -> usize {
        let (c, o) = byte_lens(rti);
        let n = (rti.width() * rti.height()).max(1);
        let per_c = c / n;
        let per_o = o / n;
        let by = |room: u64, per: usize| (room as usize).checked_div(per).unwrap_or(usize::MAX);
        by(self.window_bytes.0, per_c).min(by(self.window_bytes.1, per_o))
    }
}

/// What the lighting uploads: `sides` × K² nodes and `sides` × G² lux values.
#[derive(Debug, Clone, PartialEq)]
pub struct Lighting {
    /// Nodes per side of the grid, K (1 to 5): as [`crate::relight::render::SumGrid`], the
    /// nodes span the artwork edge to edge (its centre for K = 1) and blend bilinearly.
    pub k: usize,
    /// Side A's K² nodes, then side B's if there is one; rows from the top, left to right.
    pub nodes: Vec<NodeGpu>,
    /// Cells per side of the lux grid, G (12 in the app).
    pub lux_grid: usize,
    /// Side A's G × G illuminances, lux, rows from the top, then side B's.
    pub lux: Vec<f32>,
}

impl Lighting {
    /// How many lighting states it holds: 1, or 2 for an A/B split.
    pub fn sides(&self) -> usize {
        (self.nodes.len() / (self.k * self.k).max(1)).clamp(1, 2)
    }
}

/// What the lighting uploads for `per-light`: every node's lights (side A's K² nodes, then
/// side B's; [`PackedLights`]) and `sides` × G² lux values.
#[derive(Debug, Clone, PartialEq)]
pub struct PerLightLighting {
    /// The lights of every node, packed as the shader reads them (made on the lighting
    /// thread: the basis is evaluated there, not on the UI thread).
    pub lights: PackedLights,
    /// Cells per side of the lux grid, G (12 in the app).
    pub lux_grid: usize,
    /// Side A's G × G illuminances, lux, rows from the top, then side B's.
    pub lux: Vec<f32>,
}

/// The lighting of one frame of the preview: sums, or lights.
#[derive(Debug, Clone, PartialEq)]
pub enum PreviewLighting {
    /// The K × K grid of sums (every method with sums).
    Sums(Lighting),
    /// Every light of the K × K grid's nodes (`per-light`).
    PerLight(PerLightLighting),
}

/// The relit view drawn into a texture, redrawn only when the lighting or the view changes:
/// frames in between (a drag elsewhere in the UI, a hover) only copy it.
struct Cache {
    texture: wgpu::Texture,
    bind_group: wgpu::BindGroup,
    size: [u32; 2],
}

/// The preview's GPU state for one artwork: its bytes, the lighting, the view uniform, the
/// pipelines, and a cached texture of the last relit view.
pub struct PreviewRenderer {
    pipeline: wgpu::RenderPipeline,
    blit: wgpu::RenderPipeline,
    blit_layout: wgpu::BindGroupLayout,
    cache: Option<Cache>,
    /// What the cache shows: the view's bytes, the lighting's generation, the size.
    cache_key: Option<(Vec<u8>, u64, [u32; 2])>,
    lighting_generation: u64,
    /// Redraws of the cache so far (tests and the status line).
    pub cache_draws: u64,
    format: wgpu::TextureFormat,
    layout: wgpu::BindGroupLayout,
    view: wgpu::Buffer,
    coeffs: wgpu::Buffer,
    colours: wgpu::Buffer,
    nodes: wgpu::Buffer,
    lux: wgpu::Buffer,
    lights: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    /// The layout of the level held whole.
    art: Layout,
    /// Which level is held whole, and the room for a window of a finer one.
    residency: Residency,
    /// Region 0 (the level held whole) and 1 (the window; width 0 where none).
    regions: [RegionGpu; 2],
    /// The window uploaded, where one is.
    window: Option<Window>,
    srgb: bool,
    target_srgb: bool,
    k: u32,
    sides: u32,
    lux_grid: u32,
    per_light: bool,
}

impl PreviewRenderer {
    /// Storage buffers the fragment stage reads: coefficients, colours, nodes, lux, lights.
    pub const STORAGE_BUFFERS: u32 = 5;

    /// Upload an artwork's bytes and build the pipeline for `target` (the colour format of
    /// the pass it will draw into); refused where the artwork is more than the adapter
    /// binds ([`Self::with_levels`] draws any size from its pyramid).
    pub fn new(
        device: &wgpu::Device,
        target: wgpu::TextureFormat,
        rti: &Rti,
        encoding: Encoding,
    ) -> Result<Self, GpuError> {
        let max = device.limits().max_storage_buffer_binding_size;
        Self::with_levels(device, target, rti, &Pyramid::default(), encoding, Some(max))
    }

    /// [`Self::new`] for an artwork of any size: its pyramid `levels` held as
    /// [`Residency::plan`] says under the adapter's limits and `budget` bytes a buffer
    /// (`None`: [`RESIDENT_BYTES`]) — level 0 whole where it fits, else a coarser level
    /// whole and room for a window of a finer one over the view ([`Self::set_window`]).
    pub fn with_levels(
        device: &wgpu::Device,
        target: wgpu::TextureFormat,
        rti: &Rti,
        levels: &Pyramid,
        encoding: Encoding,
        budget: Option<u64>,
    ) -> Result<Self, GpuError> {
        let limits = device.limits();
        let limit = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size)
            .min(budget.unwrap_or(RESIDENT_BYTES));
        if limits.max_storage_buffers_per_shader_stage < Self::STORAGE_BUFFERS {
            return Err(GpuError::Device(format!(
                "the preview needs {} storage buffers in a fragment shader; this adapter \
                 allows {}",
                Self::STORAGE_BUFFERS,
                limits.max_storage_buffers_per_shader_stage
            )));
        }
        let residency = Residency::plan(rti, levels, limit)?;
        let base = levels.level(rti, residency.base_level);
        let art = layout_of(base, limit)?;
        // Each buffer: the base level's bytes, then the room for the window.
        let buffer = |label: &str, bytes: &[u8], room: u64| {
            let padded = words(bytes);
            let b = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: padded.len() as u64 + room,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: true,
            });
            b.slice(..padded.len() as u64)
                .get_mapped_range_mut()
                .map_err(|e| {
                    GpuError::Device(format!("the {label} buffer could not be written: {e}"))
                })?
                .copy_from_slice(&padded);
            b.unmap();
            Ok::<_, GpuError>(b)
        };
        let (c, o) = byte_arrays(base);
        let coeffs = buffer("artwork coeffs", &c, residency.window_bytes.0)?;
        let colours = buffer("artwork colours", o, residency.window_bytes.1)?;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("preview.wgsl"),
            source: wgpu::ShaderSource::Wgsl(Cow::Borrowed(super::shaders::PREVIEW)),
        });
        let entry = |binding: u32, ty: wgpu::BufferBindingType| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer { ty, has_dynamic_offset: false, min_binding_size: None },
            count: None,
        };
        let read = wgpu::BufferBindingType::Storage { read_only: true };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("preview"),
            entries: &[
                entry(0, wgpu::BufferBindingType::Uniform),
                entry(1, read),
                entry(2, read),
                entry(3, read),
                entry(4, read),
                entry(5, read),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("preview"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        // The relight and the cache copy: one vertex stage, a fragment entry each.
        let render_pipeline = |label: &str, layout: &wgpu::PipelineLayout, fragment: &str| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(fragment),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: target,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                multiview_mask: None,
                cache: None,
            })
        };
        let pipeline = render_pipeline("preview", &pipeline_layout, "fs_main");
        let blit_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("preview cache"),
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
        let empty = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("preview blit group 0"),
            entries: &[],
        });
        let blit_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("preview blit"),
            bind_group_layouts: &[Some(&empty), Some(&blit_layout)],
            immediate_size: 0,
        });
        let blit = render_pipeline("preview blit", &blit_pipeline_layout, "fs_blit");
        let storage = |label: &str, bytes: &[u8]| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: &words(bytes),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            })
        };
        // Until lighting arrives: one dark node, one lux value, no lights.
        let nodes = storage("preview nodes", &vec![0u8; NodeGpu::SIZE]);
        let lux = storage("preview lux", &[0u8; 4]);
        let lights = storage("preview lights", &PackedLights::empty(rti).bytes());
        let view = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("preview view"),
            size: VIEW_SIZE as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group =
            Self::bind(device, &layout, [&view, &coeffs, &colours, &nodes, &lux, &lights]);
        Ok(Self {
            pipeline,
            blit,
            blit_layout,
            cache: None,
            cache_key: None,
            lighting_generation: 0,
            cache_draws: 0,
            format: target,
            layout,
            view,
            coeffs,
            colours,
            nodes,
            lux,
            lights,
            bind_group,
            art,
            residency,
            regions: [RegionGpu::whole(art.width, art.height), RegionGpu::default()],
            window: None,
            srgb: encoding == Encoding::Srgb,
            target_srgb: target.is_srgb(),
            k: 1,
            sides: 1,
            lux_grid: 1,
            per_light: false,
        })
    }

    fn bind(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        buffers: [&wgpu::Buffer; 6],
    ) -> wgpu::BindGroup {
        let entries: Vec<wgpu::BindGroupEntry<'_>> = buffers
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: b.as_entire_binding(),
            })
            .collect();
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("preview"),
            layout,
            entries: &entries,
        })
    }

    /// Upload new lighting: only the nodes and the lux grid (a few KiB); buffers grow when
    /// the grid does. The preview relights from the sums from now on.
    pub fn set_lighting(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, l: &Lighting) {
        let mut nodes = Vec::with_capacity(l.nodes.len() * NodeGpu::SIZE);
        for n in &l.nodes {
            n.push_bytes(&mut nodes);
        }
        let lux: Vec<u8> = l.lux.iter().flat_map(|v| v.to_le_bytes()).collect();
        if nodes.is_empty() || lux.is_empty() {
            return;
        }
        let rebind = Self::upload(device, queue, &mut self.nodes, &nodes, "preview nodes")
            | Self::upload(device, queue, &mut self.lux, &lux, "preview lux");
        if rebind {
            self.rebind(device);
        }
        self.lighting_generation += 1;
        self.k = l.k.max(1) as u32;
        self.sides = l.sides() as u32;
        self.lux_grid = l.lux_grid.max(1) as u32;
        self.per_light = false;
    }

    /// Upload new per-light lighting: every node's lights and the lux grid; the preview
    /// relights light by light from now on. Lights larger than the adapter binds
    /// (`max_storage_buffer_binding_size`) are refused, the lighting left as it was.
    pub fn set_per_light_lighting(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        l: &PerLightLighting,
    ) -> Result<(), GpuError> {
        let lights = l.lights.bytes();
        let lux: Vec<u8> = l.lux.iter().flat_map(|v| v.to_le_bytes()).collect();
        let max = device.limits().max_storage_buffer_binding_size;
        if lights.len() as u64 > max {
            return Err(GpuError::Binding {
                what: "the per-light lights".into(),
                need_mib: (lights.len() as u64).div_ceil(1 << 20),
                max_mib: max / (1 << 20),
            });
        }
        if lux.is_empty() {
            return Ok(());
        }
        let rebind = Self::upload(device, queue, &mut self.lights, &lights, "preview lights")
            | Self::upload(device, queue, &mut self.lux, &lux, "preview lux");
        if rebind {
            self.rebind(device);
        }
        self.lighting_generation += 1;
        self.k = l.lights.k().max(1) as u32;
        self.sides = l.lights.sides() as u32;
        self.lux_grid = l.lux_grid.max(1) as u32;
        self.per_light = true;
        Ok(())
    }

    /// Upload either kind of lighting ([`Self::set_lighting`], [`Self::set_per_light_lighting`]).
    pub fn set(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        l: &PreviewLighting,
    ) -> Result<(), GpuError> {
        match l {
            PreviewLighting::Sums(s) => {
                self.set_lighting(device, queue, s);
                Ok(())
            }
            PreviewLighting::PerLight(p) => self.set_per_light_lighting(device, queue, p),
        }
    }

    /// Write `bytes` to `buf`, first replacing it by a larger buffer where it is too small;
    /// true when it was replaced (the bind group must be rebuilt).
    fn upload(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        buf: &mut wgpu::Buffer,
        bytes: &[u8],
        label: &str,
    ) -> bool {
        let grown = buf.size() < bytes.len() as u64;
        if grown {
            *buf = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes.len() as u64,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
        }
        queue.write_buffer(buf, 0, bytes);
        grown
    }

    fn rebind(&mut self, device: &wgpu::Device) {
        self.bind_group = Self::bind(
            device,
            &self.layout,
            [&self.view, &self.coeffs, &self.colours, &self.nodes, &self.lux, &self.lights],
        );
    }

    /// Whether the lighting uploaded last is per light.
    pub fn is_per_light(&self) -> bool {
        self.per_light
    }

    /// The `View` uniform's bytes for `v` (layout checked against naga in tests/gpu.rs).
    pub fn view_bytes(&self, v: &ViewGpu) -> Vec<u8> {
        let st = ViewState {
            srgb: self.srgb,
            k: self.k,
            sides: self.sides,
            lux_grid: self.lux_grid,
            target_srgb: self.target_srgb,
            per_light: self.per_light,
            row0: 0,
            regions: self.regions,
        };
        view_block(&self.art, &st, v)
    }

    /// How the artwork is held ([`Residency`]).
    pub fn residency(&self) -> Residency {
        self.residency
    }

    /// The window of a finer level uploaded last, where one is.
    pub fn window(&self) -> Option<Window> {
        self.window
    }

    /// Replace the level held whole by `levels`' same level (the averaged pyramid after
    /// the point-sampled one an artwork was first drawn from: the same sizes), and the
    /// window, where one is, by its pixels of `levels`.
    pub fn set_levels(&mut self, queue: &wgpu::Queue, rti: &Rti, levels: &Pyramid) {
        // Level 0 is the artwork itself, the same in every pyramid (and no window then).
        if self.residency.base_level == 0 {
            return;
        }
        let base = levels.level(rti, self.residency.base_level);
        if (base.width() as u32, base.height() as u32) != (self.art.width, self.art.height) {
            return;
        }
        let (c, o) = byte_arrays(base);
        queue.write_buffer(&self.coeffs, 0, &words(&c));
        if !o.is_empty() {
            queue.write_buffer(&self.colours, 0, &words(o));
        }
        if let Some(w) = self.window {
            let _ = self.set_window(queue, levels.level(rti, w.level), Some(&w));
        }
        // The cached view shows the old bytes.
        self.lighting_generation += 1;
    }

    /// Upload window `w` of its level `level_rti` (of the artwork's pyramid; `None`: no
    /// window) into the room after the level held whole: fragments within it are relit
    /// from its finer pixels from the next draw on. Refused, the last window kept, where
    /// its bytes are more than the room ([`Residency::window_pixels`]) or its level is not
    /// finer than the one held whole.
    pub fn set_window(
        &mut self,
        queue: &wgpu::Queue,
        level_rti: &Rti,
        w: Option<&Window>,
    ) -> Result<(), GpuError> {
        let Some(w) = w else {
            self.window = None;
            self.regions[1] = RegionGpu::default();
            return Ok(());
        };
        let room = self.residency.window_pixels(level_rti);
        if w.level >= self.residency.base_level || w.pixels() > room {
            return Err(GpuError::Binding {
                what: format!("a {}×{} window of preview level {}", w.width, w.height, w.level),
                need_mib: (w.pixels() as u64 * self.art.stride as u64).div_ceil(1 << 20),
                max_mib: self.residency.limit / (1 << 20),
            });
        }
        let cut = w.cut(level_rti);
        let (c, o) = byte_arrays(&cut);
        let (c_at, o_at) = self.residency.base_bytes;
        queue.write_buffer(&self.coeffs, c_at, &words(&c));
        if !o.is_empty() {
            queue.write_buffer(&self.colours, o_at, &words(o));
        }
        self.regions[1] = RegionGpu::window(w, c_at as u32, o_at as u32);
        self.window = Some(*w);
        Ok(())
    }

    /// Upload `v` as the `View` uniform for the next draw (no redraw of the cache).
    pub fn set_view(&self, queue: &wgpu::Queue, v: &ViewGpu) {
        queue.write_buffer(&self.view, 0, &self.view_bytes(v));
    }

    /// Redraw the cached view of `size` pixels into `encoder` when the view, the lighting
    /// or the size changed since it was drawn (the egui callback's `prepare`).
    pub fn prepare_cached(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        v: &ViewGpu,
        size: [u32; 2],
    ) {
        // The cache is a texture: at most the adapter's `max_texture_dimension_2d` a side
        // (the copy into the viewport scales it up past that).
        let max = device.limits().max_texture_dimension_2d.max(1);
        let size = [size[0].clamp(1, max), size[1].clamp(1, max)];
        let key = (self.view_bytes(v), self.lighting_generation, size);
        if self.cache_key.as_ref() == Some(&key) {
            return;
        }
        if self.cache.as_ref().is_none_or(|c| c.size != size) {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("preview cache"),
                size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: self.format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            });
            let view = texture.create_view(&Default::default());
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("preview cache"),
                layout: &self.blit_layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&view),
                }],
            });
            self.cache = Some(Cache { texture, bind_group, size });
        }
        let Some(cache) = &self.cache else { return };
        queue.write_buffer(&self.view, 0, &key.0);
        let target = cache.texture.create_view(&Default::default());
        {
            let mut pass = clear_pass(encoder, &target, "preview cache");
            self.paint(&mut pass);
        }
        self.cache_key = Some(key);
        self.cache_draws += 1;
    }

    /// Copy the cached view into the pass's viewport.
    pub fn paint_cached(&self, pass: &mut wgpu::RenderPass<'_>) {
        let Some(cache) = &self.cache else { return };
        pass.set_pipeline(&self.blit);
        pass.set_bind_group(1, &cache.bind_group, &[]);
        pass.draw(0..3, 0..1);
    }

    /// Draw into the pass's viewport (one triangle).
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.draw(0..3, 0..1);
    }

    /// Draw `v` into a `width × height` RGBA8 texture and read it back (rows top-down): for
    /// tests and benchmarks. The renderer must have been built for `Rgba8Unorm`.
    pub fn render_offscreen(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        v: &ViewGpu,
        width: u32,
        height: u32,
    ) -> Result<Vec<u8>, GpuError> {
        self.render_frames(device, queue, v, width, height, 1)
    }

    /// Draw `frames` times (one render pass each, submitted together) and read the last
    /// back: the draw's throughput without a read-back per frame.
    pub fn render_frames(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        v: &ViewGpu,
        width: u32,
        height: u32,
        frames: usize,
    ) -> Result<Vec<u8>, GpuError> {
        self.set_view(queue, v);
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("preview offscreen"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let target = texture.create_view(&Default::default());
        let row = (width * 4).div_ceil(256) * 256;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("preview readback"),
            size: (row * height) as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = device.create_command_encoder(&Default::default());
        for _ in 0..frames.max(1) {
            let mut pass = clear_pass(&mut encoder, &target, "preview offscreen");
            self.paint(&mut pass);
        }
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row),
                    rows_per_image: Some(height),
                },
            },
            wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        );
        queue.submit([encoder.finish()]);
        let (w, h, row) = (width as usize * 4, height as usize, row as usize);
        super::relight::read_back(device, &readback, |mapped| {
            (0..h).flat_map(|y| &mapped[y * row..y * row + w]).copied().collect()
        })
    }
}

/// A render pass into `view`, cleared to black first: what the offscreen draws (the view
/// cache, the read-back frame, the frame timer) begin with.
pub(crate) fn clear_pass<'a>(
    encoder: &'a mut wgpu::CommandEncoder,
    view: &'a wgpu::TextureView,
    label: &'static str,
) -> wgpu::RenderPass<'a> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: None,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

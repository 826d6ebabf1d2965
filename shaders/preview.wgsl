// The app's live preview: an RTI relit per fragment from the sums of a K × K grid of
// environments (Ludwig & Meyer, Eq. 3) or, in per-light mode, from every light of the
// grid's nodes, tone-mapped for display, with zoom and pan, an A/B split between two
// lighting states and a false-colour overlay of lux. `cs_per_light` is the per-light
// relight as a compute pass writing linear RGB (stills: `gpu::per_light`).
//
// Twin of `relight::grid::linear_image` followed by `relight::display::display_adapted`
// (src/relight/grid.rs, display.rs): per channel c the byte-scale sum
//   t_c = (c0_c + Σ_i byte_i · u_ci) / W_c,   times the colour byte / 255 for LRGB,
// decoded W_c · srgb⁻¹(t_c / 255) for sRGB files (t_c / 255 for linear ones), adapted by
// the side's matrix (`adapt`), times the exposure, through the filmic curve and the sRGB
// transfer. The node weights `u` and `c0` are unnormalised (linear in the sums), so
// blending them bilinearly between nodes and then dividing by the blended W is the CPU's
// blend of the sums. Bytes arrive packed four to a
// u32, little-endian.

struct View {
    // Artwork uv (0..1, rows from the top) = offset + panel uv · scale.
    offset: vec2<f32>,
    scale: vec2<f32>,
    // Artwork size in pixels; bytes per pixel; terms per channel.
    width: u32,
    height: u32,
    stride: u32,
    terms: u32,
    // Byte offset of each channel's terms within a pixel (x, y, z).
    channel_offset: vec4<u32>,
    // 1 when a colour plane multiplies the sums (LRGB); 1 when the file is sRGB-encoded.
    has_rgb: u32,
    srgb: u32,
    // Grid nodes per side (K) and sides present (1 or 2).
    k: u32,
    sides: u32,
    // Exposure factors of side A and B on the linear image.
    exposure: vec2<f32>,
    // Panel x (0..1) where side B begins (≥ 1: A only).
    split: f32,
    // 1: false-colour lux overlay; its full scale (lux), 2 × the limit.
    overlay: u32,
    lux_grid: u32,
    lux_scale: f32,
    // 1 when the target is an sRGB format (write linear values).
    target_srgb: u32,
    // 1: relight per light from `lights` (`relit_per_light`); 0: from the sums in `nodes`.
    per_light: u32,
    // cs_per_light: the image row of the dispatch's first row (stills go in bands).
    row0: u32,
    // 1: per-light records carry each channel's weights and a constant (web format).
    channel_phi: u32,
    // 1: the LRGB colour is the pixel's first three coefficient bytes (web lrgb).
    colour_inline: u32,
    // How the capture hangs: clockwise quarter turns (0..3), plus 4 when mirrored first;
    // offset and scale are in the hung picture's uv (`hung_to_capture`).
    hang: u32,
    // Where the bytes of the pyramid levels drawn lie (twin: `gpu::preview::RegionGpu`):
    // [0] a level whole, [1] a window of a finer level over the view (w = 0: none), in
    // the same buffers after region 0's bytes. A fragment takes the finer where it falls.
    regions: array<Region, 2>,
    // Chromatic adaptation of side A and B on linear RGB, before the exposure (twin:
    // `color::adapt::Cat`; the identity for none).
    adapt: array<mat3x3<f32>, 2>,
}

struct Region {
    // Byte offsets of its first pixel's coefficients and colour in `coeffs`, `colours`.
    coeff_start: u32,
    colour_start: u32,
    // Its first column and row in its level, its width and height, the level's size.
    x0: u32,
    y0: u32,
    w: u32,
    h: u32,
    lw: u32,
    lh: u32,
}

struct Node {
    u: array<vec4<f32>, 16>,
    c0: vec4<f32>,
    weight: vec4<f32>,
}

@group(0) @binding(0) var<uniform> view: View;
@group(0) @binding(1) var<storage, read> coeffs: array<u32>;
@group(0) @binding(2) var<storage, read> colours: array<u32>;
// Side A's K² nodes, then side B's.
@group(0) @binding(3) var<storage, read> nodes: array<Node>;
// Side A's G × G lux grid (rows from the top), then side B's.
@group(0) @binding(4) var<storage, read> lux: array<f32>;
// Per-light mode's lights, as vec4s (twin: `gpu::per_light::LightPacker::pack`):
//   [0, 12)              per term k (16, zero past the file's) the dequantisation
//                        a_k = (byte_k − sub_k) · mul_k + add_k: sub 0..4, mul 4..8, add 8..12;
//   [12, 12 + nodes)     per node (side A's K², then side B's): (first record, count, 0, 0)
//                        as u32 bits;
//   then the records     per light ⌈terms / 4⌉ vec4s of basis values φ (zero-padded), then
//                        (r, g, b, 0) = rgb / E_c. Only lights in front, of some colour.
//                        With `channel_phi` (web format) a record is each channel's
//                        ⌈terms / 4⌉ vec4s of weights, then (c0_r, c0_g, c0_b, 0), then
//                        the colour: a channel's value is c0_c + Σ byte_i · w_ci.
@group(0) @binding(5) var<storage, read> lights: array<vec4<f32>>;
// cs_per_light's output: linear RGB of the band's rows, three floats a pixel.
@group(0) @binding(6) var<storage, read_write> linear_out: array<f32>;

const LIGHTS_HEADER: u32 = 12u;

struct VertexOut {
    @builtin(position) position: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> VertexOut {
    // One triangle covering the viewport.
    let x = f32((i << 1u) & 2u);
    let y = f32(i & 2u);
    var out: VertexOut;
    out.position = vec4<f32>(x * 2.0 - 1.0, 1.0 - y * 2.0, 0.0, 1.0);
    out.uv = vec2<f32>(x, y);
    return out;
}

fn colour_byte(i: u32) -> f32 {
    return f32((colours[i >> 2u] >> ((i & 3u) * 8u)) & 0xffu);
}

fn coeff_byte(i: u32) -> f32 {
    return f32((coeffs[i >> 2u] >> ((i & 3u) * 8u)) & 0xffu);
}

// The LRGB colour (0..1) of the pixel `at` of region r, whose coefficients start at `px`.
fn pixel_colour(r: Region, at: u32, px: u32) -> vec3<f32> {
    if (view.colour_inline == 1u) {
        return vec3<f32>(coeff_byte(px), coeff_byte(px + 1u), coeff_byte(px + 2u)) / 255.0;
    }
    let q = r.colour_start + at * 3u;
    return vec3<f32>(colour_byte(q), colour_byte(q + 1u), colour_byte(q + 2u)) / 255.0;
}

fn srgb_to_linear(e: f32) -> f32 {
    if (e <= 0.0) {
        return 0.0;
    }
    if (e <= 0.04045) {
        return e / 12.92;
    }
    return pow((e + 0.055) / 1.055, 2.4);
}

fn linear_to_srgb(l: f32) -> f32 {
    if (l <= 0.0) {
        return 0.0;
    }
    if (l <= 0.0031308) {
        return l * 12.92;
    }
    return 1.055 * pow(l, 1.0 / 2.4) - 0.055;
}

// Twin of `relight::tone::filmic`.
fn filmic(v: f32) -> f32 {
    let x = 0.6 * max(v, 0.0);
    return clamp(x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}

// Bilinear position of pixel (x, y) among K nodes: lower node index and fraction.
fn grid_at(p: f32, n: u32) -> vec2<f32> {
    if (view.k <= 1u) {
        return vec2<f32>(0.0, 0.0);
    }
    let km = f32(view.k - 1u);
    let g = clamp((p + 0.5) / f32(n) * km, 0.0, km);
    let lo = min(floor(g), km - 1.0);
    return vec2<f32>(lo, g - lo);
}

// `n` (≤ 16) bytes from `start`, each word read once.
fn pixel_bytes(start: u32, n: u32) -> array<f32, 16> {
    var a: array<f32, 16>;
    var wi = start >> 2u;
    var w = coeffs[wi];
    for (var i = 0u; i < n; i = i + 1u) {
        let b = start + i;
        if ((b >> 2u) != wi) {
            wi = b >> 2u;
            w = coeffs[wi];
        }
        a[i] = f32((w >> ((b & 3u) * 8u)) & 0xffu);
    }
    return a;
}

// Linear RGB of pixel (x, y) under side s: per channel c0 + Σ_i byte_i · u_i with the
// nodes' weights blended bilinearly (the sums are linear in them). Channels that share
// their bytes (LRGB, LUM) read them once.
fn relit(r: Region, x: u32, y: u32, s: u32) -> vec3<f32> {
    let k = view.k;
    let base = s * k * k;
    let at = (y - r.y0) * r.w + (x - r.x0);
    let px = r.coeff_start + at * view.stride;
    let o = view.channel_offset;
    let ar = pixel_bytes(px + o.x, view.terms);
    var ag = ar;
    var ab = ar;
    if (o.y != o.x || o.z != o.x) {
        ag = pixel_bytes(px + o.y, view.terms);
        ab = pixel_bytes(px + o.z, view.terms);
    }
    var t: vec3<f32>;
    var w: vec3<f32>;
    if (k <= 1u) {
        t = nodes[base].c0.xyz;
        for (var i = 0u; i < view.terms; i = i + 1u) {
            t = t + vec3<f32>(ar[i], ag[i], ab[i]) * nodes[base].u[i].xyz;
        }
        w = nodes[base].weight.xyz;
    } else {
        let gx = grid_at(f32(x), r.lw);
        let gy = grid_at(f32(y), r.lh);
        let i00 = base + u32(gy.x) * k + u32(gx.x);
        let i01 = i00 + 1u;
        let i10 = i00 + k;
        let i11 = i10 + 1u;
        let b = vec4<f32>((1.0 - gx.y) * (1.0 - gy.y), gx.y * (1.0 - gy.y), (1.0 - gx.y) * gy.y, gx.y * gy.y);
        t = b.x * nodes[i00].c0.xyz + b.y * nodes[i01].c0.xyz + b.z * nodes[i10].c0.xyz + b.w * nodes[i11].c0.xyz;
        for (var i = 0u; i < view.terms; i = i + 1u) {
            let u = b.x * nodes[i00].u[i].xyz + b.y * nodes[i01].u[i].xyz + b.z * nodes[i10].u[i].xyz + b.w * nodes[i11].u[i].xyz;
            t = t + vec3<f32>(ar[i], ag[i], ab[i]) * u;
        }
        w = b.x * nodes[i00].weight.xyz + b.y * nodes[i01].weight.xyz + b.z * nodes[i10].weight.xyz + b.w * nodes[i11].weight.xyz;
    }
    var norm = vec3<f32>(1.0, 1.0, 1.0);
    if (view.srgb == 1u) {
        norm = select(vec3<f32>(1.0, 1.0, 1.0), w, w > vec3<f32>(0.0, 0.0, 0.0));
        t = t / norm;
    }
    if (view.has_rgb == 1u) {
        t = t * pixel_colour(r, at, px);
    }
    let e = max(t, vec3<f32>(0.0, 0.0, 0.0)) / 255.0;
    if (view.srgb == 1u) {
        return norm * vec3<f32>(srgb_to_linear(e.x), srgb_to_linear(e.y), srgb_to_linear(e.z));
    }
    return e;
}

// Twin of `color::srgb_to_linear` per channel (the exact formula, beyond 1 too), without
// branches: values straddle the knee at random, and lanes that disagree would run both.
fn srgb_to_linear3(e: vec3<f32>) -> vec3<f32> {
    let p = pow((max(e, vec3<f32>(0.0, 0.0, 0.0)) + 0.055) / 1.055, vec3<f32>(2.4, 2.4, 2.4));
    let v = select(p, e / 12.92, e <= vec3<f32>(0.04045, 0.04045, 0.04045));
    return select(v, vec3<f32>(0.0, 0.0, 0.0), e <= vec3<f32>(0.0, 0.0, 0.0));
}

// A pixel's dequantised coefficients of one channel (0..255 file scale), four terms a
// vec4, zero past the file's terms. Fields, not an array, so that nothing is indexed at
// run time (registers, not scratch memory).
struct Coeffs {
    q0: vec4<f32>,
    q1: vec4<f32>,
    q2: vec4<f32>,
    q3: vec4<f32>,
}

// Byte i of the terms from `start` (0 past the file's terms).
fn term_byte(start: u32, i: u32) -> f32 {
    if (i >= view.terms) {
        return 0.0;
    }
    let b = start + i;
    return f32((coeffs[b >> 2u] >> ((b & 3u) * 8u)) & 0xffu);
}

// Terms 4q..4q+3 from `start`, dequantised: a_k = (byte_k − sub_k) · mul_k + add_k.
fn coefficient_quad(start: u32, q: u32) -> vec4<f32> {
    let i = 4u * q;
    let b = vec4<f32>(
        term_byte(start, i),
        term_byte(start, i + 1u),
        term_byte(start, i + 2u),
        term_byte(start, i + 3u),
    );
    return (b - lights[q]) * lights[4u + q] + lights[8u + q];
}

// The dequantised coefficients of the `view.terms` bytes from `start`: twin of
// `Ptm::coefficients` and `255 · Hsh::coefficient`.
fn coefficients(start: u32) -> Coeffs {
    return Coeffs(
        coefficient_quad(start, 0u),
        coefficient_quad(start, 1u),
        coefficient_quad(start, 2u),
        coefficient_quad(start, 3u),
    );
}

// a · φ of the light record at `base` (nq vec4s of φ, zero-padded).
fn dot_phi(a: Coeffs, base: u32, nq: u32) -> f32 {
    var t = dot(a.q0, lights[base]);
    if (nq > 1u) {
        t = t + dot(a.q1, lights[base + 1u]);
    }
    if (nq > 2u) {
        t = t + dot(a.q2, lights[base + 2u]);
    }
    if (nq > 3u) {
        t = t + dot(a.q3, lights[base + 3u]);
    }
    return t;
}

// One node's per-light sum at a pixel, per channel Σ_j rgb_j · decode(max(0, a_c · φ_j) / 255)
// (decode: sRGB → linear for sRGB files, none for linear ones); with one polynomial
// (`shared_poly`: PTM LRGB, LUM) every channel is the colour times the one value, decoded.
// Twin of `relight::per_light::per_light_image`'s accumulate; lights are summed in blocks
// of 64 so that thousands of them (reference) keep f32's precision.
fn node_per_light(
    n: u32,
    ar: Coeffs,
    ag: Coeffs,
    ab: Coeffs,
    shared_poly: bool,
    colour: vec3<f32>,
) -> vec3<f32> {
    let range = bitcast<vec4<u32>>(lights[LIGHTS_HEADER + n]);
    let nq = (view.terms + 3u) / 4u;
    let per_channel = view.channel_phi == 1u;
    let rec = select(nq + 1u, 3u * nq + 2u, per_channel);
    let srgb = view.srgb == 1u;
    var total = vec3<f32>(0.0, 0.0, 0.0);
    var block = vec3<f32>(0.0, 0.0, 0.0);
    for (var j = 0u; j < range.y; j = j + 1u) {
        let base = range.x + j * rec;
        var v: vec3<f32>;
        if (per_channel) {
            // Twin of `relight::per_light::web_lanes`: the colour before the clamp.
            let t = vec3<f32>(
                dot_phi(ar, base, nq),
                dot_phi(ag, base + nq, nq),
                dot_phi(ab, base + 2u * nq, nq),
            ) + lights[base + 3u * nq].xyz;
            v = max(t * colour, vec3<f32>(0.0, 0.0, 0.0)) * (1.0 / 255.0);
        } else if (shared_poly) {
            v = colour * (max(dot_phi(ar, base, nq), 0.0) * (1.0 / 255.0));
        } else {
            let t = vec3<f32>(dot_phi(ar, base, nq), dot_phi(ag, base, nq), dot_phi(ab, base, nq));
            v = max(t, vec3<f32>(0.0, 0.0, 0.0)) * (1.0 / 255.0);
        }
        if (srgb) {
            v = srgb_to_linear3(v);
        }
        block = block + lights[base + rec - 1u].xyz * v;
        if ((j & 63u) == 63u) {
            total = total + block;
            block = vec3<f32>(0.0, 0.0, 0.0);
        }
    }
    return total + block;
}

// Linear RGB of pixel (x, y) under side s, per light: the per-light sums of the up to four
// nodes of the pixel's grid cell blended bilinearly (twin of
// `relight::per_light::per_light_grid`, whose `grid_cell` is `grid_at`).
fn relit_per_light(r: Region, x: u32, y: u32, s: u32) -> vec3<f32> {
    let k = view.k;
    let base = s * k * k;
    let at = (y - r.y0) * r.w + (x - r.x0);
    let px = r.coeff_start + at * view.stride;
    let o = view.channel_offset;
    let ar = coefficients(px + o.x);
    var ag = ar;
    var ab = ar;
    let shared_poly = o.y == o.x && o.z == o.x;
    if (!shared_poly) {
        ag = coefficients(px + o.y);
        ab = coefficients(px + o.z);
    }
    var colour = vec3<f32>(1.0, 1.0, 1.0);
    if (view.has_rgb == 1u) {
        colour = pixel_colour(r, at, px);
    }
    if (k <= 1u) {
        return node_per_light(base, ar, ag, ab, shared_poly, colour);
    }
    let gx = grid_at(f32(x), r.lw);
    let gy = grid_at(f32(y), r.lh);
    let i00 = base + u32(gy.x) * k + u32(gx.x);
    // In `per_light_grid`'s order; a node of no weight adds nothing (the CPU adds 0 times
    // its finite sum).
    let b = vec4<f32>(
        (1.0 - gy.y) * (1.0 - gx.y),
        (1.0 - gy.y) * gx.y,
        gy.y * (1.0 - gx.y),
        gy.y * gx.y,
    );
    var out = vec3<f32>(0.0, 0.0, 0.0);
    if (b.x != 0.0) {
        out = out + b.x * node_per_light(i00, ar, ag, ab, shared_poly, colour);
    }
    if (b.y != 0.0) {
        out = out + b.y * node_per_light(i00 + 1u, ar, ag, ab, shared_poly, colour);
    }
    if (b.z != 0.0) {
        out = out + b.z * node_per_light(i00 + k, ar, ag, ab, shared_poly, colour);
    }
    if (b.w != 0.0) {
        out = out + b.w * node_per_light(i00 + k + 1u, ar, ag, ab, shared_poly, colour);
    }
    return out;
}

// Lux at artwork uv under side s, bilinear between the grid's cell centres.
fn lux_at(uv: vec2<f32>, s: u32) -> f32 {
    let g = view.lux_grid;
    let gf = f32(g);
    let p = clamp(uv * gf - 0.5, vec2<f32>(0.0, 0.0), vec2<f32>(gf - 1.0, gf - 1.0));
    let lo = vec2<u32>(min(floor(p), vec2<f32>(gf - 1.0, gf - 1.0)));
    let hi = min(lo + vec2<u32>(1u, 1u), vec2<u32>(g - 1u, g - 1u));
    let f = p - vec2<f32>(lo);
    let base = s * g * g;
    let a = mix(lux[base + lo.y * g + lo.x], lux[base + lo.y * g + hi.x], f.x);
    let c = mix(lux[base + hi.y * g + lo.x], lux[base + hi.y * g + hi.x], f.x);
    return mix(a, c, f.y);
}

// Blue (0) → cyan → green → yellow (half scale: the limit) → red (full scale, twice it).
fn false_colour(v: f32) -> vec3<f32> {
    let x = clamp(v, 0.0, 1.0) * 4.0;
    if (x < 1.0) {
        return vec3<f32>(0.0, x, 1.0);
    }
    if (x < 2.0) {
        return vec3<f32>(0.0, 1.0, 2.0 - x);
    }
    if (x < 3.0) {
        return vec3<f32>(x - 2.0, 1.0, 0.0);
    }
    return vec3<f32>(1.0, 4.0 - x, 0.0);
}

// The capture's uv shown at hung uv `h` (twin: `Hang::source_uv`).
fn hung_to_capture(h: vec2<f32>, code: u32) -> vec2<f32> {
    let t = code & 3u;
    var c = h;
    if (t == 1u) {
        c = vec2<f32>(h.y, 1.0 - h.x);
    } else if (t == 2u) {
        c = vec2<f32>(1.0 - h.x, 1.0 - h.y);
    } else if (t == 3u) {
        c = vec2<f32>(1.0 - h.y, h.x);
    }
    if ((code & 4u) != 0u) {
        c.x = 1.0 - c.x;
    }
    return c;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let uv = hung_to_capture(view.offset + in.uv * view.scale, view.hang);
    var out = vec3<f32>(0.08, 0.08, 0.09);
    if (all(uv >= vec2<f32>(0.0, 0.0)) && all(uv < vec2<f32>(1.0, 1.0))) {
        let s = select(0u, 1u, in.uv.x >= view.split && view.sides > 1u);
        // The window of the finer level where the fragment falls in it, else the level
        // held whole.
        var r = view.regions[0];
        var x = min(u32(uv.x * f32(r.lw)), r.lw - 1u);
        var y = min(u32(uv.y * f32(r.lh)), r.lh - 1u);
        let f = view.regions[1];
        if (f.w > 0u) {
            let fx = min(u32(uv.x * f32(f.lw)), f.lw - 1u);
            let fy = min(u32(uv.y * f32(f.lh)), f.lh - 1u);
            if (fx >= f.x0 && fx < f.x0 + f.w && fy >= f.y0 && fy < f.y0 + f.h) {
                r = f;
                x = fx;
                y = fy;
            }
        }
        var lin: vec3<f32>;
        if (view.per_light == 1u) {
            lin = relit_per_light(r, x, y, s);
        } else {
            lin = relit(r, x, y, s);
        }
        lin = (view.adapt[s] * lin) * view.exposure[s];
        out = vec3<f32>(linear_to_srgb(filmic(lin.x)), linear_to_srgb(filmic(lin.y)), linear_to_srgb(filmic(lin.z)));
        if (view.overlay == 1u) {
            let grey = dot(out, vec3<f32>(0.2126, 0.7152, 0.0722));
            out = mix(vec3<f32>(grey, grey, grey), false_colour(lux_at(uv, s) / view.lux_scale), 0.55);
        }
    }
    if (view.sides > 1u && abs(in.uv.x - view.split) < 0.002) {
        out = vec3<f32>(1.0, 1.0, 1.0);
    }
    if (view.target_srgb == 1u) {
        out = vec3<f32>(srgb_to_linear(out.x), srgb_to_linear(out.y), srgb_to_linear(out.z));
    }
    return vec4<f32>(out, 1.0);
}

// The cached preview (the relit view drawn once per change of lighting or view), copied
// texel for texel into the viewport it was drawn for.
@group(1) @binding(0) var cache: texture_2d<f32>;

@fragment
fn fs_blit(in: VertexOut) -> @location(0) vec4<f32> {
    let size = textureDimensions(cache);
    let p = min(vec2<u32>(in.uv * vec2<f32>(size)), size - vec2<u32>(1u, 1u));
    return textureLoad(cache, p, 0);
}

// Per-light relight of a band of image rows into `linear_out` (linear RGB, three floats a
// pixel, rows top-down from `view.row0`): side A of the nodes in `lights`, one invocation
// a pixel, no exposure or tone curve (the CPU writes PNG or EXR from it).
@compute @workgroup_size(64)
fn cs_per_light(@builtin(global_invocation_id) id: vec3<u32>) {
    let y = view.row0 + id.y;
    if (id.x >= view.width || y >= view.height) {
        return;
    }
    let v = relit_per_light(view.regions[0], id.x, y, 0u);
    let o = (id.y * view.width + id.x) * 3u;
    linear_out[o] = v.x;
    linear_out[o + 1u] = v.y;
    linear_out[o + 2u] = v.z;
}

// Relight an LRGB PTM into display pixels (Ludwig & Meyer, Eq. 3): per pixel the three
// sums t_c = c0_c + Σ_j a_j w_jc, times the colour byte, then the display table at
// √(t · inv). Twin of `relight_pixel` in src/relight/fast.rs (same order of operations).
// Bytes arrive packed four to a u32, little-endian.

struct Params {
    // w[j] = (w_jr, w_jg, w_jb, 0) for the six PTM terms.
    w: array<vec4<f32>, 6>,
    c0: vec4<f32>,
    // Display-table scale per channel, the colour byte's 1/255 included.
    inv: vec4<f32>,
    width: u32,
    height: u32,
    pad0: u32,
    pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> coeffs: array<u32>;
@group(0) @binding(2) var<storage, read> colours: array<u32>;
// Three tables of LUT_SIZE bytes (R, G, B), packed.
@group(0) @binding(3) var<storage, read> tables: array<u32>;
@group(0) @binding(4) var<storage, read_write> pixels: array<u32>;

const LUT_SIZE: u32 = 4096u;

fn coeff_byte(i: u32) -> u32 {
    return (coeffs[i >> 2u] >> ((i & 3u) * 8u)) & 0xffu;
}

fn colour_byte(i: u32) -> u32 {
    return (colours[i >> 2u] >> ((i & 3u) * 8u)) & 0xffu;
}

fn table_byte(i: u32) -> u32 {
    return (tables[i >> 2u] >> ((i & 3u) * 8u)) & 0xffu;
}

fn lut_index(t: f32, inv: f32) -> u32 {
    return u32(min(sqrt(max(t, 0.0) * inv), f32(LUT_SIZE - 1u)));
}

fn relight_pixel(k: u32) -> u32 {
    var t = params.c0.xyz;
    for (var j = 0u; j < 6u; j = j + 1u) {
        t = t + f32(coeff_byte(k * 6u + j)) * params.w[j].xyz;
    }
    let c = vec3<f32>(f32(colour_byte(k * 3u)), f32(colour_byte(k * 3u + 1u)), f32(colour_byte(k * 3u + 2u)));
    let v = t * c;
    let r = table_byte(lut_index(v.x, params.inv.x));
    let g = table_byte(LUT_SIZE + lut_index(v.y, params.inv.y));
    let b = table_byte(2u * LUT_SIZE + lut_index(v.z, params.inv.z));
    return r | (g << 8u) | (b << 16u) | (255u << 24u);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= params.width || id.y >= params.height) {
        return;
    }
    let k = id.y * params.width + id.x;
    pixels[k] = relight_pixel(k);
}

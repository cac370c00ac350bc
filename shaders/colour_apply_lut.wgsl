// Applies a per-channel lookup table (colour correction, DESIGN §2.1) with linear interpolation
// between entries; entry k holds F(k / (entries - 1)). Alpha passes through unchanged.

// Keep in sync with `LutParams` in src/gpu_data.rs.
struct LutParams {
    width: u32,
    height: u32,
    entries: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: LutParams;
@group(0) @binding(1) var<storage, read> pixels: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> lut: array<f32>;
@group(0) @binding(3) var<storage, read_write> dst: array<vec4<f32>>;

fn lookup(channel: u32, v: f32) -> f32 {
    let n = params.entries;
    let pos = clamp(v, 0.0, 1.0) * f32(n - 1u);
    let k = min(u32(floor(pos)), n - 2u);
    let f = pos - f32(k);
    let base = channel * n + k;
    return mix(lut[base], lut[base + 1u], f);
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height || params.entries < 2u {
        return;
    }
    let i = id.y * params.width + id.x;
    let p = pixels[i];
    dst[i] = vec4<f32>(lookup(0u, p.r), lookup(1u, p.g), lookup(2u, p.b), p.a);
}

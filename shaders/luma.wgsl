// Luma of an RGBA image (Rec. 601 weights, as `Image::luma` on the host): what the flow
// estimator sees.

// Keep in sync with `Extent` in src/gpu_data.rs.
struct Extent {
    width: u32,
    height: u32,
}

@group(0) @binding(0) var<uniform> extent: Extent;
@group(0) @binding(1) var<storage, read> pixels: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> luma: array<f32>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= extent.width || id.y >= extent.height {
        return;
    }
    let i = id.y * extent.width + id.x;
    let p = pixels[i];
    luma[i] = 0.299 * p.r + 0.587 * p.g + 0.114 * p.b;
}

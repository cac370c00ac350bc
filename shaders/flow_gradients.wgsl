// Spatial gradients of the template image (central differences, border clamped) and the
// per-pixel products Ix², IxIy, Iy² that the windowed structure tensor sums; four pixels along a
// row per invocation.
#import common
#import flow_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> image: array<f32>;
@group(0) @binding(2) var<storage, read_write> grad: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> products: array<vec4<f32>>;

fn at(x: i32, y: i32) -> f32 {
    return image[clamp_xy(x, y, params.width, params.height)];
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    if id.x * 4u >= w || id.y >= params.height {
        return;
    }
    let x = i32(id.x * 4u);
    let y = i32(id.y);
    let row = array<f32, 6>(at(x - 1, y), at(x, y), at(x + 1, y), at(x + 2, y), at(x + 3, y), at(x + 4, y));
    let n = min(w - id.x * 4u, 4u);
    let base = id.y * w + id.x * 4u;
    for (var j = 0u; j < n; j++) {
        let xj = x + i32(j);
        let gx = 0.5 * (row[j + 2u] - row[j]);
        let gy = 0.5 * (at(xj, y + 1) - at(xj, y - 1));
        grad[base + j] = vec2<f32>(gx, gy);
        products[base + j] = vec4<f32>(gx * gx, gx * gy, gy * gy, 0.0);
    }
}

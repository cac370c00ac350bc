// Spatial gradients of the template image (central differences, border clamped) and the
// per-pixel products Ix², IxIy, Iy² that the windowed structure tensor sums.
#import common
#import flow_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> image: array<f32>;
@group(0) @binding(2) var<storage, read_write> grad: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> products: array<vec4<f32>>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    let x = i32(id.x);
    let y = i32(id.y);
    let w = params.width;
    let h = params.height;
    let gx = 0.5 * (image[clamp_xy(x + 1, y, w, h)] - image[clamp_xy(x - 1, y, w, h)]);
    let gy = 0.5 * (image[clamp_xy(x, y + 1, w, h)] - image[clamp_xy(x, y - 1, w, h)]);
    let i = id.y * w + id.x;
    grad[i] = vec2<f32>(gx, gy);
    products[i] = vec4<f32>(gx * gx, gx * gy, gy * gy, 0.0);
}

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
    let r0 = at(x - 1, y);
    let r1 = at(x, y);
    let r2 = at(x + 1, y);
    let r3 = at(x + 2, y);
    let r4 = at(x + 3, y);
    let r5 = at(x + 4, y);
    let base = id.y * w + id.x * 4u;
    let n = min(w - id.x * 4u, 4u);
    store(base, 0.5 * (r2 - r0), 0.5 * (at(x, y + 1) - at(x, y - 1)));
    if n > 1u {
        store(base + 1u, 0.5 * (r3 - r1), 0.5 * (at(x + 1, y + 1) - at(x + 1, y - 1)));
    }
    if n > 2u {
        store(base + 2u, 0.5 * (r4 - r2), 0.5 * (at(x + 2, y + 1) - at(x + 2, y - 1)));
    }
    if n > 3u {
        store(base + 3u, 0.5 * (r5 - r3), 0.5 * (at(x + 3, y + 1) - at(x + 3, y - 1)));
    }
}

fn store(i: u32, gx: f32, gy: f32) {
    grad[i] = vec2<f32>(gx, gy);
    products[i] = vec4<f32>(gx * gx, gx * gy, gy * gy, 0.0);
}

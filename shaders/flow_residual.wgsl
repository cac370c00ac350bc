// Mismatch of one LK iteration: It = target(p + u(p)) − template(p), bilinear in the target with
// clamped borders, times the template gradient, for four pixels along a row per invocation. The
// window blur then sums it.
#import common
#import flow_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> template_img: array<f32>;
@group(0) @binding(2) var<storage, read> target_img: array<f32>;
@group(0) @binding(3) var<storage, read> grad: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> flow: array<vec2<f32>>;
@group(0) @binding(5) var<storage, read_write> mismatch: array<vec2<f32>>;

fn sample_target(pos: vec2<f32>) -> f32 {
    let w = params.width;
    let h = params.height;
    // Clamp first so that wild flow cannot overflow the integer conversion.
    let f = clamp(pos - vec2<f32>(0.5), vec2<f32>(-1.0), vec2<f32>(f32(w), f32(h)));
    let f0 = floor(f);
    let a = f - f0;
    let x0 = i32(f0.x);
    let y0 = i32(f0.y);
    let p00 = target_img[clamp_xy(x0, y0, w, h)];
    let p10 = target_img[clamp_xy(x0 + 1, y0, w, h)];
    let p01 = target_img[clamp_xy(x0, y0 + 1, w, h)];
    let p11 = target_img[clamp_xy(x0 + 1, y0 + 1, w, h)];
    let top = p00 + (p10 - p00) * a.x;
    let bottom = p01 + (p11 - p01) * a.x;
    return top + (bottom - top) * a.y;
}

fn one(x: u32, y: u32) {
    let i = y * params.width + x;
    let centre = vec2<f32>(f32(x) + 0.5, f32(y) + 0.5);
    let it = sample_target(centre + flow[i]) - template_img[i];
    let g = grad[i];
    mismatch[i] = g * it;
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let x = id.x * 4u;
    if x >= params.width || id.y >= params.height {
        return;
    }
    let n = min(params.width - x, 4u);
    for (var j = 0u; j < n; j++) {
        one(x + j, id.y);
    }
}

// Mismatch of one LK iteration: It = target(p + u(p)) − template(p), bilinear in the target with
// clamped borders, times the template gradient, for four pixels along a row per invocation. The
// window blur then sums it.
#import common
#import flow_params
#import flow_sample

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> template_img: array<f32>;
@group(0) @binding(2) var<storage, read> target_img: array<f32>;
@group(0) @binding(3) var<storage, read> grad: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> flow: array<vec2<f32>>;
@group(0) @binding(5) var<storage, read_write> mismatch: array<vec2<f32>>;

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

// Mismatch of one LK iteration: It = target(p + u(p)) − template(p), bilinear in the target with
// clamped borders, times the template gradient, for four pixels along a row per invocation. The
// window blur then sums it. Where p + u(p) leaves the image there is no observation (It = 0):
// matched against the replicated border, a pixel that leaves the frame would otherwise be pushed
// further out at every iteration and level (−120 px for a true −20 at the edge of a pan).
// `with_offset` also keeps It itself, (Ix·It, Iy·It, It, 0), whose window mean the
// brightness-offset compensation of flow_solve takes out.
#import common
#import flow_params
#import flow_sample

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> template_img: array<f32>;
@group(0) @binding(2) var<storage, read> target_img: array<f32>;
@group(0) @binding(3) var<storage, read> grad: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> flow: array<vec2<f32>>;
@group(0) @binding(5) var<storage, read_write> mismatch: array<vec2<f32>>;
// Bound instead of `mismatch` by `with_offset` (each entry point has its own layout).
@group(0) @binding(5) var<storage, read_write> mismatch_offset: array<vec4<f32>>;

fn it_at(i: u32, x: u32, y: u32) -> f32 {
    let q = vec2<f32>(f32(x) + 0.5, f32(y) + 0.5) + flow[i];
    if !inside_image(q, params.width, params.height) {
        return 0.0;
    }
    return sample_target(q) - template_img[i];
}

fn one(x: u32, y: u32) {
    let i = y * params.width + x;
    mismatch[i] = grad[i] * it_at(i, x, y);
}

fn one_with_offset(x: u32, y: u32) {
    let i = y * params.width + x;
    let it = it_at(i, x, y);
    mismatch_offset[i] = vec4<f32>(grad[i] * it, it, 0.0);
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

@compute @workgroup_size(8, 8)
fn with_offset(@builtin(global_invocation_id) id: vec3<u32>) {
    let x = id.x * 4u;
    if x >= params.width || id.y >= params.height {
        return;
    }
    let n = min(params.width - x, 4u);
    for (var j = 0u; j < n; j++) {
        one_with_offset(x + j, id.y);
    }
}

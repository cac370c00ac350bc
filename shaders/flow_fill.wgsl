// One direction (horizontal or vertical) of a confidence-weighted joint-bilateral smoothing of
// the flow, guided by the template's luma at this level: unreliable vectors (occlusions, flat
// areas) are replaced by reliable ones of the same-looking surface, and averaging does not cross
// an intensity edge, so motion boundaries stay where the image edges are. Applied separably
// (horizontal then vertical = one iteration): 2(2r+1) taps instead of (2r+1)², which on lavapipe
// was the difference between the fill dominating the pipeline and not.
#import common
#import flow_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> src: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> confidence: array<f32>;
@group(0) @binding(3) var<storage, read> guide: array<f32>;
@group(0) @binding(4) var<storage, read_write> dst: array<vec2<f32>>;

fn fill_along(id: vec2<u32>, step: vec2<i32>) {
    let w = params.width;
    let h = params.height;
    let i = id.y * w + id.x;
    let gp = guide[i];
    let r = i32(params.fill_radius);
    let inv_c = 1.0 / (2.0 * params.colour_sigma * params.colour_sigma);
    let inv_s = 1.0 / (2.0 * params.fill_sigma * params.fill_sigma);
    var sum = vec2<f32>(0.0);
    var total = 0.0;
    for (var k = -r; k <= r; k++) {
        let j = clamp_xy(i32(id.x) + k * step.x, i32(id.y) + k * step.y, w, h);
        let dc = guide[j] - gp;
        // Cauchy-like falloffs instead of Gaussians: no `exp` in the inner loop.
        let c = 1.0 / (1.0 + dc * dc * inv_c);
        let s = 1.0 / (1.0 + f32(k * k) * inv_s);
        let wq = max(confidence[j], 1e-3) * s * c * c;
        sum += wq * src[j];
        total += wq;
    }
    dst[i] = sum / total;
}

@compute @workgroup_size(8, 8)
fn horizontal(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    fill_along(id.xy, vec2<i32>(1, 0));
}

@compute @workgroup_size(8, 8)
fn vertical(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    fill_along(id.xy, vec2<i32>(0, 1));
}

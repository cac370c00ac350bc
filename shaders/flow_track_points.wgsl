// Sparse pyramidal LK (Bouguet): one invocation per point and one dispatch per level, coarse to
// fine. The template window around the point is sampled bilinearly, its gradient matrix built
// once per level, then `iterations` warp-and-solve steps move the point's flow. The flow is kept
// in full-resolution pixels so each level only rescales it. `coarse_width/height` carry the
// full-resolution size here.
#import common
#import flow_params
#import flow_sample

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> template_img: array<f32>;
@group(0) @binding(2) var<storage, read> target_img: array<f32>;
@group(0) @binding(3) var<storage, read> points: array<vec2<f32>>;
// Start offset of each point in full-resolution pixels (the forward flow when tracking back).
@group(0) @binding(4) var<storage, read> start: array<vec4<f32>>;
// xy: flow in full-resolution pixels; z: 0 tracked, 1 lost.
@group(0) @binding(5) var<storage, read_write> state: array<vec4<f32>>;

fn sample_template(pos: vec2<f32>) -> f32 {
    let t = bilinear_taps(pos);
    let top = mix(template_img[t.index.x], template_img[t.index.y], t.frac.x);
    let bottom = mix(template_img[t.index.z], template_img[t.index.w], t.frac.x);
    return mix(top, bottom, t.frac.y);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= params.count {
        return;
    }
    let ratio = vec2<f32>(f32(params.width) / f32(params.coarse_width), f32(params.height) / f32(params.coarse_height));
    let s = start[i];
    let centre = (points[i] + s.xy) * ratio;
    var flow = state[i].xy * ratio;
    let r = i32(params.radius);
    let inv2s2 = 1.0 / (2.0 * params.sigma * params.sigma);
    var gxx = 0.0;
    var gxy = 0.0;
    var gyy = 0.0;
    for (var dy = -r; dy <= r; dy++) {
        for (var dx = -r; dx <= r; dx++) {
            let q = centre + vec2<f32>(f32(dx), f32(dy));
            let wq = exp(-f32(dx * dx + dy * dy) * inv2s2);
            let ix = 0.5 * (sample_template(q + vec2<f32>(1.0, 0.0)) - sample_template(q - vec2<f32>(1.0, 0.0)));
            let iy = 0.5 * (sample_template(q + vec2<f32>(0.0, 1.0)) - sample_template(q - vec2<f32>(0.0, 1.0)));
            gxx += wq * ix * ix;
            gxy += wq * ix * iy;
            gyy += wq * iy * iy;
        }
    }
    gxx += params.lambda;
    gyy += params.lambda;
    let det = gxx * gyy - gxy * gxy;
    for (var it = 0u; it < params.iterations; it++) {
        var b = vec2<f32>(0.0);
        for (var dy = -r; dy <= r; dy++) {
            for (var dx = -r; dx <= r; dx++) {
                let q = centre + vec2<f32>(f32(dx), f32(dy));
                let wq = exp(-f32(dx * dx + dy * dy) * inv2s2);
                let ix = 0.5 * (sample_template(q + vec2<f32>(1.0, 0.0)) - sample_template(q - vec2<f32>(1.0, 0.0)));
                let iy = 0.5 * (sample_template(q + vec2<f32>(0.0, 1.0)) - sample_template(q - vec2<f32>(0.0, 1.0)));
                let e = sample_target(q + flow) - sample_template(q);
                b += wq * e * vec2<f32>(ix, iy);
            }
        }
        var du = vec2<f32>(-(gyy * b.x - gxy * b.y), -(gxx * b.y - gxy * b.x)) / det;
        let len = length(du);
        if len > params.max_step {
            du = du * (params.max_step / len);
        }
        flow += du;
    }
    // Trace/determinant give the smaller eigenvalue: a window without texture in some direction
    // cannot be tracked, whatever the solve returned.
    let tr = gxx + gyy - 2.0 * params.lambda;
    let min_eig = 0.5 * (tr - sqrt(max((gxx - gyy) * (gxx - gyy) + 4.0 * gxy * gxy, 0.0)));
    let end = centre + flow;
    let inside = end.x >= 0.0 && end.y >= 0.0 && end.x <= f32(params.width) && end.y <= f32(params.height);
    var lost = 0.0;
    if !inside || min_eig < params.min_eigen {
        lost = 1.0;
    }
    state[i] = vec4<f32>(flow / ratio, lost, 0.0);
}

// One iteration of confidence-weighted joint-bilateral smoothing of the flow, guided by the
// template image: unreliable vectors (occlusions, flat areas) are replaced by reliable ones of
// the same-looking surface, and averaging never crosses a colour edge, so motion boundaries stay
// where the image edges are.
#import common
#import flow_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> src: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> confidence: array<f32>;
@group(0) @binding(3) var<storage, read> guide: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> dst: array<vec2<f32>>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    let w = params.width;
    let h = params.height;
    let i = id.y * w + id.x;
    let gp = guide[i].xyz;
    let r = i32(params.fill_radius);
    let inv_s = 1.0 / (2.0 * params.fill_sigma * params.fill_sigma);
    let inv_c = 1.0 / (2.0 * params.colour_sigma * params.colour_sigma);
    var sum = vec2<f32>(0.0);
    var total = 0.0;
    for (var dy = -r; dy <= r; dy++) {
        for (var dx = -r; dx <= r; dx++) {
            let x = i32(id.x) + dx;
            let y = i32(id.y) + dy;
            if x < 0 || y < 0 || x >= i32(w) || y >= i32(h) {
                continue;
            }
            let j = u32(y) * w + u32(x);
            let dc = guide[j].xyz - gp;
            let wq = max(confidence[j], 1e-3)
                * exp(-f32(dx * dx + dy * dy) * inv_s - dot(dc, dc) * inv_c);
            sum += wq * src[j];
            total += wq;
        }
    }
    dst[i] = sum / total;
}

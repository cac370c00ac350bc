// The vertical half of the window sum of the mismatch, then the regularised 2×2 solve
// (G + λI) du = −b, and the flow update. λ keeps flat regions from exploding; the step clamp
// keeps one bad linearisation from throwing a pixel out of its basin.
#import common
#import flow_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> tensor: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> mismatch_h: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> flow: array<vec2<f32>>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    let r = i32(params.radius);
    var b = vec2<f32>(0.0);
    for (var k = -r; k <= r; k++) {
        let wk = window_weight(k);
        b += wk * mismatch_h[clamp_xy(i32(id.x), i32(id.y) + k, params.width, params.height)].xy;
    }
    let i = id.y * params.width + id.x;
    let g = tensor[i];
    let gxx = g.x + params.lambda;
    let gxy = g.y;
    let gyy = g.z + params.lambda;
    let det = gxx * gyy - gxy * gxy;
    var du = vec2<f32>(-(gyy * b.x - gxy * b.y), -(gxx * b.y - gxy * b.x)) / det;
    let len = length(du);
    if len > params.max_step {
        du = du * (params.max_step / len);
    }
    flow[i] = flow[i] + du;
}

// Forward–backward consistency: e = |F(p) + G(p + F(p))| with G bilinear; confidence
// exp(−(e/threshold)²) in [0, 1], and 0 where p + F(p) leaves the image (nothing to match there).
// Where `count` is 1 the confidence is also scaled by the window's texture, λmin / (λmin + τ):
// in a flat area both directions agree on a wrong answer, so consistency alone is not trust.
#import common
#import flow_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> forward: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> backward: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> confidence: array<f32>;
@group(0) @binding(4) var<storage, read> tensor: array<vec4<f32>>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    let w = params.width;
    let h = params.height;
    let i = id.y * w + id.x;
    let f = forward[i];
    let q = vec2<f32>(f32(id.x) + 0.5, f32(id.y) + 0.5) + f;
    if !inside_image(q, w, h) {
        confidence[i] = 0.0;
        return;
    }
    let s = q - vec2<f32>(0.5);
    let s0 = floor(s);
    let a = s - s0;
    let x0 = i32(s0.x);
    let y0 = i32(s0.y);
    let p00 = backward[clamp_xy(x0, y0, w, h)];
    let p10 = backward[clamp_xy(x0 + 1, y0, w, h)];
    let p01 = backward[clamp_xy(x0, y0 + 1, w, h)];
    let p11 = backward[clamp_xy(x0 + 1, y0 + 1, w, h)];
    let top = p00 + (p10 - p00) * a.x;
    let bottom = p01 + (p11 - p01) * a.x;
    let e = length(f + top + (bottom - top) * a.y) / params.fb_threshold;
    var texture = 1.0;
    if params.count == 1u {
        let g = tensor[i];
        let half_tr = 0.5 * (g.x + g.z);
        let d = 0.5 * (g.x - g.z);
        let min_eig = max(half_tr - sqrt(d * d + g.y * g.y), 0.0);
        texture = min_eig / (min_eig + params.min_eigen);
    }
    confidence[i] = exp(-e * e) * texture;
}

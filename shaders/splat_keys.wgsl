// Depth key of every source pixel of A (z = 0) and B (z = 1), once per image pair: visibility in
// the other image from the forward–backward check of the two flows, parallax |F(p)|, and the
// flow's confidence. Visibility outranks parallax because under independent motion (video) a
// fast far surface can move more than a near one, but a pixel hidden in the other image is
// behind whatever hides it wherever the two collide.
#import common
#import view_params

@group(0) @binding(0) var<uniform> params: ViewPassParams;
@group(0) @binding(1) var<storage, read> flow_ab: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> flow_ba: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read> conf_ab: array<f32>;
@group(0) @binding(4) var<storage, read> conf_ba: array<f32>;
@group(0) @binding(5) var<storage, read_write> keys: array<u32>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h || id.z > 1u {
        return;
    }
    let i = id.y * w + id.x;
    var f: vec2<f32>;
    var conf: f32;
    if id.z == 0u {
        f = flow_ab[i];
        conf = conf_ab[i];
    } else {
        f = flow_ba[i];
        conf = conf_ba[i];
    }
    let q = vec2<f32>(f32(id.x) + 0.5, f32(id.y) + 0.5) + f;
    // Leaving the frame is not occlusion: nothing in the other image can hide the pixel.
    var visible = true;
    if inside_image(q, w, h) {
        let s = q - vec2<f32>(0.5);
        let s0 = floor(s);
        let a = s - s0;
        let x0 = i32(s0.x);
        let y0 = i32(s0.y);
        var g00: vec2<f32>;
        var g10: vec2<f32>;
        var g01: vec2<f32>;
        var g11: vec2<f32>;
        if id.z == 0u {
            g00 = flow_ba[clamp_xy(x0, y0, w, h)];
            g10 = flow_ba[clamp_xy(x0 + 1, y0, w, h)];
            g01 = flow_ba[clamp_xy(x0, y0 + 1, w, h)];
            g11 = flow_ba[clamp_xy(x0 + 1, y0 + 1, w, h)];
        } else {
            g00 = flow_ab[clamp_xy(x0, y0, w, h)];
            g10 = flow_ab[clamp_xy(x0 + 1, y0, w, h)];
            g01 = flow_ab[clamp_xy(x0, y0 + 1, w, h)];
            g11 = flow_ab[clamp_xy(x0 + 1, y0 + 1, w, h)];
        }
        let top = g00 + (g10 - g00) * a.x;
        let bottom = g01 + (g11 - g01) * a.x;
        let e = length(f + top + (bottom - top) * a.y);
        visible = e <= params.vis_abs + params.vis_rel * length(f);
    }
    keys[id.z * w * h + i] = encode_key(visible, length(f), conf);
}

// Candidate selection after the LK iterations of a level (PatchMatch-style propagation): each
// pixel tests its own flow against the flows of the pixels `offset` and `offset / 2` away along ±x and ±y by a
// small colour-weighted photometric cost (five-point cross, bilinear in the target) and keeps the
// cheapest. A window that straddles a motion boundary blends both surfaces' motion; this snaps
// the pixel to the side whose motion explains its colour.
#import common
#import flow_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> template_img: array<f32>;
@group(0) @binding(2) var<storage, read> target_img: array<f32>;
@group(0) @binding(3) var<storage, read> src: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read_write> dst: array<vec2<f32>>;

fn sample_target(pos: vec2<f32>) -> f32 {
    let w = params.width;
    let h = params.height;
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

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h {
        return;
    }
    let x = i32(id.x);
    let y = i32(id.y);
    let i = id.y * w + id.x;
    let o = i32(params.offset);
    let p = vec2<f32>(f32(x) + 0.5, f32(y) + 0.5);
    // The patch: centre and its four neighbours, weighted by colour similarity to the centre.
    let tc = template_img[i];
    let tl = template_img[clamp_xy(x - 1, y, w, h)];
    let tr = template_img[clamp_xy(x + 1, y, w, h)];
    let tu = template_img[clamp_xy(x, y - 1, w, h)];
    let td = template_img[clamp_xy(x, y + 1, w, h)];
    let inv_c = 1.0 / (params.colour_sigma * params.colour_sigma);
    let wt = vec4<f32>(
        1.0 / (1.0 + (tl - tc) * (tl - tc) * inv_c),
        1.0 / (1.0 + (tr - tc) * (tr - tc) * inv_c),
        1.0 / (1.0 + (tu - tc) * (tu - tc) * inv_c),
        1.0 / (1.0 + (td - tc) * (td - tc) * inv_c),
    );
    var best = src[i];
    var best_cost = 3.0e38;
    // Own flow, then the neighbours at ±offset and ±offset/2 along x and y.
    let o2 = max(o / 2, 1);
    for (var c = 0; c < 9; c++) {
        var q = vec2<i32>(x, y);
        let d = select(o, o2, c > 4);
        let m = (c - 1) % 4;
        if c == 0 {
        } else if m == 0 {
            q.x = x - d;
        } else if m == 1 {
            q.x = x + d;
        } else if m == 2 {
            q.y = y - d;
        } else {
            q.y = y + d;
        }
        let f = src[clamp_xy(q.x, q.y, w, h)];
        let s = p + f;
        let e = vec4<f32>(
            sample_target(s - vec2<f32>(1.0, 0.0)) - tl,
            sample_target(s + vec2<f32>(1.0, 0.0)) - tr,
            sample_target(s - vec2<f32>(0.0, 1.0)) - tu,
            sample_target(s + vec2<f32>(0.0, 1.0)) - td,
        );
        let e0 = sample_target(s) - tc;
        let cost = abs(e0) + dot(wt, abs(e));
        // Strictly cheaper only, so that ties keep the pixel's own flow.
        if cost < best_cost {
            best_cost = cost;
            best = f;
        }
    }
    dst[i] = best;
}

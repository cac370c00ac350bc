// Candidate selection after the LK iterations of a level (PatchMatch-style propagation): each
// pixel tests its own flow against the flows of the pixels `offset / 2`, `offset` and
// `2 · offset` away along ±x and ±y by a small colour-weighted photometric cost (five-point
// cross, bilinear in the target) and keeps the cheapest. A window that straddles a motion
// boundary blends both surfaces' motion; this snaps the pixel to the side whose motion explains
// its colour. The far ring reaches past the blended band where two surfaces' motions differ a
// lot (with LK at half resolution: `moving` B→A 0.502 → 0.409 px, every scene's AEPE lower);
// the near one keeps thin structures' own motion (without it `thin`'s views lose 0.7 dB).
// Where the LK solves for a brightness offset (weight k = params.offset_weight: by default 0.5,
// up to 1 where the colour correction moved the colours), the cost first takes k times the mean
// of the cross's five differences off each, so that the same local offset does not decide
// which candidate wins: under a ×0.9…×1.1 lighting ramp across B the absolute cost picked wrong
// neighbours (`layers` 320×240 through the CLI: 3.1 px AEPE, 0.27 now). The mean is unweighted:
// with the colour weights it is the centre's own colour's, and a 1 px wire matched onto
// background became a uniform offset that cost nothing (`thin` views −5.7 dB).
#import common
#import flow_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> template_img: array<f32>;
@group(0) @binding(2) var<storage, read> target_img: array<f32>;
@group(0) @binding(3) var<storage, read> src: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read_write> dst: array<vec2<f32>>;

fn tgt(x: i32, y: i32) -> f32 {
    return target_img[clamp_xy(x, y, params.width, params.height)];
}

// The target at the five points of the cross around `s`, bilinear: all five share the same
// fractional offset, so twelve loads serve them instead of twenty. Returns left, right, up,
// down in a vector and the centre in `centre`.
struct Cross {
    arms: vec4<f32>,
    centre: f32,
}

fn sample_cross(s: vec2<f32>) -> Cross {
    let w = params.width;
    let h = params.height;
    let f = clamp(s - vec2<f32>(0.5), vec2<f32>(-1.0), vec2<f32>(f32(w), f32(h)));
    let f0 = floor(f);
    let a = f - f0;
    let x = i32(f0.x);
    let y = i32(f0.y);
    // Rows y and y + 1 over columns x − 1 … x + 2; rows y − 1 and y + 2 over x, x + 1.
    let r0 = vec4<f32>(tgt(x - 1, y), tgt(x, y), tgt(x + 1, y), tgt(x + 2, y));
    let r1 = vec4<f32>(tgt(x - 1, y + 1), tgt(x, y + 1), tgt(x + 1, y + 1), tgt(x + 2, y + 1));
    let up = vec2<f32>(tgt(x, y - 1), tgt(x + 1, y - 1));
    let dn = vec2<f32>(tgt(x, y + 2), tgt(x + 1, y + 2));
    // Horizontal interpolation of each row at the three column pairs.
    let h0 = r0.xyz + (r0.yzw - r0.xyz) * a.x;
    let h1 = r1.xyz + (r1.yzw - r1.xyz) * a.x;
    let hu = up.x + (up.y - up.x) * a.x;
    let hd = dn.x + (dn.y - dn.x) * a.x;
    let v = h0 + (h1 - h0) * a.y;
    return Cross(
        vec4<f32>(v.x, v.z, hu + (h0.y - hu) * a.y, h1.y + (hd - h1.y) * a.y),
        v.y,
    );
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
    let k = params.offset_weight;
    var best = src[i];
    var best_cost = 3.0e38;
    // Own flow, then the neighbours at ±offset, ±offset/2 and ±2·offset along x and y.
    let rings = vec3<i32>(o, max(o / 2, 1), 2 * o);
    for (var c = 0; c < 13; c++) {
        var q = vec2<i32>(x, y);
        let d = rings[u32(max(c - 1, 0) / 4)];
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
        let cross = sample_cross(s);
        let e_raw = cross.arms - vec4<f32>(tl, tr, tu, td);
        let e0_raw = cross.centre - tc;
        let shift = k * 0.2 * (e0_raw + dot(e_raw, vec4<f32>(1.0)));
        let e = e_raw - vec4<f32>(shift);
        let e0 = e0_raw - shift;
        let cost = abs(e0) + dot(wt, abs(e));
        // Strictly cheaper only, so that ties keep the pixel's own flow.
        if cost < best_cost {
            best_cost = cost;
            best = f;
        }
    }
    dst[i] = best;
}

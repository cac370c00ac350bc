// Parallax of every source pixel along the baseline direction: F_AB·d for A's pixels and
// −F_BA·d for B's, so both read "nearer moves more" with the same sign. Also the histogram of
// all of them, from which the host picks the thresholds between depth layers.
// The histogram counts surfaces, not the transitions between them: estimated flow blends two
// surfaces' motions across their boundary, and a pixel whose parallax lies between those of its
// two opposite neighbours (along a row, a column or a diagonal) by more than the histogram's
// blur on both sides is on such a ramp and counts 1 / HIST_STEPS. Thin structures are nearly all
// boundary: counted fully, their ramps filled the valley between them and the background to
// just under or just over the depth a layer needs, so that a few hundredths of a pixel of flow
// decided whether the poles of `thin` at 320×240 were a layer at all. Smooth surfaces change by
// far less than the blur from one pixel to the next and keep their full weight.
#import common
#import zoom_params

@group(0) @binding(0) var<uniform> params: ZoomPassParams;
@group(0) @binding(1) var<storage, read> flow_ab: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> flow_ba: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> parallax: array<f32>;
@group(0) @binding(4) var<storage, read_write> hist: array<atomic<u32>>;

// Weight of a pixel off any ramp; a ramp pixel counts one (keep in sync with `HIST_STEPS` in
// src/zoom/mod.rs). Integer weights, so that the sums do not depend on the atomics' order.
const HIST_STEPS: u32 = 16u;
// The step (px) a ramp pixel clears on both sides: the histogram's blur (`layer_thresholds`;
// keep in sync with `RAMP_STEP_PX` in src/zoom/mod.rs).
const RAMP_STEP_PX: f32 = 0.25;

fn parallax_at(z: u32, x: i32, y: i32) -> f32 {
    let j = clamp_xy(x, y, params.width, params.height);
    let v = select(-flow_ba[j], flow_ab[j], z == 0u);
    return dot(v, vec2<f32>(params.dir_x, params.dir_y));
}

// Whether p lies between its neighbours at −o and +o by more than the step on both sides.
fn on_ramp(p: f32, z: u32, x: i32, y: i32, o: vec2<i32>) -> bool {
    let a = parallax_at(z, x - o.x, y - o.y);
    let b = parallax_at(z, x + o.x, y + o.y);
    return p - min(a, b) > RAMP_STEP_PX && max(a, b) - p > RAMP_STEP_PX;
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h || id.z > 1u {
        return;
    }
    let i = id.y * w + id.x;
    let x = i32(id.x);
    let y = i32(id.y);
    let p = parallax_at(id.z, x, y);
    parallax[id.z * w * h + i] = p;
    let ramp = on_ramp(p, id.z, x, y, vec2<i32>(1, 0)) || on_ramp(p, id.z, x, y, vec2<i32>(0, 1))
        || on_ramp(p, id.z, x, y, vec2<i32>(1, 1)) || on_ramp(p, id.z, x, y, vec2<i32>(1, -1));
    let weight = select(HIST_STEPS, 1u, ramp);
    atomicAdd(&hist[parallax_bin(p, params.hist_lo, params.hist_hi, params.bins)], weight);
}

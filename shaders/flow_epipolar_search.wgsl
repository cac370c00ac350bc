// The search for thin structures' own motion along their epipolar line, after the projection of
// shaders/flow_epipolar_project.wgsl. A wire or pole a few pixels wide in front of a textured
// background fills a small part of every LK window around it, so the LK, the selection and the
// smoothing give it the background's motion; where it runs nearly parallel to the baseline the
// projection cannot help either, since the background's motion already lies on the wire's
// epipolar line (`thin` at 640×480: the AEPE of its wires' and poles' visible pixels 1.07 px
// after the projection, 0.46 after this search).
//
// So each pixel whose 5 × 5 patch is mostly of another luma (the minority of its neighbourhood:
// a thin structure, or the thin side of an edge) tries the vectors along its epipolar line
// within `search_range` times its own length (at most `search_range_max` px) of its vector,
// every pixel, then half and a quarter pixel either side of the best. The score is the patch's
// sum of absolute differences weighted by luma similarity to the centre (the background's
// pixels of the patch, which move otherwise, count little). A whole-pixel move is taken only if
// it costs less than `search_gain` times the vector's own cost. Then the vector, moved or not,
// is refined to sub-pixel along the line on the same weighted patch (`refine_step`). A pixel
// that has no true match (occluded in the other view) may pick a wrong one: the
// forward–backward check that follows marks it, and the occlusion fill replaces it.
#import common
#import epipolar_params
#import flow_sample

@group(0) @binding(0) var<uniform> params: EpipolarParams;
// The flow's source luma and the other view's (as the flow saw them).
@group(0) @binding(1) var<storage, read> template_img: array<f32>;
@group(0) @binding(2) var<storage, read> target_img: array<f32>;
@group(0) @binding(3) var<storage, read> state: array<f32, 8>;
@group(0) @binding(4) var<storage, read_write> flow: array<vec2<f32>>;

// `arguments` binds the epipole's state at 1 and its output at 2 instead.
@group(0) @binding(1) var<storage, read> arguments_state: array<f32, 8>;
@group(0) @binding(2) var<storage, read_write> dispatch_args: array<u32, 4>;

const SEARCH_RADIUS: i32 = 2;
const SEARCH_TAPS: u32 = 25u;
// Whole-pixel steps of the coarse search: at most this many either side.
const MAX_STEPS: i32 = 32;
// Gauss–Newton steps of the sub-pixel refinement, and the least curvature it divides by (keep in
// sync with EPIPOLAR_REFINE_ITERATIONS and EPIPOLAR_REFINE_MIN_CURVATURE in src/flow/mod.rs).
const REFINE_ITERATIONS: u32 = 4u;
const REFINE_MIN_CURVATURE: f32 = 1e-12;

// One invocation, after the estimate: the search's workgroup counts, none where the pair is not
// rigid. Every invocation costs on lavapipe, even one that returns at once: dispatched over the
// whole image, a pair the correction skips paid 270 ms a frame at 1280×720 for nothing.
@compute @workgroup_size(1)
fn arguments() {
    let rigid = epi_rigid(arguments_state[3], arguments_state[4]);
    dispatch_args[0] = select(0u, (params.width + 7u) / 8u, rigid);
    dispatch_args[1] = select(0u, (params.height + 7u) / 8u, rigid);
    dispatch_args[2] = select(0u, 1u, rigid);
    dispatch_args[3] = 0u;
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    // Dispatched only where the pair is rigid (`arguments`).
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    let x = i32(id.x);
    let y = i32(id.y);
    let i = id.y * params.width + id.x;
    let centre = template_img[i];
    var template_patch: array<f32, SEARCH_TAPS>;
    var weight: array<f32, SEARCH_TAPS>;
    var support = 0.0;
    let inv = 1.0 / (2.0 * params.search_sigma * params.search_sigma);
    var k = 0u;
    for (var dy = -SEARCH_RADIUS; dy <= SEARCH_RADIUS; dy++) {
        for (var dx = -SEARCH_RADIUS; dx <= SEARCH_RADIUS; dx++) {
            let v = template_img[clamp_xy(x + dx, y + dy, params.width, params.height)];
            let wt = exp(-(v - centre) * (v - centre) * inv);
            template_patch[k] = v;
            weight[k] = wt;
            support += wt;
            k++;
        }
    }
    if support >= params.search_support * f32(SEARCH_TAPS) {
        return;
    }
    let e = vec3<f32>(state[0], state[1], state[2]);
    let p = vec2<f32>(f32(x) + 0.5, f32(y) + 0.5);
    let d = epi_direction(epi_normalised(p.x, p.y), e);
    if d.x == 0.0 && d.y == 0.0 {
        return;
    }
    let f0 = flow[i];
    let steps = min(
        i32(ceil(min(params.search_range * length(f0), params.search_range_max))),
        MAX_STEPS,
    );
    let own_cost = patch_cost(p, f0, &template_patch, &weight, false);
    var best_cost = own_cost;
    var best_step = 0.0;
    for (var s = -steps; s <= steps; s++) {
        if s == 0 {
            continue;
        }
        let c = candidate_cost(p, f0, d, f32(s), &template_patch, &weight);
        if c < best_cost {
            best_cost = c;
            best_step = f32(s);
        }
    }
    let moved = best_step != 0.0;
    if moved {
        if !(best_cost < params.search_gain * own_cost) {
            return;
        }
        // Halve the step twice about the best so far: quarter-pixel resolution.
        for (var refine = 0; refine < 2; refine++) {
            let half = select(0.25, 0.5, refine == 0);
            let around = best_step;
            for (var side = 0; side < 2; side++) {
                let step = around + select(-half, half, side == 1);
                let c = candidate_cost(p, f0, d, step, &template_patch, &weight);
                if c < best_cost {
                    best_cost = c;
                    best_step = step;
                }
            }
        }
    }
    // Then to sub-pixel, moved or not (`refine_step`): the whole-pixel search leaves a vector
    // that it did not move where the LK left it, and the LK's window couples a thin structure
    // to the pixels beside it (their residuals, where the structure covers them in the other
    // view, and their gradients, which its edges reach). Kept only where the patch's weighted
    // squared differences, which the refinement minimises, fall.
    let refined = refine_step(p, f0, d, best_step, &template_patch, &weight);
    if inside_image(p + f0 + refined * d, params.width, params.height)
        && patch_cost(p, f0 + refined * d, &template_patch, &weight, true)
            < patch_cost(p, f0 + best_step * d, &template_patch, &weight, true) {
        best_step = refined;
    }
    if best_step != 0.0 {
        flow[i] = f0 + best_step * d;
    }
}

// `REFINE_ITERATIONS` Gauss–Newton steps along `d` from `start` minimising the patch's weighted
// sum of squared differences, the derivative a central difference one pixel wide; at most
// half a pixel from `start` (keep in sync with refine_step in src/flow/reference.rs).
fn refine_step(
    p: vec2<f32>,
    f0: vec2<f32>,
    d: vec2<f32>,
    start: f32,
    template_patch: ptr<function, array<f32, SEARCH_TAPS>>,
    weight: ptr<function, array<f32, SEARCH_TAPS>>,
) -> f32 {
    var step = start;
    let half_d = 0.5 * d;
    for (var iteration = 0u; iteration < REFINE_ITERATIONS; iteration++) {
        let f = f0 + step * d;
        var num = 0.0;
        var den = 0.0;
        var k = 0u;
        for (var dy = -SEARCH_RADIUS; dy <= SEARCH_RADIUS; dy++) {
            for (var dx = -SEARCH_RADIUS; dx <= SEARCH_RADIUS; dx++) {
                let s = p + f + vec2<f32>(f32(dx), f32(dy));
                let residual = sample_target(s) - (*template_patch)[k];
                let slope = sample_target(s + half_d) - sample_target(s - half_d);
                num += (*weight)[k] * slope * residual;
                den += (*weight)[k] * slope * slope;
                k++;
            }
        }
        if !(den > REFINE_MIN_CURVATURE) {
            break;
        }
        step = clamp(step - num / den, start - 0.5, start + 0.5);
    }
    return step;
}

// The cost of `f0` moved by `step` px along `d`; a vector whose match leaves the image
// measures nothing and never wins.
fn candidate_cost(
    p: vec2<f32>,
    f0: vec2<f32>,
    d: vec2<f32>,
    step: f32,
    template_patch: ptr<function, array<f32, SEARCH_TAPS>>,
    weight: ptr<function, array<f32, SEARCH_TAPS>>,
) -> f32 {
    let f = f0 + step * d;
    if !inside_image(p + f, params.width, params.height) {
        return 3.0e38;
    }
    return patch_cost(p, f, template_patch, weight, false);
}

// The patch's weighted sum of absolute differences at `f` (what the search ranks by) or, with
// `squared`, of squared ones (what `refine_step` minimises).
fn patch_cost(
    p: vec2<f32>,
    f: vec2<f32>,
    template_patch: ptr<function, array<f32, SEARCH_TAPS>>,
    weight: ptr<function, array<f32, SEARCH_TAPS>>,
    squared: bool,
) -> f32 {
    var cost = 0.0;
    var k = 0u;
    for (var dy = -SEARCH_RADIUS; dy <= SEARCH_RADIUS; dy++) {
        for (var dx = -SEARCH_RADIUS; dx <= SEARCH_RADIUS; dx++) {
            let s = p + f + vec2<f32>(f32(dx), f32(dy));
            let r = sample_target(s) - (*template_patch)[k];
            cost += (*weight)[k] * select(abs(r), r * r, squared);
            k++;
        }
    }
    return cost;
}

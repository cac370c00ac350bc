// Occlusion fill of the final flows. A pixel that fails the forward–backward check while its match
// stays in the image is (mostly) occluded in the other view: no window can match it, and the
// smoothing only carried in a blend of whatever surrounds it, often the occluder's motion. It
// belongs to one of the surfaces next to it, and a neighbouring surface of its own colour is the
// likeliest: each such pixel looks along eight directions for the first pixel that is not
// occluded and takes the flow of the one whose colour is nearest its own. The check itself is
// flow_fb_check's (without the texture factor), run on both directions before either is filled.
// Two entry points: `classify` copies every pixel that is not occluded and appends the occluded
// ones to a list, and `march` (an indirect dispatch over the list) fills them. On lavapipe a
// workgroup with a single occluded pixel would otherwise run the whole march for all of its
// invocations; over the list every invocation marches for a pixel of its own. The list's order
// depends on the threads, but each pixel's fill depends on the inputs alone, so the output does
// not.
#import common

// Keep in sync with `OcclusionFillParams` in src/gpu_data.rs.
struct OcclusionFillParams {
    width: u32,
    height: u32,
    // Farthest step (pixels) along each direction.
    radius: u32,
    _pad: u32,
}

// exp(−(e/threshold)²) below this means e > threshold (`OCCLUDED_BELOW` in src/flow/mod.rs).
const OCCLUDED_BELOW: f32 = 0.36787944;

@group(0) @binding(0) var<uniform> params: OcclusionFillParams;
@group(0) @binding(1) var<storage, read> flow: array<vec2<f32>>;
// flow_fb_check's agreement of `flow` with the opposite direction (0 where the match leaves).
@group(0) @binding(2) var<storage, read> consistency: array<f32>;
// The colours of the image the flow starts from (RGBA; alpha unused).
@group(0) @binding(3) var<storage, read> colour: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> filled: array<vec2<f32>>;
// The occluded pixels' indices, `args[3]` of them.
@group(0) @binding(5) var<storage, read_write> list: array<u32>;
// The march's indirect dispatch (workgroups x, y, z) and the list's length; the host sets it to
// (0, 1, 1, 0) before `classify`.
@group(0) @binding(6) var<storage, read_write> args: array<atomic<u32>, 4>;

// Invocations per workgroup of `march`: its @workgroup_size.
const MARCH_GROUP: u32 = 64u;
// Most workgroups of the march's dispatch: WebGPU's guaranteed limit per dimension. Beyond
// 64 × 65535 occluded pixels (a 4K pair that does not match) each invocation takes several.
const MAX_MARCH_GROUPS: u32 = 65535u;

// A match outside the image is not an occlusion: the surface left the frame, and the flow it
// has (carried from inside) is what the views need there.
fn is_occluded(x: u32, y: u32) -> bool {
    let i = y * params.width + x;
    let q = vec2<f32>(f32(x) + 0.5, f32(y) + 0.5) + flow[i];
    return consistency[i] < OCCLUDED_BELOW && inside_image(q, params.width, params.height);
}

// The first pixel that is not occluded from (x, y) along `step`, within the radius: its colour
// distance to `own` (sum over R, G, B) and its flow; distance −1 when there is none.
fn march_along(x: i32, y: i32, step: vec2<i32>, own: vec3<f32>) -> vec3<f32> {
    var px = x;
    var py = y;
    for (var k = 0u; k < params.radius; k++) {
        px += step.x;
        py += step.y;
        if px < 0 || py < 0 || px >= i32(params.width) || py >= i32(params.height) {
            break;
        }
        if !is_occluded(u32(px), u32(py)) {
            let j = u32(py) * params.width + u32(px);
            let diff = abs(colour[j].rgb - own);
            return vec3<f32>(diff.x + diff.y + diff.z, flow[j]);
        }
    }
    return vec3<f32>(-1.0, 0.0, 0.0);
}

// The candidate with the smaller colour distance; on a tie the earlier (`best`) stays.
fn nearer(best: vec3<f32>, candidate: vec3<f32>) -> vec3<f32> {
    if candidate.x >= 0.0 && (best.x < 0.0 || candidate.x < best.x) {
        return candidate;
    }
    return best;
}

@compute @workgroup_size(8, 8)
fn classify(@builtin(global_invocation_id) id: vec3<u32>) {
    // Kept in this entry point's bindings so that both take the same buffers in the same order
    // (the host binds them by position).
    _ = &colour;
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    let i = id.y * params.width + id.x;
    if !is_occluded(id.x, id.y) {
        filled[i] = flow[i];
        return;
    }
    let k = atomicAdd(&args[3], 1u);
    list[k] = i;
    if k % MARCH_GROUP == 0u && k / MARCH_GROUP < MAX_MARCH_GROUPS {
        atomicAdd(&args[0], 1u);
    }
}

@compute @workgroup_size(64)
fn march(@builtin(global_invocation_id) id: vec3<u32>) {
    let count = atomicLoad(&args[3]);
    let stride = atomicLoad(&args[0]) * MARCH_GROUP;
    for (var k = id.x; k < count; k += stride) {
        fill_one(list[k]);
    }
}

fn fill_one(i: u32) {
    let x = i32(i % params.width);
    let y = i32(i / params.width);
    // The directions in a fixed order (ties go to the earlier), so the result does not depend on
    // the order of the invocations either: they read `flow`, and write only `filled`.
    let own = colour[i].rgb;
    var best = march_along(x, y, vec2<i32>(1, 0), own);
    best = nearer(best, march_along(x, y, vec2<i32>(-1, 0), own));
    best = nearer(best, march_along(x, y, vec2<i32>(0, 1), own));
    best = nearer(best, march_along(x, y, vec2<i32>(0, -1), own));
    best = nearer(best, march_along(x, y, vec2<i32>(1, 1), own));
    best = nearer(best, march_along(x, y, vec2<i32>(-1, -1), own));
    best = nearer(best, march_along(x, y, vec2<i32>(1, -1), own));
    best = nearer(best, march_along(x, y, vec2<i32>(-1, 1), own));
    filled[i] = select(flow[i], best.yz, best.x >= 0.0);
}

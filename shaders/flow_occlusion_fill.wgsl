// Occlusion fill of the final flows. A pixel that fails the forward–backward check while its match
// stays in the image is (mostly) occluded in the other view: no window can match it, and the
// smoothing only carried in a blend of whatever surrounds it, often the occluder's motion. It
// belongs to one of the surfaces next to it, and a neighbouring surface of its own colour is the
// likeliest: each such pixel looks along eight directions for the first pixel that is not
// occluded, within the radius, and takes the flow of the one whose colour is nearest its own. The
// check itself is flow_fb_check's (without the texture factor), run on both directions before
// either is filled.
//
// With `reliable_first` the scans fill a second time, for the close-up's depth: each direction
// offers its first *reliable* pixel (check at least RELIABLE_FROM) as well, and a reliable donor
// counts as RELIABLE_BONUS nearer in colour than it is. The pixels right beside an occluded band
// pass the check barely, with a flow the smoothing smeared across the edge; the first reliable
// one is a little farther in, on the surface itself. The bonus is bounded because a pixel fails
// the check also where its surface is too faint to match (its own flow smeared from the edges),
// and there the first reliable pixel along a line is often another surface's: an unbounded
// preference gave the left edge of a faint near panel the parallax of the panel behind (`closeup
// scene flat --size 480x360`). The views keep the first fill: a wire's pixel finds no reliable
// pixel of the wire along the eight lines, takes the background's flow and breaks the wire in
// the views, while in the close-up's parallax the band's pixels matter more.
//
// `classify` marks the occluded pixels, copies every flow and lists the occluded pixels;
// `mark_spans` (an indirect dispatch over the list) records where each line segment has them. On
// lavapipe the span arithmetic inside `classify`'s branch cost its time on every pixel, occluded or
// not, while over the list it costs only where there are occluded pixels. The search then runs as
// scans along lines, not as a march from each occluded pixel: one dispatch per family of lines
// (rows, columns, diagonals, anti-diagonals), each invocation a segment of one line, scanned once
// along the step and once against it while it carries the nearest pixel that is not occluded. A
// march costs (occluded pixels) × 8 × (steps to the first hit); on a pair that does not match (a
// scene cut) nearly every pixel is occluded and nothing is hit, and at 1280×720 the march took 12
// to 24 s a frame on lavapipe (days differ), the scans 0.3 to 0.7 s. A scan reads each pixel at
// most a fixed number of times, whatever the flows. The directions are offered in the order of
// src/flow/reference.rs `cpu_occlusion_fill` (rows +x then −x, columns +y then −y, (1, 1),
// (−1, −1), (1, −1), (−1, 1)), one dispatch after the other, and a later one replaces the held
// pixel only where its colour is strictly nearer (in the depth fill: its distance less the bonus
// of a reliable donor), the reference's tie rule, so the result is the same.
// Each pixel lies on one line of each family and one segment of it, so no two invocations of a
// dispatch write the same pixel.
#import common

// Keep in sync with `OcclusionFillParams` in src/gpu_data.rs.
struct OcclusionFillParams {
    width: u32,
    height: u32,
    // Farthest step (pixels) along each direction.
    radius: u32,
    // Pixels of a line per invocation of a scan; each also reads `radius` beyond both ends.
    segment: u32,
    // 1: a reliable donor first (the depth fill), 0: the nearest colour among the first clear.
    reliable_first: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

// exp(−(e/threshold)²) below this means e > threshold (`OCCLUDED_BELOW` in src/flow/mod.rs).
const OCCLUDED_BELOW: f32 = 0.36787944;
// A pixel whose check is at least this is a reliable donor (`FILL_RELIABLE_FROM` in
// src/flow/mod.rs): e below 0.23 of the threshold.
const RELIABLE_FROM: f32 = 0.95;
// In `nearest`, set on the index of a reliable donor.
const RELIABLE_BIT: u32 = 0x80000000u;
// What a reliable donor's colour distance (sum over R, G, B) is lessened by in the depth fill
// (`FILL_RELIABLE_BONUS` in src/flow/mod.rs).
const RELIABLE_BONUS: f32 = 0.2;

@group(0) @binding(0) var<uniform> params: OcclusionFillParams;
@group(0) @binding(1) var<storage, read> flow: array<vec2<f32>>;
// flow_fb_check's agreement of `flow` with the opposite direction (0 where the match leaves).
@group(0) @binding(2) var<storage, read> consistency: array<f32>;
// The colours of the image the flow starts from (RGBA; alpha unused).
@group(0) @binding(3) var<storage, read> colour: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> filled: array<vec2<f32>>;
// 1 where the pixel is occluded, else 0: cleared by the host, marked by `classify`, read by the
// scans. It is apart from `nearest` because a scan reads it beyond its own segment, where
// another invocation of the same dispatch writes `nearest`.
@group(0) @binding(5) var<storage, read_write> occluded: array<u32>;
// Of each occluded pixel, 1 + the index of the pixel whose flow it holds, with `RELIABLE_BIT` set
// where that pixel is reliable, 0 for none yet (the host clears it before each fill); only the
// invocation that owns the pixel in a scan reads or writes it. Indices stay below 2³¹.
@group(0) @binding(6) var<storage, read_write> nearest: array<u32>;
// Per segment of each family's lines (`segment_slot`), the span of its occluded pixels: at
// 2 × slot `segment` − (the first one's position in the segment), at 2 × slot + 1 the last one's
// position + 1, so 0 and 0 where it has none (the host clears it before `classify`). A scan
// skips a segment with none, which most are on a pair that matches, and reads little more than
// the span of the others.
@group(0) @binding(7) var<storage, read_write> span: array<atomic<u32>>;
// The occluded pixels' indices, `args[3]` of them, in the order of the threads (each pixel's
// span marks are the same whatever the order).
@group(0) @binding(8) var<storage, read_write> list: array<u32>;
// The indirect dispatch of `mark_spans` (workgroups x, y, z) and the list's length; the host
// sets it to (0, 1, 1, 0) before `classify`.
@group(0) @binding(9) var<storage, read_write> args: array<atomic<u32>, 4>;

// Invocations per workgroup of the scans, along the lines of a family: their @workgroup_size.
const SCAN_GROUP: u32 = 64u;
// Invocations per workgroup of `mark_spans`: its @workgroup_size.
const MARK_GROUP: u32 = 64u;
// Most workgroups of the dispatch of `mark_spans`: WebGPU's guaranteed limit per dimension.
// Beyond 64 × 65535 occluded pixels (a 4K pair that does not match) each invocation takes
// several.
const MAX_MARK_GROUPS: u32 = 65535u;

// Segments of a line of `length` pixels.
fn segments(length: u32) -> u32 {
    return (length + params.segment - 1u) / params.segment;
}

// The slot in `span` of segment `part` of line `line` of `family` (0 rows, 1 columns,
// 2 diagonals, 3 anti-diagonals): each family's lines in order, as many slots a line as its
// family's longest line has segments.
fn segment_slot(family: u32, line: u32, part: u32) -> u32 {
    let w = params.width;
    let h = params.height;
    let diagonal = segments(min(w, h));
    let columns = h * segments(w);
    let diagonals = columns + w * segments(h);
    if family == 0u {
        return line * segments(w) + part;
    } else if family == 1u {
        return columns + line * segments(h) + part;
    } else if family == 2u {
        return diagonals + line * diagonal + part;
    }
    return diagonals + (w + h - 1u) * diagonal + line * diagonal + part;
}

// A match outside the image is not an occlusion: the surface left the frame, and the flow it
// has (carried from inside) is what the views need there.
fn is_occluded(i: u32, x: u32, y: u32) -> bool {
    let q = vec2<f32>(f32(x) + 0.5, f32(y) + 0.5) + flow[i];
    return consistency[i] < OCCLUDED_BELOW && inside_image(q, params.width, params.height);
}

// Every entry point takes all the bindings, so that the host binds the same buffers by position
// to each.
fn bind_all() {
    _ = &flow;
    _ = &consistency;
    _ = &colour;
    _ = &filled;
    _ = &occluded;
    _ = &nearest;
    _ = &span;
    _ = &list;
    _ = &args;
}

@compute @workgroup_size(8, 8)
fn classify(@builtin(global_invocation_id) id: vec3<u32>) {
    bind_all();
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    let i = id.y * params.width + id.x;
    filled[i] = flow[i];
    if !is_occluded(i, id.x, id.y) {
        return;
    }
    occluded[i] = 1u;
    let k = atomicAdd(&args[3], 1u);
    list[k] = i;
    if k % MARK_GROUP == 0u && k / MARK_GROUP < MAX_MARK_GROUPS {
        atomicAdd(&args[0], 1u);
    }
}

@compute @workgroup_size(MARK_GROUP)
fn mark_spans(@builtin(global_invocation_id) id: vec3<u32>) {
    bind_all();
    let count = atomicLoad(&args[3]);
    let stride = atomicLoad(&args[0]) * MARK_GROUP;
    let h = params.height;
    for (var k = id.x; k < count; k += stride) {
        // The line and the position along it of each family, as the scans number them.
        let x = list[k] % params.width;
        let y = list[k] / params.width;
        widen_span(0u, y, x);
        widen_span(1u, x, y);
        widen_span(2u, x + (h - 1u) - y, min(x, y));
        widen_span(3u, x + y, min(x, h - 1u - y));
    }
}

// Adds the occluded pixel at `position` along line `line` of `family` to its segment's span.
fn widen_span(family: u32, line: u32, position: u32) {
    let s = params.segment;
    let slot = segment_slot(family, line, position / s);
    let offset = position % s;
    atomicMax(&span[2u * slot], s - offset);
    atomicMax(&span[2u * slot + 1u], offset + 1u);
}

// A reliable donor: its flow agrees closely with the other direction's. Where the match leaves
// the image `consistency` is 0: a flow carried in from inside is no donor of the first rank.
fn is_reliable(i: u32) -> bool {
    return params.reliable_first != 0u && consistency[i] >= RELIABLE_FROM;
}

// Donor j's score for occluded pixel i: the colour distance (the sum over R, G, B) less
// RELIABLE_BONUS for a reliable donor; the lower the better.
fn donor_score(i: u32, j: u32, reliable: bool) -> f32 {
    let diff = abs(colour[j].rgb - colour[i].rgb);
    return diff.x + diff.y + diff.z - select(0.0, RELIABLE_BONUS, reliable);
}

// Offers pixel j (`reliable` or not) to occluded pixel i: held where i holds none yet or where
// its score is strictly below the held one's.
fn offer(i: u32, j: u32, reliable: bool) {
    let held = nearest[i];
    if held != 0u {
        let held_score = donor_score(i, (held & ~RELIABLE_BIT) - 1u, (held & RELIABLE_BIT) != 0u);
        if !(donor_score(i, j, reliable) < held_score) {
            return;
        }
    }
    nearest[i] = (j + 1u) | select(0u, RELIABLE_BIT, reliable);
    filled[i] = flow[j];
}

// Offers occluded pixel i this direction's donors at line positions `reliable` and `clear` (−1
// for none), `reliable_steps` and `clear_steps` away, each where it is within the radius: the
// reliable one first, then the first non-occluded one (which may be the same pixel).
fn offer_nearest(
    i: u32,
    start: vec2<i32>,
    step: vec2<i32>,
    reliable: i32,
    clear: i32,
    reliable_steps: i32,
    clear_steps: i32,
) {
    let radius = i32(params.radius);
    if reliable >= 0 && reliable_steps <= radius {
        offer(i, pixel_index(start + reliable * step), true);
    }
    if clear >= 0 && clear_steps <= radius {
        offer(i, pixel_index(start + clear * step), false);
    }
}

fn pixel_index(p: vec2<i32>) -> u32 {
    return u32(p.y) * params.width + u32(p.x);
}

// The segment `part` of the line of `length` pixels from `start` by `step`: first along the step
// (each occluded pixel's nearest non-occluded pixel ahead, and with `reliable_first` its nearest
// reliable one), then against it. Only the span of its occluded pixels and the way to those
// pixels beyond each end (at most the radius) are read.
fn scan(family: u32, line: u32, start: vec2<i32>, step: vec2<i32>, length: i32, part: u32) {
    let slot = segment_slot(family, line, part);
    let from_first = atomicLoad(&span[2u * slot]);
    if from_first == 0u || i32(part * params.segment) >= length {
        return;
    }
    let base = i32(part * params.segment);
    let first = base + i32(params.segment - from_first);
    let last = base + i32(atomicLoad(&span[2u * slot + 1u])) - 1;
    let radius = i32(params.radius);
    // Line positions of the nearest pixel ahead that is not occluded and of the nearest reliable
    // one; −1 for none. A reliable pixel is never occluded (RELIABLE_FROM > OCCLUDED_BELOW).
    let want_reliable = params.reliable_first != 0u;
    var clear = -1;
    var reliable = -1;
    for (var k = last + 1; k < min(last + 1 + radius, length); k++) {
        let j = pixel_index(start + k * step);
        if clear < 0 && occluded[j] == 0u {
            clear = k;
        }
        if reliable < 0 && is_reliable(j) {
            reliable = k;
        }
        if clear >= 0 && (reliable >= 0 || !want_reliable) {
            break;
        }
    }
    for (var k = last; k >= first; k--) {
        let i = pixel_index(start + k * step);
        if occluded[i] == 0u {
            clear = k;
            if is_reliable(i) {
                reliable = k;
            }
        } else {
            offer_nearest(i, start, step, reliable, clear, reliable - k, clear - k);
        }
    }
    clear = -1;
    reliable = -1;
    for (var k = first - 1; k >= max(first - radius, 0); k--) {
        let j = pixel_index(start + k * step);
        if clear < 0 && occluded[j] == 0u {
            clear = k;
        }
        if reliable < 0 && is_reliable(j) {
            reliable = k;
        }
        if clear >= 0 && (reliable >= 0 || !want_reliable) {
            break;
        }
    }
    for (var k = first; k <= last; k++) {
        let i = pixel_index(start + k * step);
        if occluded[i] == 0u {
            clear = k;
            if is_reliable(i) {
                reliable = k;
            }
        } else {
            offer_nearest(i, start, step, reliable, clear, k - reliable, k - clear);
        }
    }
}

// Rows: +x, then −x. Invocation x: the row; y: the segment.
@compute @workgroup_size(SCAN_GROUP)
fn scan_rows(@builtin(global_invocation_id) id: vec3<u32>) {
    bind_all();
    if id.x < params.height {
        scan(0u, id.x, vec2<i32>(0, i32(id.x)), vec2<i32>(1, 0), i32(params.width), id.y);
    }
}

// Columns: +y, then −y.
@compute @workgroup_size(SCAN_GROUP)
fn scan_columns(@builtin(global_invocation_id) id: vec3<u32>) {
    bind_all();
    if id.x < params.width {
        scan(1u, id.x, vec2<i32>(i32(id.x), 0), vec2<i32>(0, 1), i32(params.height), id.y);
    }
}

// Diagonals x − y = id.x − (height − 1): (1, 1), then (−1, −1).
@compute @workgroup_size(SCAN_GROUP)
fn scan_diagonals(@builtin(global_invocation_id) id: vec3<u32>) {
    bind_all();
    let w = i32(params.width);
    let h = i32(params.height);
    let line = i32(id.x);
    if line < w + h - 1 {
        let start = vec2<i32>(max(0, line - (h - 1)), max(0, (h - 1) - line));
        scan(2u, id.x, start, vec2<i32>(1, 1), min(w - start.x, h - start.y), id.y);
    }
}

// Anti-diagonals x + y = id.x: (1, −1), then (−1, 1).
@compute @workgroup_size(SCAN_GROUP)
fn scan_antidiagonals(@builtin(global_invocation_id) id: vec3<u32>) {
    bind_all();
    let w = i32(params.width);
    let h = i32(params.height);
    let line = i32(id.x);
    if line < w + h - 1 {
        let start = vec2<i32>(max(0, line - (h - 1)), min(line, h - 1));
        scan(3u, id.x, start, vec2<i32>(1, -1), min(w - start.x, start.y + 1), id.y);
    }
}

// Parameters and helpers shared by the virtual-view passes (pulled in with `#import view_params`).
// Keep in sync with `ViewPassParams` in src/gpu_data.rs and with src/views/reference.rs.
struct ViewPassParams {
    width: u32,
    height: u32,
    // Whether image A / B takes part (its fusion weight is above zero).
    use_a: u32,
    use_b: u32,
    // A splats by scale_a * F_AB, B by scale_b * F_BA.
    scale_a: f32,
    scale_b: f32,
    weight_a: f32,
    weight_b: f32,
    tol_abs: f32,
    tol_rel: f32,
    depth_min_weight: f32,
    vis_abs: f32,
    vis_rel: f32,
    // Both images have alpha 1 everywhere: alpha is not accumulated (fusion writes 1).
    opaque: u32,
    // How much the flow's confidence scales an image's fusion weight (0: not at all; the
    // confidence accumulator is then skipped).
    fusion_confidence: f32,
    // 0: the accumulators sum colour (each image's colour is the splats' weighted mean); 1: they
    // sum where each target pixel maps back to in the source, and fusion samples the source
    // there with a bicubic kernel (shaders/fuse_views.wgsl).
    resample: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
    _pad3: u32,
}

// Fixed-point scale of the colour·weight accumulators: 2^14 leaves room for 2^18 full-weight
// splats of one image on one pixel before a u32 overflows.
const ACCUM_SCALE: f32 = 16384.0;
// Resample mode: displacements in 1/DISP_STEPS px, weighted by round(wt · DISP_WEIGHT_SCALE), so
// that a target pixel's sums fit u32 while its weight sum stays below displacement_overflow.
const DISP_STEPS: f32 = 32.0;
const DISP_WEIGHT_SCALE: f32 = 64.0;

// Largest displacement the resample accumulators hold: a splat on the canvas maps back within
// the image's larger side (and the footprint) of its target pixel; the margin covers a
// close-up's minified splats.
fn displacement_range(w: u32, h: u32) -> f32 {
    return f32(max(w, h)) + 16.0;
}

// Whether a target pixel's displacement sums may have wrapped: each tap adds at most
// s' · 2 · range · DISP_STEPS, so the sums are exact while Σ s' stays below this.
fn displacement_overflow(w: u32, h: u32) -> f32 {
    return 4294967295.0 / (2.0 * displacement_range(w, h) * DISP_STEPS + 1.0);
}
// Depth key: bit 31 = visible in the other image, bits 8..30 = parallax in 1/64 px,
// bits 0..7 = 1 + confidence * 254 (so a written key is never 0, the empty value).
const KEY_VISIBLE: u32 = 0x80000000u;
const PARALLAX_STEPS: f32 = 64.0;
const PARALLAX_MAX_Q: u32 = 0x7fffffu;

fn encode_key(visible: bool, parallax: f32, confidence: f32) -> u32 {
    let q = u32(min(round(max(parallax, 0.0) * PARALLAX_STEPS), f32(PARALLAX_MAX_Q)));
    let c = u32(round(clamp(confidence, 0.0, 1.0) * 254.0)) + 1u;
    return select(0u, KEY_VISIBLE, visible) | (q << 8u) | c;
}

fn key_parallax_q(key: u32) -> u32 {
    return (key >> 8u) & PARALLAX_MAX_Q;
}

fn key_confidence(key: u32) -> f32 {
    return f32((key & 255u) - 1u) / 254.0;
}

// Whether a splat with `key` belongs to the surface that won the pixel (`winner`): at least as
// visible, and no farther than the tolerance behind it. Splats in front of the winner (their
// weight was too small to enter the depth test) pass as well.
fn key_passes(key: u32, winner: u32, tol_abs: f32, tol_rel: f32) -> bool {
    if winner == 0u {
        return true;
    }
    let tier = key >> 31u;
    let wtier = winner >> 31u;
    if tier != wtier {
        return tier > wtier;
    }
    let wq = key_parallax_q(winner);
    let tol = max(tol_abs, tol_rel * f32(wq) / PARALLAX_STEPS) * PARALLAX_STEPS;
    return f32(key_parallax_q(key)) + tol >= f32(wq);
}

// The bilinear footprint of a splat whose centre lands at `pos` (pixel coordinates, centre of
// pixel (i, j) at (i + 0.5, j + 0.5)): top-left pixel and fractional offsets. A splat landing on
// a pixel centre has zero offsets and puts all its weight on that pixel.
struct Footprint {
    x0: i32,
    y0: i32,
    ax: f32,
    ay: f32,
}

fn footprint(pos: vec2<f32>) -> Footprint {
    let f = pos - vec2<f32>(0.5);
    let b = floor(f);
    return Footprint(i32(b.x), i32(b.y), f.x - b.x, f.y - b.y);
}

fn footprint_weight(fp: Footprint, k: u32) -> f32 {
    let wx = select(1.0 - fp.ax, fp.ax, (k & 1u) == 1u);
    let wy = select(1.0 - fp.ay, fp.ay, (k & 2u) == 2u);
    return wx * wy;
}

// Index of footprint pixel k (0..3), or -1 when it lies outside the target.
fn footprint_index(fp: Footprint, k: u32, w: u32, h: u32) -> i32 {
    let x = fp.x0 + i32(k & 1u);
    let y = fp.y0 + i32((k >> 1u) & 1u);
    if x < 0 || y < 0 || x >= i32(w) || y >= i32(h) {
        return -1;
    }
    return y * i32(w) + x;
}

// Splats far outside the frame are skipped before the float-to-int conversion can overflow.
fn on_canvas(pos: vec2<f32>, w: u32, h: u32) -> bool {
    return pos.x > -1.0 && pos.y > -1.0 && pos.x < f32(w) + 1.0 && pos.y < f32(h) + 1.0;
}

// Most sub-samples per side of one source pixel in target mode: a pixel magnified by m covers
// m × m target pixels, and sub-samples further apart than one target pixel would leave cracks.
const MAX_SUB: u32 = 4u;

// Sub-samples per side for a pixel magnified by `m` (1 when it is not magnified, so an
// unmagnified target splats exactly like a view).
fn sub_samples(m: f32) -> u32 {
    return clamp(u32(ceil(m - 1.0e-4)), 1u, MAX_SUB);
}

// Offset (source pixels) of sub-sample (u, v) of `sub` × `sub` from the pixel centre.
fn sub_offset(u: u32, v: u32, sub: u32) -> vec2<f32> {
    let k = f32(sub);
    return (vec2<f32>(f32(u), f32(v)) + vec2<f32>(0.5)) / k - vec2<f32>(0.5);
}

// Fusion of the two splatted images at one target pixel: each image's normalised colour (or,
// resampling, the image sampled where its splats map the pixel back to) weighted by its fusion
// weight ((1 − t) for A, t for B) × coverage² (× confidence as far as
// fusion_confidence asks). Squared, the coverage trusts a surface's fringe, where the footprints
// of its last pixels only graze a target pixel, less against an image that covers the pixel
// fully (measured in the README's Scores). Writes the colour and, for the hole filling,
// (coverage, parallax of the winning surface); coverage 0 marks a hole.
// Also writes, for the colour transfer, B − A where both images cover the pixel (weight = the
// smaller coverage) and how far the fused colour's share of B is from t: where only one image
// sees a surface (an occlusion strip), or confidence favours one image, the colour carries too
// much of that image's exposure.
#import common
#import view_params
#import hole_params

@group(0) @binding(0) var<uniform> params: ViewPassParams;
@group(0) @binding(1) var<storage, read> depth: array<u32>;
// The accumulators of shaders/splat_accumulate.wgsl, per pixel: A's colour sums (r, g, b, a;
// resampling: displacement x, y and their weight), B's, and (A's confidence, A's weight, B's
// confidence, B's weight).
@group(0) @binding(2) var<storage, read> accum_colour_a: array<vec4<u32>>;
@group(0) @binding(3) var<storage, read> accum_colour_b: array<vec4<u32>>;
@group(0) @binding(4) var<storage, read> accum_weights: array<vec4<u32>>;
@group(0) @binding(5) var<storage, read_write> colour_out: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> aux_out: array<vec2<f32>>;
@group(0) @binding(7) var<storage, read_write> diff_out: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> diff_aux_out: array<vec2<f32>>;
@group(0) @binding(9) var<storage, read_write> transfer_out: array<f32>;
// Resample mode: the source images (A's pixels, then B's, as 16-bit RGBA from
// shaders/views_pack_images.wgsl), sampled where the accumulated displacements point; the
// source pixels' depth keys (shaders/splat_keys.wgsl) and the range of their parallax over each
// pixel's 4 × 4 block (shaders/splat_key_range.wgsl), both A's then B's.
@group(0) @binding(10) var<storage, read> images: array<vec2<u32>>;
@group(0) @binding(11) var<storage, read> keys: array<u32>;
@group(0) @binding(12) var<storage, read> key_ranges: array<u32>;

// Keeps zero-confidence splats usable where they are all there is.
const CONF_FLOOR: f32 = 0.001;

fn texel_at(image: u32, j: u32) -> vec4<f32> {
    let p = images[image * params.width * params.height + j];
    return vec4<f32>(unpack2x16unorm(p.x), unpack2x16unorm(p.y));
}

fn texel(image: u32, x: i32, y: i32) -> vec4<f32> {
    return texel_at(image, clamp_xy(x, y, params.width, params.height));
}

// Catmull-Rom weights of the four taps around a fractional offset a in [0, 1).
fn cubic_weights(a: f32) -> vec4<f32> {
    let a2 = a * a;
    let a3 = a2 * a;
    return 0.5 * vec4<f32>(
        -a3 + 2.0 * a2 - a,
        3.0 * a3 - 5.0 * a2 + 2.0,
        -3.0 * a3 + 4.0 * a2 + a,
        a3 - a2,
    );
}

// Whether source pixel (x, y) of `image` lies on the surface whose key is `winner`: its parallax
// within the depth test's tolerance of the winner's, either way.
fn on_surface(image: u32, x: i32, y: i32, winner_q: f32, tol: f32) -> bool {
    let n = params.width * params.height;
    let key = keys[image * n + clamp_xy(x, y, params.width, params.height)];
    return abs(f32(key_parallax_q(key)) - winner_q) <= tol;
}

// Image `image` at continuous position `pos` (pixel centres at i + 0.5). Bicubic (Catmull-Rom)
// where the 4 × 4 texels all lie on the winning surface: it keeps the detail that a bilinear
// sample, or the splats' tent average, blurs at half-pixel offsets. Near a depth edge the
// kernel would reach across it into another surface, so there the sample is bilinear over the
// texels of the winning surface only (as the splat takes only its splats), or plain bilinear
// where none of them is. Clamped to [0, 1] against the cubic kernel's overshoot.
fn sample_source(image: u32, pos: vec2<f32>, winner: u32) -> vec4<f32> {
    let f = pos - vec2<f32>(0.5);
    let b = floor(f);
    let a = f - b;
    let x = i32(b.x);
    let y = i32(b.y);
    let wq = f32(key_parallax_q(winner));
    let tol = max(params.tol_abs, params.tol_rel * wq / PARALLAX_STEPS) * PARALLAX_STEPS;
    var uniform_block = true;
    if winner != 0u {
        // The block of the clamped base texel holds every texel the sample reads (clamped the
        // same way), so the test is conservative at the border.
        let n = params.width * params.height;
        let range = key_ranges[image * n + clamp_xy(x, y, params.width, params.height)];
        let lo = f32(range >> 16u) * 4.0;
        let hi_q = range & 0xffffu;
        let hi = f32(hi_q) * 4.0;
        uniform_block = hi_q < 0xffffu && hi - wq <= tol && wq - lo <= tol;
    }
    if uniform_block {
        let wx = cubic_weights(a.x);
        let wy = cubic_weights(a.y);
        let last = vec2<i32>(i32(params.width) - 1, i32(params.height) - 1);
        let cols = vec4<u32>(clamp(vec4<i32>(x - 1, x, x + 1, x + 2), vec4<i32>(0), vec4<i32>(last.x)));
        let rows = vec4<u32>(clamp(vec4<i32>(y - 1, y, y + 1, y + 2), vec4<i32>(0), vec4<i32>(last.y)))
            * params.width;
        var sum = vec4<f32>(0.0);
        for (var r = 0u; r < 4u; r++) {
            let o = rows[r];
            let row = wx.x * texel_at(image, o + cols.x) + wx.y * texel_at(image, o + cols.y)
                + wx.z * texel_at(image, o + cols.z) + wx.w * texel_at(image, o + cols.w);
            sum += wy[r] * row;
        }
        return clamp(sum, vec4<f32>(0.0), vec4<f32>(1.0));
    }
    var sum = vec4<f32>(0.0);
    var total = 0.0;
    var plain = vec4<f32>(0.0);
    for (var k = 0; k < 4; k++) {
        let tx = x + (k & 1);
        let ty = y + (k >> 1u);
        let wt = select(1.0 - a.x, a.x, (k & 1) == 1) * select(1.0 - a.y, a.y, (k >> 1u) == 1);
        let c = texel(image, tx, ty);
        plain += wt * c;
        if on_surface(image, tx, ty, wq, tol) {
            sum += wt * c;
            total += wt;
        }
    }
    if total > 0.0 {
        return sum / total;
    }
    return plain;
}

// One image's share of a target pixel: its colour, coverage and fusion weight (0 where it
// has no splat here).
struct Term {
    colour: vec4<f32>,
    cov: f32,
    fw: f32,
}

// Called with a constant `k` for each image, so that each call reads its own buffers.
fn image_term(k: u32, id: vec3<u32>, i: u32) -> Term {
    let weights = accum_weights[i];
    let wsum = select(weights.w, weights.y, k == 0u);
    if wsum == 0u {
        return Term(vec4<f32>(0.0), 0.0, 0.0);
    }
    let inv = 1.0 / f32(wsum);
    var sums: vec4<u32>;
    if k == 0u {
        sums = accum_colour_a[i];
    } else {
        sums = accum_colour_b[i];
    }
    var c: vec4<f32>;
    if params.resample != 0u {
        let count = f32(sums.z);
        if count >= displacement_overflow(params.width, params.height) {
            // More splats piled onto this pixel than the sums can hold (far beyond any real
            // flow's compression): the image is left out here.
            return Term(vec4<f32>(0.0), 0.0, 0.0);
        }
        let range = displacement_range(params.width, params.height);
        let d = vec2<f32>(f32(sums.x), f32(sums.y)) / (count * DISP_STEPS) - vec2<f32>(range);
        let centre = vec2<f32>(f32(id.x) + 0.5, f32(id.y) + 0.5);
        c = sample_source(k, centre + d, depth[i]);
        if params.opaque != 0u {
            c.w = 1.0;
        }
    } else {
        c = vec4<f32>(
            f32(sums.x),
            f32(sums.y),
            f32(sums.z),
            select(f32(sums.w), f32(wsum), params.opaque != 0u)
        ) * inv;
    }
    let conf = f32(select(weights.z, weights.x, k == 0u)) * inv;
    let cov = min(f32(wsum) / ACCUM_SCALE, 1.0);
    let conf_factor = (1.0 - params.fusion_confidence)
        + params.fusion_confidence * max(conf, CONF_FLOOR);
    let fw = select(params.weight_b, params.weight_a, k == 0u) * cov * cov * conf_factor;
    return Term(c, cov, fw);
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h {
        return;
    }
    let i = id.y * w + id.x;
    let ta = image_term(0u, id, i);
    let tb = image_term(1u, id, i);
    let sum = ta.fw * ta.colour + tb.fw * tb.colour;
    let total = ta.fw + tb.fw;
    let coverage = max(ta.cov, tb.cov);
    let winner = depth[i];
    var parallax = UNKNOWN_PARALLAX;
    if winner != 0u {
        parallax = f32(key_parallax_q(winner)) / PARALLAX_STEPS;
    }
    let both = min(ta.cov, tb.cov);
    if both > 0.0 {
        diff_out[i] = tb.colour - ta.colour;
        diff_aux_out[i] = vec2<f32>(both, parallax);
    } else {
        diff_out[i] = vec4<f32>(0.0);
        diff_aux_out[i] = vec2<f32>(0.0, 0.0);
    }
    if total > 0.0 {
        colour_out[i] = sum / total;
        aux_out[i] = vec2<f32>(coverage, parallax);
        // How far the fused colour's share of B is from t, wherever it is: one-sided pixels
        // carry one image's exposure alone, and where confidence tilts the blend of both the
        // mix of exposures tilts with it; the smoothed B − A difference moves either back.
        transfer_out[i] = params.weight_b - tb.fw / total;
    } else {
        colour_out[i] = vec4<f32>(0.0);
        aux_out[i] = vec2<f32>(0.0, 0.0);
        transfer_out[i] = 0.0;
    }
}

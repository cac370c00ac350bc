// Fusion of the two splatted images at one target pixel: each image's normalised colour weighted
// by its fusion weight ((1 − t) for A, t for B) × coverage² (× confidence as far as
// fusion_confidence asks). Squared, the coverage trusts a surface's fringe, where the footprints
// of its last pixels only graze a target pixel, less against an image that covers the pixel
// fully (measured in the README's Scores). Writes the colour and, for the hole filling,
// (coverage, parallax of the winning surface); coverage 0 marks a hole.
// Also writes, for the colour transfer, B − A where both images cover the pixel (weight = the
// smaller coverage) and how far the fused colour's share of B is from t: where only one image
// sees a surface (an occlusion strip), or confidence favours one image, the colour carries too
// much of that image's exposure.
#import view_params

@group(0) @binding(0) var<uniform> params: ViewPassParams;
@group(0) @binding(1) var<storage, read> depth: array<u32>;
// The accumulators of shaders/splat_accumulate.wgsl, per pixel: A's colour sums (r, g, b, a),
// B's, and (A's confidence, A's weight, B's confidence, B's weight).
@group(0) @binding(2) var<storage, read> accum_colour_a: array<vec4<u32>>;
@group(0) @binding(3) var<storage, read> accum_colour_b: array<vec4<u32>>;
@group(0) @binding(4) var<storage, read> accum_weights: array<vec4<u32>>;
@group(0) @binding(5) var<storage, read_write> colour_out: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> aux_out: array<vec2<f32>>;
@group(0) @binding(7) var<storage, read_write> diff_out: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> diff_aux_out: array<vec2<f32>>;
@group(0) @binding(9) var<storage, read_write> transfer_out: array<f32>;

// Keeps zero-confidence splats usable where they are all there is.
const CONF_FLOOR: f32 = 0.001;
// Parallax given to pixels reached only by footprint tails (no depth winner): treated as near,
// so the hole filling does not spread them.
const UNKNOWN_PARALLAX: f32 = 1.0e6;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h {
        return;
    }
    let i = id.y * w + id.x;
    var sum = vec4<f32>(0.0);
    var total = 0.0;
    var coverage = 0.0;
    var colours: array<vec4<f32>, 2>;
    var covs = array<f32, 2>(0.0, 0.0);
    var fws = array<f32, 2>(0.0, 0.0);
    let weights = accum_weights[i];
    for (var k = 0u; k < 2u; k++) {
        let wsum = select(weights.w, weights.y, k == 0u);
        if wsum == 0u {
            continue;
        }
        let inv = 1.0 / f32(wsum);
        let sums = select(accum_colour_b[i], accum_colour_a[i], k == 0u);
        let c = vec4<f32>(
            f32(sums.x),
            f32(sums.y),
            f32(sums.z),
            select(f32(sums.w), f32(wsum), params.opaque != 0u)
        ) * inv;
        let conf = f32(select(weights.z, weights.x, k == 0u)) * inv;
        let cov = min(f32(wsum) / ACCUM_SCALE, 1.0);
        let conf_factor = (1.0 - params.fusion_confidence)
            + params.fusion_confidence * max(conf, CONF_FLOOR);
        let fw = select(params.weight_b, params.weight_a, k == 0u) * cov * cov * conf_factor;
        sum += fw * c;
        total += fw;
        coverage = max(coverage, cov);
        colours[k] = c;
        covs[k] = cov;
        fws[k] = fw;
    }
    let winner = depth[i];
    var parallax = UNKNOWN_PARALLAX;
    if winner != 0u {
        parallax = f32(key_parallax_q(winner)) / PARALLAX_STEPS;
    }
    let both = min(covs[0], covs[1]);
    if both > 0.0 {
        diff_out[i] = colours[1] - colours[0];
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
        transfer_out[i] = params.weight_b - fws[1] / total;
    } else {
        colour_out[i] = vec4<f32>(0.0);
        aux_out[i] = vec2<f32>(0.0, 0.0);
        transfer_out[i] = 0.0;
    }
}

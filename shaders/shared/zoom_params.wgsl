// Parameters shared by the close-up passes (pulled in with `#import zoom_params`).
// Keep in sync with `ZoomPassParams` in src/gpu_data.rs.
struct ZoomPassParams {
    width: u32,
    height: u32,
    // Bins of the parallax histograms.
    bins: u32,
    // Closing step: 0 dilate along x, 1 dilate along y, 2 erode along x, 3 erode along y.
    op: u32,
    // Half-width of the closing or smoothing window (px).
    radius: u32,
    thresholds_len: u32,
    // The smoothing's plane: 0 A's pixels, 1 B's.
    plane: u32,
    _pad1: u32,
    // A's pixels sit at p + scale_a·F_AB(p) in the view at t, B's at p + scale_b·F_BA(p).
    scale_a: f32,
    scale_b: f32,
    // Unit baseline direction: the dominant direction of F_AB (and of −F_BA).
    dir_x: f32,
    dir_y: f32,
    // Range of the parallax histograms.
    hist_lo: f32,
    hist_hi: f32,
    // Zoom centre c in the view at t.
    cx: f32,
    cy: f32,
    centre_radius: f32,
    zoom: f32,
    // Parallax of the surface under c (nearness 1).
    parallax_c: f32,
    m_max: f32,
    m_min: f32,
    // The within-layer smoothing averages only parallax within max(agree_abs, agree_rel·|p|) of
    // the pixel's own p (`ZoomParams::agree_px` and `agree_rel`): tighter than the views' depth
    // test, which blends the splats of one surface, since the smoothing keeps surfaces apart.
    agree_abs: f32,
    agree_rel: f32,
    // Ridge on the slopes of the within-layer plane fit; negative: the members' mean instead.
    fit_ridge: f32,
    // Ascending parallax thresholds between layers; label = how many lie below the parallax.
    thresholds: array<vec4<f32>, 2>,
}

// Angle bins of the flow-direction histogram; the last entry holds the largest |F| (f32 bits).
const DIR_BINS: u32 = 256u;
// Flow shorter than this (px) has no reliable direction and does not vote.
const DIR_MIN_FLOW: f32 = 0.5;

fn parallax_bin(v: f32, lo: f32, hi: f32, bins: u32) -> u32 {
    let f = (v - lo) / max(hi - lo, 1.0e-6) * f32(bins);
    return u32(clamp(f, 0.0, f32(bins) - 1.0));
}

fn threshold(k: u32, p: ZoomPassParams) -> f32 {
    return p.thresholds[k / 4u][k % 4u];
}

// A pixel whose parallax agrees with less than this share of its layer's weight around it is an
// outlier of the layer and takes the layer's mean instead (keep in sync with `AGREE_SHARE` in
// src/zoom/mod.rs).
const AGREE_SHARE: f32 = 0.25;

fn agree_tolerance(p: f32, params: ZoomPassParams) -> f32 {
    return max(params.agree_abs, params.agree_rel * abs(p));
}

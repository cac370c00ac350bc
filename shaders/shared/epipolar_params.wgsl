// Parameters of the epipolar aperture correction (pulled in with `#import epipolar_params`):
// shaders/flow_epipole.wgsl estimates where the flow field's lines meet, and
// shaders/flow_epipolar_project.wgsl moves aperture-limited vectors onto their epipolar line,
// shaders/flow_epipolar_search.wgsl searches thin structures' motion along it.
// Keep in sync with `EpipolarParams` in src/gpu_data.rs and with flow::reference::cpu_epipolar.
struct EpipolarParams {
    width: u32,
    height: u32,
    // Partial sums: one per EPI_SEGMENT consecutive samples of a row of samples (every
    // EPI_STRIDE-th pixel along both axes), `segments_x` per row, `segments` in all.
    segments_x: u32,
    segments: u32,
    // Vectors shorter than this (px) take no part in the estimate: their direction is too
    // uncertain to test against the epipolar lines.
    min_flow: f32,
    // Cauchy scale (px) of the reweighting: a vector this far off its epipolar line counts half.
    scale_px: f32,
    // A vector within this (px) of its epipolar line counts as consistent with the geometry,
    consistent_px: f32,
    // and the correction runs only where at least this share of the vectors is.
    min_consistent: f32,
    // Per pixel: only vectors at least this far (px) off their epipolar line are moved,
    min_perp: f32,
    // where the luma's structure tensor is this coherent ((λ1 − λ2)/(λ1 + λ2))²,
    min_coherence: f32,
    // its larger eigenvalue at least this,
    min_tensor: f32,
    // dᵀ T d at least this share of tr T (d the epipolar direction: the structure is not
    // parallel to the epipolar line, which would make the move arbitrary),
    min_alignment: f32,
    // and the move at most this long (px).
    max_move: f32,
    // The estimate needs at least this share of the samples to move by `min_flow` or more: a
    // pair with little motion has little to correct and too few directions to test rigidity.
    min_moving_share: f32,
    // The search of shaders/flow_epipolar_search.wgsl: luma sigma of its patch weights,
    search_sigma: f32,
    // the patch's largest mean weight at which a pixel counts as a thin structure,
    search_support: f32,
    // and its range along the epipolar line: this share of the vector's length, at most
    // `search_range_max` px.
    search_range: f32,
    search_range_max: f32,
    // A candidate replaces the vector only where it costs less than this share of its cost.
    search_gain: f32,
    _pad0: u32,
}

const EPI_SEGMENT: u32 = 64u;
const EPI_STRIDE: u32 = 4u;

// Whether the estimate's state (shaders/flow_epipole.wgsl: [3] > 0 once solved, [4] the share
// of consistent samples) says the pair is rigid, so that the correction runs.
fn epi_rigid(solved: f32, consistent: f32) -> bool {
    return solved > 0.0 && consistent >= params.min_consistent;
}

// Position of pixel centre (x + 0.5, y + 0.5) in the normalised frame of the estimate: origin at
// the image centre, the longer side spanning 1, so that the epipole's homogeneous vector is
// well conditioned whether it lies in the image or at infinity.
fn epi_normalised(x: f32, y: f32) -> vec2<f32> {
    let s = 1.0 / f32(max(params.width, params.height));
    return vec2<f32>((x - 0.5 * f32(params.width)) * s, (y - 0.5 * f32(params.height)) * s);
}

// Unit direction of the epipolar line through normalised position `p` for the epipole `e`
// (homogeneous; sign arbitrary), or zero at the epipole itself.
fn epi_direction(p: vec2<f32>, e: vec3<f32>) -> vec2<f32> {
    let d = p * e.z - e.xy;
    let n = length(d);
    if n <= 1.0e-20 {
        return vec2<f32>(0.0);
    }
    return d / n;
}

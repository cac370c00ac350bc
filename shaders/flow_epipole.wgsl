// Where the lines of a rigid scene's flow meet: the epipole of the pair. Between two views of a
// still scene (after the registration has removed the rotation: a translation), every pixel
// moves along the line through it and the epipole (at infinity for a sideways step, where all
// the lines are parallel). Each vector of at least `min_flow` px gives the line through its
// pixel along itself; the epipole is the homogeneous point closest to all of them: the smallest
// eigenvector of Σ w l lᵀ, weights |F|² (so that residuals are in pixels) and, from the second
// round on, a Cauchy factor of the distance to the previous estimate's line (iteratively
// reweighted least squares, a fixed number of rounds). Partial sums per row segment and one
// invocation summing them, each in a fixed order: the same inputs give the same bits.
// Each round also counts the samples (of any length) within `consistent_px` of the previous
// estimate's lines: the share that decides whether the scene is rigid enough to correct
// (independent motion leaves it well below).
#import epipolar_params

// Bindings ordered so that each entry point uses a prefix of them (reset: the state; solve:
// and the parameters and partial sums; accumulate: and the flow).
// ex, ey, ez (the epipole, homogeneous, unit length), valid (1 once estimated), consistent
// share (against the estimate before the last), then unused.
@group(0) @binding(0) var<storage, read_write> state: array<f32, 8>;
@group(0) @binding(1) var<uniform> params: EpipolarParams;
// Per row segment: Σ w l lᵀ (xx, xy, xz, yy, yz, zz), vectors in the estimate, consistent
// samples.
@group(0) @binding(2) var<storage, read_write> partials: array<array<f32, 8>>;
@group(0) @binding(3) var<storage, read> flow: array<vec2<f32>>;

fn clear_state() {
    for (var k = 0u; k < 8u; k++) {
        state[k] = 0.0;
    }
}

@compute @workgroup_size(1)
fn reset() {
    clear_state();
}

// One invocation sums one segment of EPI_SEGMENT samples along a row of samples, in order: no
// workgroup barriers (on lavapipe a shared-memory tree reduction of 16 × 16 samples cost about
// 85 ms a round at 1280×720, this about 4) and a fixed order of summation.
@compute @workgroup_size(64)
fn accumulate(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.segments {
        return;
    }
    let row = id.x / params.segments_x;
    let y = row * EPI_STRIDE;
    let first = (id.x % params.segments_x) * EPI_SEGMENT;
    var v = array<f32, 8>(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let has_estimate = state[3] > 0.0;
    let e = vec3<f32>(state[0], state[1], state[2]);
    for (var k = 0u; k < EPI_SEGMENT; k++) {
        let x = (first + k) * EPI_STRIDE;
        if x >= params.width || y >= params.height {
            break;
        }
        let f = flow[y * params.width + x];
        let len = length(f);
        let p = epi_normalised(f32(x) + 0.5, f32(y) + 0.5);
        // Every sample counts towards the consistent share (a still background is consistent
        // with any epipole, one moving another way is not); only long vectors, whose
        // direction is well measured, towards the estimate.
        var w = len * len;
        if has_estimate {
            let d = epi_direction(p, e);
            let perp = abs(f.x * d.y - f.y * d.x);
            v[7] += select(0.0, 1.0, perp <= params.consistent_px);
            let r = perp / params.scale_px;
            w = w / (1.0 + r * r);
        }
        if len > params.min_flow {
            let n = vec2<f32>(-f.y, f.x) / len;
            let l = vec3<f32>(n, -dot(n, p));
            v[0] += w * l.x * l.x;
            v[1] += w * l.x * l.y;
            v[2] += w * l.x * l.z;
            v[3] += w * l.y * l.y;
            v[4] += w * l.y * l.z;
            v[5] += w * l.z * l.z;
            v[6] += 1.0;
        }
    }
    partials[id.x] = v;
}

// One Jacobi rotation of the symmetric `a` in the (p, q) plane (Numerical Recipes' form),
// accumulated into the eigenvector columns `v`.
fn rotate(a: ptr<function, mat3x3<f32>>, v: ptr<function, mat3x3<f32>>, p: u32, q: u32) {
    let apq = (*a)[q][p];
    if abs(apq) <= 1.0e-30 {
        return;
    }
    let theta = ((*a)[q][q] - (*a)[p][p]) / (2.0 * apq);
    let t = sign(theta) / (abs(theta) + sqrt(theta * theta + 1.0));
    let tt = select(t, 1.0, theta == 0.0);
    let c = 1.0 / sqrt(tt * tt + 1.0);
    let s = tt * c;
    var j = mat3x3<f32>(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0, 0.0, 1.0));
    // Column-major: j[col][row]. Row p, column q holds s; row q, column p holds −s.
    j[p][p] = c;
    j[q][q] = c;
    j[q][p] = s;
    j[p][q] = -s;
    *a = transpose(j) * (*a) * j;
    *v = (*v) * j;
}

@compute @workgroup_size(1)
fn solve() {
    var s = array<f32, 8>(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for (var g = 0u; g < params.segments; g++) {
        let pg = partials[g];
        for (var k = 0u; k < 8u; k++) {
            s[k] += pg[k];
        }
    }
    let had_estimate = state[3] > 0.0;
    // Too few moving pixels to say anything (a still pair, small motion): no estimate, no
    // correction.
    let samples = f32(((params.width + EPI_STRIDE - 1u) / EPI_STRIDE) * ((params.height + EPI_STRIDE - 1u) / EPI_STRIDE));
    if s[6] < max(64.0, params.min_moving_share * samples) {
        clear_state();
        return;
    }
    var a = mat3x3<f32>(
        vec3<f32>(s[0], s[1], s[2]),
        vec3<f32>(s[1], s[3], s[4]),
        vec3<f32>(s[2], s[4], s[5]),
    );
    var v = mat3x3<f32>(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0, 0.0, 1.0));
    for (var sweep = 0u; sweep < 8u; sweep++) {
        rotate(&a, &v, 0u, 1u);
        rotate(&a, &v, 0u, 2u);
        rotate(&a, &v, 1u, 2u);
    }
    var k_min = 0u;
    if a[1][1] < a[k_min][k_min] {
        k_min = 1u;
    }
    if a[2][2] < a[k_min][k_min] {
        k_min = 2u;
    }
    let e = normalize(v[k_min]);
    state[0] = e.x;
    state[1] = e.y;
    state[2] = e.z;
    state[3] = 1.0;
    state[4] = select(0.0, s[7] / samples, had_estimate);
}

// The aperture correction of a rigid pair's flow: along an edge or a thin line, LK, the
// selection and the smoothing measure only the motion across the structure and fill in the
// motion along it from the surroundings (a wire nearly parallel to the baseline takes the
// background's motion: on `thin` 5 px off its own). Where the pair is rigid
// (shaders/flow_epipole.wgsl found the epipole and most vectors on their epipolar lines), the
// vector must lie on the line through the pixel and the epipole: each vector at least
// `min_perp` px off it, on a coherent structure that crosses it, moves to the point of the line
// that keeps what the image measured. With T the luma's structure tensor (σ 1 px) and d the
// line's direction, that is F' = d · (dᵀ T F) / (dᵀ T d): the motion across the structure
// stays, the motion along it follows the line (on an isotropic texture, the same formula
// projects orthogonally). Vectors of consistent surfaces are left as they are, since they are
// already within `min_perp` of their line.
#import common
#import epipolar_params

@group(0) @binding(0) var<uniform> params: EpipolarParams;
// The flow's source luma (as the flow saw it).
@group(0) @binding(1) var<storage, read> luma: array<f32>;
@group(0) @binding(2) var<storage, read_write> state: array<f32, 8>;
@group(0) @binding(3) var<storage, read_write> flow: array<vec2<f32>>;

// The luma's structure tensor at (x, y): Sobel gradients (their smoothing across the
// derivative keeps a 2–3 px wire's orientation where central differences see its two flanks
// apart: on `thin` wire AEPE after the correction 2.6 px against 3.4), products summed over a
// 5 × 5 Gaussian of σ 1 px, positions clamped to the image. Computed here, for the few pixels
// that get this far, rather than as full-image passes (about 200 ms a frame at 1280×720 on
// lavapipe for the two directions).
fn structure_tensor(x: i32, y: i32) -> vec3<f32> {
    let g1 = exp(-0.5);
    let g2 = exp(-2.0);
    let total = 1.0 + 2.0 * (g1 + g2);
    let window = vec4<f32>(1.0, g1, g2, 0.0) / total;
    let last = vec2<i32>(i32(params.width) - 1, i32(params.height) - 1);
    var t = vec3<f32>(0.0);
    for (var dy = -2; dy <= 2; dy++) {
        let py = clamp(y + dy, 0, last.y);
        for (var dx = -2; dx <= 2; dx++) {
            let px = clamp(x + dx, 0, last.x);
            let tl = lum(px - 1, py - 1);
            let tc = lum(px, py - 1);
            let tr = lum(px + 1, py - 1);
            let ml = lum(px - 1, py);
            let mr = lum(px + 1, py);
            let bl = lum(px - 1, py + 1);
            let bc = lum(px, py + 1);
            let br = lum(px + 1, py + 1);
            let gx = 0.125 * ((tr + 2.0 * mr + br) - (tl + 2.0 * ml + bl));
            let gy = 0.125 * ((bl + 2.0 * bc + br) - (tl + 2.0 * tc + tr));
            let wt = window[abs(dx)] * window[abs(dy)];
            t += wt * vec3<f32>(gx * gx, gx * gy, gy * gy);
        }
    }
    return t;
}

fn lum(x: i32, y: i32) -> f32 {
    return luma[clamp_xy(x, y, params.width, params.height)];
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    if !epi_rigid(state[3], state[4]) {
        return;
    }
    let i = id.y * params.width + id.x;
    let e = vec3<f32>(state[0], state[1], state[2]);
    let d = epi_direction(epi_normalised(f32(id.x) + 0.5, f32(id.y) + 0.5), e);
    let f = flow[i];
    if abs(f.x * d.y - f.y * d.x) < params.min_perp {
        return;
    }
    // A vector whose match leaves the image measured nothing there to keep.
    let q = vec2<f32>(f32(id.x) + 0.5, f32(id.y) + 0.5) + f;
    if !inside_image(q, params.width, params.height) {
        return;
    }
    let t = structure_tensor(i32(id.x), i32(id.y));
    let tr = t.x + t.z;
    let root = sqrt(max(0.25 * (t.x - t.z) * (t.x - t.z) + t.y * t.y, 0.0));
    let l1 = 0.5 * tr + root;
    let l2 = 0.5 * tr - root;
    if l1 < params.min_tensor {
        return;
    }
    let coherence = (l1 - l2) / (l1 + l2);
    if coherence * coherence < params.min_coherence {
        return;
    }
    let td = vec2<f32>(t.x * d.x + t.y * d.y, t.y * d.x + t.z * d.y);
    let den = dot(td, d);
    if den < params.min_alignment * tr || den <= 0.0 {
        return;
    }
    let moved = d * (dot(td, f) / den);
    if length(moved - f) > params.max_move {
        return;
    }
    flow[i] = moved;
}

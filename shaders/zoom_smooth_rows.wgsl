// First (horizontal) half of the region-guided smoothing of the parallax: per pixel, the sum and
// count of parallax over the row window, taken only from pixels of the same closed layer whose
// own flow agrees with that layer (raw label = closed label). Nothing is averaged across a layer
// edge, and the pixels the closing added take their layer's parallax, not their own. Members
// count by their flow's forward–backward confidence, so a layer's value comes from where its
// flow was found consistently (edges, texture) rather than from where it was guessed.
// Two sums: over the members whose parallax lies within the agreement tolerance of the
// pixel's own (`agree_tolerance`), and over all members. A layer can hold several surfaces (a
// pole and the wire crossing it, whose parallax the thresholds did not split): the first keeps
// them apart, the second is the layer's mean for a pixel that agrees with too few of them.
#import zoom_params

@group(0) @binding(0) var<uniform> params: ZoomPassParams;
@group(0) @binding(1) var<storage, read> parallax: array<f32>;
@group(0) @binding(2) var<storage, read> labels_raw: array<u32>;
@group(0) @binding(3) var<storage, read> labels_closed: array<u32>;
@group(0) @binding(4) var<storage, read> conf_ab: array<f32>;
@group(0) @binding(5) var<storage, read> conf_ba: array<f32>;
// Per pixel, over the members whose parallax agrees with the pixel's own (none for a pixel the
// closing added: it has no parallax of its layer), with u = dx / radius their offset along the
// row and q = p − the pixel's own parallax (moments about it keep f32 from cancelling):
// (Σ w, Σ w·u, Σ w·u², Σ w·q) here and (Σ w·q·u, Σ w·q²) in `partial_fit.xw`; then over all
// members, (Σ w·p, Σ w) in `partial_fit.yz`.
// One plane (A's or B's pixels, `params.plane`) per dispatch, so that neither buffer holds more
// than 16 bytes a pixel.
@group(0) @binding(6) var<storage, read_write> partial_near: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> partial_fit: array<vec4<f32>>;

// Keeps a layer whose flow is all low-confidence usable (keep in sync with
// `zoom::cpu_smoothed_parallax`).
const CONF_FLOOR: f32 = 0.01;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h || id.z > 0u {
        return;
    }
    let z = params.plane;
    let base = z * w * h + id.y * w;
    let own = labels_closed[base + id.x];
    let has_ref = labels_raw[base + id.x] == own;
    let ref_p = parallax[base + id.x];
    let tol = agree_tolerance(ref_p, params);
    let r = i32(params.radius);
    let inv_r = 1.0 / f32(max(params.radius, 1u));
    var near = vec4<f32>(0.0);
    var near_q = vec2<f32>(0.0);
    var all = vec2<f32>(0.0);
    for (var d = -r; d <= r; d++) {
        let x = i32(id.x) + d;
        if x < 0 || x >= i32(w) {
            continue;
        }
        let j = base + u32(x);
        if labels_closed[j] == own && labels_raw[j] == own {
            let i = id.y * w + u32(x);
            let c = select(conf_ba[i], conf_ab[i], z == 0u);
            let wt = max(c, CONF_FLOOR);
            let p = parallax[j];
            all += vec2<f32>(wt * p, wt);
            if has_ref && abs(p - ref_p) <= tol {
                let u = f32(d) * inv_r;
                let q = p - ref_p;
                near += vec4<f32>(wt, wt * u, wt * u * u, wt * q);
                near_q += vec2<f32>(wt * q * u, wt * q * q);
            }
        }
    }
    partial_near[id.y * w + id.x] = near;
    partial_fit[id.y * w + id.x] = vec4<f32>(near_q.x, all, near_q.y);
}

// Second (vertical) half of the region-guided smoothing: sums the row results over the column
// window within the same closed layer, giving the smoothed parallax: the plane fit (or, for a
// negative `fit_ridge`, the mean) of the members that agree with the pixel's own parallax (the
// rows' agreeing sums of the members whose own parallax agrees with it), kept within the
// agreement tolerance of their mean, unless they hold less than AGREE_SHARE of its layer's
// weight there (an outlier of its layer, or a pixel the closing added), then the mean of all
// members; the pixel's own where its window holds no member of its layer. Then every source pixel that lands
// within `centre_radius` of the zoom centre in the view at t votes its smoothed parallax into
// the centre histogram, whose median is the parallax of nearness 1.
#import zoom_params

@group(0) @binding(0) var<uniform> params: ZoomPassParams;
@group(0) @binding(1) var<storage, read> parallax: array<f32>;
@group(0) @binding(2) var<storage, read> labels_closed: array<u32>;
@group(0) @binding(3) var<storage, read> partial_near: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> flow_ab: array<vec2<f32>>;
@group(0) @binding(5) var<storage, read> flow_ba: array<vec2<f32>>;
@group(0) @binding(6) var<storage, read_write> smoothed: array<f32>;
@group(0) @binding(7) var<storage, read_write> centre_hist: array<atomic<u32>>;
// Last, so that the earlier bindings keep their places.
@group(0) @binding(8) var<storage, read> labels_raw: array<u32>;
@group(0) @binding(9) var<storage, read> partial_fit: array<vec4<f32>>;

// The agreeing members' weighted least-squares plane q ≈ a + b·u + c·v (u, v: offsets over the
// radius; q: parallax about the pixel's own) from their moments over Σ w: `m` the means of u, v
// and q, `second` those of u², v² and u·v, `cross` those of q·u, q·v and q². `ridge` pulls the
// slopes towards 0, so that members along a line (a wire) or in one row still give a finite
// fit. Returns the mean of q less the share of the plane's correction (its value at the pixel
// minus the mean) that the plane's share of the members' variance supports: a slanted surface
// gets its plane, one whose slopes are only noise keeps its mean.
fn plane_at_pixel(m: vec3<f32>, second: vec3<f32>, cross: vec3<f32>, ridge: f32) -> f32 {
    let cuu = second.x - m.x * m.x + ridge;
    let cvv = second.y - m.y * m.y + ridge;
    let cuv = second.z - m.x * m.y;
    let gu = cross.x - m.z * m.x;
    let gv = cross.y - m.z * m.y;
    let det = cuu * cvv - cuv * cuv;
    // Only without a ridge: members along a line leave the slope across it undetermined.
    if !(det > 0.0) {
        return m.z;
    }
    let b = (cvv * gu - cuv * gv) / det;
    let c = (cuu * gv - cuv * gu) / det;
    let variance = cross.z - m.z * m.z;
    var share = 0.0;
    if variance > 0.0 {
        share = clamp((b * gu + c * gv) / variance, 0.0, 1.0);
    }
    return m.z - share * (b * m.x + c * m.y);
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h || id.z > 0u {
        return;
    }
    // The row sums hold one plane: A's pixels or B's (`params.plane`).
    let z = params.plane;
    let base = z * w * h;
    let i = id.y * w + id.x;
    let own = labels_closed[base + i];
    let has_ref = labels_raw[base + i] == own;
    let ref_p = parallax[base + i];
    let tol = agree_tolerance(ref_p, params);
    let r = i32(params.radius);
    let inv_r = 1.0 / f32(max(params.radius, 1u));
    // About the pixel's own parallax: (Σ w, Σ w·u, Σ w·u², Σ w·q), then (Σ w·v, Σ w·v², Σ w·u·v),
    // then (Σ w·q·u, Σ w·q·v, Σ w·q²).
    var near = vec4<f32>(0.0);
    var near_v = vec3<f32>(0.0);
    var near_q = vec3<f32>(0.0);
    var all = vec2<f32>(0.0);
    for (var d = -r; d <= r; d++) {
        let y = i32(id.y) + d;
        if y < 0 || y >= i32(h) {
            continue;
        }
        let j = base + u32(y) * w + id.x;
        if labels_closed[j] == own {
            let s = partial_near[j - base];
            let f = partial_fit[j - base];
            all += f.yz;
            // A row pixel the closing added has no agreeing sums (zero), whatever its parallax.
            if has_ref && abs(parallax[j] - ref_p) <= tol {
                let v = f32(d) * inv_r;
                // The row sums are about the row pixel's own parallax: move them to this one's.
                let shift = parallax[j] - ref_p;
                let sq = s.w + shift * s.x;
                near += vec4<f32>(s.xyz, sq);
                near_v += vec3<f32>(v * s.x, v * v * s.x, v * s.y);
                let sqq = f.w + shift * (2.0 * s.w + shift * s.x);
                near_q += vec3<f32>(f.x + shift * s.y, v * sq, sqq);
            }
        }
    }
    var p = ref_p;
    if params.radius > 0u {
        if near.x > 0.0 && near.x >= AGREE_SHARE * all.y {
            let inv = 1.0 / near.x;
            var q = near.w * inv;
            if params.fit_ridge >= 0.0 {
                let m = vec3<f32>(near.y, near_v.x, near.w) * inv;
                let second = vec3<f32>(near.z, near_v.y, near_v.z) * inv;
                let fit = plane_at_pixel(m, second, near_q * inv, params.fit_ridge);
                q = clamp(fit, q - tol, q + tol);
            }
            p = ref_p + q;
        } else if all.y > 0.0 {
            p = all.x / all.y;
        }
    }
    smoothed[base + i] = p;
    var q = vec2<f32>(f32(id.x) + 0.5, f32(id.y) + 0.5);
    if z == 0u {
        q += params.scale_a * flow_ab[i];
    } else {
        q += params.scale_b * flow_ba[i];
    }
    if distance(q, vec2<f32>(params.cx, params.cy)) <= params.centre_radius {
        atomicAdd(&centre_hist[parallax_bin(p, params.hist_lo, params.hist_hi, params.bins)], 1u);
    }
}

// Second (vertical) half of the region-guided smoothing: sums the row results over the column
// window within the same closed layer, giving the smoothed parallax: the mean of the members
// that agree with the pixel's own parallax (the rows' agreeing sums of the members whose own
// parallax agrees with it), unless they hold less than AGREE_SHARE of its layer's weight there
// (an outlier of its layer, or a pixel the closing added), then the mean of all members; the
// pixel's own where its window holds no member of its layer. Then every source pixel that lands
// within `centre_radius` of the zoom centre in the view at t votes its smoothed parallax into
// the centre histogram, whose median is the parallax of nearness 1.
#import zoom_params

@group(0) @binding(0) var<uniform> params: ZoomPassParams;
@group(0) @binding(1) var<storage, read> parallax: array<f32>;
@group(0) @binding(2) var<storage, read> labels_closed: array<u32>;
@group(0) @binding(3) var<storage, read> partial: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> flow_ab: array<vec2<f32>>;
@group(0) @binding(5) var<storage, read> flow_ba: array<vec2<f32>>;
@group(0) @binding(6) var<storage, read_write> smoothed: array<f32>;
@group(0) @binding(7) var<storage, read_write> centre_hist: array<atomic<u32>>;
// Last, so that the earlier bindings keep their places.
@group(0) @binding(8) var<storage, read> labels_raw: array<u32>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h || id.z > 1u {
        return;
    }
    let base = id.z * w * h;
    let i = id.y * w + id.x;
    let own = labels_closed[base + i];
    let has_ref = labels_raw[base + i] == own;
    let ref_p = parallax[base + i];
    let tol = agree_tolerance(ref_p, params);
    let r = i32(params.radius);
    var near = vec2<f32>(0.0);
    var all = vec2<f32>(0.0);
    for (var d = -r; d <= r; d++) {
        let y = i32(id.y) + d;
        if y < 0 || y >= i32(h) {
            continue;
        }
        let j = base + u32(y) * w + id.x;
        if labels_closed[j] == own {
            let s = partial[j];
            all += s.zw;
            // A row pixel the closing added has no agreeing sums (zero), whatever its parallax.
            if has_ref && abs(parallax[j] - ref_p) <= tol {
                near += s.xy;
            }
        }
    }
    var p = ref_p;
    if params.radius > 0u {
        if near.y > 0.0 && near.y >= AGREE_SHARE * all.y {
            p = near.x / near.y;
        } else if all.y > 0.0 {
            p = all.x / all.y;
        }
    }
    smoothed[base + i] = p;
    var q = vec2<f32>(f32(id.x) + 0.5, f32(id.y) + 0.5);
    if id.z == 0u {
        q += params.scale_a * flow_ab[i];
    } else {
        q += params.scale_b * flow_ba[i];
    }
    if distance(q, vec2<f32>(params.cx, params.cy)) <= params.centre_radius {
        atomicAdd(&centre_hist[parallax_bin(p, params.hist_lo, params.hist_hi, params.bins)], 1u);
    }
}

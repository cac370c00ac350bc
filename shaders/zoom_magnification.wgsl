// Radial stretch of every source pixel: nearness n = parallax / parallax(c), magnification
// m = 1 / (1 − n (1 − 1/s)) (a dolly that magnifies the surface under c by s magnifies one at
// nearness n by m), clamped to [m_min, m_max] where the camera would reach or pass the surface
// (counted, so the host can report it), and target c + m (q − c) with q the pixel's position in
// the view at t. Also the foreground mask of A: every layer nearer than the farthest.
#import zoom_params

@group(0) @binding(0) var<uniform> params: ZoomPassParams;
@group(0) @binding(1) var<storage, read> smoothed: array<f32>;
@group(0) @binding(2) var<storage, read> flow_ab: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read> flow_ba: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> labels_closed: array<u32>;
// A's and B's targets in two buffers, so that neither outgrows the storage binding limit.
@group(0) @binding(5) var<storage, read_write> targets_a: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> targets_b: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> mask: array<f32>;
// [0]: pixels clamped at m_max (the zoom would pass them), [1]: pixels clamped at m_min.
@group(0) @binding(8) var<storage, read_write> stats: array<atomic<u32>>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h || id.z > 1u {
        return;
    }
    let i = id.y * w + id.x;
    let j = id.z * w * h + i;
    // Negative parallax is noise (nothing lies behind infinity) and would shrink the pixel.
    // parallax_c = 0: the flow shows no parallax anywhere, so every surface is taken to lie at
    // the centre's depth (the close-up degenerates to simple magnification).
    var n = 1.0;
    if params.parallax_c > 0.0 {
        n = max(smoothed[j], 0.0) / params.parallax_c;
    }
    let denom = 1.0 - n * (1.0 - 1.0 / params.zoom);
    var m: f32;
    if !(denom > 1.0 / params.m_max) {
        m = params.m_max;
        atomicAdd(&stats[0], 1u);
    } else {
        m = 1.0 / denom;
        if m < params.m_min {
            m = params.m_min;
            atomicAdd(&stats[1], 1u);
        }
    }
    // Same expression as the view splat's target, so an unmagnified pixel lands exactly there.
    var q = vec2<f32>(f32(id.x) + 0.5, f32(id.y) + 0.5);
    if id.z == 0u {
        q += params.scale_a * flow_ab[i];
    } else {
        q += params.scale_b * flow_ba[i];
    }
    let c = vec2<f32>(params.cx, params.cy);
    let pos = select(c + m * (q - c), q, m == 1.0);
    let dst = vec4<f32>(pos, m, 0.0);
    if id.z == 0u {
        targets_a[i] = dst;
        mask[i] = select(0.0, 1.0, labels_closed[j] > 0u);
    } else {
        targets_b[i] = dst;
    }
}

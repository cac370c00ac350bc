// Parallax of every source pixel along the baseline direction: F_AB·d for A's pixels and
// −F_BA·d for B's, so both read "nearer moves more" with the same sign. Also the histogram of
// all of them, from which the host picks the thresholds between depth layers.
#import zoom_params

@group(0) @binding(0) var<uniform> params: ZoomPassParams;
@group(0) @binding(1) var<storage, read> flow_ab: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> flow_ba: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> parallax: array<f32>;
@group(0) @binding(4) var<storage, read_write> hist: array<atomic<u32>>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h || id.z > 1u {
        return;
    }
    let i = id.y * w + id.x;
    let v = select(-flow_ba[i], flow_ab[i], id.z == 0u);
    let p = dot(v, vec2<f32>(params.dir_x, params.dir_y));
    parallax[id.z * w * h + i] = p;
    atomicAdd(&hist[parallax_bin(p, params.hist_lo, params.hist_hi, params.bins)], 1u);
}

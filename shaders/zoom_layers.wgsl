// Depth layer of every source pixel: how many of the layer thresholds its parallax exceeds
// (0 = the farthest layer).
#import zoom_params

@group(0) @binding(0) var<uniform> params: ZoomPassParams;
@group(0) @binding(1) var<storage, read> parallax: array<f32>;
@group(0) @binding(2) var<storage, read_write> labels: array<u32>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h || id.z > 1u {
        return;
    }
    let j = id.z * w * h + id.y * w + id.x;
    let p = parallax[j];
    var label = 0u;
    for (var k = 0u; k < params.thresholds_len; k++) {
        if p > threshold(k, params) {
            label += 1u;
        }
    }
    labels[j] = label;
}

// One level of a Gaussian pyramid: blur with the separable binomial [1 3 3 1]/8 and halve.
// Output pixel i's centre (i + 0.5) * 2 lies between input pixels 2i and 2i + 1, so an even-length
// symmetric filter over 2i-1 .. 2i+2 keeps the pyramid aligned to pixel centres exactly.
#import common

// Keep in sync with `PyramidParams` in src/gpu_data.rs.
struct PyramidParams {
    src_width: u32,
    src_height: u32,
    dst_width: u32,
    dst_height: u32,
}

@group(0) @binding(0) var<uniform> params: PyramidParams;
@group(0) @binding(1) var<storage, read> src: array<f32>;
@group(0) @binding(2) var<storage, read_write> dst: array<f32>;

const TAPS = array<f32, 4>(0.125, 0.375, 0.375, 0.125);

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.dst_width || id.y >= params.dst_height {
        return;
    }
    let x0 = i32(id.x) * 2 - 1;
    let y0 = i32(id.y) * 2 - 1;
    var sum = 0.0;
    for (var j = 0; j < 4; j++) {
        var row = 0.0;
        for (var i = 0; i < 4; i++) {
            row += TAPS[i] * src[clamp_xy(x0 + i, y0 + j, params.src_width, params.src_height)];
        }
        sum += TAPS[j] * row;
    }
    dst[id.y * params.dst_width + id.x] = sum;
}

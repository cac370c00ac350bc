// 3×3 median of each flow component between pyramid levels: removes isolated outliers and
// sharpens motion boundaries that the Gaussian window smeared (Sun, Roth & Black).
#import common
#import flow_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> src: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec2<f32>>;

fn median9(v: array<f32, 9>) -> f32 {
    var a = v;
    for (var i = 1; i < 9; i++) {
        let key = a[i];
        var j = i - 1;
        while j >= 0 && a[j] > key {
            a[j + 1] = a[j];
            j--;
        }
        a[j + 1] = key;
    }
    return a[4];
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    var xs: array<f32, 9>;
    var ys: array<f32, 9>;
    var n = 0;
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let f = src[clamp_xy(i32(id.x) + dx, i32(id.y) + dy, params.width, params.height)];
            xs[n] = f.x;
            ys[n] = f.y;
            n++;
        }
    }
    dst[id.y * params.width + id.x] = vec2<f32>(median9(xs), median9(ys));
}

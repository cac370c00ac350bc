// One separable half of the Gaussian LK window, applied to four channels at once (the structure
// tensor, or the mismatch vector). Borders are clamped, as in the CPU reference.
#import common
#import flow_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4<f32>>;

@compute @workgroup_size(8, 8)
fn horizontal(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    let r = i32(params.radius);
    var sum = vec4<f32>(0.0);
    for (var k = -r; k <= r; k++) {
        let wk = window_weight(k);
        sum += wk * src[clamp_xy(i32(id.x) + k, i32(id.y), params.width, params.height)];
    }
    dst[id.y * params.width + id.x] = sum;
}

@compute @workgroup_size(8, 8)
fn vertical(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    let r = i32(params.radius);
    var sum = vec4<f32>(0.0);
    for (var k = -r; k <= r; k++) {
        let wk = window_weight(k);
        sum += wk * src[clamp_xy(i32(id.x), i32(id.y) + k, params.width, params.height)];
    }
    dst[id.y * params.width + id.x] = sum;
}

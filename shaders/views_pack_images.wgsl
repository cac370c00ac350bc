// Once per image pair, for the bicubic resampling of the fusion: A (z = 0) and B (z = 1) as
// 16-bit unorm RGBA, two u32s a pixel, so that each of the sixteen taps of a bicubic sample
// loads half as much. Lossless for 8- and 16-bit inputs (v / 255 and v / 65535 land exactly on
// the 16-bit grid); other values move by at most half a 16-bit step.
#import view_params

@group(0) @binding(0) var<uniform> params: ViewPassParams;
@group(0) @binding(1) var<storage, read> image_a: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> image_b: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> packed: array<vec2<u32>>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h || id.z > 1u {
        return;
    }
    let i = id.y * w + id.x;
    var c: vec4<f32>;
    if id.z == 0u {
        c = image_a[i];
    } else {
        c = image_b[i];
    }
    packed[id.z * w * h + i] = vec2<u32>(pack2x16unorm(c.xy), pack2x16unorm(c.zw));
}

// View mode, last step: the hole filling ran on the motion field M (background-biased push-pull,
// so a disocclusion takes the motion of the farther surface beside it), and each pixel that its
// splats did not cover fully takes the rest of its colour by backward warping both images with
// that motion (A at q − t·M, B at q + (1 − t)·M, blended by the fusion weights): a disocclusion
// shows the background's texture instead of a blurred average of it.
#import view_params

@group(0) @binding(0) var<uniform> params: ViewPassParams;
@group(0) @binding(1) var<storage, read> accum: array<u32>;
@group(0) @binding(2) var<storage, read> fused: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> motion: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> image_a: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> image_b: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> colour_out: array<vec4<f32>>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h {
        return;
    }
    let i = id.y * w + id.x;
    // Coverage as the fusion computed it: the larger of the two images' splat weights.
    var coverage = 0.0;
    for (var k = 0u; k < 2u; k++) {
        let wsum = accum[i * ACCUM_STRIDE + k * 6u + 5u];
        coverage = max(coverage, min(f32(wsum) / ACCUM_SCALE, 1.0));
    }
    if coverage >= 1.0 {
        colour_out[i] = fused[i];
        return;
    }
    let q = vec2<f32>(f32(id.x) + 0.5, f32(id.y) + 0.5);
    let m = motion[i].xy;
    var fill = vec4<f32>(0.0);
    if params.weight_a > 0.0 {
        let b = bilinear(q - params.scale_a * m, w, h);
        let c = bilinear_mix(b, image_a[b.i00], image_a[b.i10], image_a[b.i01], image_a[b.i11]);
        fill += params.weight_a * c;
    }
    if params.weight_b > 0.0 {
        let b = bilinear(q + params.scale_b * m, w, h);
        let c = bilinear_mix(b, image_b[b.i00], image_b[b.i10], image_b[b.i01], image_b[b.i11]);
        fill += params.weight_b * c;
    }
    fill = clamp(fill / (params.weight_a + params.weight_b), vec4<f32>(0.0), vec4<f32>(1.0));
    colour_out[i] = coverage * fused[i] + (1.0 - coverage) * fill;
}

// Colour transfer of the one-sided pixels: the fused colour plus (t − its share of B) × the local
// B − A difference (filled into the occlusion strips by the push-pull pyramid), so a surface
// seen by one image only takes the exposure a camera at t would give it, as two-sided ones do.
#import view_params

@group(0) @binding(0) var<uniform> params: ViewPassParams;
@group(0) @binding(1) var<storage, read> diff: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> transfer: array<f32>;
@group(0) @binding(3) var<storage, read_write> colour: array<vec4<f32>>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    let i = id.y * params.width + id.x;
    let k = transfer[i];
    if k != 0.0 {
        colour[i] = clamp(colour[i] + k * diff[i], vec4<f32>(0.0), vec4<f32>(1.0));
    }
}

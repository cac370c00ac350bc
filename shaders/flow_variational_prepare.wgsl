// Linearisation step of the variational refinement: at the current flow u0 it records, per pixel,
// the data term of brightness constancy, target(p + u0) − template(p) and the gradient averaged
// over the template at p and the target at p + u0, and the smoothness diffusivity of the flow
// (total variation, Charbonnier-smoothed). The relax passes then minimise the linearised energy
// around u0, so the data term is only re-linearised here (a warp per outer iteration).
#import common
#import flow_params
#import flow_sample
#import variational_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<uniform> vparams: VariationalParams;
@group(0) @binding(2) var<storage, read> template_img: array<f32>;
@group(0) @binding(3) var<storage, read> target_img: array<f32>;
@group(0) @binding(4) var<storage, read> flow: array<vec2<f32>>;
// Per pixel: (gradient x, gradient y, temporal difference, 0).
@group(0) @binding(5) var<storage, read_write> terms: array<vec4<f32>>;
// Per pixel: (u0 x, u0 y, smoothness diffusivity, template luma).
@group(0) @binding(6) var<storage, read_write> anchor: array<vec4<f32>>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h {
        return;
    }
    let x = i32(id.x);
    let y = i32(id.y);
    let i = id.y * w + id.x;
    let u0 = flow[i];
    let q = vec2<f32>(f32(x) + 0.5, f32(y) + 0.5) + u0;
    var term = vec4<f32>(0.0);
    // Where p + u0 leaves the image there is no data: smoothness alone decides.
    if inside_image(q, w, h) {
        let gt = 0.5 * vec2<f32>(
            sample_target(q + vec2<f32>(1.0, 0.0)) - sample_target(q - vec2<f32>(1.0, 0.0)),
            sample_target(q + vec2<f32>(0.0, 1.0)) - sample_target(q - vec2<f32>(0.0, 1.0)),
        );
        let g0 = 0.5 * vec2<f32>(
            template_img[clamp_xy(x + 1, y, w, h)] - template_img[clamp_xy(x - 1, y, w, h)],
            template_img[clamp_xy(x, y + 1, w, h)] - template_img[clamp_xy(x, y - 1, w, h)],
        );
        let g = 0.5 * (gt + g0);
        term = vec4<f32>(g, sample_target(q) - template_img[i], 0.0);
    }
    terms[i] = term;
    let dx = flow[clamp_xy(x + 1, y, w, h)] - u0;
    let dy = flow[clamp_xy(x, y + 1, w, h)] - u0;
    let grad2 = dot(dx, dx) + dot(dy, dy);
    let diffusivity = 1.0 / sqrt(grad2 + vparams.eps_smooth * vparams.eps_smooth);
    anchor[i] = vec4<f32>(u0, diffusivity, template_img[i]);
}

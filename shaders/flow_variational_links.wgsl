// Smoothness link weights of the variational refinement, once per linearisation: for each pixel
// the weight of its left, right, upper and lower neighbour (the mean of both diffusivities,
// damped across an intensity edge; zero outside the image). They stay fixed over the
// linearisation's sweeps, so the relax passes read four weights instead of recomputing them
// from four neighbours' diffusivity and luma at every sweep.
#import common
#import flow_params
#import variational_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<uniform> vparams: VariationalParams;
// Per pixel: (u0 x, u0 y, smoothness diffusivity, template luma), from prepare.
@group(0) @binding(2) var<storage, read> anchor: array<vec4<f32>>;
// Per pixel: weights of the left, right, upper and lower neighbour.
@group(0) @binding(3) var<storage, read_write> links: array<vec4<f32>>;

// Mean of both diffusivities, damped across an intensity edge (squared Cauchy falloff, as the
// fill's) so that smoothing does not pull one surface's flow into a neighbour of another
// brightness.
fn link(a: vec4<f32>, b: vec2<f32>) -> f32 {
    let dc = a.w - b.y;
    let c = 1.0 / (1.0 + dc * dc * vparams.inv_edge);
    return 0.5 * (a.z + b.x) * c * c;
}

fn neighbour(a: vec4<f32>, x: i32, y: i32, inside: bool) -> f32 {
    let j = clamp_xy(x, y, params.width, params.height);
    return select(0.0, link(a, anchor[j].zw), inside);
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h {
        return;
    }
    let i = id.y * w + id.x;
    let a = anchor[i];
    let x = i32(id.x);
    let y = i32(id.y);
    links[i] = vec4<f32>(
        neighbour(a, x - 1, y, id.x > 0u),
        neighbour(a, x + 1, y, id.x + 1u < w),
        neighbour(a, x, y - 1, id.y > 0u),
        neighbour(a, x, y + 1, id.y + 1u < h),
    );
}

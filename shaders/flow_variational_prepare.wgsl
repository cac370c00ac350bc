// Linearisation step of the variational refinement: at the current flow u0 it records, per pixel,
// two data terms on the image A = mean of the template at p and the target at p + u0 (both
// sampled at the same integer offsets o around their point),
// Iz = target(p + u0 + o) − template(p + o):
//   brightness constancy  Iz + ∇A·du    in luma: its weight grows with the contrast, so a sharp
//                                       edge pins the flow across it (1–2 px wide structures)
//   gradient constancy    ∇Iz + H(A)·du divided by the Hessian's norm (|H|² + ζ²), a distance in
//                                       pixels: texture of any contrast counts, and a smooth
//                                       brightness offset between the views barely moves it
// and the smoothness diffusivity of the flow (total variation, Charbonnier-smoothed). The relax
// passes then minimise the linearised energy around u0, so the data terms are only
// re-linearised here (a warp per outer iteration).
#import common
#import flow_params
#import variational_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<uniform> vparams: VariationalParams;
@group(0) @binding(2) var<storage, read> template_img: array<f32>;
@group(0) @binding(3) var<storage, read> target_img: array<f32>;
@group(0) @binding(4) var<storage, read> flow: array<vec2<f32>>;
// Per pixel: brightness term (∇A x, ∇A y, Iz) and the gradient term's Izy (see below).
@group(0) @binding(5) var<storage, read_write> terms: array<vec4<f32>>;
// Per pixel: (u0 x, u0 y, smoothness diffusivity, template luma).
@group(0) @binding(6) var<storage, read_write> anchor: array<vec4<f32>>;
// Per pixel, the normalised gradient term: (Axx, Axy, Ayy, Izx); its Izy is terms.w.
@group(0) @binding(7) var<storage, read_write> hessian_terms: array<vec4<f32>>;

// (mean, difference) of the target at q + o, bilinear from the 6 × 6 texels around q, and the
// template at p + o.
fn pair(
    texel: ptr<function, array<f32, 36>>,
    frac: vec2<f32>,
    x: i32,
    y: i32,
    ox: i32,
    oy: i32,
) -> vec2<f32> {
    let k = (oy + 2) * 6 + ox + 2;
    let top = (*texel)[k] + ((*texel)[k + 1] - (*texel)[k]) * frac.x;
    let bottom = (*texel)[k + 6] + ((*texel)[k + 7] - (*texel)[k + 6]) * frac.x;
    let t = top + (bottom - top) * frac.y;
    let s = template_img[clamp_xy(x + ox, y + oy, params.width, params.height)];
    return vec2<f32>(0.5 * (t + s), t - s);
}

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
    var hessian = vec4<f32>(0.0);
    // Where p + u0 leaves the image there is no data: smoothness alone decides.
    if inside_image(q, w, h) {
        // The bilinear samples q + o at integer offsets o share one fractional offset: they
        // interpolate the 6 × 6 texels around q. Clamped like bilinear_taps (an index outside
        // the image reads its edge texel), the same values.
        let f = q - vec2<f32>(0.5);
        let f0 = floor(f);
        let frac = f - f0;
        let x0 = i32(f0.x) - 2;
        let y0 = i32(f0.y) - 2;
        var texel: array<f32, 36>;
        for (var k = 0; k < 36; k++) {
            texel[k] = target_img[clamp_xy(x0 + k % 6, y0 + k / 6, w, h)];
        }
        // Each derivative is the central difference D of the one before, so that the gradient
        // term is the exact linearisation of D(target ∘ warp) = D(template): Axx = DxDx A.
        let c = pair(&texel, frac, x, y, 0, 0);
        let l = pair(&texel, frac, x, y, -1, 0);
        let r = pair(&texel, frac, x, y, 1, 0);
        let u = pair(&texel, frac, x, y, 0, -1);
        let d = pair(&texel, frac, x, y, 0, 1);
        let ll = pair(&texel, frac, x, y, -2, 0).x;
        let rr = pair(&texel, frac, x, y, 2, 0).x;
        let uu = pair(&texel, frac, x, y, 0, -2).x;
        let dd = pair(&texel, frac, x, y, 0, 2).x;
        let ul = pair(&texel, frac, x, y, -1, -1).x;
        let ur = pair(&texel, frac, x, y, 1, -1).x;
        let dl = pair(&texel, frac, x, y, -1, 1).x;
        let dr = pair(&texel, frac, x, y, 1, 1).x;
        let g = 0.5 * vec2<f32>(r.x - l.x, d.x - u.x);
        let axx = 0.25 * (rr - 2.0 * c.x + ll);
        let ayy = 0.25 * (dd - 2.0 * c.x + uu);
        let axy = 0.25 * (dr - dl - ur + ul);
        let gz = 0.5 * vec2<f32>(r.y - l.y, d.y - u.y);
        let z2 = vparams.zeta * vparams.zeta;
        let sh = inverseSqrt(axx * axx + 2.0 * axy * axy + ayy * ayy + z2);
        term = vec4<f32>(g, c.y, gz.y * sh);
        hessian = vec4<f32>(axx, axy, ayy, gz.x) * sh;
    }
    terms[i] = term;
    hessian_terms[i] = hessian;
    let dx = flow[clamp_xy(x + 1, y, w, h)] - u0;
    let dy = flow[clamp_xy(x, y + 1, w, h)] - u0;
    let grad2 = dot(dx, dx) + dot(dy, dy);
    let diffusivity = 1.0 / sqrt(grad2 + vparams.eps_smooth * vparams.eps_smooth);
    anchor[i] = vec4<f32>(u0, diffusivity, template_img[i]);
}

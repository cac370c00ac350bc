// One red–black Gauss–Seidel half-sweep of the variational refinement: the pixels of one
// checkerboard colour minimise, in place, the linearised energy
//   phi(r²) with r = Iz + g·(u − u0)   (Charbonnier brightness term, reweighted from the
//                                        current u)
//   + gamma psi(|rg|²), rg = Hz + H·(u − u0)
//                                       (Charbonnier gradient term, normalised in prepare)
//   + alpha Σ_n d_pn |u − u_n|²        (total variation, diffusivity lagged from prepare,
//                                        damped across intensity edges)
//   + beta c |u − u_initial|²          (confident LK vectors stay near their value)
// by its 2×2 normal equations, over-relaxed. A colour reads only the other colour's pixels,
// which this dispatch does not write, so the result does not depend on thread order.
#import common
#import flow_params
#import variational_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<uniform> vparams: VariationalParams;
@group(0) @binding(2) var<storage, read> terms: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> anchor: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> flow: array<vec2<f32>>;
// The flow before the refinement and its forward–backward confidence: consistent vectors are
// held near where LK put them (thin structures that the smoothness would wash out).
@group(0) @binding(5) var<storage, read> initial: array<vec2<f32>>;
@group(0) @binding(6) var<storage, read> confidence: array<f32>;
// Link weights of the four neighbours, from flow_variational_links.
@group(0) @binding(7) var<storage, read> links: array<vec4<f32>>;
// Normalised gradient-constancy term from prepare: (Axx, Axy, Ayy, Izx); Izy is terms.w.
@group(0) @binding(8) var<storage, read> hessian_terms: array<vec4<f32>>;

// Neighbour at (x, y) + (dx, dy) weighted by its link; loads clamped so every lane runs the same
// code, the link being zero outside the image.
fn neighbour(d: f32, x: i32, y: i32) -> vec3<f32> {
    let j = clamp_xy(x, y, params.width, params.height);
    return vec3<f32>(d * flow[j], d);
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    // Each invocation owns the pixel of the dispatch's colour among two along the row.
    let x = id.x * 2u + ((id.y + vparams.parity) & 1u);
    if x >= w || id.y >= h {
        return;
    }
    let i = id.y * w + x;
    let t = terms[i];
    let a = anchor[i];
    let u = flow[i];
    let g = t.xy;
    let du = u - a.xy;
    let eps2 = vparams.eps_data * vparams.eps_data;
    let r = t.z + dot(g, du);
    let phi = 1.0 / sqrt(r * r + eps2);
    let hs = hessian_terms[i];
    let hx = hs.xy;
    let hy = hs.yz;
    let hz = vec2<f32>(hs.w, t.w);
    let rg = hz + vec2<f32>(dot(hx, du), dot(hy, du));
    let psi = vparams.gamma / sqrt(dot(rg, rg) + eps2);
    let xi = i32(x);
    let yi = i32(id.y);
    // The neighbours are of the other colour: not written by this dispatch.
    let d = links[i];
    let n = neighbour(d.x, xi - 1, yi) + neighbour(d.y, xi + 1, yi) + neighbour(d.z, xi, yi - 1)
        + neighbour(d.w, xi, yi + 1);
    let alpha = vparams.alpha;
    let beta = vparams.proximity * confidence[i];
    // (phi g gᵀ + psi HᵀH + alpha W + beta) u
    //     = phi g (g·u0 − Iz) + psi Hᵀ(H u0 − Hz) + alpha Σ d u_n + beta u_initial,
    // H symmetric with rows hx, hy: HᵀH = [[hx·hx, hx·hy], [hx·hy, hy·hy]].
    let m00 = phi * g.x * g.x + psi * dot(hx, hx) + alpha * n.z + beta;
    let m01 = phi * g.x * g.y + psi * dot(hx, hy);
    let m11 = phi * g.y * g.y + psi * dot(hy, hy) + alpha * n.z + beta;
    let hu0 = vec2<f32>(dot(hx, a.xy), dot(hy, a.xy)) - hz;
    let rhs = phi * g * (dot(g, a.xy) - t.z) + psi * (hx * hu0.x + hy * hu0.y) + alpha * n.xy
        + beta * initial[i];
    let det = m00 * m11 - m01 * m01;
    if det <= 1e-12 {
        return;
    }
    let solved = vec2<f32>(m11 * rhs.x - m01 * rhs.y, m00 * rhs.y - m01 * rhs.x) / det;
    flow[i] = u + vparams.omega * (solved - u);
}

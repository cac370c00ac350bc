//! Plain-Rust references, for the tests to compare the GPU against: the dense LK step at one
//! level, the same arithmetic as flow_gradients, flow_window_blur, flow_residual and flow_solve
//! (border clamp, no observation where the target leaves the image, normalised Gaussian window,
//! the solve's brightness-offset compensation, regularised solve, step clamp), and the variational
//! refinement of flow_variational_prepare, flow_variational_links and flow_variational_relax,
//! the flat-area prior, the epipolar aperture correction and the occlusion fill.

use super::{
    FlowParams, VARIATIONAL_EPS_DATA, VARIATIONAL_EPS_SMOOTH, VARIATIONAL_OMEGA,
    VARIATIONAL_PROXIMITY, VARIATIONAL_ZETA,
};

/// Whether a continuous position (pixel centres at i + 0.5) lies on the w × h image, edges
/// included: `inside_image` of shaders/shared/common.wgsl.
pub(crate) fn inside_image(x: f32, y: f32, w: u32, h: u32) -> bool {
    x >= 0.0 && y >= 0.0 && x <= w as f32 && y <= h as f32
}

fn at<T: Copy>(v: &[T], w: u32, h: u32, x: i64, y: i64) -> T {
    let x = x.clamp(0, w as i64 - 1) as usize;
    let y = y.clamp(0, h as i64 - 1) as usize;
    v[y * w as usize + x]
}

/// The normalised 1-D Gaussian window, `2 radius + 1` taps.
pub fn window(radius: u32, sigma: f32) -> Vec<f32> {
    let r = radius as i32;
    let raw: Vec<f32> = (-r..=r)
        .map(|k| (-((k * k) as f32) / (2.0 * sigma * sigma)).exp())
        .collect();
    let total: f32 = raw.iter().sum();
    raw.iter().map(|v| v / total).collect()
}

fn blur4(src: &[[f32; 4]], w: u32, h: u32, weights: &[f32], horizontal: bool) -> Vec<[f32; 4]> {
    let r = (weights.len() / 2) as i64;
    let mut out = vec![[0.0f32; 4]; src.len()];
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            let mut s = [0.0f32; 4];
            for (t, wk) in weights.iter().enumerate() {
                let k = t as i64 - r;
                let v = if horizontal {
                    at(src, w, h, x + k, y)
                } else {
                    at(src, w, h, x, y + k)
                };
                for c in 0..4 {
                    s[c] += wk * v[c];
                }
            }
            out[(y * w as i64 + x) as usize] = s;
        }
    }
    out
}

fn bilinear(img: &[f32], w: u32, h: u32, px: f32, py: f32) -> f32 {
    let fx = (px - 0.5).clamp(-1.0, w as f32);
    let fy = (py - 0.5).clamp(-1.0, h as f32);
    let (x0, y0) = (fx.floor(), fy.floor());
    let (ax, ay) = (fx - x0, fy - y0);
    let (x0, y0) = (x0 as i64, y0 as i64);
    let p00 = at(img, w, h, x0, y0);
    let p10 = at(img, w, h, x0 + 1, y0);
    let p01 = at(img, w, h, x0, y0 + 1);
    let p11 = at(img, w, h, x0 + 1, y0 + 1);
    let top = p00 + (p10 - p00) * ax;
    let bottom = p01 + (p11 - p01) * ax;
    top + (bottom - top) * ay
}

/// `params.iterations` LK warp-and-solve steps of `template` → `target` at one level, starting
/// from `init`.
pub fn cpu_lk_level(
    template: &[f32],
    target: &[f32],
    w: u32,
    h: u32,
    init: &[[f32; 2]],
    params: &FlowParams,
) -> Vec<[f32; 2]> {
    let weights = window(params.window_radius, params.window_sigma);
    let n = (w * h) as usize;
    let mut grad = vec![[0.0f32; 2]; n];
    let mut products = vec![[0.0f32; 4]; n];
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            let gx = 0.5 * (at(template, w, h, x + 1, y) - at(template, w, h, x - 1, y));
            let gy = 0.5 * (at(template, w, h, x, y + 1) - at(template, w, h, x, y - 1));
            let i = (y * w as i64 + x) as usize;
            grad[i] = [gx, gy];
            products[i] = [gx * gx, gx * gy, gy * gy, 0.0];
        }
    }
    let window_sum = |v: &[[f32; 4]]| blur4(&blur4(v, w, h, &weights, true), w, h, &weights, false);
    let tensor = window_sum(&products);
    let grad4: Vec<[f32; 4]> = grad.iter().map(|g| [g[0], g[1], 0.0, 0.0]).collect();
    let gradient_mean = window_sum(&grad4);
    let kappa = params.offset_weight();
    let mut flow = init.to_vec();
    let lambda = params.regularisation;
    for _ in 0..params.iterations {
        let mut mismatch = vec![[0.0f32; 4]; n];
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) as usize;
                let (px, py) = (x as f32 + 0.5 + flow[i][0], y as f32 + 0.5 + flow[i][1]);
                // No observation where the target leaves the image (flow_residual).
                let it = if inside_image(px, py, w, h) {
                    bilinear(target, w, h, px, py) - template[i]
                } else {
                    0.0
                };
                mismatch[i] = [grad[i][0] * it, grad[i][1] * it, it, 0.0];
            }
        }
        let sums = window_sum(&mismatch);
        for i in 0..n {
            // The offset's elimination (flow_solve's `with_offset`); κ = 0 is plain LK.
            let g = tensor[i];
            let gm = gradient_mean[i];
            let m = [gm[0] * kappa, gm[1] * kappa];
            let b = [
                sums[i][0] - m[0] * sums[i][2],
                sums[i][1] - m[1] * sums[i][2],
            ];
            let gxx = g[0] - m[0] * gm[0] + lambda;
            let gxy = g[1] - m[0] * gm[1];
            let gyy = g[2] - m[1] * gm[1] + lambda;
            let det = gxx * gyy - gxy * gxy;
            let mut du = [
                -(gyy * b[0] - gxy * b[1]) / det,
                -(gxx * b[1] - gxy * b[0]) / det,
            ];
            let len = (du[0] * du[0] + du[1] * du[1]).sqrt();
            if len > params.max_step {
                du = [du[0] * params.max_step / len, du[1] * params.max_step / len];
            }
            flow[i] = [flow[i][0] + du[0], flow[i][1] + du[1]];
        }
    }
    flow
}

/// The variational refinement of `init` (template → target, with its forward–backward
/// `confidence`) at one level: per linearisation the data terms and diffusivities at the current
/// flow, then red–black over-relaxed sweeps, in the order the GPU runs them.
pub fn cpu_variational(
    template: &[f32],
    target: &[f32],
    w: u32,
    h: u32,
    init: &[[f32; 2]],
    confidence: &[f32],
    params: &FlowParams,
) -> Vec<[f32; 2]> {
    let n = (w * h) as usize;
    let mut flow = init.to_vec();
    let inv_edge = 1.0 / (2.0 * params.colour_sigma * params.colour_sigma);
    let eps_s2 = VARIATIONAL_EPS_SMOOTH * VARIATIONAL_EPS_SMOOTH;
    let eps_d2 = VARIATIONAL_EPS_DATA * VARIATIONAL_EPS_DATA;
    let zeta2 = VARIATIONAL_ZETA * VARIATIONAL_ZETA;
    let gamma = params.variational_gamma;
    for _ in 0..params.variational_iterations {
        // Brightness term (gx, gy, Iz), normalised gradient term (Axx, Axy, Ayy, Izx,
        // Izy) and (u0, diffusivity, luma) per pixel.
        let mut terms = vec![[0.0f32; 3]; n];
        let mut hessian = vec![[0.0f32; 5]; n];
        let mut anchor = vec![[0.0f32; 4]; n];
        for y in 0..h as i64 {
            for x in 0..w as i64 {
                let i = (y * w as i64 + x) as usize;
                let u0 = flow[i];
                let (qx, qy) = (x as f32 + 0.5 + u0[0], y as f32 + 0.5 + u0[1]);
                if inside_image(qx, qy, w, h) {
                    // (mean, difference) of the target at q + o and the template at p + o.
                    let pair = |ox: i64, oy: i64| {
                        let t = bilinear(target, w, h, qx + ox as f32, qy + oy as f32);
                        let s = at(template, w, h, x + ox, y + oy);
                        [0.5 * (t + s), t - s]
                    };
                    let (c, l, r, u, d) =
                        (pair(0, 0), pair(-1, 0), pair(1, 0), pair(0, -1), pair(0, 1));
                    let g = [0.5 * (r[0] - l[0]), 0.5 * (d[0] - u[0])];
                    let axx = 0.25 * (pair(2, 0)[0] - 2.0 * c[0] + pair(-2, 0)[0]);
                    let ayy = 0.25 * (pair(0, 2)[0] - 2.0 * c[0] + pair(0, -2)[0]);
                    let axy =
                        0.25 * (pair(1, 1)[0] - pair(-1, 1)[0] - pair(1, -1)[0] + pair(-1, -1)[0]);
                    let gz = [0.5 * (r[1] - l[1]), 0.5 * (d[1] - u[1])];
                    let sh = 1.0 / (axx * axx + 2.0 * axy * axy + ayy * ayy + zeta2).sqrt();
                    terms[i] = [g[0], g[1], c[1]];
                    hessian[i] = [axx * sh, axy * sh, ayy * sh, gz[0] * sh, gz[1] * sh];
                }
                let fx = at(&flow, w, h, x + 1, y);
                let fy = at(&flow, w, h, x, y + 1);
                let (dx, dy) = (
                    [fx[0] - u0[0], fx[1] - u0[1]],
                    [fy[0] - u0[0], fy[1] - u0[1]],
                );
                let grad2 = dx[0] * dx[0] + dx[1] * dx[1] + dy[0] * dy[0] + dy[1] * dy[1];
                anchor[i] = [u0[0], u0[1], 1.0 / (grad2 + eps_s2).sqrt(), template[i]];
            }
        }
        for _ in 0..params.variational_sweeps {
            for parity in 0..2u32 {
                for y in 0..h {
                    for x in 0..w {
                        if (x + y) % 2 != parity {
                            continue;
                        }
                        let i = (y * w + x) as usize;
                        let [gx, gy, iz] = terms[i];
                        let a = anchor[i];
                        let u = flow[i];
                        let du = [u[0] - a[0], u[1] - a[1]];
                        let r = iz + gx * du[0] + gy * du[1];
                        let phi = 1.0 / (r * r + eps_d2).sqrt();
                        let [hxx, hxy, hyy, hzx, hzy] = hessian[i];
                        let rg = [
                            hzx + hxx * du[0] + hxy * du[1],
                            hzy + hxy * du[0] + hyy * du[1],
                        ];
                        let psi = gamma / (rg[0] * rg[0] + rg[1] * rg[1] + eps_d2).sqrt();
                        let mut weight_sum = 0.0;
                        let mut nb = [0.0f32; 2];
                        let neighbours = [
                            (x > 0).then(|| i - 1),
                            (x + 1 < w).then(|| i + 1),
                            (y > 0).then(|| i - w as usize),
                            (y + 1 < h).then(|| i + w as usize),
                        ];
                        for j in neighbours.into_iter().flatten() {
                            let dc = a[3] - anchor[j][3];
                            let c = 1.0 / (1.0 + dc * dc * inv_edge);
                            let d = 0.5 * (a[2] + anchor[j][2]) * c * c;
                            weight_sum += d;
                            nb = [nb[0] + d * flow[j][0], nb[1] + d * flow[j][1]];
                        }
                        let alpha = params.variational_alpha;
                        let beta = VARIATIONAL_PROXIMITY * confidence[i];
                        let m00 = phi * gx * gx
                            + psi * (hxx * hxx + hxy * hxy)
                            + alpha * weight_sum
                            + beta;
                        let m01 = phi * gx * gy + psi * (hxx * hxy + hxy * hyy);
                        let m11 = phi * gy * gy
                            + psi * (hxy * hxy + hyy * hyy)
                            + alpha * weight_sum
                            + beta;
                        let gu0 = gx * a[0] + gy * a[1] - iz;
                        let hu0 = [hxx * a[0] + hxy * a[1] - hzx, hxy * a[0] + hyy * a[1] - hzy];
                        let rhs = [
                            phi * gx * gu0
                                + psi * (hxx * hu0[0] + hxy * hu0[1])
                                + alpha * nb[0]
                                + beta * init[i][0],
                            phi * gy * gu0
                                + psi * (hxy * hu0[0] + hyy * hu0[1])
                                + alpha * nb[1]
                                + beta * init[i][1],
                        ];
                        let det = m00 * m11 - m01 * m01;
                        if det <= 1e-12 {
                            continue;
                        }
                        let solved = [
                            (m11 * rhs[0] - m01 * rhs[1]) / det,
                            (m00 * rhs[1] - m01 * rhs[0]) / det,
                        ];
                        flow[i] = [
                            u[0] + VARIATIONAL_OMEGA * (solved[0] - u[0]),
                            u[1] + VARIATIONAL_OMEGA * (solved[1] - u[1]),
                        ];
                    }
                }
            }
        }
    }
    flow
}

/// flow_fb_check's plain forward–backward agreement exp(−(e/`fb_threshold`)²) of each final
/// flow with the opposite one, as the occlusion fill checks it, `[A→B, B→A]`: 1 where the match
/// leaves the image (no occlusion there), and below [`super::OCCLUDED_BELOW`] where the pixel
/// is occluded.
pub fn cpu_occlusion_check(
    flows: [&[[f32; 2]]; 2],
    w: u32,
    h: u32,
    fb_threshold: f32,
) -> [Vec<f32>; 2] {
    let idx = |x: i64, y: i64| (y * w as i64 + x) as usize;
    [0, 1].map(|d| {
        let (f, g) = (flows[d], flows[1 - d]);
        (0..h as i64)
            .flat_map(|y| (0..w as i64).map(move |x| (x, y)))
            .map(|(x, y)| {
                let v = f[idx(x, y)];
                let (qx, qy) = (x as f32 + 0.5 + v[0], y as f32 + 0.5 + v[1]);
                if !inside_image(qx, qy, w, h) {
                    return 1.0;
                }
                let (sx, sy) = (qx - 0.5, qy - 0.5);
                let (x0, y0) = (sx.floor(), sy.floor());
                let (ax, ay) = (sx - x0, sy - y0);
                let (x0, y0) = (x0 as i64, y0 as i64);
                let lerp = |p: [f32; 2], q: [f32; 2], t: f32| {
                    [p[0] + (q[0] - p[0]) * t, p[1] + (q[1] - p[1]) * t]
                };
                let top = lerp(at(g, w, h, x0, y0), at(g, w, h, x0 + 1, y0), ax);
                let bottom = lerp(at(g, w, h, x0, y0 + 1), at(g, w, h, x0 + 1, y0 + 1), ax);
                let back = lerp(top, bottom, ay);
                let e = (v[0] + back[0]).hypot(v[1] + back[1]) / fb_threshold;
                (-(e * e)).exp()
            })
            .collect()
    })
}

/// The occlusion fill of shaders/flow_occlusion_fill.wgsl after [`cpu_occlusion_check`] of both
/// directions: `[A→B, B→A]` filled, from the final flows and the RGBA colours of A and B, with
/// the GPU's order of directions and its tie rule. With `reliable_first` (the depth fill,
/// [`super::FlowParams::depth_fill`]) each direction also offers its first reliable pixel (check
/// at least [`super::FILL_RELIABLE_FROM`], match inside the image), and the nearest colour wins
/// with a reliable donor's distance lessened by [`super::FILL_RELIABLE_BONUS`].
pub fn cpu_occlusion_fill(
    flows: [&[[f32; 2]]; 2],
    colours: [&[[f32; 4]]; 2],
    w: u32,
    h: u32,
    fb_threshold: f32,
    reliable_first: bool,
) -> [Vec<[f32; 2]>; 2] {
    let radius = super::occlusion_fill_params(w, h).radius as i64;
    let idx = |x: i64, y: i64| (y * w as i64 + x) as usize;
    let checks = cpu_occlusion_check(flows, w, h, fb_threshold);
    let masks = checks.each_ref().map(|check| {
        check
            .iter()
            .map(|&c| c < super::OCCLUDED_BELOW)
            .collect::<Vec<_>>()
    });
    // The check is 1 where the match leaves the image; the GPU's consistency there is 0, and
    // such a pixel is no reliable donor.
    let reliables = [0, 1].map(|d| {
        (0..h as i64)
            .flat_map(|y| (0..w as i64).map(move |x| (x, y)))
            .map(|(x, y)| {
                let v = flows[d][idx(x, y)];
                let (qx, qy) = (x as f32 + 0.5 + v[0], y as f32 + 0.5 + v[1]);
                reliable_first
                    && inside_image(qx, qy, w, h)
                    && checks[d][idx(x, y)] >= super::FILL_RELIABLE_FROM
            })
            .collect::<Vec<_>>()
    });
    [0, 1].map(|d| {
        let (flow, colour, mask, reliable) = (flows[d], colours[d], &masks[d], &reliables[d]);
        let mut out = flow.to_vec();
        for y in 0..h as i64 {
            for x in 0..w as i64 {
                let i = idx(x, y);
                if !mask[i] {
                    continue;
                }
                let own = colour[i];
                // (score, flow) of the held donor: its colour distance, less the bonus of a
                // reliable one.
                let mut best: Option<(f32, [f32; 2])> = None;
                for (dx, dy) in [
                    (1, 0),
                    (-1, 0),
                    (0, 1),
                    (0, -1),
                    (1, 1),
                    (-1, -1),
                    (1, -1),
                    (-1, 1),
                ] {
                    let mut line = (1..=radius)
                        .map(|k| (x + dx * k, y + dy * k))
                        .take_while(|&(px, py)| {
                            px >= 0 && py >= 0 && px < w as i64 && py < h as i64
                        })
                        .map(|(px, py)| idx(px, py));
                    let first_reliable = line.clone().find(|&j| reliable[j]);
                    let first_clear = line.find(|&j| !mask[j]);
                    for (j, is_reliable) in [(first_reliable, true), (first_clear, false)] {
                        let Some(j) = j else { continue };
                        let c = colour[j];
                        let distance =
                            (c[0] - own[0]).abs() + (c[1] - own[1]).abs() + (c[2] - own[2]).abs();
                        // The shader's order of operations, so that ties fall alike.
                        let score = distance
                            - if is_reliable {
                                super::FILL_RELIABLE_BONUS
                            } else {
                                0.0
                            };
                        if best.is_none_or(|(b, _)| score < b) {
                            best = Some((score, flow[j]));
                        }
                    }
                }
                if let Some((_, v)) = best {
                    out[i] = v;
                }
            }
        }
        out
    })
}

/// The flat-area prior of flow_flat_cells, flow_flat_spread and flow_flat_apply on a
/// full-resolution `flow` (A's grid) with A's luma as the flow saw it: the same cells, sweeps,
/// tie rule and order of summation.
pub fn cpu_flat_prior(luma: &[f32], w: u32, h: u32, flow: &[[f32; 2]]) -> Vec<[f32; 2]> {
    let g = super::flat_grid(w, h);
    let (cw, ch, cell, margin) = (g.cells_w, g.cells_h, g.cell, g.margin);
    let at = |x: u32, y: u32| (y * w + x) as usize;
    let mut flat = vec![false; (cw * ch) as usize];
    let mut informs = vec![false; (cw * ch) as usize];
    let mut offer = vec![[0.0f32; 2]; (cw * ch) as usize];
    for cy in 0..ch {
        for cx in 0..cw {
            let (x0, y0) = (cx * cell, cy * cell);
            let (x1, y1) = ((x0 + cell).min(w), (y0 + cell).min(h));
            let first = luma[at(x0, y0)];
            let (ex0, ey0) = (x0.saturating_sub(margin), y0.saturating_sub(margin));
            let (ex1, ey1) = ((x1 + margin).min(w), (y1 + margin).min(h));
            let c = (cy * cw + cx) as usize;
            flat[c] = (ey0..ey1).all(|y| (ex0..ex1).all(|x| luma[at(x, y)] == first));
            let mut sum = [0.0f32; 2];
            for y in y0..y1 {
                let mut row = [0.0f32; 2];
                for x in x0..x1 {
                    row[0] += flow[at(x, y)][0];
                    row[1] += flow[at(x, y)][1];
                }
                sum[0] += row[0];
                sum[1] += row[1];
            }
            let n = ((x1 - x0) * (y1 - y0)) as f32;
            let m = [sum[0] / n, sum[1] / n];
            offer[c] = m;
            if !flat[c] {
                let length = (m[0] * m[0] + m[1] * m[1]).sqrt();
                let still = length <= super::FLAT_STILL;
                let along = if still {
                    [0.0, 0.0]
                } else {
                    [m[0] / length, m[1] / length]
                };
                let mut energy = 0.0f32;
                let mut weighted = [0.0f32; 2];
                for y in y0..y1 {
                    for x in x0..x1 {
                        let (xi, yi) = (x as i64, y as i64);
                        let grad = [
                            0.5 * (self::at(luma, w, h, xi + 1, yi)
                                - self::at(luma, w, h, xi - 1, yi)),
                            0.5 * (self::at(luma, w, h, xi, yi + 1)
                                - self::at(luma, w, h, xi, yi - 1)),
                        ];
                        let e = if still {
                            grad[0] * grad[0] + grad[1] * grad[1]
                        } else {
                            let d = grad[0] * along[0] + grad[1] * along[1];
                            d * d
                        };
                        energy += e;
                        let v = flow[at(x, y)];
                        weighted[0] += e * v[0];
                        weighted[1] += e * v[1];
                    }
                }
                informs[c] = energy >= g.seed_energy;
                if informs[c] {
                    offer[c] = [weighted[0] / energy, weighted[1] / energy];
                }
            }
        }
    }
    let mut state: Vec<Option<[f32; 2]>> = vec![None; (cw * ch) as usize];
    let norm = |v: [f32; 2]| v[0] * v[0] + v[1] * v[1];
    let sweep = |cells: &mut dyn Iterator<Item = usize>, state: &mut [Option<[f32; 2]>]| {
        let mut carry: Option<[f32; 2]> = None;
        for c in cells {
            if !flat[c] {
                carry = informs[c].then_some(offer[c]);
                continue;
            }
            if let Some(v) = carry {
                if state[c].is_none_or(|s| norm(v) < norm(s)) {
                    state[c] = Some(v);
                }
            }
            carry = state[c];
        }
    };
    for _ in 0..super::FLAT_SPREAD_ROUNDS {
        for y in 0..ch {
            let row = |x: u32| (y * cw + x) as usize;
            sweep(&mut (0..cw).map(row), &mut state);
            sweep(&mut (0..cw).rev().map(row), &mut state);
        }
        for x in 0..cw {
            let column = |y: u32| (y * cw + x) as usize;
            sweep(&mut (0..ch).map(column), &mut state);
            sweep(&mut (0..ch).rev().map(column), &mut state);
        }
    }
    // The pixel and its four neighbours all have luma `l` (a neighbour outside the image clamps
    // to the pixel itself).
    let interior_of = |x: u32, y: u32, l: f32| {
        let (xi, yi) = (x as i64, y as i64);
        luma[at(x, y)] == l
            && [(-1, 0), (1, 0), (0, -1), (0, 1)]
                .iter()
                .all(|&(dx, dy)| self::at(luma, w, h, xi + dx, yi + dy) == l)
    };
    // The reached flat cells one and two cells away along −x, +x, −y, +y, in the GPU's order.
    const OFFSETS: [(i64, i64); 8] = [
        (-1, 0),
        (1, 0),
        (0, -1),
        (0, 1),
        (-2, 0),
        (2, 0),
        (0, -2),
        (0, 2),
    ];
    let mut out = flow.to_vec();
    for cy in 0..ch {
        for cx in 0..cw {
            let c = (cy * cw + cx) as usize;
            let (x0, y0) = (cx * cell, cy * cell);
            let (x1, y1) = ((x0 + cell).min(w), (y0 + cell).min(h));
            if flat[c] {
                if let Some(v) = state[c] {
                    for y in y0..y1 {
                        for x in x0..x1 {
                            out[at(x, y)] = v;
                        }
                    }
                }
                continue;
            }
            let areas: Vec<(f32, [f32; 2])> = OFFSETS
                .iter()
                .filter_map(|&(dx, dy)| {
                    let (nx, ny) = (cx as i64 + dx, cy as i64 + dy);
                    if nx < 0 || ny < 0 || nx >= cw as i64 || ny >= ch as i64 {
                        return None;
                    }
                    let nc = (ny as u32 * cw + nx as u32) as usize;
                    let v = state[nc].filter(|_| flat[nc])?;
                    Some((luma[at(nx as u32 * cell, ny as u32 * cell)], v))
                })
                .collect();
            for y in y0..y1 {
                for x in x0..x1 {
                    let mut best: Option<[f32; 2]> = None;
                    for &(l, v) in &areas {
                        if best.is_none_or(|b| norm(v) < norm(b)) && interior_of(x, y, l) {
                            best = Some(v);
                        }
                    }
                    if let Some(v) = best {
                        out[at(x, y)] = v;
                    }
                }
            }
        }
    }
    out
}

/// The thin-structure search of flow_epipolar_search on a full-resolution `flow` (after
/// `cpu_epipolar`'s projection), with the lumas of its source and of the other view as the flow
/// saw them and the epipole `cpu_epipolar` estimated: the same patch, weights, candidates, order
/// and acceptance, in f32 like the GPU.
pub fn cpu_epipolar_search(
    template: &[f32],
    target: &[f32],
    w: u32,
    h: u32,
    flow: &[[f32; 2]],
    epipole: &Epipole,
) -> Vec<[f32; 2]> {
    let p = super::epipolar_params(w, h, 1.0);
    let mut out = flow.to_vec();
    if epipole.consistent < p.min_consistent as f64 {
        return out;
    }
    let e = epipole.point.map(|c| c as f32);
    let r = super::EPIPOLAR_SEARCH_RADIUS;
    let taps = ((2 * r + 1) * (2 * r + 1)) as f32;
    let inv = 1.0 / (2.0 * p.search_sigma * p.search_sigma);
    let scale = 1.0 / w.max(h) as f32;
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            let i = (y * w as i64 + x) as usize;
            let centre = template[i];
            let mut patch = Vec::with_capacity(taps as usize);
            let mut support = 0.0f32;
            for dy in -r..=r {
                for dx in -r..=r {
                    let v = at(template, w, h, x + dx, y + dy);
                    let wt = (-(v - centre) * (v - centre) * inv).exp();
                    patch.push((dx, dy, v, wt));
                    support += wt;
                }
            }
            if support >= p.search_support * taps {
                continue;
            }
            let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
            let (nx, ny) = ((px - 0.5 * w as f32) * scale, (py - 0.5 * h as f32) * scale);
            let (ddx, ddy) = (nx * e[2] - e[0], ny * e[2] - e[1]);
            let len = (ddx * ddx + ddy * ddy).sqrt();
            if len <= 1e-20 {
                continue;
            }
            let d = [ddx / len, ddy / len];
            let f0 = flow[i];
            // Absolute differences (the search's ranking) or squared ones (the refinement's).
            let patch_cost = |f: [f32; 2], squared: bool| {
                patch.iter().fold(0.0f32, |acc, &(dx, dy, v, wt)| {
                    let s = bilinear(target, w, h, px + f[0] + dx as f32, py + f[1] + dy as f32);
                    let r = s - v;
                    acc + wt * if squared { r * r } else { r.abs() }
                })
            };
            let cost = |f: [f32; 2]| patch_cost(f, false);
            let candidate = |step: f32| {
                let f = [f0[0] + step * d[0], f0[1] + step * d[1]];
                if inside_image(px + f[0], py + f[1], w, h) {
                    cost(f)
                } else {
                    f32::MAX
                }
            };
            let length = (f0[0] * f0[0] + f0[1] * f0[1]).sqrt();
            let steps = (((p.search_range * length).min(p.search_range_max)).ceil() as i32)
                .min(super::EPIPOLAR_SEARCH_MAX_STEPS);
            let own = cost(f0);
            let (mut best_cost, mut best_step) = (own, 0.0f32);
            for s in -steps..=steps {
                if s == 0 {
                    continue;
                }
                let c = candidate(s as f32);
                if c < best_cost {
                    (best_cost, best_step) = (c, s as f32);
                }
            }
            if best_step != 0.0 {
                let clearly_better =
                    best_cost.partial_cmp(&(p.search_gain * own)) == Some(std::cmp::Ordering::Less);
                if !clearly_better {
                    continue;
                }
                for half in [0.5f32, 0.25] {
                    let around = best_step;
                    for step in [around - half, around + half] {
                        let c = candidate(step);
                        if c < best_cost {
                            (best_cost, best_step) = (c, step);
                        }
                    }
                }
            }
            let refined = refine_step(&patch, target, w, h, [px, py], f0, d, best_step);
            let ssd = |step: f32| patch_cost([f0[0] + step * d[0], f0[1] + step * d[1]], true);
            if inside_image(
                px + f0[0] + refined * d[0],
                py + f0[1] + refined * d[1],
                w,
                h,
            ) && ssd(refined) < ssd(best_step)
            {
                best_step = refined;
            }
            if best_step != 0.0 {
                out[i] = [f0[0] + best_step * d[0], f0[1] + best_step * d[1]];
            }
        }
    }
    out
}

/// The search's sub-pixel refinement (flow_epipolar_search's `refine_step`): Gauss–Newton along
/// `d` from `start` on the patch's weighted squared differences, in the same f32 order.
#[allow(clippy::too_many_arguments)]
fn refine_step(
    patch: &[(i64, i64, f32, f32)],
    target: &[f32],
    w: u32,
    h: u32,
    p: [f32; 2],
    f0: [f32; 2],
    d: [f32; 2],
    start: f32,
) -> f32 {
    let mut step = start;
    let half_d = [0.5 * d[0], 0.5 * d[1]];
    for _ in 0..super::EPIPOLAR_REFINE_ITERATIONS {
        let f = [f0[0] + step * d[0], f0[1] + step * d[1]];
        let (mut num, mut den) = (0.0f32, 0.0f32);
        for &(dx, dy, v, wt) in patch {
            let (sx, sy) = (p[0] + f[0] + dx as f32, p[1] + f[1] + dy as f32);
            let residual = bilinear(target, w, h, sx, sy) - v;
            let slope = bilinear(target, w, h, sx + half_d[0], sy + half_d[1])
                - bilinear(target, w, h, sx - half_d[0], sy - half_d[1]);
            num += wt * slope * residual;
            den += wt * slope * slope;
        }
        // A NaN curvature stops it too, as on the GPU.
        if den.partial_cmp(&super::EPIPOLAR_REFINE_MIN_CURVATURE)
            != Some(std::cmp::Ordering::Greater)
        {
            break;
        }
        step = (step - num / den).clamp(start - 0.5, start + 0.5);
    }
    step
}

/// Epipole of a rigid pair's flow as `cpu_epipolar` estimated it: the homogeneous point
/// (normalised frame of shaders/shared/epipolar_params.wgsl, unit length, sign arbitrary) and
/// the share of the samples (every fourth pixel along both axes, of any length) within
/// `consistent_px` of their epipolar line.
#[derive(Clone, Copy, Debug)]
pub struct Epipole {
    pub point: [f64; 3],
    pub consistent: f64,
}

/// The epipolar aperture correction of flow_epipole and flow_epipolar_project on a
/// full-resolution `flow`, with the luma its source image had for the flow: the same sampling,
/// weights, rounds and thresholds, the sums in f64 (the GPU's are f32, per row segment, so the
/// two agree to rounding, and a vector at a threshold may fall either side). Returns the
/// corrected flow and the epipole, `None` where too few vectors move to estimate one (the flow
/// is then returned unchanged).
pub fn cpu_epipolar(
    luma: &[f32],
    w: u32,
    h: u32,
    flow: &[[f32; 2]],
) -> (Vec<[f32; 2]>, Option<Epipole>) {
    // The reference takes a full-resolution flow (LK at level 0).
    let p = super::epipolar_params(w, h, 1.0);
    let n = (w * h) as usize;
    let mut products = vec![[0.0f32; 4]; n];
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            let l = |dx: i64, dy: i64| at(luma, w, h, x + dx, y + dy);
            let gx = 0.125
                * ((l(1, -1) + 2.0 * l(1, 0) + l(1, 1)) - (l(-1, -1) + 2.0 * l(-1, 0) + l(-1, 1)));
            let gy = 0.125
                * ((l(-1, 1) + 2.0 * l(0, 1) + l(1, 1)) - (l(-1, -1) + 2.0 * l(0, -1) + l(1, -1)));
            products[(y * w as i64 + x) as usize] = [gx * gx, gx * gy, gy * gy, 0.0];
        }
    }
    let weights = window(super::EPIPOLAR_TENSOR_RADIUS, super::EPIPOLAR_TENSOR_SIGMA);
    let tensor = blur4(
        &blur4(&products, w, h, &weights, true),
        w,
        h,
        &weights,
        false,
    );
    let scale = 1.0 / w.max(h) as f64;
    let normalised = |x: u32, y: u32| {
        (
            (x as f64 + 0.5 - 0.5 * w as f64) * scale,
            (y as f64 + 0.5 - 0.5 * h as f64) * scale,
        )
    };
    let direction = |(px, py): (f64, f64), e: &[f64; 3]| {
        let (dx, dy) = (px * e[2] - e[0], py * e[2] - e[1]);
        let len = (dx * dx + dy * dy).sqrt();
        if len <= 1e-20 {
            (0.0, 0.0)
        } else {
            (dx / len, dy / len)
        }
    };
    let stride = super::EPIPOLAR_STRIDE;
    let samples = w.div_ceil(stride) as f64 * h.div_ceil(stride) as f64;
    let mut estimate: Option<Epipole> = None;
    for _ in 0..super::EPIPOLAR_ROUNDS {
        let mut m = [0.0f64; 6];
        let (mut moving, mut consistent) = (0.0f64, 0.0f64);
        for y in (0..h).step_by(stride as usize) {
            for x in (0..w).step_by(stride as usize) {
                let f = flow[(y * w + x) as usize];
                let (fx, fy) = (f[0] as f64, f[1] as f64);
                let len = (fx * fx + fy * fy).sqrt();
                let q = normalised(x, y);
                let long = len > p.min_flow as f64;
                let mut wt = len * len;
                if let Some(e) = &estimate {
                    let d = direction(q, &e.point);
                    let perp = (fx * d.1 - fy * d.0).abs();
                    if perp <= p.consistent_px as f64 {
                        consistent += 1.0;
                    }
                    let r = perp / p.scale_px as f64;
                    wt /= 1.0 + r * r;
                }
                if !long {
                    continue;
                }
                let (nx, ny) = (-fy / len, fx / len);
                let l = [nx, ny, -(nx * q.0 + ny * q.1)];
                for (k, (i, j)) in [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]
                    .into_iter()
                    .enumerate()
                {
                    m[k] += wt * l[i] * l[j];
                }
                moving += 1.0;
            }
        }
        if moving < (p.min_moving_share as f64 * samples).max(64.0) {
            return (flow.to_vec(), None);
        }
        let full = vec![m[0], m[1], m[2], m[1], m[3], m[4], m[2], m[4], m[5]];
        let v = crate::align::homography::smallest_eigenvector(full, 3);
        let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        estimate = Some(Epipole {
            point: [v[0] / len, v[1] / len, v[2] / len],
            consistent: if estimate.is_some() {
                consistent / samples
            } else {
                0.0
            },
        });
    }
    let e = estimate.expect("at least one round");
    if e.consistent < p.min_consistent as f64 {
        return (flow.to_vec(), Some(e));
    }
    let point = e.point.map(|c| c as f32);
    let mut out = flow.to_vec();
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let [txx, txy, tyy, _] = tensor[i];
            let tr = txx + tyy;
            let root = (0.25 * (txx - tyy) * (txx - tyy) + txy * txy)
                .max(0.0)
                .sqrt();
            let (l1, l2) = (0.5 * tr + root, 0.5 * tr - root);
            if l1 < p.min_tensor {
                continue;
            }
            let coherence = (l1 - l2) / (l1 + l2);
            if coherence * coherence < p.min_coherence {
                continue;
            }
            let q = normalised(x, y);
            let d = direction(q, &point.map(|c| c as f64));
            let d = (d.0 as f32, d.1 as f32);
            let f = flow[i];
            if (f[0] * d.1 - f[1] * d.0).abs() < p.min_perp {
                continue;
            }
            if !inside_image(x as f32 + 0.5 + f[0], y as f32 + 0.5 + f[1], w, h) {
                continue;
            }
            let td = (txx * d.0 + txy * d.1, txy * d.0 + tyy * d.1);
            let den = td.0 * d.0 + td.1 * d.1;
            if den < p.min_alignment * tr || den <= 0.0 {
                continue;
            }
            let s = (td.0 * f[0] + td.1 * f[1]) / den;
            let moved = [d.0 * s, d.1 * s];
            let step = ((moved[0] - f[0]).powi(2) + (moved[1] - f[1]).powi(2)).sqrt();
            if step > p.max_move {
                continue;
            }
            out[i] = moved;
        }
    }
    (out, Some(e))
}

//! Relative pose of two views with assumed intrinsics, for the parallax-preserving registration
//! (DESIGN §2.2): the essential matrix by the normalised 8-point algorithm inside RANSAC (fixed
//! seed, Sampson distance), its singular values enforced, the four (R, t) candidates of its
//! decomposition decided by cheirality, then a Levenberg–Marquardt refinement of (R, t) on the
//! Sampson residuals of the inliers. All in f64 on the host.
//!
//! Convention: a scene point seen along the calibrated ray `x_B = K⁻¹ p_B` (depth `Z_B`) in B
//! lies at `Z_A x_A = Z_B R x_B + t` in A's camera, so `x_Aᵀ E x_B = 0` with `E = [t]× R`, and
//! `H = K R K⁻¹` maps B's pixels to A's as the project's homographies do (`x_A ~ H·x_B`) for
//! points at infinity: it removes the rotation and leaves the parallax of the translation.

use glam::{DMat3, DVec2, DVec3};

use super::homography::{
    from_rows, jacobi_eigen, normaliser, rotation_from_vector, rotation_to_vector,
    smallest_eigenvector, solve, to_rows, Match, SplitMix, RANSAC_SEED,
};

/// Singular value decomposition of a 3×3 matrix, `a = U diag(σ) Vᵀ`, from the Jacobi
/// eigen-decomposition of `aᵀa`. σ is in decreasing order of magnitude; U and V are rotations
/// (determinant +1), so the last singular value carries the sign of `det a`. `None` when the rank
/// is below 2 (U is then not determined).
pub fn svd3(a: &DMat3) -> Option<(DMat3, DVec3, DMat3)> {
    let ata = to_rows(&(a.transpose() * *a));
    let (vals, vecs) = jacobi_eigen(ata.iter().flatten().copied().collect(), 3);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| vals[j].total_cmp(&vals[i]));
    let col = |k: usize| DVec3::new(vecs[k], vecs[3 + k], vecs[6 + k]);
    let v0 = col(order[0]).normalize();
    let v1 = (col(order[1]) - v0 * v0.dot(col(order[1]))).normalize();
    // Right-handed V: the third column follows from the first two.
    let v2 = v0.cross(v1);
    let (av0, av1) = (*a * v0, *a * v1);
    let s0 = av0.length();
    if !s0.is_finite() || s0 <= 0.0 {
        return None;
    }
    let u0 = av0 / s0;
    let w1 = av1 - u0 * u0.dot(av1);
    let s1 = w1.length();
    if s1.is_nan() || s1 <= 1e-12 * s0 {
        return None;
    }
    let u1 = w1 / s1;
    let u2 = u0.cross(u1);
    let s2 = u2.dot(*a * v2);
    Some((
        DMat3::from_cols(u0, u1, u2),
        DVec3::new(s0, s1, s2),
        DMat3::from_cols(v0, v1, v2),
    ))
}

/// `[t]×`, the matrix of the cross product `t × ·`.
pub fn skew(t: DVec3) -> DMat3 {
    from_rows([[0.0, -t.z, t.y], [t.z, 0.0, -t.x], [-t.y, t.x, 0.0]])
}

/// The essential matrix of a pose, `[t]× R`.
pub fn essential_from_pose(r: &DMat3, t: DVec3) -> DMat3 {
    skew(t) * *r
}

/// The nearest essential matrix (singular values (1, 1, 0)) to `e`, with its SVD factors.
fn enforce_essential(e: &DMat3) -> Option<(DMat3, DMat3, DMat3)> {
    let (u, _, v) = svd3(e)?;
    let d = DMat3::from_diagonal(DVec3::new(1.0, 1.0, 0.0));
    Some((u * d * v.transpose(), u, v))
}

/// Normalised 8-point algorithm on ≥ 8 calibrated correspondences `(x_B, x_A)` (rays' first two
/// coordinates, z = 1): Hartley normalisation of each side, the least-squares null vector of the
/// epipolar constraints, de-normalised and projected onto the essential matrices.
pub fn eight_point(pairs: &[(DVec2, DVec2)]) -> Option<DMat3> {
    if pairs.len() < 8 {
        return None;
    }
    let tb = normaliser(pairs.iter().map(|p| p.0));
    let ta = normaliser(pairs.iter().map(|p| p.1));
    let mut ata = vec![0.0; 81];
    for (b, a) in pairs {
        let b = tb * DVec3::new(b.x, b.y, 1.0);
        let a = ta * DVec3::new(a.x, a.y, 1.0);
        let row = [
            a.x * b.x,
            a.x * b.y,
            a.x * b.z,
            a.y * b.x,
            a.y * b.y,
            a.y * b.z,
            a.z * b.x,
            a.z * b.y,
            a.z * b.z,
        ];
        for i in 0..9 {
            for j in 0..9 {
                ata[i * 9 + j] += row[i] * row[j];
            }
        }
    }
    let v = smallest_eigenvector(ata, 9);
    let en = from_rows([[v[0], v[1], v[2]], [v[3], v[4], v[5]], [v[6], v[7], v[8]]]);
    let e = ta.transpose() * en * tb;
    if !e.is_finite() {
        return None;
    }
    enforce_essential(&e).map(|(e, _, _)| e)
}

/// Signed Sampson residual of `x_Aᵀ E x_B = 0` (calibrated units): its square is the first-order
/// squared distance of the correspondence (both images together) to the epipolar manifold.
pub fn sampson(e: &DMat3, b: DVec2, a: DVec2) -> f64 {
    let xb = DVec3::new(b.x, b.y, 1.0);
    let xa = DVec3::new(a.x, a.y, 1.0);
    let eb = *e * xb;
    let ea = e.transpose() * xa;
    let den = eb.x * eb.x + eb.y * eb.y + ea.x * ea.x + ea.y * ea.y;
    if den.is_nan() || den <= 1e-300 {
        return f64::INFINITY;
    }
    xa.dot(eb) / den.sqrt()
}

/// Depths `(Z_B, Z_A)` of the least-squares triangulation `Z_A x_A ≈ Z_B R x_B + t`; `None` for
/// (nearly) parallel rays, which carry no depth sign.
pub fn triangulate(r: &DMat3, t: DVec3, b: DVec2, a: DVec2) -> Option<(f64, f64)> {
    let p = *r * DVec3::new(b.x, b.y, 1.0);
    let q = DVec3::new(a.x, a.y, 1.0);
    // Normal equations of [p, −q]·(Z_B, Z_A) = −t.
    let (pp, pq, qq) = (p.dot(p), p.dot(q), q.dot(q));
    let det = pp * qq - pq * pq;
    if det.is_nan() || det <= 1e-12 * pp * qq {
        return None;
    }
    let (rb, ra) = (-p.dot(t), q.dot(t));
    Some(((qq * rb + pq * ra) / det, (pq * rb + pp * ra) / det))
}

/// Number of correspondences triangulated in front of both cameras.
fn in_front(r: &DMat3, t: DVec3, pairs: &[(DVec2, DVec2)]) -> usize {
    pairs
        .iter()
        .filter(|(b, a)| triangulate(r, t, *b, *a).is_some_and(|(zb, za)| zb > 0.0 && za > 0.0))
        .count()
}

/// The pose among the four decompositions of the essential matrix `e` that puts the most of
/// `pairs` in front of both cameras: (R, unit t, that count).
pub fn decompose(e: &DMat3, pairs: &[(DVec2, DVec2)]) -> Option<(DMat3, DVec3, usize)> {
    let (_, u, v) = enforce_essential(e)?;
    let w = from_rows([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]);
    let t = u.z_axis;
    let mut best: Option<(DMat3, DVec3, usize)> = None;
    for r in [u * w * v.transpose(), u * w.transpose() * v.transpose()] {
        for t in [t, -t] {
            let n = in_front(&r, t, pairs);
            if best.as_ref().is_none_or(|b| n > b.2) {
                best = Some((r, t, n));
            }
        }
    }
    best
}

/// A unit vector orthogonal to `t` and a second completing the basis.
fn tangent_basis(t: DVec3) -> (DVec3, DVec3) {
    let helper = if t.x.abs() < 0.6 { DVec3::X } else { DVec3::Y };
    let e1 = t.cross(helper).normalize();
    (e1, t.cross(e1))
}

fn pose_residuals(r: &DMat3, t: DVec3, pairs: &[(DVec2, DVec2)]) -> Vec<f64> {
    let e = essential_from_pose(r, t);
    pairs.iter().map(|(b, a)| sampson(&e, *b, *a)).collect()
}

/// The pose moved by `d`: R ← exp([d₀..₂]×)·R, t moved by d₃, d₄ in its tangent plane.
fn pose_step(r: &DMat3, t: DVec3, d: &[f64; 5]) -> (DMat3, DVec3) {
    let (e1, e2) = tangent_basis(t);
    (
        rotation_from_vector(DVec3::new(d[0], d[1], d[2])) * *r,
        (t + e1 * d[3] + e2 * d[4]).normalize(),
    )
}

/// `JᵀJ` (row-major 5×5) and `Jᵀr` of the Sampson residuals at (R, t), with a central-difference
/// Jacobian in [`pose_step`]'s parameters.
fn normal_equations(r: &DMat3, t: DVec3, pairs: &[(DVec2, DVec2)]) -> ([f64; 25], [f64; 5]) {
    let res = pose_residuals(r, t, pairs);
    let h = 1e-7;
    let mut jac = vec![[0.0f64; 5]; pairs.len()];
    for k in 0..5 {
        let mut d = [0.0; 5];
        d[k] = h;
        let (rp, tp) = pose_step(r, t, &d);
        d[k] = -h;
        let (rm, tm) = pose_step(r, t, &d);
        let (fp, fm) = (
            pose_residuals(&rp, tp, pairs),
            pose_residuals(&rm, tm, pairs),
        );
        for (i, row) in jac.iter_mut().enumerate() {
            row[k] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let mut jtj = [0.0f64; 25];
    let mut jtr = [0.0f64; 5];
    for (row, e) in jac.iter().zip(&res) {
        if !e.is_finite() || row.iter().any(|v| !v.is_finite()) {
            continue;
        }
        for a in 0..5 {
            jtr[a] += row[a] * e;
            for b in 0..5 {
                jtj[a * 5 + b] += row[a] * row[b];
            }
        }
    }
    (jtj, jtr)
}

/// Levenberg–Marquardt on the Sampson residuals of `pairs` over the 5 degrees of freedom of a
/// pose (see [`pose_step`]).
fn refine_pose(
    r0: &DMat3,
    t0: DVec3,
    pairs: &[(DVec2, DVec2)],
    iterations: usize,
) -> (DMat3, DVec3) {
    let (mut r, mut t) = (*r0, t0.normalize());
    let cost = |res: &[f64]| -> f64 { res.iter().map(|v| v * v).sum() };
    let mut c = cost(&pose_residuals(&r, t, pairs));
    let mut lambda = 1e-3;
    for _ in 0..iterations {
        let (jtj, jtr) = normal_equations(&r, t, pairs);
        let mut improved = false;
        for _ in 0..10 {
            let mut m = jtj;
            for a in 0..5 {
                m[a * 5 + a] += lambda * jtj[a * 5 + a].max(1e-12);
            }
            let Some(d) = solve(m.to_vec(), jtr.iter().map(|v| -v).collect(), 5) else {
                lambda *= 10.0;
                continue;
            };
            let d = [d[0], d[1], d[2], d[3], d[4]];
            let (rn, tn) = pose_step(&r, t, &d);
            let nc = cost(&pose_residuals(&rn, tn, pairs));
            if nc < c {
                let done = c - nc < 1e-12 * c;
                (r, t, c) = (rn, tn, nc);
                lambda = (lambda * 0.3).max(1e-9);
                improved = !done;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    (r, t)
}

/// A robust relative pose.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseFit {
    /// Rotation taking B's rays into A's camera.
    pub r: DMat3,
    /// Unit translation direction (A's camera frame), sign fixed by cheirality.
    pub t: DVec3,
    /// `inliers[i]`: match i is within the threshold of the epipolar geometry.
    pub inliers: Vec<bool>,
    /// Sampson distance of every match, in pixels.
    pub errors_px: Vec<f64>,
    /// RMS Sampson distance of the inliers (px).
    pub rms_px: f64,
    /// Inliers triangulated in front of both cameras.
    pub in_front: usize,
}

impl PoseFit {
    pub fn inlier_count(&self) -> usize {
        self.inliers.iter().filter(|&&b| b).count()
    }
    pub fn inlier_ratio(&self) -> f64 {
        self.inlier_count() as f64 / self.inliers.len().max(1) as f64
    }
}

/// The relative pose of B and A from pixel matches (`from` in B, `to` in A) with intrinsics
/// `k`: 8-point essential matrices in RANSAC (fixed seed, at most `iterations` samples, adaptive
/// stop at 99.9 % confidence, MSAC score on the Sampson distance with `threshold_px` converted
/// to calibrated units by the focal length), re-estimated on the inliers, decomposed by
/// cheirality, refined by Levenberg–Marquardt on the inliers and then on a tighter, robustly
/// scaled inlier set.
/// `None` when fewer than 8 matches fit any essential matrix.
pub fn ransac_pose(
    matches: &[Match],
    k: &DMat3,
    threshold_px: f64,
    iterations: u32,
) -> Option<PoseFit> {
    const SAMPLE: usize = 8;
    if matches.len() < SAMPLE {
        return None;
    }
    let focal = (k.x_axis.x * k.y_axis.y).abs().sqrt();
    let kinv = k.inverse();
    let calibrated = |p: DVec2| {
        let q = kinv * DVec3::new(p.x, p.y, 1.0);
        DVec2::new(q.x / q.z, q.y / q.z)
    };
    let pairs: Vec<(DVec2, DVec2)> = matches
        .iter()
        .map(|m| (calibrated(m.from), calibrated(m.to)))
        .collect();
    let thr = threshold_px / focal;
    let errors = |e: &DMat3| -> Vec<f64> {
        pairs
            .iter()
            .map(|(b, a)| sampson(e, *b, *a).abs())
            .collect()
    };
    let msac = |d: &[f64]| -> (f64, usize) {
        d.iter().fold((0.0, 0), |(c, n), &v| {
            if v <= thr {
                (c + v * v, n + 1)
            } else {
                (c + thr * thr, n)
            }
        })
    };
    let mut rng = SplitMix(RANSAC_SEED);
    let mut best: Option<(f64, DMat3)> = None;
    let mut needed = iterations as f64;
    let mut it = 0u32;
    let mut sample = Vec::with_capacity(SAMPLE);
    let mut idx = [0usize; SAMPLE];
    while (it as f64) < needed && it < iterations {
        it += 1;
        for k in 0..SAMPLE {
            loop {
                let c = rng.below(pairs.len());
                if !idx[..k].contains(&c) {
                    idx[k] = c;
                    break;
                }
            }
        }
        sample.clear();
        sample.extend(idx.iter().map(|&i| pairs[i]));
        let Some(e) = eight_point(&sample) else {
            continue;
        };
        let (cost, n) = msac(&errors(&e));
        if best.as_ref().is_none_or(|(bc, _)| cost < *bc) {
            best = Some((cost, e));
            let p_good = (n as f64 / pairs.len() as f64).powi(SAMPLE as i32);
            if p_good >= 1.0 {
                needed = 0.0;
            } else if p_good > 0.0 {
                needed = ((1.0 - 0.999f64).ln() / (1.0 - p_good).ln()).max(200.0);
            }
        }
    }
    let (_, mut e) = best?;
    let select = |d: &[f64]| -> Vec<(DVec2, DVec2)> {
        pairs
            .iter()
            .zip(d)
            .filter(|(_, v)| **v <= thr)
            .map(|(p, _)| *p)
            .collect()
    };
    // Linear re-estimate on all inliers of the best sample.
    let inl = select(&errors(&e));
    if inl.len() < SAMPLE {
        return None;
    }
    if let Some(e2) = eight_point(&inl) {
        if msac(&errors(&e2)).0 <= msac(&errors(&e)).0 {
            e = e2;
        }
    }
    let inl = select(&errors(&e));
    let (mut r, mut t, _) = decompose(&e, &inl)?;
    // Refine on the inliers, then again on those within 3 robust standard deviations of the
    // residuals (at least a quarter of the threshold): matches near the threshold are mostly
    // bad tracks that happen to lie close to their epipolar line, and bias a least-squares fit.
    let mut tight = thr;
    for _ in 0..3 {
        let d = errors(&essential_from_pose(&r, t));
        let inl: Vec<(DVec2, DVec2)> = pairs
            .iter()
            .zip(&d)
            .filter(|(_, v)| **v <= tight)
            .map(|(p, _)| *p)
            .collect();
        if inl.len() < SAMPLE {
            break;
        }
        (r, t) = refine_pose(&r, t, &inl, 30);
        let d = errors(&essential_from_pose(&r, t));
        let mut within: Vec<f64> = d.into_iter().filter(|v| *v <= thr).collect();
        within.sort_by(f64::total_cmp);
        let mad = within.get(within.len() / 2).copied().unwrap_or(thr);
        tight = (3.0 * 1.4826 * mad).clamp(0.25 * thr, thr);
    }
    let d = errors(&essential_from_pose(&r, t));
    let inl = select(&d);
    if inl.len() < SAMPLE {
        return None;
    }
    let front = in_front(&r, t, &inl);
    let inliers: Vec<bool> = d.iter().map(|v| *v <= thr).collect();
    let sq: f64 = d.iter().filter(|v| **v <= thr).map(|v| v * v).sum();
    Some(PoseFit {
        r,
        t,
        rms_px: (sq / inl.len() as f64).sqrt() * focal,
        errors_px: d.iter().map(|v| v * focal).collect(),
        inliers,
        in_front: front,
    })
}

/// Where the matches cannot tell a pan from a sideways step, keep it as parallax. A rotation
/// about the image-plane axis across the baseline (ẑ × t) shifts the image along the baseline
/// as the step does, and the epipolar geometry sees it only through second-order image motion
/// (and not at all for a scene of one or two planes). The pan component of R is tested against
/// zero by the cost increase of the constrained optimum (translation and the other rotation
/// components free), in units of the inliers' noise variance: a χ²₁ statistic. Below `min_chi2`
/// the constrained pose replaces the fit's (one linearised constrained Gauss–Newton step from the
/// optimum; inliers re-selected). Returns the statistic (infinite where it does not apply).
pub fn drop_weak_rotation(
    fit: &mut PoseFit,
    matches: &[Match],
    k: &DMat3,
    threshold_px: f64,
    min_chi2: f64,
) -> f64 {
    let focal = (k.x_axis.x * k.y_axis.y).abs().sqrt();
    let kinv = k.inverse();
    let calibrated = |p: DVec2| {
        let q = kinv * DVec3::new(p.x, p.y, 1.0);
        DVec2::new(q.x / q.z, q.y / q.z)
    };
    let all: Vec<(DVec2, DVec2)> = matches
        .iter()
        .map(|m| (calibrated(m.from), calibrated(m.to)))
        .collect();
    let pairs: Vec<(DVec2, DVec2)> = all
        .iter()
        .zip(&fit.inliers)
        .filter(|(_, ok)| **ok)
        .map(|(p, _)| *p)
        .collect();
    if pairs.len() < 8 {
        return f64::INFINITY;
    }
    let (jtj, _) = normal_equations(&fit.r, fit.t, &pairs);
    let Some(hinv) = invert(&jtj, 5) else {
        return f64::INFINITY;
    };
    // The pan: the rotation about the image-plane axis across the baseline's image direction,
    // ẑ × t, which shifts the image along the baseline as a sideways step does. Its marginal
    // variance is uᵀ (H⁻¹)_ωω u.
    let axis = DVec3::Z.cross(fit.t);
    if axis.length() < 0.2 {
        // Mostly forward motion: no pan mimics it.
        return f64::INFINITY;
    }
    let v = axis.normalize();
    let vv = [v.x, v.y, v.z];
    let var: f64 = (0..3)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .map(|(i, j)| vv[i] * hinv[i * 5 + j] * vv[j])
        .sum();
    let sse: f64 = pose_residuals(&fit.r, fit.t, &pairs)
        .iter()
        .map(|e| e * e)
        .sum();
    let noise = sse / (pairs.len() - 5) as f64;
    let b = -v.dot(rotation_to_vector(&fit.r));
    if var.is_nan() || noise.is_nan() || var <= 0.0 || noise <= 0.0 {
        return f64::INFINITY;
    }
    // Constraint C·δ = b with C = (vᵀ, 0, 0): δ = H⁻¹Cᵀ b / (C H⁻¹ Cᵀ), cost increase b² / (C H⁻¹ Cᵀ).
    let chi2 = b * b / var / noise;
    if chi2 >= min_chi2 {
        return chi2;
    }
    let c = [v.x, v.y, v.z, 0.0, 0.0];
    let mut d = [0.0f64; 5];
    for (i, di) in d.iter_mut().enumerate() {
        *di = (0..5).map(|j| hinv[i * 5 + j] * c[j]).sum::<f64>() * b / var;
    }
    let (r, t) = pose_step(&fit.r, fit.t, &d);
    let thr = threshold_px / focal;
    let e = essential_from_pose(&r, t);
    let d: Vec<f64> = all.iter().map(|(b, a)| sampson(&e, *b, *a).abs()).collect();
    let inl: Vec<(DVec2, DVec2)> = all
        .iter()
        .zip(&d)
        .filter(|(_, v)| **v <= thr)
        .map(|(p, _)| *p)
        .collect();
    if inl.len() < 8 {
        return chi2;
    }
    let sq: f64 = d.iter().filter(|v| **v <= thr).map(|v| v * v).sum();
    fit.r = r;
    fit.t = t;
    fit.in_front = in_front(&r, t, &inl);
    fit.inliers = d.iter().map(|v| *v <= thr).collect();
    fit.rms_px = (sq / inl.len() as f64).sqrt() * focal;
    fit.errors_px = d.iter().map(|v| v * focal).collect();
    chi2
}

/// Inverse of a row-major n×n matrix (Gauss–Jordan via [`solve`] on the unit vectors).
fn invert(m: &[f64], n: usize) -> Option<Vec<f64>> {
    let mut inv = vec![0.0; n * n];
    for c in 0..n {
        let mut e = vec![0.0; n];
        e[c] = 1.0;
        let x = solve(m.to_vec(), e, n)?;
        for r in 0..n {
            inv[r * n + c] = x[r];
        }
    }
    Some(inv)
}

/// MSAC cost of a fit in pixels: Σ min(d², threshold²) over all matches.
fn msac_px(fit: &PoseFit, threshold_px: f64) -> f64 {
    let t2 = threshold_px * threshold_px;
    fit.errors_px.iter().map(|d| (d * d).min(t2)).sum()
}

/// [`ransac_pose`] with the focal length searched too: the principal point at the image centre
/// and focal lengths from half to twice `prior` (17 log-spaced values, then a parabola through
/// the best and its neighbours in log f), scored by the MSAC cost in pixels. Two views fix the
/// focal length only through the perspective parts of the motion (a roll about the centre and a
/// sideways step fit any focal length), so the search keeps `prior` unless another value lowers
/// the cost by at least `min_chi2` times the inliers' noise variance (a likelihood-ratio test
/// for the one extra parameter: 10.8 is the 99.9 % point of χ²₁), and the minimum must lie
/// inside the range. Returns (focal, fit).
pub fn ransac_pose_focal(
    matches: &[Match],
    width: u32,
    height: u32,
    prior: f64,
    threshold_px: f64,
    iterations: u32,
    min_chi2: f64,
) -> Option<(f64, PoseFit)> {
    let fit_at = |f: f64| {
        let k = super::homography::intrinsics(width, height, f);
        ransac_pose(matches, &k, threshold_px, iterations).map(|fit| {
            let c = msac_px(&fit, threshold_px);
            (f, c, fit)
        })
    };
    const STEPS: i32 = 8;
    let grid: Vec<(f64, f64, PoseFit)> = (-STEPS..=STEPS)
        .filter_map(|i| fit_at(prior * 2f64.powf(i as f64 / STEPS as f64)))
        .collect();
    let at_prior = grid.iter().find(|g| g.0 == prior)?;
    // A likelihood-ratio test of "the focal length is not the prior" (one more parameter): the
    // cost must fall by `min_chi2` times the noise variance, estimated from the prior's inliers.
    let n = at_prior.2.inlier_count();
    let sse: f64 = at_prior
        .2
        .errors_px
        .iter()
        .zip(&at_prior.2.inliers)
        .filter(|(_, ok)| **ok)
        .map(|(d, _)| d * d)
        .sum();
    let variance = sse / (n.saturating_sub(5).max(1)) as f64;
    let (bi, best) = grid
        .iter()
        .enumerate()
        .min_by(|a, b| a.1 .1.total_cmp(&b.1 .1))?;
    if bi == 0 || bi + 1 == grid.len() || at_prior.1 - best.1 < min_chi2 * variance {
        return Some((prior, at_prior.2.clone()));
    }
    // Parabola through the three costs around the minimum, in log f.
    let (c0, c1, c2) = (grid[bi - 1].1, best.1, grid[bi + 1].1);
    let den = c0 - 2.0 * c1 + c2;
    let step = if den > 0.0 {
        (0.5 * (c0 - c2) / den).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    let refined = best.0 * 2f64.powf(step / STEPS as f64);
    match fit_at(refined) {
        Some((f, c, fit)) if c <= best.1 => Some((f, fit)),
        _ => Some((best.0, best.2.clone())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::align::homography::intrinsics;

    #[test]
    fn svd_reconstructs() {
        let a = from_rows([[0.3, -1.2, 2.0], [0.7, 0.1, -0.4], [-1.5, 0.9, 0.25]]);
        let (u, s, v) = svd3(&a).unwrap();
        let back = u * DMat3::from_diagonal(s) * v.transpose();
        assert!((back - a).to_cols_array().iter().all(|d| d.abs() < 1e-10));
        assert!((u.determinant() - 1.0).abs() < 1e-10);
        assert!((v.determinant() - 1.0).abs() < 1e-10);
        assert!(s.x >= s.y && s.y >= s.z.abs());
    }

    /// Synthetic matches: B's pixel (u, v) at depth z, A's camera rotated by `truth` and moved by
    /// `shift`; 30 % gross outliers (moved 3 to 10 px).
    fn synthetic(k: &DMat3, truth: &DMat3, shift: DVec3, seed: u64) -> Vec<Match> {
        let mut rng = SplitMix(seed);
        (0..300)
            .map(|_| {
                let u = (rng.next() % 3000) as f64 / 3000.0 * 320.0;
                let v = (rng.next() % 3000) as f64 / 3000.0 * 240.0;
                let z = [20.0, 10.0, 5.0, 3.4][rng.below(4)];
                let xb = k.inverse() * DVec3::new(u, v, 1.0) * z;
                let pa = *k * (*truth * xb + shift);
                let mut to = DVec2::new(pa.x / pa.z, pa.y / pa.z);
                if rng.below(10) < 3 {
                    let angle = rng.below(360) as f64 * std::f64::consts::PI / 180.0;
                    let length = 3.0 + rng.below(70) as f64 / 10.0;
                    to += DVec2::new(angle.cos(), angle.sin()) * length;
                }
                Match {
                    from: DVec2::new(u, v),
                    to,
                }
            })
            .collect()
    }

    #[test]
    fn pose_recovers_roll_and_pan_under_parallax() {
        let k = intrinsics(320, 240, 320.0);
        for (w, shift) in [
            (
                DVec3::new(0.0, 0.0, 2f64.to_radians()),
                DVec3::new(0.1, 0.0, 0.0),
            ),
            (
                DVec3::new(0.01, -0.02, 0.015),
                DVec3::new(-0.05, 0.02, 0.03),
            ),
        ] {
            let truth = rotation_from_vector(w);
            let m = synthetic(&k, &truth, shift, 7);
            let fit = ransac_pose(&m, &k, 1.0, 2000).unwrap();
            let err = rotation_to_vector(&(fit.r * truth.transpose()))
                .length()
                .to_degrees();
            eprintln!(
                "rotation error {err}°, inliers {} rms {} front {}",
                fit.inlier_count(),
                fit.rms_px,
                fit.in_front
            );
            assert!(err < 0.02, "rotation error {err}° for {w:?}");
            assert!(fit.t.dot(shift.normalize()) > 0.999, "{:?}", fit.t);
            assert!(fit.inlier_ratio() > 0.65 && fit.inlier_ratio() < 0.8);
            assert!(fit.in_front * 10 >= fit.inlier_count() * 9);
        }
    }
}

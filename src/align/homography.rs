//! Homography maths on the host, in f64: normalised DLT, RANSAC with a fixed seed, Gauss–Newton
//! refinement of the reprojection error, rotation helpers for the parallax-preserving model
//! (see [`super::essential`]), interpolation in t, and the homography file format.
//!
//! Convention (DESIGN §3): H maps B's pixel coordinates to A's, `x_A ~ H·x_B`, with (0, 0) the
//! top-left corner of the image (pixel (i, j) has its centre at (i + 0.5, j + 0.5)).

use std::path::Path;

use glam::{DMat3, DVec2, DVec3};

use crate::error::{Error, Result};
use crate::io::IoError;

/// A correspondence: the same scene point in B (`from`) and in A (`to`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Match {
    pub from: DVec2,
    pub to: DVec2,
}

/// Applies `h` to a point (`None` where it maps to infinity).
pub fn apply(h: &DMat3, p: DVec2) -> Option<DVec2> {
    let q = *h * DVec3::new(p.x, p.y, 1.0);
    if q.z.abs() < 1e-12 || !q.is_finite() {
        return None;
    }
    Some(DVec2::new(q.x / q.z, q.y / q.z))
}

/// Reprojection error of one match in pixels (infinite where H sends the point to infinity).
pub fn reprojection_error(h: &DMat3, m: &Match) -> f64 {
    apply(h, m.from).map_or(f64::INFINITY, |q| q.distance(m.to))
}

/// Builds a row-major matrix.
pub fn from_rows(r: [[f64; 3]; 3]) -> DMat3 {
    DMat3::from_cols_array_2d(&r).transpose()
}

/// Row-major entries.
pub fn to_rows(h: &DMat3) -> [[f64; 3]; 3] {
    h.transpose().to_cols_array_2d()
}

/// Scales `h` so that its largest entry has magnitude 1 and h22 ≥ 0 (a canonical form for files
/// and comparisons).
pub fn normalise(h: &DMat3) -> DMat3 {
    let r = to_rows(h);
    let m = r.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    if m == 0.0 {
        return *h;
    }
    let s = if r[2][2] < 0.0 { -1.0 / m } else { 1.0 / m };
    *h * s
}

/// Largest displacement of the four image corners under `h`, in pixels.
pub fn corner_displacement(h: &DMat3, width: u32, height: u32) -> f64 {
    corners(width, height)
        .iter()
        .map(|&c| apply(h, c).map_or(f64::INFINITY, |q| q.distance(c)))
        .fold(0.0, f64::max)
}

fn corners(width: u32, height: u32) -> [DVec2; 4] {
    let (w, h) = (width as f64, height as f64);
    [
        DVec2::new(0.0, 0.0),
        DVec2::new(w, 0.0),
        DVec2::new(w, h),
        DVec2::new(0.0, h),
    ]
}

/// Eigen-decomposition of a symmetric matrix by cyclic Jacobi rotations: (eigenvalues,
/// eigenvectors as columns of a row-major n×n array), unsorted. Small n only (≤ 9 here).
pub(crate) fn jacobi_eigen(mut a: Vec<f64>, n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut v = vec![0.0; n * n];
    for i in 0..n {
        v[i * n + i] = 1.0;
    }
    for _sweep in 0..60 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i * n + j] * a[i * n + j])
            .sum();
        let diag: f64 = (0..n).map(|i| a[i * n + i] * a[i * n + i]).sum();
        if off <= 1e-30 * diag.max(1e-300) {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[p * n + q];
                if apq.abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q * n + q] - a[p * n + p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let akp = a[k * n + p];
                    let akq = a[k * n + q];
                    a[k * n + p] = c * akp - s * akq;
                    a[k * n + q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let apk = a[p * n + k];
                    let aqk = a[q * n + k];
                    a[p * n + k] = c * apk - s * aqk;
                    a[q * n + k] = s * apk + c * aqk;
                }
                for k in 0..n {
                    let vkp = v[k * n + p];
                    let vkq = v[k * n + q];
                    v[k * n + p] = c * vkp - s * vkq;
                    v[k * n + q] = s * vkp + c * vkq;
                }
            }
        }
    }
    ((0..n).map(|i| a[i * n + i]).collect(), v)
}

/// The unit vector minimising `xᵀ M x` for a symmetric n×n `m`.
pub(crate) fn smallest_eigenvector(m: Vec<f64>, n: usize) -> Vec<f64> {
    let (vals, vecs) = jacobi_eigen(m, n);
    let k = (0..n)
        .min_by(|&i, &j| vals[i].total_cmp(&vals[j]))
        .expect("n > 0");
    (0..n).map(|r| vecs[r * n + k]).collect()
}

/// Hartley normalisation: translate the centroid to 0 and scale the mean distance to √2.
pub(crate) fn normaliser(points: impl Iterator<Item = DVec2> + Clone) -> DMat3 {
    let n = points.clone().count().max(1) as f64;
    let c = points.clone().fold(DVec2::ZERO, |a, p| a + p) / n;
    let d = points.map(|p| p.distance(c)).sum::<f64>() / n;
    let s = if d > 1e-12 {
        std::f64::consts::SQRT_2 / d
    } else {
        1.0
    };
    from_rows([[s, 0.0, -s * c.x], [0.0, s, -s * c.y], [0.0, 0.0, 1.0]])
}

/// Normalised DLT through ≥ 4 matches (least squares for more). `None` when degenerate.
pub fn dlt(matches: &[Match]) -> Option<DMat3> {
    if matches.len() < 4 {
        return None;
    }
    let tf = normaliser(matches.iter().map(|m| m.from));
    let tt = normaliser(matches.iter().map(|m| m.to));
    let mut ata = vec![0.0; 81];
    for m in matches {
        let p = tf * DVec3::new(m.from.x, m.from.y, 1.0);
        let q = tt * DVec3::new(m.to.x, m.to.y, 1.0);
        let (x, y) = (p.x / p.z, p.y / p.z);
        let (u, v) = (q.x / q.z, q.y / q.z);
        let rows = [
            [-x, -y, -1.0, 0.0, 0.0, 0.0, u * x, u * y, u],
            [0.0, 0.0, 0.0, -x, -y, -1.0, v * x, v * y, v],
        ];
        for r in &rows {
            for i in 0..9 {
                for j in 0..9 {
                    ata[i * 9 + j] += r[i] * r[j];
                }
            }
        }
    }
    let h = smallest_eigenvector(ata, 9);
    let hn = from_rows([[h[0], h[1], h[2]], [h[3], h[4], h[5]], [h[6], h[7], h[8]]]);
    let full = tt.inverse() * hn * tf;
    let det = full.determinant();
    (det.is_finite() && det.abs() > 1e-12 * frobenius(&full).powi(3)).then(|| normalise(&full))
}

fn frobenius(h: &DMat3) -> f64 {
    to_rows(h)
        .iter()
        .flatten()
        .map(|v| v * v)
        .sum::<f64>()
        .sqrt()
}

/// A small deterministic generator (SplitMix64): RANSAC must give the same answer every run.
pub(crate) struct SplitMix(pub(crate) u64);

impl SplitMix {
    pub(crate) fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    pub(crate) fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// The fixed seed of every RANSAC run.
pub const RANSAC_SEED: u64 = 0x0063_6c6f_7365_7570;

/// Result of a robust fit.
#[derive(Clone, Debug, PartialEq)]
pub struct RobustFit {
    pub h: DMat3,
    /// `inliers[i]`: match i is within the threshold of `h`.
    pub inliers: Vec<bool>,
    /// Root-mean-square reprojection error over the inliers (px).
    pub rms: f64,
}

impl RobustFit {
    pub fn inlier_count(&self) -> usize {
        self.inliers.iter().filter(|&&b| b).count()
    }
    pub fn inlier_ratio(&self) -> f64 {
        self.inlier_count() as f64 / self.inliers.len().max(1) as f64
    }
}

fn classify(h: &DMat3, matches: &[Match], threshold: f64) -> (Vec<bool>, usize, f64) {
    let mut inl = Vec::with_capacity(matches.len());
    let (mut n, mut sq) = (0usize, 0.0f64);
    for m in matches {
        let e = reprojection_error(h, m);
        let ok = e <= threshold;
        if ok {
            n += 1;
            sq += e * e;
        }
        inl.push(ok);
    }
    (inl, n, sq)
}

/// 4-point normalised DLT in RANSAC (fixed seed), then least squares on the inliers: DLT and
/// Gauss–Newton on the reprojection error, re-classifying once. `threshold` in pixels.
pub fn ransac_homography(matches: &[Match], threshold: f64, iterations: u32) -> Option<RobustFit> {
    if matches.len() < 4 {
        return None;
    }
    let mut rng = SplitMix(RANSAC_SEED);
    let mut best: Option<(usize, f64, DMat3)> = None;
    let mut needed = iterations as f64;
    let mut it = 0u32;
    while (it as f64) < needed && it < iterations {
        it += 1;
        let mut idx = [0usize; 4];
        for k in 0..4 {
            loop {
                let c = rng.below(matches.len());
                if !idx[..k].contains(&c) {
                    idx[k] = c;
                    break;
                }
            }
        }
        let sample: Vec<Match> = idx.iter().map(|&i| matches[i]).collect();
        let Some(h) = dlt(&sample) else { continue };
        let (_, n, sq) = classify(&h, matches, threshold);
        let better = best
            .as_ref()
            .is_none_or(|(bn, bsq, _)| n > *bn || (n == *bn && sq < *bsq));
        if better {
            best = Some((n, sq, h));
            // Adaptive stop at 99.9 % confidence of having drawn one all-inlier sample.
            let w = n as f64 / matches.len() as f64;
            let p_good = w.powi(4);
            if p_good >= 1.0 {
                needed = 0.0;
            } else if p_good > 0.0 {
                needed = ((1.0 - 0.999f64).ln() / (1.0 - p_good).ln()).max(50.0);
            }
        }
    }
    let (_, _, mut h) = best?;
    for _ in 0..2 {
        let (inl, n, _) = classify(&h, matches, threshold);
        if n < 4 {
            break;
        }
        let inliers: Vec<Match> = matches
            .iter()
            .zip(&inl)
            .filter(|(_, &ok)| ok)
            .map(|(m, _)| *m)
            .collect();
        if let Some(lsq) = dlt(&inliers) {
            h = gauss_newton(&lsq, &inliers, 10);
        }
    }
    let (inliers, n, sq) = classify(&h, matches, threshold);
    Some(RobustFit {
        h,
        inliers,
        rms: if n > 0 {
            (sq / n as f64).sqrt()
        } else {
            f64::NAN
        },
    })
}

/// Solves `a x = b` (n×n, row-major) by Gaussian elimination with partial pivoting.
pub(crate) fn solve(mut a: Vec<f64>, mut b: Vec<f64>, n: usize) -> Option<Vec<f64>> {
    for col in 0..n {
        let piv =
            (col..n).max_by(|&i, &j| a[i * n + col].abs().total_cmp(&a[j * n + col].abs()))?;
        if a[piv * n + col].abs() < 1e-300 {
            return None;
        }
        if piv != col {
            for k in 0..n {
                a.swap(piv * n + k, col * n + k);
            }
            b.swap(piv, col);
        }
        for r in col + 1..n {
            let f = a[r * n + col] / a[col * n + col];
            for k in col..n {
                a[r * n + k] -= f * a[col * n + k];
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r * n + k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r * n + r];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Gauss–Newton on the sum of squared reprojection errors, in Hartley-normalised coordinates
/// (both sides) for conditioning, with h22 fixed to 1 (8 parameters).
fn gauss_newton(h0: &DMat3, matches: &[Match], iterations: usize) -> DMat3 {
    let tf = normaliser(matches.iter().map(|m| m.from));
    let tt = normaliser(matches.iter().map(|m| m.to));
    let hn = tt * *h0 * tf.inverse();
    let r = to_rows(&hn);
    if r[2][2].abs() < 1e-9 {
        return *h0;
    }
    let mut p: Vec<f64> = r.iter().flatten().map(|v| v / r[2][2]).take(8).collect();
    let pts: Vec<(DVec2, DVec2)> = matches
        .iter()
        .map(|m| {
            let a = tf * DVec3::new(m.from.x, m.from.y, 1.0);
            let b = tt * DVec3::new(m.to.x, m.to.y, 1.0);
            (DVec2::new(a.x, a.y), DVec2::new(b.x, b.y))
        })
        .collect();
    let cost = |p: &[f64]| -> f64 {
        pts.iter()
            .map(|(s, d)| {
                let w = p[6] * s.x + p[7] * s.y + 1.0;
                let u = (p[0] * s.x + p[1] * s.y + p[2]) / w;
                let v = (p[3] * s.x + p[4] * s.y + p[5]) / w;
                (u - d.x).powi(2) + (v - d.y).powi(2)
            })
            .sum()
    };
    let mut c = cost(&p);
    for _ in 0..iterations {
        let mut jtj = vec![0.0; 64];
        let mut jtr = [0.0; 8];
        for (s, d) in &pts {
            let w = p[6] * s.x + p[7] * s.y + 1.0;
            let u = (p[0] * s.x + p[1] * s.y + p[2]) / w;
            let v = (p[3] * s.x + p[4] * s.y + p[5]) / w;
            let ju = [
                s.x / w,
                s.y / w,
                1.0 / w,
                0.0,
                0.0,
                0.0,
                -u * s.x / w,
                -u * s.y / w,
            ];
            let jv = [
                0.0,
                0.0,
                0.0,
                s.x / w,
                s.y / w,
                1.0 / w,
                -v * s.x / w,
                -v * s.y / w,
            ];
            for (j, r) in [(ju, u - d.x), (jv, v - d.y)] {
                for a in 0..8 {
                    jtr[a] += j[a] * r;
                    for b in 0..8 {
                        jtj[a * 8 + b] += j[a] * j[b];
                    }
                }
            }
        }
        let Some(step) = solve(jtj, jtr.iter().map(|v| -v).collect(), 8) else {
            break;
        };
        let next: Vec<f64> = p.iter().zip(&step).map(|(a, b)| a + b).collect();
        let nc = cost(&next);
        if nc.partial_cmp(&c) != Some(std::cmp::Ordering::Less) {
            break;
        }
        let done = (c - nc) < 1e-14 * c.max(1e-30);
        p = next;
        c = nc;
        if done {
            break;
        }
    }
    let hn = from_rows([[p[0], p[1], p[2]], [p[3], p[4], p[5]], [p[6], p[7], 1.0]]);
    normalise(&(tt.inverse() * hn * tf))
}

/// Intrinsics assumed for the rotation model: principal point at the image centre, focal
/// length `focal` in pixels.
pub fn intrinsics(width: u32, height: u32, focal: f64) -> DMat3 {
    from_rows([
        [focal, 0.0, width as f64 / 2.0],
        [0.0, focal, height as f64 / 2.0],
        [0.0, 0.0, 1.0],
    ])
}

/// Rotation matrix of the rotation vector `w` (axis × angle), Rodrigues' formula.
pub fn rotation_from_vector(w: DVec3) -> DMat3 {
    let theta = w.length();
    if theta < 1e-15 {
        return DMat3::IDENTITY;
    }
    let k = w / theta;
    let kx = from_rows([[0.0, -k.z, k.y], [k.z, 0.0, -k.x], [-k.y, k.x, 0.0]]);
    DMat3::IDENTITY + kx * theta.sin() + kx * kx * (1.0 - theta.cos())
}

/// Rotation vector of a rotation matrix (inverse of [`rotation_from_vector`], angle < π).
pub fn rotation_to_vector(r: &DMat3) -> DVec3 {
    let m = to_rows(r);
    let cos = ((m[0][0] + m[1][1] + m[2][2] - 1.0) / 2.0).clamp(-1.0, 1.0);
    let theta = cos.acos();
    let axis = DVec3::new(m[2][1] - m[1][2], m[0][2] - m[2][0], m[1][0] - m[0][1]);
    if theta < 1e-12 {
        return axis * 0.5;
    }
    axis * (theta / (2.0 * theta.sin()))
}

/// The registration at view time t, for view synthesis: maps pixel coordinates of the view at
/// t to A's (registered) coordinates, with `homography_at(h, 0) = I` (t = 0 frames as A) and
/// `homography_at(h, 1) = h` (t = 1 frames as B). The four image corners move linearly in t
/// between their positions under I and under h, and the homography through them is returned, so
/// the result is defined for any H (and for t outside [0, 1], extrapolating), degrades gracefully
/// and is close to the rotation by t·θ for a rotation homography.
pub fn homography_at(h: &DMat3, t: f64, width: u32, height: u32) -> DMat3 {
    if t == 0.0 {
        return DMat3::IDENTITY;
    }
    if t == 1.0 {
        return *h;
    }
    let matches: Vec<Match> = corners(width, height)
        .iter()
        .filter_map(|&c| {
            apply(h, c).map(|q| Match {
                from: c,
                to: c + (q - c) * t,
            })
        })
        .collect();
    if matches.len() < 4 {
        return DMat3::IDENTITY;
    }
    dlt(&matches).unwrap_or(DMat3::IDENTITY)
}

/// Reads a homography file: 9 numbers, whitespace-separated, row-major (line breaks optional).
/// Errors (one line naming the file): unreadable, not exactly 9 finite numbers, or singular.
pub fn read_homography(path: &Path) -> Result<DMat3> {
    let text = std::fs::read_to_string(path).map_err(|cause| IoError::Read {
        path: path.to_path_buf(),
        cause,
    })?;
    parse_homography(&text).map_err(|m| Error::Invalid(format!("'{}': {m}", path.display())))
}

/// Parses the text of a homography file (see [`read_homography`]).
pub fn parse_homography(text: &str) -> std::result::Result<DMat3, String> {
    let mut v = Vec::with_capacity(9);
    for tok in text.split_whitespace() {
        let x: f64 = tok
            .parse()
            .map_err(|_| format!("'{tok}' is not a number (expected 9 numbers, row-major 3x3)"))?;
        if !x.is_finite() {
            return Err(format!("'{tok}' is not finite"));
        }
        v.push(x);
    }
    if v.len() != 9 {
        return Err(format!(
            "expected 9 numbers (a row-major 3x3 homography), found {}",
            v.len()
        ));
    }
    let h = from_rows([[v[0], v[1], v[2]], [v[3], v[4], v[5]], [v[6], v[7], v[8]]]);
    let scale = frobenius(&h);
    if scale == 0.0 || h.determinant().abs() <= 1e-10 * scale.powi(3) {
        return Err("the homography is singular".into());
    }
    Ok(h)
}

/// Writes `h` row-major, one row per line, atomically.
pub fn write_homography(path: &Path, h: &DMat3) -> Result<()> {
    let r = to_rows(h);
    let text: String = r
        .iter()
        .map(|row| format!("{:.12e} {:.12e} {:.12e}\n", row[0], row[1], row[2]))
        .collect();
    crate::io::write_bytes_atomic(path, text.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dlt_recovers_exact_homography() {
        let h = from_rows([[1.02, 0.05, 3.0], [-0.04, 0.98, -2.0], [1e-4, -5e-5, 1.0]]);
        let m: Vec<Match> = [
            (10.0, 20.0),
            (300.0, 15.0),
            (290.0, 200.0),
            (5.0, 230.0),
            (150.0, 120.0),
        ]
        .iter()
        .map(|&(x, y)| {
            let p = DVec2::new(x, y);
            Match {
                from: p,
                to: apply(&h, p).unwrap(),
            }
        })
        .collect();
        let e = dlt(&m).unwrap();
        for mm in &m {
            assert!(reprojection_error(&e, mm) < 1e-8);
        }
    }

    #[test]
    fn rotation_vector_round_trip() {
        let w = DVec3::new(0.01, -0.03, 0.02);
        let r = rotation_from_vector(w);
        assert!((rotation_to_vector(&r) - w).length() < 1e-12);
    }

    #[test]
    fn interpolation_ends() {
        let h = from_rows([[1.0, 0.02, 3.0], [-0.02, 1.0, 1.0], [0.0, 0.0, 1.0]]);
        assert_eq!(homography_at(&h, 0.0, 64, 48), DMat3::IDENTITY);
        let half = homography_at(&h, 0.5, 64, 48);
        let p = DVec2::new(64.0, 48.0);
        let full = apply(&h, p).unwrap();
        assert!((apply(&half, p).unwrap() - (p + (full - p) * 0.5)).length() < 1e-9);
    }
}

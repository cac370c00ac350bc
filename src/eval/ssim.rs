//! SSIM (Wang et al. 2004) exactly as scikit-image computes it with the settings papers use:
//! `structural_similarity(a, b, channel_axis=2, data_range=255, gaussian_weights=True,
//! sigma=1.5, use_sample_covariance=False)` on 8-bit RGB.

use crate::io::quantise8;
use crate::types::Image;

const SIGMA: f64 = 1.5;
/// scipy's `gaussian_filter` radius, `int(truncate * sigma + 0.5)` with skimage's truncate 3.5.
const RADIUS: usize = 5;
const TAPS: usize = 2 * RADIUS + 1;
const K1: f64 = 0.01;
const K2: f64 = 0.03;
const DATA_RANGE: f64 = 255.0;

/// The normalised 11-tap Gaussian, built like scipy's `_gaussian_kernel1d`.
fn gaussian_taps() -> [f64; TAPS] {
    let mut taps = [0.0; TAPS];
    for (i, t) in taps.iter_mut().enumerate() {
        let x = i as f64 - RADIUS as f64;
        *t = (-0.5 / (SIGMA * SIGMA) * x * x).exp();
    }
    let sum: f64 = taps.iter().sum();
    taps.map(|t| t / sum)
}

/// Mean SSIM over the RGB channels of the 8-bit quantised images (alpha ignored), matching
/// scikit-image (see the module docs) to floating-point rounding.
///
/// scikit-image filters the whole image with `mode='reflect'` and then crops a border of
/// `(11 - 1) / 2 = 5` pixels before averaging the SSIM map. The 11-tap window of every pixel that
/// survives the crop lies inside the image, so the reflection never reaches the result and only
/// that interior is computed here.
///
/// Returns NaN when either side is shorter than the 11-pixel window (scikit-image raises an
/// error there).
///
/// # Panics
/// If the sizes of `a` and `b` differ.
pub fn ssim(a: &Image, b: &Image) -> f64 {
    assert!(
        (a.width, a.height) == (b.width, b.height),
        "ssim: size mismatch {}x{} vs {}x{}",
        a.width,
        a.height,
        b.width,
        b.height
    );
    let (w, h) = (a.width as usize, a.height as usize);
    if w < TAPS || h < TAPS {
        return f64::NAN;
    }
    let taps = gaussian_taps();
    let total: f64 = (0..3)
        .map(|c| {
            let x: Vec<f64> = a.pixels.iter().map(|p| quantise8(p[c]) as f64).collect();
            let y: Vec<f64> = b.pixels.iter().map(|p| quantise8(p[c]) as f64).collect();
            channel_ssim(&x, &y, w, h, &taps)
        })
        .sum();
    total / 3.0
}

/// Mean of the cropped SSIM map of one channel.
fn channel_ssim(x: &[f64], y: &[f64], w: usize, h: usize, taps: &[f64; TAPS]) -> f64 {
    let vw = w - 2 * RADIUS; // width of the interior that survives the crop
    let vh = h - 2 * RADIUS;

    // Horizontal pass over every row (the vertical pass needs the rows above and below the
    // interior), for the five moments at once so each input is read once.
    let mut rows = vec![[0.0f64; 5]; vw * h];
    for r in 0..h {
        let xr = &x[r * w..(r + 1) * w];
        let yr = &y[r * w..(r + 1) * w];
        for (i, out) in rows[r * vw..(r + 1) * vw].iter_mut().enumerate() {
            let mut m = [0.0f64; 5];
            for (k, &t) in taps.iter().enumerate() {
                let (xv, yv) = (xr[i + k], yr[i + k]);
                m[0] += t * xv;
                m[1] += t * yv;
                m[2] += t * xv * xv;
                m[3] += t * yv * yv;
                m[4] += t * xv * yv;
            }
            *out = m;
        }
    }

    let c1 = (K1 * DATA_RANGE).powi(2);
    let c2 = (K2 * DATA_RANGE).powi(2);
    let mut sum = 0.0f64;
    let mut col = vec![[0.0f64; 5]; vw];
    for r in 0..vh {
        col.iter_mut().for_each(|m| *m = [0.0; 5]);
        for (k, &t) in taps.iter().enumerate() {
            let src = &rows[(r + k) * vw..(r + k + 1) * vw];
            for (acc, s) in col.iter_mut().zip(src) {
                for j in 0..5 {
                    acc[j] += t * s[j];
                }
            }
        }
        for &[ux, uy, uxx, uyy, uxy] in &col {
            // Population (not sample) covariance: use_sample_covariance=False.
            let vx = uxx - ux * ux;
            let vy = uyy - uy * uy;
            let vxy = uxy - ux * uy;
            let num = (2.0 * ux * uy + c1) * (2.0 * vxy + c2);
            let den = (ux * ux + uy * uy + c1) * (vx + vy + c2);
            sum += num / den;
        }
    }
    sum / (vw * vh) as f64
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A deterministic 8-bit pattern reproduced in Python for the reference values below:
    /// `v = (x*x*3 + y*7 + x*y*5 + c*50 + seed*31) % 256` per channel `c`, as f32 `v / 255`.
    pub(crate) fn pattern(w: u32, h: u32, seed: u32) -> Image {
        let mut img = Image::filled(w, h, [0.0, 0.0, 0.0, 1.0]);
        for y in 0..h {
            for x in 0..w {
                let v = |c: u32| {
                    ((x * x * 3 + y * 7 + x * y * 5 + c * 50 + seed * 31) % 256) as f32 / 255.0
                };
                img.set(x, y, [v(0), v(1), v(2), 1.0]);
            }
        }
        img
    }

    /// A smooth image and a noisy version of it, closer to real comparisons than `pattern`.
    pub(crate) fn smooth_pair(w: u32, h: u32) -> (Image, Image) {
        let mut a = Image::filled(w, h, [0.0, 0.0, 0.0, 1.0]);
        let mut b = a.clone();
        for y in 0..h {
            for x in 0..w {
                // A triangle wave: smooth ramps in integers, so numpy reproduces it bit for bit.
                let base = |c: u32| {
                    let t = ((x * 3 + y * 2 + c * 40) % 512) as i32;
                    if t < 256 {
                        t
                    } else {
                        511 - t
                    }
                };
                let noise = |c: u32| ((x * 13 + y * 29 + c * 7) % 11) as i32 - 5;
                let av = [0, 1, 2].map(|c| base(c) as f32 / 255.0);
                let bv = [0, 1, 2].map(|c| (base(c) + noise(c)).clamp(0, 255) as f32 / 255.0);
                a.set(x, y, [av[0], av[1], av[2], 1.0]);
                b.set(x, y, [bv[0], bv[1], bv[2], 1.0]);
            }
        }
        (a, b)
    }

    #[test]
    fn taps_are_normalised_and_symmetric() {
        let t = gaussian_taps();
        assert!((t.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        for i in 0..TAPS {
            assert_eq!(t[i], t[TAPS - 1 - i]);
        }
    }

    #[test]
    fn identical_is_one_and_small_is_nan() {
        let a = pattern(20, 15, 0);
        assert!((ssim(&a, &a) - 1.0).abs() < 1e-12);
        let s = pattern(10, 40, 0);
        assert!(ssim(&s, &s).is_nan());
    }

    #[test]
    fn symmetric_and_ignores_alpha() {
        let a = pattern(24, 17, 0);
        let mut b = pattern(24, 17, 1);
        assert!((ssim(&a, &b) - ssim(&b, &a)).abs() < 1e-12);
        let before = ssim(&a, &b);
        b.pixels.iter_mut().for_each(|p| p[3] = 0.2);
        assert_eq!(ssim(&a, &b), before);
    }

    #[test]
    fn matches_scikit_image() {
        // Reference values from scikit-image 0.26.0 (see the module docs for the call) on the
        // same images generated in numpy.
        let cases = [
            (pattern(37, 23, 0), pattern(37, 23, 1), REF_PATTERN),
            (smooth_pair(64, 48).0, smooth_pair(64, 48).1, REF_SMOOTH),
        ];
        for (a, b, reference) in cases {
            let s = ssim(&a, &b);
            assert!(
                (s - reference).abs() < 1e-6,
                "ours {s}, skimage {reference}"
            );
        }
    }

    const REF_PATTERN: f64 = 0.36050259734623086;
    const REF_SMOOTH: f64 = 0.9208554026118811;
}

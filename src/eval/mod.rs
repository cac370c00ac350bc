//! Accuracy metrics for `closeup eval` and the CPU baselines the pipeline is compared against.
//!
//! Image metrics work on 8-bit quantised RGB (`round(clamp(v, 0, 1) * 255)`, alpha ignored), i.e.
//! on exactly what the PNG files hold, so the numbers agree with tools run on those files
//! (scikit-image, ImageMagick, ...).
//!
//! Size mismatches between the arguments of any function here are programming errors and panic;
//! the CLI checks sizes of user inputs before it gets here.

mod baselines;
pub mod scene_eval;
mod ssim;

pub use baselines::{backward_warp, cross_fade, simple_magnify};
pub use ssim::ssim;

use crate::io::quantise8;
use crate::types::{FlowField, Image, Mask};

/// Endpoint error above which a flow vector counts as an outlier (the usual "bad pixel" measure).
pub const OUTLIER_THRESHOLD_PX: f64 = 3.0;

fn assert_same_size(what: &str, a: (u32, u32), b: (u32, u32)) {
    assert!(
        a == b,
        "{what}: size mismatch {}x{} vs {}x{}",
        a.0,
        a.1,
        b.0,
        b.1
    );
}

/// PSNR in dB between two images on their 8-bit quantised RGB, with MAX = 255.
///
/// `mask` marks pixels to EXCLUDE (`true` = occluded / not comparable). Returns
/// `f64::INFINITY` when the included pixels are identical (capping for display, e.g. at 100 dB, is
/// the caller's choice) and NaN when no pixel is included.
///
/// # Panics
/// If the sizes of `a`, `b` and `mask` differ.
pub fn psnr(a: &Image, b: &Image, mask: Option<&Mask>) -> f64 {
    assert_same_size("psnr", (a.width, a.height), (b.width, b.height));
    if let Some(m) = mask {
        assert_same_size("psnr mask", (a.width, a.height), (m.width, m.height));
    }
    let mut sum = 0u64;
    let mut count = 0u64;
    for (i, (pa, pb)) in a.pixels.iter().zip(&b.pixels).enumerate() {
        if mask.is_some_and(|m| m.values[i]) {
            continue;
        }
        for c in 0..3 {
            // Integer arithmetic: the sum of squared 8-bit differences is exact.
            let d = quantise8(pa[c]) as i64 - quantise8(pb[c]) as i64;
            sum += (d * d) as u64;
        }
        count += 3;
    }
    if count == 0 {
        return f64::NAN;
    }
    if sum == 0 {
        return f64::INFINITY;
    }
    let mse = sum as f64 / count as f64;
    10.0 * (255.0f64 * 255.0 / mse).log10()
}

/// Flow accuracy over the evaluated pixels; see [`flow_errors`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowErrors {
    /// Average endpoint error in pixels (mean of `|est - gt|`).
    pub aepe: f64,
    /// Fraction of evaluated pixels whose endpoint error exceeds [`OUTLIER_THRESHOLD_PX`].
    pub outlier_rate: f64,
    /// Number of evaluated pixels.
    pub count: usize,
}

/// Endpoint error statistics of `est` against `gt`.
///
/// Pixels where `occluded` is `true` are skipped, and so are pixels whose ground truth is not
/// finite or is a Middlebury unknown-flow marker (so `.flo` truth with holes can be used
/// directly). A non-finite estimate is not skipped: it counts as an outlier and makes `aepe`
/// infinite or NaN, because hiding a broken estimator would be worse. With no evaluated pixel,
/// `count` is 0 and both rates are NaN.
///
/// # Panics
/// If the sizes of `est`, `gt` and `occluded` differ.
pub fn flow_errors(est: &FlowField, gt: &FlowField, occluded: Option<&Mask>) -> FlowErrors {
    assert_same_size(
        "flow_errors",
        (est.width, est.height),
        (gt.width, gt.height),
    );
    if let Some(m) = occluded {
        assert_same_size(
            "flow_errors mask",
            (gt.width, gt.height),
            (m.width, m.height),
        );
    }
    let known = |v: f32| v.is_finite() && v.abs() <= crate::io::FLO_UNKNOWN_THRESHOLD;
    let mut sum = 0.0f64;
    let mut outliers = 0usize;
    let mut count = 0usize;
    for (i, (e, g)) in est.vectors.iter().zip(&gt.vectors).enumerate() {
        if occluded.is_some_and(|m| m.values[i]) || !known(g[0]) || !known(g[1]) {
            continue;
        }
        let epe = (e[0] as f64 - g[0] as f64).hypot(e[1] as f64 - g[1] as f64);
        sum += epe;
        // A NaN error (broken estimate) must count as an outlier, hence not `epe > threshold`.
        if epe.is_nan() || epe > OUTLIER_THRESHOLD_PX {
            outliers += 1;
        }
        count += 1;
    }
    let n = count as f64;
    FlowErrors {
        aepe: if count == 0 { f64::NAN } else { sum / n },
        outlier_rate: if count == 0 {
            f64::NAN
        } else {
            outliers as f64 / n
        },
        count,
    }
}

/// Precision and recall of a predicted mask (e.g. detected occlusions) against the truth, with
/// `true` as the positive class: `precision = TP / (TP + FP)`, `recall = TP / (TP + FN)`.
///
/// A ratio with a zero denominator (nothing predicted, or nothing true) is NaN: it is undefined,
/// and reporting 0 or 1 would misstate it.
///
/// # Panics
/// If the sizes differ.
pub fn mask_precision_recall(predicted: &Mask, truth: &Mask) -> (f64, f64) {
    assert_same_size(
        "mask_precision_recall",
        (predicted.width, predicted.height),
        (truth.width, truth.height),
    );
    let (mut tp, mut fp, mut fn_) = (0u64, 0u64, 0u64);
    for (&p, &t) in predicted.values.iter().zip(&truth.values) {
        match (p, t) {
            (true, true) => tp += 1,
            (true, false) => fp += 1,
            (false, true) => fn_ += 1,
            (false, false) => {}
        }
    }
    let ratio = |num: u64, den: u64| {
        if den == 0 {
            f64::NAN
        } else {
            num as f64 / den as f64
        }
    };
    (ratio(tp, tp + fp), ratio(tp, tp + fn_))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mask(w: u32, h: u32, values: &[bool]) -> Mask {
        Mask {
            width: w,
            height: h,
            values: values.to_vec(),
        }
    }

    #[test]
    fn psnr_identical_is_infinite() {
        let a = Image::filled(4, 4, [0.3, 0.6, 0.9, 1.0]);
        assert_eq!(psnr(&a, &a, None), f64::INFINITY);
        // Differences below half a quantisation step vanish, as they do in the PNG files.
        let b = Image::filled(4, 4, [0.3 + 0.001, 0.6, 0.9, 0.0]);
        assert_eq!(psnr(&a, &b, None), f64::INFINITY);
    }

    #[test]
    fn psnr_known_value() {
        // One channel of one of four pixels off by 255: MSE = 255² / 12.
        let a = Image::filled(2, 2, [0.0, 0.0, 0.0, 1.0]);
        let mut b = a.clone();
        b.set(1, 0, [1.0, 0.0, 0.0, 1.0]);
        let expected = 10.0 * 12.0f64.log10();
        assert!((psnr(&a, &b, None) - expected).abs() < 1e-12);
        // Masking the differing pixel out makes them identical; masking all leaves nothing.
        let m = mask(2, 2, &[false, true, false, false]);
        assert_eq!(psnr(&a, &b, Some(&m)), f64::INFINITY);
        assert!(psnr(&a, &b, Some(&mask(2, 2, &[true; 4]))).is_nan());
        // Off by 1/255 everywhere: 20·log10(255) ≈ 48.13 dB.
        let c = Image::filled(2, 2, [1.0 / 255.0, 1.0 / 255.0, 1.0 / 255.0, 1.0]);
        assert!((psnr(&a, &c, None) - 20.0 * 255.0f64.log10()).abs() < 1e-12);
    }

    #[test]
    fn psnr_matches_scikit_image() {
        // skimage.metrics.peak_signal_noise_ratio(a, b, data_range=255) on the uint8 arrays of
        // the SSIM test images (scikit-image 0.26.0).
        let (a, b) = (
            ssim::tests::pattern(37, 23, 0),
            ssim::tests::pattern(37, 23, 1),
        );
        assert!((psnr(&a, &b, None) - 9.758221582874073).abs() < 1e-9);
        let (a, b) = ssim::tests::smooth_pair(64, 48);
        assert!((psnr(&a, &b, None) - 38.180853814801864).abs() < 1e-9);
    }

    #[test]
    #[should_panic(expected = "size mismatch")]
    fn psnr_size_mismatch_panics() {
        psnr(
            &Image::filled(2, 2, [0.0; 4]),
            &Image::filled(2, 3, [0.0; 4]),
            None,
        );
    }

    #[test]
    fn flow_errors_basic() {
        let gt = FlowField {
            width: 2,
            height: 2,
            vectors: vec![[1.0, 0.0], [0.0, 0.0], [5.0, 5.0], [1e10, 1e10]],
        };
        let est = FlowField {
            width: 2,
            height: 2,
            vectors: vec![[1.0, 0.0], [3.0, 4.0], [5.0, 5.0], [0.0, 0.0]],
        };
        let e = flow_errors(&est, &gt, None);
        // The unknown-flow pixel is skipped; EPEs 0, 5, 0.
        assert_eq!(e.count, 3);
        assert!((e.aepe - 5.0 / 3.0).abs() < 1e-12);
        assert!((e.outlier_rate - 1.0 / 3.0).abs() < 1e-12);

        let occ = mask(2, 2, &[false, true, false, false]);
        let e = flow_errors(&est, &gt, Some(&occ));
        assert_eq!(e.count, 2);
        assert_eq!(e.aepe, 0.0);
        assert_eq!(e.outlier_rate, 0.0);

        let e = flow_errors(&est, &gt, Some(&mask(2, 2, &[true; 4])));
        assert_eq!(e.count, 0);
        assert!(e.aepe.is_nan() && e.outlier_rate.is_nan());
    }

    #[test]
    fn flow_errors_nan_estimate_is_an_outlier() {
        let gt = FlowField::zeros(2, 1);
        let est = FlowField {
            width: 2,
            height: 1,
            vectors: vec![[f32::NAN, 0.0], [0.0, 0.0]],
        };
        let e = flow_errors(&est, &gt, None);
        assert_eq!(e.count, 2);
        assert_eq!(e.outlier_rate, 0.5);
        assert!(e.aepe.is_nan());
    }

    #[test]
    fn precision_recall() {
        let truth = mask(4, 1, &[true, true, false, false]);
        let pred = mask(4, 1, &[true, false, true, false]);
        assert_eq!(mask_precision_recall(&pred, &truth), (0.5, 0.5));
        let all = mask(4, 1, &[true; 4]);
        assert_eq!(mask_precision_recall(&all, &truth), (0.5, 1.0));
        let none = mask(4, 1, &[false; 4]);
        let (p, r) = mask_precision_recall(&none, &truth);
        assert!(p.is_nan());
        assert_eq!(r, 0.0);
        let (p, r) = mask_precision_recall(&none, &none);
        assert!(p.is_nan() && r.is_nan());
    }
}

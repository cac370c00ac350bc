//! Flow-aligned colour refinement, beyond the paper's §2.2 and DESIGN §2.1. The 3-section curve
//! matches two percentiles of each channel and guesses the rest of the tone curve; between two
//! exposures of one scene its residual is structured (it bends where the true curve does not) and
//! it biases the flow. Once a first flow exists, the scene itself says what the curve is: every
//! pixel of A that passes the forward–backward check has a partner in B, and the median of A's
//! values over the partners of one value of B is the tone curve at that value. The pairs are
//! counted on the GPU into per-channel joint histograms; the host takes the conditional medians,
//! makes them monotone (weighted pool-adjacent-violators) and samples a LUT anchored at F(0) = 0
//! and F(1) = 1.

use std::fmt;
use std::str::FromStr;

use crate::align::colour::{bin_of, ColourTarget, Lut};
use crate::error::{Error, Result};
use crate::gpu::{groups, GpuError};
use crate::gpu_data::JointHistogramParams;
use crate::render::{PassSet, Renderer};
use crate::types::{FlowField, Image, Mask};

/// Bins per axis of a channel's joint histogram: 256 keeps three channels' counts under 1 MiB
/// and still leaves hundreds of pairs in a typical row.
pub const JOINT_BINS: u32 = 256;
/// The percentile fit moving some colour by at least this much (LUT units) says the two
/// exposures really differ; below it the fit mostly answers differences of content between
/// the views, which the refinement would only chase.
pub const EXPOSURE_DIFFERS_FROM: f32 = 0.01;
/// A bin of the image being corrected needs this many partners for its median to be a knot.
const MIN_PAIRS_PER_BIN: u64 = 16;
/// Fewest consistent pairs (and least share of the image) for the refinement to replace the
/// percentile fit: fewer means the first flow failed almost everywhere.
const MIN_PAIRS: u64 = 1000;
const MIN_PAIR_SHARE: f64 = 0.05;

/// The pipeline option `--colour-refine auto|on|off`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ColourRefine {
    /// Where the percentile fit moves some colour by ≥ [`EXPOSURE_DIFFERS_FROM`], refine it;
    /// below that the exposures match and the fit only answers the views' differences of
    /// content, so the flow sees the images as they are.
    #[default]
    Auto,
    /// Always refine (one more flow per pair).
    On,
    /// The percentile fit as it is (the paper's correction).
    Off,
}

/// What the flow's colour correction of one pair does, decided from the percentile fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColourPlan {
    /// No correction: the exposures match.
    Identity,
    /// The percentile fit.
    Fit,
    /// The percentile fit, then the flow-aligned refinement.
    Refine,
}

impl ColourRefine {
    /// The plan for a pair whose percentile fit gave `luts`.
    pub fn plan(self, luts: &[&Lut]) -> ColourPlan {
        let differ = luts.iter().any(|l| l.max_change() >= EXPOSURE_DIFFERS_FROM);
        match self {
            Self::On => ColourPlan::Refine,
            Self::Off => ColourPlan::Fit,
            Self::Auto if differ => ColourPlan::Refine,
            Self::Auto => ColourPlan::Identity,
        }
    }
}

impl FromStr for ColourRefine {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "auto" => Ok(Self::Auto),
            "on" => Ok(Self::On),
            "off" => Ok(Self::Off),
            _ => Err(format!(
                "'{s}' is not a refinement mode (expected auto, on or off)"
            )),
        }
    }
}

impl fmt::Display for ColourRefine {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Auto => "auto",
            Self::On => "on",
            Self::Off => "off",
        })
    }
}

/// Per channel, `bins × bins` counts of corresponding colours: `channels[c][b * bins + a]`
/// counts the pixels of A with value in bin `a` whose partner in B has value in bin `b`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct JointHistograms {
    pub bins: u32,
    pub channels: [Vec<u32>; 3],
}

impl JointHistograms {
    /// Number of pairs counted (each pair counts once in every channel).
    pub fn pairs(&self) -> u64 {
        self.channels[0].iter().map(|&c| c as u64).sum()
    }
}

/// B sampled bilinearly at `(x, y) + flow` for each consistent, opaque pixel of A, counted like
/// shaders/colour_joint_histogram.wgsl does; the plain-Rust reference of that pass.
pub fn joint_histograms_cpu(
    a: &Image,
    b: &Image,
    flow: &FlowField,
    occluded: &Mask,
    bins: u32,
) -> JointHistograms {
    let (w, h) = (a.width as usize, a.height as usize);
    let n = bins as usize;
    let mut channels = [vec![0u32; n * n], vec![0u32; n * n], vec![0u32; n * n]];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let pa = a.pixels[i];
            if occluded.values[i] || pa[3] <= 0.0 {
                continue;
            }
            let q = [x as f32 + flow.vectors[i][0], y as f32 + flow.vectors[i][1]];
            let inside =
                q[0] >= 0.0 && q[1] >= 0.0 && q[0] <= (w - 1) as f32 && q[1] <= (h - 1) as f32;
            if !inside {
                continue;
            }
            let x0 = (q[0].floor() as usize).min(w - 2);
            let y0 = (q[1].floor() as usize).min(h - 2);
            let (fx, fy) = (q[0] - x0 as f32, q[1] - y0 as f32);
            let k = y0 * w + x0;
            let taps = [
                b.pixels[k],
                b.pixels[k + 1],
                b.pixels[k + w],
                b.pixels[k + w + 1],
            ];
            if taps.iter().any(|t| t[3] <= 0.0) {
                continue;
            }
            for (c, channel) in channels.iter_mut().enumerate() {
                let top = taps[0][c] + (taps[1][c] - taps[0][c]) * fx;
                let bottom = taps[2][c] + (taps[3][c] - taps[2][c]) * fx;
                let pb = top + (bottom - top) * fy;
                let cell = bin_of(pb, bins) as usize * n + bin_of(pa[c], bins) as usize;
                channel[cell] += 1;
            }
        }
    }
    JointHistograms { bins, channels }
}

/// The median of a distribution given as bin counts over [0, 1], interpolated inside its bin.
fn median_of(counts: impl Iterator<Item = u32>, total: u64, bins: usize) -> f64 {
    let half = 0.5 * total as f64;
    let mut below = 0.0f64;
    for (k, c) in counts.enumerate() {
        let c = c as f64;
        if c > 0.0 && below + c >= half {
            return (k as f64 + ((half - below) / c).clamp(0.0, 1.0)) / bins as f64;
        }
        below += c;
    }
    1.0
}

/// Weighted least-squares non-decreasing fit of `(x, y, weight)` knots sorted by x (pool
/// adjacent violators): each pooled block takes its weighted mean and spans its knots.
fn monotone(knots: &[(f64, f64, f64)]) -> Vec<(f64, f64)> {
    // (weighted mean, weight, knots pooled)
    let mut blocks: Vec<(f64, f64, usize)> = Vec::with_capacity(knots.len());
    for &(_, y, wt) in knots {
        blocks.push((y, wt, 1));
        while blocks.len() > 1 {
            let (y2, w2, n2) = blocks[blocks.len() - 1];
            let (y1, w1, n1) = blocks[blocks.len() - 2];
            if y1 <= y2 {
                break;
            }
            blocks.pop();
            let wsum = w1 + w2;
            *blocks.last_mut().expect("two blocks") = ((y1 * w1 + y2 * w2) / wsum, wsum, n1 + n2);
        }
    }
    let mut out = Vec::with_capacity(knots.len());
    let mut next = 0;
    for (y, _, n) in blocks {
        for knot in &knots[next..next + n] {
            out.push((knot.0, y.clamp(0.0, 1.0)));
        }
        next += n;
    }
    out
}

/// LUT entries of the piecewise-linear curve through monotone knots, anchored at (0, 0) and
/// (1, 1) like the 3-section curve, so colours no pair showed map as the nearest ones did.
fn sample_curve(knots: &[(f64, f64)], entries: usize) -> Vec<f32> {
    let mut points = Vec::with_capacity(knots.len() + 2);
    points.push((0.0, 0.0));
    points.extend(knots.iter().copied());
    points.push((1.0, 1.0));
    let last = (entries - 1) as f64;
    let mut seg = 0;
    (0..entries)
        .map(|k| {
            let x = k as f64 / last;
            while seg + 2 < points.len() && points[seg + 1].0 < x {
                seg += 1;
            }
            let (x0, y0) = points[seg];
            let (x1, y1) = points[seg + 1];
            let f = if x1 > x0 {
                ((x - x0) / (x1 - x0)).clamp(0.0, 1.0)
            } else {
                1.0
            };
            (y0 + (y1 - y0) * f) as f32
        })
        .collect()
}

/// Knots of one channel's curve: for every bin of one image with enough partners, the bin's
/// centre and the target value there (`mix` = 1: the partner's median; ½: halfway to it).
fn channel_knots(counts: &[u32], bins: usize, by_rows: bool, mix: f64) -> Vec<(f64, f64, f64)> {
    let mut knots = Vec::new();
    for k in 0..bins {
        let line = |j: usize| {
            if by_rows {
                counts[k * bins + j]
            } else {
                counts[j * bins + k]
            }
        };
        let total: u64 = (0..bins).map(|j| line(j) as u64).sum();
        if total < MIN_PAIRS_PER_BIN {
            continue;
        }
        let x = (k as f64 + 0.5) / bins as f64;
        let partner = median_of((0..bins).map(line), total, bins);
        knots.push((x, x + mix * (partner - x), total as f64));
    }
    knots
}

/// The refined LUTs of A and B for `target` from the joint histograms; a channel with fewer
/// than two knots keeps its `fallback` curve. `Err` says why the pairs cannot be trusted.
pub fn refined_luts(
    joint: &JointHistograms,
    target: ColourTarget,
    fallback: (&Lut, &Lut),
    pixels: u64,
) -> std::result::Result<(Lut, Lut), String> {
    let pairs = joint.pairs();
    let needed = MIN_PAIRS.max((MIN_PAIR_SHARE * pixels as f64) as u64);
    if pairs < needed {
        return Err(format!(
            "too few consistent pixel pairs to measure the tone curve: {pairs} of {pixels} \
             pixels (needs {needed})"
        ));
    }
    let bins = joint.bins as usize;
    let entries = fallback.1.entries();
    let mut lut_a = fallback.0.clone();
    let mut lut_b = fallback.1.clone();
    let identity = Lut::identity(entries);
    for c in 0..3 {
        let curve = |by_rows: bool, mix: f64| {
            let knots = channel_knots(&joint.channels[c], bins, by_rows, mix);
            (knots.len() >= 2).then(|| sample_curve(&monotone(&knots), entries))
        };
        match target {
            ColourTarget::A => {
                lut_a.channels[c] = identity.channels[c].clone();
                if let Some(curve) = curve(true, 1.0) {
                    lut_b.channels[c] = curve;
                }
            }
            ColourTarget::Mean => {
                if let (Some(ca), Some(cb)) = (curve(false, 0.5), curve(true, 0.5)) {
                    lut_a.channels[c] = ca;
                    lut_b.channels[c] = cb;
                }
            }
        }
    }
    Ok((lut_a, lut_b))
}

/// The joint-histogram pipeline, created once per renderer.
pub struct ColourRefinePasses {
    joint: wgpu::ComputePipeline,
}

impl PassSet for ColourRefinePasses {
    fn create(gpu: &crate::gpu::Gpu) -> std::result::Result<Self, GpuError> {
        Ok(Self {
            joint: gpu.compute_pipeline("colour_joint_histogram", "main")?,
        })
    }
}

impl Renderer {
    /// Joint histograms (`JOINT_BINS` per axis) of A and of B sampled where `flow` (A → B)
    /// takes each pixel, over the pixels `occluded` leaves out; counted on the GPU.
    pub fn colour_joint_histograms(
        &self,
        a: &Image,
        b: &Image,
        flow: &FlowField,
        occluded: &Mask,
    ) -> Result<JointHistograms> {
        let (w, h) = (a.width, a.height);
        let n = w as usize * h as usize;
        let sizes_match = (b.width, b.height) == (w, h)
            && (flow.width, flow.height) == (w, h)
            && (occluded.width, occluded.height) == (w, h)
            && a.pixels.len() == n
            && b.pixels.len() == n
            && flow.vectors.len() == n
            && occluded.values.len() == n;
        if !sizes_match || w < 2 || h < 2 {
            return Err(Error::Invalid(format!(
                "colour refinement: images, flow and mask must all be {w}x{h}, at least 2x2"
            )));
        }
        let gpu = self.gpu();
        // The RGBA images are the largest buffers: 16 bytes a pixel.
        gpu.check_size(w, h, 16)?;
        let passes = self.pass_set::<ColourRefinePasses>()?;
        let bins = JOINT_BINS;
        let params = gpu.uniform_buffer(
            "colour_joint_histogram params",
            &JointHistogramParams {
                width: w,
                height: h,
                bins,
                _pad: 0,
            },
        );
        let src_a = gpu.storage_buffer_init("colour_joint_histogram A", &a.pixels);
        let src_b = gpu.storage_buffer_init("colour_joint_histogram B", &b.pixels);
        let vectors = gpu.storage_buffer_init("colour_joint_histogram flow", &flow.vectors);
        let mask: Vec<u32> = occluded.values.iter().map(|&o| o as u32).collect();
        let mask = gpu.storage_buffer_init("colour_joint_histogram occluded", &mask);
        let cells = 3 * bins as u64 * bins as u64;
        let hist = gpu.storage_buffer("colour_joint_histogram counts", cells * 4);
        let bind = gpu.bind_buffers(
            "colour_joint_histogram",
            &passes.joint,
            &[&params, &src_a, &src_b, &vectors, &mask, &hist],
        );
        gpu.submit_pass(
            "colour_joint_histogram",
            &passes.joint,
            &bind,
            [groups(w, 8), groups(h, 8), 1],
            &[&hist],
        );
        let counts: Vec<u32> = gpu.read_buffer(&hist)?;
        let per = (bins * bins) as usize;
        Ok(JointHistograms {
            bins,
            channels: [
                counts[..per].to_vec(),
                counts[per..2 * per].to_vec(),
                counts[2 * per..].to_vec(),
            ],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pooling_makes_the_knots_monotone_and_keeps_weighted_means() {
        let knots = [
            (0.1, 0.2, 1.0),
            (0.2, 0.5, 1.0),
            (0.3, 0.3, 3.0),
            (0.4, 0.6, 1.0),
        ];
        let fit = monotone(&knots);
        assert_eq!(fit.len(), 4);
        assert!((fit[1].1 - 0.35).abs() < 1e-12 && (fit[2].1 - 0.35).abs() < 1e-12);
        assert!(fit.windows(2).all(|p| p[0].1 <= p[1].1));
        assert_eq!(fit[0].1, 0.2);
        assert_eq!(fit[3].1, 0.6);
    }

    #[test]
    fn sampled_curve_is_anchored_and_interpolates() {
        let lut = sample_curve(&[(0.25, 0.5), (0.75, 0.9)], 5);
        let expect = [0.0, 0.5, 0.7, 0.9, 1.0];
        for (v, e) in lut.iter().zip(expect) {
            assert!((v - e).abs() < 1e-6, "{lut:?}");
        }
    }

    #[test]
    fn median_interpolates_inside_its_bin() {
        // Half of 8 pairs lie in bins 0 and 1; the median is at the top of bin 1.
        let m = median_of([2u32, 2, 4].into_iter(), 8, 4);
        assert!((m - 0.5).abs() < 1e-12, "{m}");
    }
}

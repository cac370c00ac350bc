//! Colour correction (paper §2.2, DESIGN §2.1): per channel, a 3-section transfer function maps
//! one image's 5th/95th percentiles onto the other's (or both onto their mean). Histograms are
//! counted on the GPU with integer atomics, the percentiles and the LUT are computed on the host
//! from the 3 × 1024 read-back counts, and the LUT is applied by a GPU pass. Plain-Rust versions
//! of the histogram and the LUT application are the tests' reference.

use std::fmt;
use std::str::FromStr;

use crate::error::{Error, Result};
use crate::gpu::{groups, Gpu, GpuError};
use crate::gpu_data::{ColourParams, LutParams};
use crate::render::{PassSet, Renderer};
use crate::types::Image;

/// Histogram bins per channel. A power of two, so `v * BINS` is exact in f32 and the GPU and the
/// reference put every value in the same bin.
pub const BINS: u32 = 1024;
/// LUT entries per channel.
pub const LUT_ENTRIES: usize = 1024;
/// Lower and upper percentiles that anchor the linear middle section.
pub const LOW_PERCENTILE: f64 = 0.05;
pub const HIGH_PERCENTILE: f64 = 0.95;
/// Pixels one histogram workgroup counts (256 threads × 16).
const PIXELS_PER_GROUP: u32 = 4096;
/// Percentiles are kept this far inside (0, 1) so the tails' exponents stay finite.
const EDGE: f64 = 1.0 / 1024.0;
/// The middle section needs a spread of at least this much in both images; below it the image is
/// (nearly) flat in that channel and its contrast cannot be measured.
const MIN_SPREAD: f64 = 4.0 / 255.0;
/// Slopes and tail exponents outside these ranges mean the histograms do not describe the same
/// scene under another exposure; such channels keep the identity.
const MAX_SLOPE: f64 = 8.0;
const MIN_GAMMA: f64 = 0.1;
const MAX_GAMMA: f64 = 10.0;

/// Which image(s) the correction moves.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ColourTarget {
    /// Map B onto A's colours; A is unchanged.
    #[default]
    A,
    /// Map both onto the mean of their percentiles.
    Mean,
}

impl FromStr for ColourTarget {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "a" | "A" => Ok(Self::A),
            "mean" => Ok(Self::Mean),
            _ => Err(format!("'{s}' is not a colour target (expected a or mean)")),
        }
    }
}

/// The pipeline option `--colour flow|all|off`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ColourMode {
    /// Correct only the images the flow estimator sees; outputs keep the original colours.
    #[default]
    Flow,
    /// Correct the flow inputs and the colours of every output.
    All,
    /// No colour correction.
    Off,
}

impl ColourMode {
    /// Whether the flow estimator gets corrected images.
    pub fn for_flow(self) -> bool {
        self != Self::Off
    }
    /// Whether rendered outputs use corrected colours.
    pub fn for_output(self) -> bool {
        self == Self::All
    }
}

impl FromStr for ColourMode {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "flow" => Ok(Self::Flow),
            "all" => Ok(Self::All),
            "off" => Ok(Self::Off),
            _ => Err(format!(
                "'{s}' is not a colour mode (expected flow, all or off)"
            )),
        }
    }
}

impl fmt::Display for ColourMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Flow => "flow",
            Self::All => "all",
            Self::Off => "off",
        })
    }
}

/// Per-channel counts, `BINS` bins each, of the pixels with alpha > 0.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Histograms {
    pub bins: u32,
    pub channels: [Vec<u32>; 3],
}

impl Histograms {
    /// The value below which `p` of the pixels of `channel` lie, interpolated linearly inside the
    /// bin (values are spread uniformly over a bin). `None` for an empty histogram.
    pub fn percentile(&self, channel: usize, p: f64) -> Option<f64> {
        let counts = &self.channels[channel];
        let total: u64 = counts.iter().map(|&c| c as u64).sum();
        if total == 0 {
            return None;
        }
        let target = p.clamp(0.0, 1.0) * total as f64;
        let mut below = 0.0f64;
        for (k, &c) in counts.iter().enumerate() {
            let c = c as f64;
            if c > 0.0 && below + c >= target {
                let frac = ((target - below) / c).clamp(0.0, 1.0);
                return Some((k as f64 + frac) / self.bins as f64);
            }
            below += c;
        }
        Some(1.0)
    }

    /// `[low, high]` percentiles of each channel.
    pub fn anchors(&self) -> Option<[[f64; 2]; 3]> {
        let mut out = [[0.0; 2]; 3];
        for (c, o) in out.iter_mut().enumerate() {
            *o = [
                self.percentile(c, LOW_PERCENTILE)?,
                self.percentile(c, HIGH_PERCENTILE)?,
            ];
        }
        Some(out)
    }
}

/// The bin of a value; the same expression as `bin_of` in shaders/colour_histogram.wgsl.
pub fn bin_of(v: f32, bins: u32) -> u32 {
    ((v.clamp(0.0, 1.0) * bins as f32) as u32).min(bins - 1)
}

/// Plain-Rust reference of the GPU histogram.
pub fn histograms_cpu(image: &Image, bins: u32) -> Histograms {
    let mut channels = [
        vec![0u32; bins as usize],
        vec![0u32; bins as usize],
        vec![0u32; bins as usize],
    ];
    for p in image.pixels.iter().filter(|p| p[3] > 0.0) {
        for (c, ch) in channels.iter_mut().enumerate() {
            ch[bin_of(p[c], bins) as usize] += 1;
        }
    }
    Histograms { bins, channels }
}

/// The 3-section transfer function of one channel: maps source value `s1` to `r1` and `s2` to
/// `r2`, linear between, power-curve tails anchored at 0 and 1 with value and slope matched at the
/// joins (DESIGN §2.1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelFit {
    pub s1: f64,
    pub s2: f64,
    pub r1: f64,
    pub r2: f64,
    /// Slope of the middle section.
    pub b: f64,
    /// Exponents of the lower and upper tails.
    pub g1: f64,
    pub g2: f64,
    /// Why the identity was used instead, if it was.
    pub fallback: Option<&'static str>,
}

impl ChannelFit {
    pub const IDENTITY: ChannelFit = ChannelFit {
        s1: LOW_PERCENTILE,
        s2: HIGH_PERCENTILE,
        r1: LOW_PERCENTILE,
        r2: HIGH_PERCENTILE,
        b: 1.0,
        g1: 1.0,
        g2: 1.0,
        fallback: None,
    };

    fn identity_because(reason: &'static str) -> Self {
        Self {
            fallback: Some(reason),
            ..Self::IDENTITY
        }
    }

    /// Fits F with F(s1) = r1, F(s2) = r2. Degenerate inputs give the identity with a reason:
    /// a flat source or target channel (spread below 4/255: no contrast to match), a slope
    /// beyond ×8 either way, or a tail exponent outside [0.1, 10] (the histograms do not look like
    /// one scene under two exposures). Percentiles at 0 or 1 (clipped shadows or highlights) are
    /// moved one bin inside so the exponents stay finite.
    pub fn fit(source: [f64; 2], target: [f64; 2]) -> Self {
        let all_finite = source.iter().chain(&target).all(|v| v.is_finite());
        if !all_finite {
            return Self::identity_because("non-finite percentiles");
        }
        let inside = |v: f64| v.clamp(EDGE, 1.0 - EDGE);
        let (s1, s2) = (inside(source[0]), inside(source[1]));
        let (r1, r2) = (inside(target[0]), inside(target[1]));
        if s2 - s1 < MIN_SPREAD {
            return Self::identity_because("the image to correct is flat in this channel");
        }
        if r2 - r1 < MIN_SPREAD {
            return Self::identity_because("the reference image is flat in this channel");
        }
        let b = (r2 - r1) / (s2 - s1);
        if !(1.0 / MAX_SLOPE..=MAX_SLOPE).contains(&b) {
            return Self::identity_because("contrast ratio beyond x8");
        }
        let g1 = b * s1 / r1;
        let g2 = b * (1.0 - s2) / (1.0 - r2);
        if !(MIN_GAMMA..=MAX_GAMMA).contains(&g1) || !(MIN_GAMMA..=MAX_GAMMA).contains(&g2) {
            return Self::identity_because("tail exponent outside [0.1, 10]");
        }
        Self {
            s1,
            s2,
            r1,
            r2,
            b,
            g1,
            g2,
            fallback: None,
        }
    }

    /// F(x) for x in [0, 1] (clamped).
    pub fn eval(&self, x: f64) -> f64 {
        let x = x.clamp(0.0, 1.0);
        if self.fallback.is_some() {
            return x;
        }
        if x < self.s1 {
            self.r1 * (x / self.s1).powf(self.g1)
        } else if x > self.s2 {
            1.0 - (1.0 - self.r2) * ((1.0 - x) / (1.0 - self.s2)).powf(self.g2)
        } else {
            self.r1 + self.b * (x - self.s1)
        }
    }
}

/// A per-channel LUT: `channels[c][k] = F_c(k / (entries - 1))`.
#[derive(Clone, Debug, PartialEq)]
pub struct Lut {
    pub channels: [Vec<f32>; 3],
}

impl Lut {
    pub fn identity(entries: usize) -> Self {
        Self::from_fits(&[ChannelFit::IDENTITY; 3], entries)
    }

    pub fn from_fits(fits: &[ChannelFit; 3], entries: usize) -> Self {
        let entries = entries.max(2);
        let last = (entries - 1) as f64;
        let channel = |f: &ChannelFit| -> Vec<f32> {
            (0..entries)
                .map(|k| f.eval(k as f64 / last) as f32)
                .collect()
        };
        Self {
            channels: [channel(&fits[0]), channel(&fits[1]), channel(&fits[2])],
        }
    }

    pub fn entries(&self) -> usize {
        self.channels[0].len()
    }

    /// The largest |LUT(v) − v| over every entry of every channel.
    pub fn max_change(&self) -> f32 {
        let last = (self.entries().max(2) - 1) as f32;
        self.channels
            .iter()
            .flat_map(|c| c.iter().enumerate())
            .map(|(k, &v)| (v - k as f32 / last).abs())
            .fold(0.0, f32::max)
    }

    /// The channels one after another, as the GPU pass reads them.
    pub fn flat(&self) -> Vec<f32> {
        self.channels.concat()
    }

    /// The LUT's value for `v`, interpolated like shaders/colour_apply_lut.wgsl.
    pub fn lookup(&self, channel: usize, v: f32) -> f32 {
        let lut = &self.channels[channel];
        let n = lut.len();
        let pos = v.clamp(0.0, 1.0) * (n - 1) as f32;
        let k = (pos.floor() as usize).min(n - 2);
        let f = pos - k as f32;
        lut[k] + (lut[k + 1] - lut[k]) * f
    }

    /// CSV text: a header `index,input,r,g,b`, then one row per entry with the input value
    /// `index / (entries - 1)` and the three channels' outputs, all in [0, 1].
    pub fn to_csv(&self) -> String {
        let n = self.entries();
        let mut s = String::with_capacity(n * 40);
        s.push_str("index,input,r,g,b\n");
        for k in 0..n {
            s.push_str(&format!(
                "{k},{:.6},{:.6},{:.6},{:.6}\n",
                k as f64 / (n - 1) as f64,
                self.channels[0][k],
                self.channels[1][k],
                self.channels[2][k]
            ));
        }
        s
    }
}

/// Plain-Rust reference of the GPU LUT pass.
pub fn apply_lut_cpu(image: &Image, lut: &Lut) -> Image {
    let pixels = image
        .pixels
        .iter()
        .map(|p| {
            [
                lut.lookup(0, p[0]),
                lut.lookup(1, p[1]),
                lut.lookup(2, p[2]),
                p[3],
            ]
        })
        .collect();
    Image {
        width: image.width,
        height: image.height,
        pixels,
    }
}

/// The per-channel fits that move `source` onto `target` anchors.
pub fn fits_between(source: &[[f64; 2]; 3], target: &[[f64; 2]; 3]) -> [ChannelFit; 3] {
    [0, 1, 2].map(|c| ChannelFit::fit(source[c], target[c]))
}

/// What [`Renderer::colour_correct`] produced.
#[derive(Clone, Debug)]
pub struct ColourResult {
    /// A after correction (A itself for [`ColourTarget::A`]).
    pub corrected_a: Image,
    pub corrected_b: Image,
    pub lut_a: Lut,
    pub lut_b: Lut,
    pub fits_a: [ChannelFit; 3],
    pub fits_b: [ChannelFit; 3],
}

impl ColourResult {
    /// Why channels fell back to the identity, for a warning (empty when none did).
    pub fn fallbacks(&self) -> Vec<String> {
        fallback_notes(&self.fits_a, &self.fits_b)
    }
}

/// Why channels of A's and B's fits fell back to the identity (empty when none did).
pub fn fallback_notes(fits_a: &[ChannelFit; 3], fits_b: &[ChannelFit; 3]) -> Vec<String> {
    let names = ["red", "green", "blue"];
    let mut out = Vec::new();
    for (img, fits) in [("A", fits_a), ("B", fits_b)] {
        for (c, f) in fits.iter().enumerate() {
            if let Some(r) = f.fallback {
                out.push(format!("{img} {}: {r}", names[c]));
            }
        }
    }
    out
}

/// Pipelines of the colour passes.
pub struct ColourPasses {
    histogram: wgpu::ComputePipeline,
    apply: wgpu::ComputePipeline,
}

impl ColourPasses {
    /// A bind group of the LUT pass from `src` to `dst` (both `array<vec4<f32>>`), `table`
    /// holding [`Lut::flat`], `params` a uniform buffer of the matching [`LutParams`]. For a
    /// caller that records the pass into its own encoder and keeps the bind group per size.
    pub fn bind_apply(
        &self,
        gpu: &Gpu,
        params: &wgpu::Buffer,
        src: &wgpu::Buffer,
        table: &wgpu::Buffer,
        dst: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        gpu.bind_buffers("colour_apply_lut", &self.apply, &[params, src, table, dst])
    }

    /// Records the LUT pass of a bind group from [`ColourPasses::bind_apply`].
    pub fn record_apply(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        bind: &wgpu::BindGroup,
        width: u32,
        height: u32,
    ) {
        pass.set_pipeline(&self.apply);
        pass.set_bind_group(0, bind, &[]);
        pass.dispatch_workgroups(groups(width, 8), groups(height, 8), 1);
    }
}

impl PassSet for ColourPasses {
    fn create(gpu: &Gpu) -> std::result::Result<Self, GpuError> {
        Ok(Self {
            histogram: gpu.compute_pipeline("colour_histogram", "main")?,
            apply: gpu.compute_pipeline("colour_apply_lut", "main")?,
        })
    }
}

fn check_image(gpu: &Gpu, image: &Image) -> Result<()> {
    if image.width == 0
        || image.height == 0
        || image.pixels.len() != image.width as usize * image.height as usize
    {
        return Err(Error::Invalid(format!(
            "colour: an image of {} pixels does not match {}x{}",
            image.pixels.len(),
            image.width,
            image.height
        )));
    }
    gpu.check_size(image.width, image.height, 16)?;
    Ok(())
}

impl Renderer {
    /// Per-channel 1024-bin histograms of `image` (pixels with alpha > 0), counted on the GPU.
    pub fn colour_histograms(&self, image: &Image) -> Result<Histograms> {
        let gpu = self.gpu();
        check_image(gpu, image)?;
        let passes = self.pass_set::<ColourPasses>()?;
        let n = image.width * image.height;
        let src = gpu.storage_buffer_init("colour_histogram src", &image.pixels);
        let hist = gpu.storage_buffer("colour_histogram counts", 3 * BINS as u64 * 4);
        let params = gpu.uniform_buffer(
            "colour_histogram params",
            &ColourParams {
                width: image.width,
                height: image.height,
                bins: BINS,
                per_group: PIXELS_PER_GROUP,
            },
        );
        let bind = gpu.bind_buffers(
            "colour_histogram",
            &passes.histogram,
            &[&params, &src, &hist],
        );
        gpu.submit_pass(
            "colour_histogram",
            &passes.histogram,
            &bind,
            [groups(n, PIXELS_PER_GROUP), 1, 1],
            &[&hist],
        );
        let counts: Vec<u32> = gpu.read_buffer(&hist)?;
        let b = BINS as usize;
        Ok(Histograms {
            bins: BINS,
            channels: [
                counts[..b].to_vec(),
                counts[b..2 * b].to_vec(),
                counts[2 * b..3 * b].to_vec(),
            ],
        })
    }

    /// Applies `lut` to the RGB of `image` on the GPU (alpha unchanged).
    pub fn apply_lut(&self, image: &Image, lut: &Lut) -> Result<Image> {
        let gpu = self.gpu();
        check_image(gpu, image)?;
        let entries = lut.entries();
        if entries < 2 || lut.channels.iter().any(|c| c.len() != entries) {
            return Err(Error::Invalid(
                "colour LUT: every channel needs the same number (≥ 2) of entries".into(),
            ));
        }
        let passes = self.pass_set::<ColourPasses>()?;
        let (w, h) = (image.width, image.height);
        let src = gpu.storage_buffer_init("colour_apply_lut src", &image.pixels);
        let table = gpu.storage_buffer_init("colour_apply_lut table", &lut.flat());
        let dst = gpu.storage_buffer("colour_apply_lut dst", w as u64 * h as u64 * 16);
        let params = gpu.uniform_buffer(
            "colour_apply_lut params",
            &LutParams {
                width: w,
                height: h,
                entries: entries as u32,
                _pad: 0,
            },
        );
        let bind = gpu.bind_buffers(
            "colour_apply_lut",
            &passes.apply,
            &[&params, &src, &table, &dst],
        );
        gpu.submit_pass(
            "colour_apply_lut",
            &passes.apply,
            &bind,
            [groups(w, 8), groups(h, 8), 1],
            &[],
        );
        let mut pixels: Vec<[f32; 4]> = gpu.read_buffer(&dst)?;
        pixels.truncate(w as usize * h as usize);
        Ok(Image {
            width: w,
            height: h,
            pixels,
        })
    }

    /// The LUTs of a pair's colour correction (B onto A, or both onto their mean), fitted from
    /// GPU histograms; the fits say why a channel fell back to the identity.
    pub fn colour_luts(
        &self,
        a: &Image,
        b: &Image,
        target: ColourTarget,
    ) -> Result<(Lut, Lut, [ChannelFit; 3], [ChannelFit; 3])> {
        let ha = self.colour_histograms(a)?;
        let hb = self.colour_histograms(b)?;
        let (Some(pa), Some(pb)) = (ha.anchors(), hb.anchors()) else {
            // Every pixel transparent: nothing to measure, nothing to change.
            let fits = [ChannelFit::identity_because("no opaque pixels"); 3];
            let id = Lut::identity(LUT_ENTRIES);
            return Ok((id.clone(), id, fits, fits));
        };
        let (fits_a, fits_b) = match target {
            ColourTarget::A => ([ChannelFit::IDENTITY; 3], fits_between(&pb, &pa)),
            ColourTarget::Mean => {
                let mean =
                    [0, 1, 2].map(|c| [0.5 * (pa[c][0] + pb[c][0]), 0.5 * (pa[c][1] + pb[c][1])]);
                (fits_between(&pa, &mean), fits_between(&pb, &mean))
            }
        };
        Ok((
            Lut::from_fits(&fits_a, LUT_ENTRIES),
            Lut::from_fits(&fits_b, LUT_ENTRIES),
            fits_a,
            fits_b,
        ))
    }

    /// Colour correction of a pair: B onto A, or both onto their mean (DESIGN §2.1).
    pub fn colour_correct(
        &self,
        a: &Image,
        b: &Image,
        target: ColourTarget,
    ) -> Result<ColourResult> {
        let (lut_a, lut_b, fits_a, fits_b) = self.colour_luts(a, b, target)?;
        let corrected_a = match target {
            ColourTarget::A => a.clone(),
            ColourTarget::Mean => self.apply_lut(a, &lut_a)?,
        };
        let corrected_b = self.apply_lut(b, &lut_b)?;
        Ok(ColourResult {
            corrected_a,
            corrected_b,
            lut_a,
            lut_b,
            fits_a,
            fits_b,
        })
    }
}

//! The full interpolation pipeline as the sequence mode and the benchmark drive it, with the
//! scene-cut test of sequence mode.

use crate::error::Result;
use crate::flow::FlowParams;
use crate::sequence::{Interpolated, PairInterpolator};
use crate::views::ViewParams;
use crate::{FlowField, Image, Renderer};

/// How well the forward flow explains B from A, sampled on a sparse grid (cheap on the host).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CutScore {
    /// Mean |luma(A(p)) − luma(B(p + F(p)))|: what motion does not explain.
    pub warped_error: f32,
    /// Mean |luma(A(p)) − luma(B(p))|: the difference before motion is accounted for.
    pub unwarped_error: f32,
}

impl CutScore {
    /// A cut: the frames differ a lot and motion explains little of it. Plain fast motion
    /// leaves a large unwarped error but a small warped one; a static shot leaves both small.
    pub fn is_cut(&self) -> bool {
        self.warped_error > 0.08 && self.warped_error > 0.6 * self.unwarped_error
    }
}

/// Scores the pair on every `step`-th pixel of each `step`-th row.
pub fn cut_score(a: &Image, b: &Image, forward: &FlowField, step: u32) -> CutScore {
    let luma = |p: [f32; 4]| 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
    let (mut warped, mut unwarped, mut n) = (0.0f64, 0.0f64, 0u64);
    let step = step.max(1);
    for y in (0..a.height).step_by(step as usize) {
        for x in (0..a.width).step_by(step as usize) {
            let f = forward.get(x, y);
            let la = luma(a.get(x, y));
            let lb = luma(b.sample_bilinear(x as f32 + 0.5 + f[0], y as f32 + 0.5 + f[1]));
            warped += (la - lb).abs() as f64;
            unwarped += (la - luma(b.get(x, y))).abs() as f64;
            n += 1;
        }
    }
    let n = n.max(1) as f64;
    CutScore {
        warped_error: (warped / n) as f32,
        unwarped_error: (unwarped / n) as f32,
    }
}

/// Options of the interpolation pipeline.
#[derive(Clone, Debug, Default)]
pub struct InterpolateOptions {
    pub flow: FlowParams,
    pub views: ViewParams,
}

/// The GPU pipeline as a [`PairInterpolator`]: flow both ways once per pair, the cut test, then
/// every in-between view of the pair.
pub struct GpuInterpolator<'a> {
    pub renderer: &'a Renderer,
    pub options: InterpolateOptions,
    /// The score of the last pair, for reporting.
    pub last_score: Option<CutScore>,
}

impl<'a> GpuInterpolator<'a> {
    pub fn new(renderer: &'a Renderer, options: InterpolateOptions) -> Self {
        Self {
            renderer,
            options,
            last_score: None,
        }
    }
}

impl PairInterpolator for GpuInterpolator<'_> {
    fn interpolate(&mut self, a: &Image, b: &Image, ts: &[f32]) -> Result<Interpolated> {
        let flow = self.renderer.flow(a, b, &self.options.flow)?;
        let score = cut_score(a, b, &flow.forward, 4);
        self.last_score = Some(score);
        if score.is_cut() {
            return Ok(Interpolated {
                frames: Vec::new(),
                cut: true,
            });
        }
        let frames = self.renderer.views_from_flow(
            a,
            b,
            &flow.forward,
            &flow.backward,
            Some(&flow.confidence_forward),
            Some(&flow.confidence_backward),
            ts,
            &self.options.views,
        )?;
        Ok(Interpolated { frames, cut: false })
    }
}

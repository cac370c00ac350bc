//! The full pipeline of the paper: colour correction (§2.2), registration (§2.1), flow both
//! ways, then views or close-ups; as the CLI, the sequence mode and the benchmark drive it.

use glam::DMat3;

use crate::align::{homography_at, ColourMode, ColourTarget, RegisterMode, RegisterParams};
use crate::error::{Error, Result};
use crate::flow::{FlowOutput, FlowParams};
use crate::sequence::{Interpolated, PairInterpolator};
use crate::views::ViewParams;
use crate::{FlowField, Image, Renderer};

/// Options of the whole pipeline.
#[derive(Clone, Debug, Default)]
pub struct PipelineOptions {
    pub flow: FlowParams,
    pub views: ViewParams,
    /// Default `Flow`: the flow sees B corrected to A's colours, outputs keep their own.
    pub colour: ColourMode,
    pub colour_target: ColourTarget,
    /// Registration of B into A's image plane (paper §2.1).
    pub register: RegisterMode,
    pub register_params: RegisterParams,
}

impl PipelineOptions {
    /// Options for video frames: no registration (consecutive frames share an image plane up to
    /// the camera's own motion, which the views must keep).
    pub fn for_video() -> Self {
        Self {
            register: RegisterMode::Off,
            ..Self::default()
        }
    }
}

/// A pair made ready for the flow and the renderer.
pub struct PreparedPair {
    /// What the views are rendered from (B registered into A's frame when registration is on;
    /// colour-corrected with `--colour all`).
    pub render_a: Image,
    pub render_b: Image,
    pub flow: FlowOutput,
    /// x_A ~ H·x_B, when registration changed anything.
    pub homography: Option<DMat3>,
    /// Warnings worth showing the user (a registration that was skipped, colour fallbacks).
    pub warnings: Vec<String>,
}

impl Renderer {
    /// Registration, colour correction and flow both ways for one pair.
    pub fn prepare_pair(
        &self,
        a: &Image,
        b: &Image,
        options: &PipelineOptions,
    ) -> Result<PreparedPair> {
        if (a.width, a.height) != (b.width, b.height) {
            return Err(Error::Invalid(format!(
                "the images differ in size: {}x{} and {}x{}",
                a.width, a.height, b.width, b.height
            )));
        }
        let mut warnings = Vec::new();
        let homography = match &options.register {
            RegisterMode::Off => None,
            RegisterMode::Auto => {
                let reg = self.register(a, b, &options.register_params)?;
                if let Some(w) = &reg.warning {
                    warnings.push(format!("registration: {w}"));
                }
                (!reg.is_identity()).then_some(reg.h)
            }
            RegisterMode::File(path) => Some(crate::align::read_homography(path)?),
        };
        let b_registered = match &homography {
            Some(h) => self.apply_registration(b, h)?,
            None => b.clone(),
        };
        let (flow_a, flow_b) = if options.colour.for_flow() {
            let corrected = self.colour_correct(a, &b_registered, options.colour_target)?;
            warnings.extend(
                corrected
                    .fallbacks()
                    .into_iter()
                    .map(|f| format!("colour: {f}")),
            );
            (corrected.corrected_a, corrected.corrected_b)
        } else {
            (a.clone(), b_registered.clone())
        };
        let flow = self.flow(&flow_a, &flow_b, &options.flow)?;
        let (render_a, render_b) = if options.colour.for_output() {
            (flow_a, flow_b)
        } else {
            (a.clone(), b_registered)
        };
        Ok(PreparedPair {
            render_a,
            render_b,
            flow,
            homography,
            warnings,
        })
    }

    /// Views at every t of a prepared pair, framed as the camera at t (registration undone
    /// progressively, so t = 0 frames as A and t = 1 as B).
    pub fn views_of_pair(
        &self,
        pair: &PreparedPair,
        ts: &[f32],
        options: &PipelineOptions,
    ) -> Result<Vec<Image>> {
        self.views_of_pair_timed(pair, ts, options)
            .map(|(views, _)| views)
    }

    /// [`Renderer::views_of_pair`] with the GPU time of each view-synthesis stage.
    pub fn views_of_pair_timed(
        &self,
        pair: &PreparedPair,
        ts: &[f32],
        options: &PipelineOptions,
    ) -> Result<(Vec<Image>, Vec<crate::gpu::PassTiming>)> {
        let f = &pair.flow;
        let (views, timings) = self.views_from_flow_timed(
            &pair.render_a,
            &pair.render_b,
            &f.forward,
            &f.backward,
            Some(&f.confidence_forward),
            Some(&f.confidence_backward),
            ts,
            &options.views,
        )?;
        let Some(h) = &pair.homography else {
            return Ok((views, timings));
        };
        let framed = views
            .into_iter()
            .zip(ts)
            .map(|(view, &t)| {
                let m = homography_at(h, t as f64, view.width, view.height);
                self.warp_homography(&view, &m, view.width, view.height)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok((framed, timings))
    }

    /// The paper's Fig. 4 pipeline end to end: views of A and B at every t.
    pub fn synthesize_views(
        &self,
        a: &Image,
        b: &Image,
        ts: &[f32],
        options: &PipelineOptions,
    ) -> Result<Vec<Image>> {
        for &t in ts {
            crate::views::check_t(t)?;
        }
        options.flow.validate()?;
        options.views.validate()?;
        let pair = self.prepare_pair(a, b, options)?;
        for w in &pair.warnings {
            log::warn!("{w}");
        }
        self.views_of_pair(&pair, ts, options)
    }
}

impl Renderer {
    /// The paper's Fig. 5 pipeline end to end: the close-up of the view at `params.t`.
    pub fn synthesize_closeup(
        &self,
        a: &Image,
        b: &Image,
        params: &crate::zoom::ZoomParams,
        options: &PipelineOptions,
    ) -> Result<crate::zoom::ZoomOutput> {
        params.validate(a.width, a.height)?;
        options.flow.validate()?;
        options.views.validate()?;
        let pair = self.prepare_pair(a, b, options)?;
        for w in &pair.warnings {
            log::warn!("{w}");
        }
        self.closeup_of_pair(&pair, params, options)
    }

    /// The close-up of a prepared pair. With registration it is computed in A's image plane
    /// (the centre mapped there) and framed back as the camera at t, like the views.
    pub fn closeup_of_pair(
        &self,
        pair: &PreparedPair,
        params: &crate::zoom::ZoomParams,
        options: &PipelineOptions,
    ) -> Result<crate::zoom::ZoomOutput> {
        let (w, h) = (pair.render_a.width, pair.render_a.height);
        params.validate(w, h)?;
        let frame = pair
            .homography
            .map(|m| homography_at(&m, params.t as f64, w, h));
        let mut in_a = params.clone();
        if let Some(m) = &frame {
            let c = params.centre_or_default(w, h);
            let p = *m * glam::DVec3::new(c[0] as f64, c[1] as f64, 1.0);
            in_a.centre = Some([(p.x / p.z) as f32, (p.y / p.z) as f32]);
        }
        let f = &pair.flow;
        let mut out = self.zoom_from_flow(
            &pair.render_a,
            &pair.render_b,
            &f.forward,
            &f.backward,
            Some(&f.confidence_forward),
            Some(&f.confidence_backward),
            &in_a,
            &options.views,
        )?;
        if let Some(m) = &frame {
            out.image = self.warp_homography(&out.image, m, w, h)?;
            out.simple = self.warp_homography(&out.simple, m, w, h)?;
            out.overlay = self.warp_homography(&out.overlay, m, w, h)?;
            out.view = self.warp_homography(&out.view, m, w, h)?;
            out.centre = params.centre_or_default(w, h);
        }
        Ok(out)
    }
}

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

/// The GPU pipeline as a [`PairInterpolator`]: flow both ways once per pair, the cut test, then
/// every in-between view of the pair.
pub struct GpuInterpolator<'a> {
    pub renderer: &'a Renderer,
    pub options: PipelineOptions,
    /// The score of the last pair, for reporting.
    pub last_score: Option<CutScore>,
}

impl<'a> GpuInterpolator<'a> {
    pub fn new(renderer: &'a Renderer, options: PipelineOptions) -> Self {
        Self {
            renderer,
            options,
            last_score: None,
        }
    }
}

impl PairInterpolator for GpuInterpolator<'_> {
    fn interpolate(&mut self, a: &Image, b: &Image, ts: &[f32]) -> Result<Interpolated> {
        let pair = self.renderer.prepare_pair(a, b, &self.options)?;
        let score = cut_score(&pair.render_a, &pair.render_b, &pair.flow.forward, 4);
        self.last_score = Some(score);
        if score.is_cut() {
            return Ok(Interpolated {
                frames: Vec::new(),
                cut: true,
            });
        }
        let frames = self.renderer.views_of_pair(&pair, ts, &self.options)?;
        Ok(Interpolated { frames, cut: false })
    }
}

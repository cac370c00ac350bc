//! The full pipeline of the paper: colour correction (§2.2), registration (§2.1), flow both
//! ways, then views or close-ups; as the CLI, the sequence mode and the benchmark drive it.

use glam::DMat3;

use crate::align::{
    homography_at, ColourMode, ColourPlan, ColourRefine, ColourTarget, Lut, RegisterMode,
    RegisterParams,
};
use crate::error::{Error, Result};
use crate::flow::{FlowOutput, FlowParams};
use crate::sequence::{Interpolated, PairInterpolator};
use crate::views::ViewParams;
use crate::{FlowField, Image, Mask, Renderer};

/// Options of the whole pipeline.
#[derive(Clone, Debug, Default)]
pub struct PipelineOptions {
    pub flow: FlowParams,
    pub views: ViewParams,
    /// Default `Flow`: the flow sees B corrected to A's colours, outputs keep their own.
    pub colour: ColourMode,
    pub colour_target: ColourTarget,
    /// Whether the flow's colour LUTs are refined from a first flow's correspondences.
    pub colour_refine: ColourRefine,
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

    /// These options with the flow's depth fill on ([`crate::flow::FlowParams::depth_fill`]):
    /// for a pair whose close-up will be made.
    pub fn with_depth_fill(mut self) -> Self {
        self.flow.depth_fill = true;
        self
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

/// The colour LUTs the flow of a pair sees (paper §2.2, then src/align/colour_refine.rs).
pub struct FlowColour {
    pub lut_a: Lut,
    pub lut_b: Lut,
    /// Channels that fell back to the identity, a refinement that was skipped.
    pub warnings: Vec<String>,
}

impl FlowColour {
    /// A and B through their LUTs (an identity LUT leaves its image as it is).
    pub fn apply(&self, renderer: &Renderer, a: &Image, b: &Image) -> Result<(Image, Image)> {
        let through = |img: &Image, lut: &Lut| {
            if *lut == Lut::identity(lut.entries()) {
                Ok(img.clone())
            } else {
                renderer.apply_lut(img, lut)
            }
        };
        Ok((through(a, &self.lut_a)?, through(b, &self.lut_b)?))
    }
}

impl Renderer {
    /// The flow's colour LUTs of a pair: the 3-section percentile fit, then as
    /// `options.colour_refine` plans from it: left as it is, dropped (the exposures match, so
    /// the fit only answers differences of content), or replaced by the flow-aligned
    /// refinement, where a first flow through the fit gives consistent correspondences whose
    /// joint histograms (GPU) measure the tone curve itself. The refinement costs one more
    /// flow, so by default it runs only when the exposures differ.
    pub fn flow_colour(
        &self,
        a: &Image,
        b: &Image,
        options: &PipelineOptions,
    ) -> Result<FlowColour> {
        let (lut_a, lut_b, fits_a, fits_b) = self.colour_luts(a, b, options.colour_target)?;
        let mut fitted = FlowColour {
            warnings: crate::align::colour::fallback_notes(&fits_a, &fits_b),
            lut_a,
            lut_b,
        };
        match options.colour_refine.plan(&[&fitted.lut_a, &fitted.lut_b]) {
            ColourPlan::Fit => return Ok(fitted),
            ColourPlan::Identity => {
                let identity = Lut::identity(fitted.lut_a.entries());
                return Ok(FlowColour {
                    lut_a: identity.clone(),
                    lut_b: identity,
                    warnings: fitted.warnings,
                });
            }
            ColourPlan::Refine => {}
        }
        let (first_a, first_b) = fitted.apply(self, a, b)?;
        let params = options
            .flow
            .with_offset_compensation_for(&[&fitted.lut_a, &fitted.lut_b]);
        let first = self.flow(&first_a, &first_b, &params)?;
        // Pairs whose flow checks out and is textured: weak-texture pixels (a confidence below
        // 1/e without an occlusion) are left out too, which measured better on `exposure` than
        // the occlusion mask alone (close-up at 160×120 30.38 against 29.24 dB).
        let unreliable =
            crate::flow::mask_below_threshold(&first.confidence_forward, a.width, a.height);
        let joint = self.colour_joint_histograms(a, b, &first.forward, &unreliable)?;
        let pixels = a.width as u64 * a.height as u64;
        match crate::align::colour_refine::refined_luts(
            &joint,
            options.colour_target,
            (&fitted.lut_a, &fitted.lut_b),
            pixels,
        ) {
            Ok((lut_a, lut_b)) => {
                log::info!(
                    "colour: tone curve measured on {} consistent pixel pairs (moves colours by \
                     up to {:.3}; the percentile fit by {:.3})",
                    joint.pairs(),
                    lut_a.max_change().max(lut_b.max_change()),
                    fitted.lut_a.max_change().max(fitted.lut_b.max_change())
                );
                Ok(FlowColour {
                    lut_a,
                    lut_b,
                    warnings: Vec::new(),
                })
            }
            Err(why) => {
                fitted
                    .warnings
                    .push(format!("flow-aligned refinement skipped: {why}"));
                Ok(fitted)
            }
        }
    }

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
        let mut flow_params = options.flow.clone();
        let (flow_a, flow_b) = if options.colour.for_flow() {
            let colour = self.flow_colour(a, &b_registered, options)?;
            warnings.extend(colour.warnings.iter().map(|w| format!("colour: {w}")));
            flow_params = flow_params.with_offset_compensation_for(&[&colour.lut_a, &colour.lut_b]);
            colour.apply(self, a, &b_registered)?
        } else {
            (a.clone(), b_registered.clone())
        };
        let flow = self.flow(&flow_a, &flow_b, &flow_params)?;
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
        if options.register == RegisterMode::Off {
            return Ok(self.interpolate_resident(a, b, ts, options)?.0);
        }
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
        let pair = self.prepare_pair(a, b, &options.clone().with_depth_fill())?;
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
        let mut out = self.zoom_from_flow_and_depth(
            &pair.render_a,
            &pair.render_b,
            [&f.forward, &f.backward],
            f.depth(),
            [Some(&f.confidence_forward), Some(&f.confidence_backward)],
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
    /// Share of A's pixels in the forward flow's occlusion mask: the forward–backward check
    /// failed, or the match leaves the image.
    pub inconsistent_share: f32,
}

impl CutScore {
    /// A cut: the frames differ a lot and motion explains little of it, or most of A has no
    /// consistent match in B. Plain fast motion leaves a large unwarped error but a small warped
    /// one; a static shot leaves both small. A cut to a shot of the same palette (the same
    /// frame mirrored or turned over: 93–98 % inconsistent at 1280×720) lets the flow find
    /// enough similar colours to halve the error, but it finds them inconsistently both ways,
    /// where real motion stays mostly consistent (the bundled pair 1 %, a 150 px pan of it
    /// 25 %, the scenes 5–6 %).
    pub fn is_cut(&self) -> bool {
        (self.warped_error > 0.08 && self.warped_error > 0.6 * self.unwarped_error)
            || self.inconsistent_share > 0.5
    }
}

/// Scores the pair on every `step`-th pixel of each `step`-th row; `occlusion` is the forward
/// flow's occlusion mask, of every pixel.
pub fn cut_score(
    a: &Image,
    b: &Image,
    forward: &FlowField,
    occlusion: &Mask,
    step: u32,
) -> CutScore {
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
    let inconsistent = occlusion.values.iter().filter(|&&o| o).count();
    CutScore {
        warped_error: (warped / n) as f32,
        unwarped_error: (unwarped / n) as f32,
        inconsistent_share: inconsistent as f32 / occlusion.values.len().max(1) as f32,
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
        let flow = &pair.flow;
        let score = cut_score(
            &pair.render_a,
            &pair.render_b,
            &flow.forward,
            &flow.occlusion_forward,
            4,
        );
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

/// Buffers and bind groups of the GPU-resident interpolation of one size and view count.
struct ResidentResources {
    width: u32,
    height: u32,
    views: usize,
    image_a: wgpu::Buffer,
    image_b: wgpu::Buffer,
    flow_in_a: wgpu::Buffer,
    flow_in_b: wgpu::Buffer,
    lut_a: wgpu::Buffer,
    lut_b: wgpu::Buffer,
    luma_a: wgpu::Buffer,
    luma_b: wgpu::Buffer,
    forward: wgpu::Buffer,
    backward: wgpu::Buffer,
    confidence_forward: wgpu::Buffer,
    confidence_backward: wgpu::Buffer,
    outputs: Vec<wgpu::Buffer>,
    staging: wgpu::Buffer,
    lut_bind_a: wgpu::BindGroup,
    lut_bind_b: wgpu::BindGroup,
    /// Luma of the LUT outputs, and of the uploaded images where an image needs no LUT.
    luma_bind_a: wgpu::BindGroup,
    luma_bind_b: wgpu::BindGroup,
    luma_bind_raw_a: wgpu::BindGroup,
    luma_bind_raw_b: wgpu::BindGroup,
}

/// The GPU-resident interpolation: one encoder per frame from the uploaded pair to the views,
/// nothing read back until the views are done.
pub struct ResidentPasses {
    luma: wgpu::ComputePipeline,
    resources: std::sync::Mutex<Option<ResidentResources>>,
    timer: std::sync::Mutex<crate::gpu::Timer>,
}

impl crate::render::PassSet for ResidentPasses {
    fn create(gpu: &crate::Gpu) -> std::result::Result<Self, crate::GpuError> {
        Ok(Self {
            luma: gpu.compute_pipeline("luma", "main")?,
            resources: std::sync::Mutex::new(None),
            timer: std::sync::Mutex::new(crate::gpu::Timer::new(gpu, 256)),
        })
    }
}

impl ResidentPasses {
    fn allocate(
        &self,
        gpu: &crate::Gpu,
        colour: &crate::align::colour::ColourPasses,
        width: u32,
        height: u32,
        views: usize,
    ) -> ResidentResources {
        let n = width as u64 * height as u64;
        let entries = crate::align::colour::LUT_ENTRIES as u64;
        let b = |label: &str, bytes: u64| gpu.storage_buffer(label, bytes);
        let image_a = b("resident image A", n * 16);
        let image_b = b("resident image B", n * 16);
        let flow_in_a = b("resident flow input A", n * 16);
        let flow_in_b = b("resident flow input B", n * 16);
        let lut_a = b("resident LUT A", 3 * entries * 4);
        let lut_b = b("resident LUT B", 3 * entries * 4);
        let luma_a = b("resident luma A", n * 4);
        let luma_b = b("resident luma B", n * 4);
        let extent = gpu.uniform_buffer(
            "resident extent",
            &crate::gpu_data::Extent { width, height },
        );
        let lut_params = gpu.uniform_buffer(
            "resident LUT params",
            &crate::gpu_data::LutParams {
                width,
                height,
                entries: entries as u32,
                _pad: 0,
            },
        );
        let lut_bind_a = colour.bind_apply(gpu, &lut_params, &image_a, &lut_a, &flow_in_a);
        let lut_bind_b = colour.bind_apply(gpu, &lut_params, &image_b, &lut_b, &flow_in_b);
        let luma_bind_a = gpu.bind_buffers("luma A", &self.luma, &[&extent, &flow_in_a, &luma_a]);
        let luma_bind_b = gpu.bind_buffers("luma B", &self.luma, &[&extent, &flow_in_b, &luma_b]);
        let luma_bind_raw_a = gpu.bind_buffers("luma A", &self.luma, &[&extent, &image_a, &luma_a]);
        let luma_bind_raw_b = gpu.bind_buffers("luma B", &self.luma, &[&extent, &image_b, &luma_b]);
        ResidentResources {
            width,
            height,
            views,
            forward: b("resident flow A→B", n * 8),
            backward: b("resident flow B→A", n * 8),
            confidence_forward: b("resident confidence A→B", n * 4),
            confidence_backward: b("resident confidence B→A", n * 4),
            outputs: (0..views)
                .map(|k| b(&format!("resident view {k}"), n * 16))
                .collect(),
            staging: gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("resident views readback"),
                size: n * 16 * views as u64,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            image_a,
            image_b,
            flow_in_a,
            flow_in_b,
            lut_a,
            lut_b,
            luma_a,
            luma_b,
            lut_bind_a,
            lut_bind_b,
            luma_bind_a,
            luma_bind_b,
            luma_bind_raw_a,
            luma_bind_raw_b,
        }
    }
}

impl Renderer {
    /// Views at every t of a pair recorded into ONE command encoder: upload, colour LUT (fitted
    /// from GPU histograms beforehand), luma, flow both ways, splat, fusion and hole filling,
    /// then a single readback; with the GPU time of each pass. Registration is not part of this
    /// path (`options.register` must be off): use [`Renderer::synthesize_views`] for that.
    pub fn interpolate_resident(
        &self,
        a: &Image,
        b: &Image,
        ts: &[f32],
        options: &PipelineOptions,
    ) -> Result<(Vec<Image>, Vec<crate::gpu::PassTiming>)> {
        if options.register != RegisterMode::Off {
            return Err(Error::Invalid(
                "the GPU-resident interpolation does not register; use synthesize_views".into(),
            ));
        }
        if (a.width, a.height) != (b.width, b.height) {
            return Err(Error::Invalid(format!(
                "the images differ in size: {}x{} and {}x{}",
                a.width, a.height, b.width, b.height
            )));
        }
        if ts.is_empty() {
            return Err(Error::Invalid("no values of t".into()));
        }
        for &t in ts {
            crate::views::check_t(t)?;
        }
        options.flow.validate()?;
        options.views.validate()?;
        let (w, h) = (a.width, a.height);
        let n = w as usize * h as usize;
        if a.pixels.len() != n || b.pixels.len() != n {
            return Err(Error::Invalid(
                "image pixel count does not match its size".into(),
            ));
        }
        let gpu = self.gpu();
        gpu.check_size(w, h, crate::views::MAX_BINDING_BYTES_PER_PIXEL)?;
        let colour = self.pass_set::<crate::align::colour::ColourPasses>()?;
        let flow = self.pass_set::<crate::flow::FlowPasses>()?;
        let views = self.pass_set::<crate::views::ViewPasses>()?;
        let resident = self.pass_set::<ResidentPasses>()?;
        // The LUT fit reads back two small histograms per pair: it parameterises the frame's
        // passes, like the flow parameters, before the frame's encoder starts.
        // `None`: the image goes to the flow (and the views) as it is.
        let mut flow_params = options.flow.clone();
        let (lut_a, lut_b) = if options.colour.for_flow() {
            let FlowColour {
                lut_a: la,
                lut_b: lb,
                ..
            } = self.flow_colour(a, b, options)?;
            flow_params = flow_params.with_offset_compensation_for(&[&la, &lb]);
            let keep = |lut: crate::align::Lut| {
                (lut != crate::align::Lut::identity(crate::align::colour::LUT_ENTRIES))
                    .then_some(lut)
            };
            (keep(la), keep(lb))
        } else {
            (None, None)
        };

        // Views are rendered and read back in batches (all at once unless there are many).
        let batch = crate::views::views_per_batch(gpu, n as u64).min(ts.len());
        let mut slot = resident.resources.lock().unwrap_or_else(|p| p.into_inner());
        if slot
            .as_ref()
            .is_none_or(|r| (r.width, r.height, r.views) != (w, h, batch))
        {
            *slot = Some(resident.allocate(gpu, &colour, w, h, batch));
        }
        let r = slot.as_ref().expect("allocated above");
        gpu.queue
            .write_buffer(&r.image_a, 0, bytemuck::cast_slice(&a.pixels));
        gpu.queue
            .write_buffer(&r.image_b, 0, bytemuck::cast_slice(&b.pixels));
        for (lut, buffer) in [(&lut_a, &r.lut_a), (&lut_b, &r.lut_b)] {
            if let Some(lut) = lut {
                gpu.queue
                    .write_buffer(buffer, 0, bytemuck::cast_slice(&lut.flat()));
            }
        }

        let mut timer = resident.timer.lock().unwrap_or_else(|p| p.into_inner());
        timer.reset();
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("resident interpolation"),
            });
        {
            let mut pass = crate::gpu::timing::timed_pass(
                &mut encoder,
                "colour LUT and luma",
                Some(&mut timer),
            );
            if lut_a.is_some() {
                colour.record_apply(&mut pass, &r.lut_bind_a, w, h);
            }
            if lut_b.is_some() {
                colour.record_apply(&mut pass, &r.lut_bind_b, w, h);
            }
            let luma_a = if lut_a.is_some() {
                &r.luma_bind_a
            } else {
                &r.luma_bind_raw_a
            };
            let luma_b = if lut_b.is_some() {
                &r.luma_bind_b
            } else {
                &r.luma_bind_raw_b
            };
            pass.set_pipeline(&resident.luma);
            for bind in [luma_a, luma_b] {
                pass.set_bind_group(0, bind, &[]);
                pass.dispatch_workgroups(crate::gpu::groups(w, 8), crate::gpu::groups(h, 8), 1);
            }
        }
        flow.record_into(
            gpu,
            &mut encoder,
            &r.luma_a,
            &r.luma_b,
            w,
            h,
            &flow_params,
            Some(&mut timer),
            &crate::flow::FlowTargets {
                forward: &r.forward,
                backward: &r.backward,
                confidence_forward: &r.confidence_forward,
                confidence_backward: &r.confidence_backward,
                // The images the lumas were taken from.
                colour: [
                    if lut_a.is_some() {
                        &r.flow_in_a
                    } else {
                        &r.image_a
                    },
                    if lut_b.is_some() {
                        &r.flow_in_b
                    } else {
                        &r.image_b
                    },
                ],
                consistency: None,
                depth: None,
            },
        )?;
        // `--colour all` renders from the corrected images, `flow` from the originals.
        let corrected = |lut: &Option<crate::align::Lut>, out, raw| {
            if lut.is_some() && options.colour.for_output() {
                out
            } else {
                raw
            }
        };
        let render_a = corrected(&lut_a, &r.flow_in_a, &r.image_a);
        let render_b = corrected(&lut_b, &r.flow_in_b, &r.image_b);
        let inputs = crate::views::ViewInputs {
            image_a: render_a,
            image_b: render_b,
            flow_ab: &r.forward,
            flow_ba: &r.backward,
            conf_ab: &r.confidence_forward,
            conf_ba: &r.confidence_backward,
            width: w,
            height: h,
            // The colour LUT maps colour channels only: alpha stays as uploaded.
            opaque: crate::views::both_opaque(a, b),
        };
        let outputs: Vec<&wgpu::Buffer> = r.outputs.iter().collect();
        // The first batch shares the flow's encoder; later ones reuse its resident results.
        views.render_in_batches(
            gpu,
            encoder,
            &inputs,
            ts,
            &options.views,
            &outputs,
            &r.staging,
            &mut timer,
        )
    }
}

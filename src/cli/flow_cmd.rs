//! `closeup flow A B -o AB.flo [--backward BA.flo] [--viz AB.png] [--confidence C.png]`.

use std::path::PathBuf;

use anyhow::anyhow;
use clap::Args;
use closeup::flow::FlowParams;
use closeup::io;
use closeup::Image;

use super::{CliResult, Failure, GlobalArgs};

/// The flow estimator's parameters as flags (shared by every command that computes flow).
#[derive(Args, Clone, Debug)]
pub struct FlowParamArgs {
    /// Most pyramid levels, full resolution included.
    #[arg(long, default_value_t = FlowParams::default().levels)]
    pub flow_levels: u32,
    /// Smallest side of the coarsest pyramid level.
    #[arg(long, default_value_t = FlowParams::default().min_level_side)]
    pub flow_min_side: u32,
    /// Finest level LK runs at (0 = full resolution; 1 = half, faster).
    #[arg(long, default_value_t = FlowParams::default().finest_level)]
    pub flow_finest_level: u32,
    /// LK also stops at the first level with at most this many pixels (0 = no limit), so the
    /// cost does not grow with the image.
    #[arg(long, default_value_t = FlowParams::default().max_work_pixels)]
    pub flow_max_work_pixels: u32,
    /// LK window radius in pixels (1..=4).
    #[arg(long, default_value_t = FlowParams::default().window_radius)]
    pub flow_window_radius: u32,
    /// LK window Gaussian sigma in pixels.
    #[arg(long, default_value_t = FlowParams::default().window_sigma)]
    pub flow_window_sigma: f32,
    /// Warp-and-solve iterations at the finest LK level.
    #[arg(long, default_value_t = FlowParams::default().iterations)]
    pub flow_iterations: u32,
    /// Extra warp-and-solve iterations at each coarser level.
    #[arg(long, default_value_t = FlowParams::default().coarse_extra_iterations)]
    pub flow_coarse_extra_iterations: u32,
    /// Regularisation added to the structure tensor.
    #[arg(long, default_value_t = FlowParams::default().regularisation)]
    pub flow_regularisation: f32,
    /// Regularisation of the second estimate that gives a close-up its depth flows (`zoom`,
    /// `eval`, `demo`); the views' flows keep `--flow-regularisation`.
    #[arg(long, default_value_t = FlowParams::default().depth_regularisation)]
    pub flow_depth_regularisation: f32,
    /// Weight in [0, 1] of the brightness-offset compensation of the LK solve: each window's
    /// brightness offset is solved for with its motion (0 = plain brightness constancy); auto
    /// gives 0.5 to a pair whose colour correction is (nearly) the identity, rising to 1 as
    /// the correction moves the colours.
    #[arg(long, default_value = "auto", value_name = "auto|WEIGHT", value_parser = parse_offset_compensation)]
    pub flow_offset_compensation: OffsetCompensationArg,
    /// Offset (pixels of the level) of the neighbours whose flow each pixel tries after each
    /// level's LK, also at half and twice this distance (0 = no candidate selection).
    #[arg(long, default_value_t = FlowParams::default().select_offset)]
    pub flow_select_offset: u32,
    /// Forward-backward error (px) above which a pixel counts as occluded.
    #[arg(long, default_value_t = FlowParams::default().fb_threshold)]
    pub flow_fb_threshold: f32,
    /// Iterations of the edge-aware, confidence-weighted smoothing.
    #[arg(long, default_value_t = FlowParams::default().smoothing_iterations)]
    pub flow_smoothing_iterations: u32,
    /// At most this many smoothing iterations at the finest LK level.
    #[arg(long, default_value_t = FlowParams::default().finest_smoothing_iterations)]
    pub flow_finest_smoothing_iterations: u32,
    /// Radius of the edge-aware smoothing.
    #[arg(long, default_value_t = FlowParams::default().smoothing_radius)]
    pub flow_smoothing_radius: u32,
    /// Colour sigma of the edge-aware smoothing (RGB in [0, 1]).
    #[arg(long, default_value_t = FlowParams::default().colour_sigma)]
    pub flow_colour_sigma: f32,
    /// Linearisations of the variational refinement at the finest LK level and the coarser ones of at least 40 px (0 = off).
    #[arg(long, default_value_t = FlowParams::default().variational_iterations)]
    pub flow_variational_iterations: u32,
    /// Red-black sweeps per linearisation of the variational refinement.
    #[arg(long, default_value_t = FlowParams::default().variational_sweeps)]
    pub flow_variational_sweeps: u32,
    /// Smoothness weight (total variation) of the variational refinement.
    #[arg(long, default_value_t = FlowParams::default().variational_alpha)]
    pub flow_variational_alpha: f32,
    /// Weight of the gradient-constancy data term of the variational refinement against its
    /// brightness term (0 = brightness constancy only); it tolerates smooth brightness offsets.
    #[arg(long, default_value_t = FlowParams::default().variational_gamma)]
    pub flow_variational_gamma: f32,
    /// Smallest eigenvalue of a window's structure tensor at which its confidence is halved
    /// (0 = textureless windows count as much as textured ones).
    #[arg(long, default_value_t = FlowParams::default().texture_threshold)]
    pub flow_texture_threshold: f32,
    /// Areas of exactly constant colour (no motion to measure) take the smallest flow of the
    /// textured surround they touch where its image varies along that flow, their farthest
    /// neighbour (`farthest`), or keep what the smoothing carried in from their edges (`off`).
    #[arg(long, value_enum, default_value_t = FlatPriorArg::Farthest)]
    pub flow_flat_prior: FlatPriorArg,
    /// Aperture correction of rigid pairs: where the flow field is that of a rigid scene,
    /// vectors on edges and thin lines move along their structure onto the epipolar line and
    /// thin structures search their own motion along it (`rigid`), or only move onto the line
    /// (`project`), or keep the motion along the structure that the smoothing gave them (`off`).
    #[arg(long, value_enum, default_value_t = EpipolarArg::Rigid)]
    pub flow_epipolar: EpipolarArg,
    /// Pixels occluded in the other view (forward–backward check failed, match inside the
    /// image) take the flow of the nearest non-occluded neighbour, among eight directions, of
    /// the most similar colour (`colour`), or keep what the smoothing gave them (`off`).
    #[arg(long, value_enum, default_value_t = OcclusionFillArg::Colour)]
    pub flow_occlusion_fill: OcclusionFillArg,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum OcclusionFillArg {
    Colour,
    Off,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum EpipolarArg {
    Rigid,
    Project,
    Off,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum FlatPriorArg {
    Farthest,
    Off,
}

/// `auto` (`None`) or a weight in [0, 1]; a type of its own because clap reads an `Option`
/// field as "the flag may be absent".
#[derive(Clone, Copy, Debug)]
pub struct OffsetCompensationArg(pub Option<f32>);

fn parse_offset_compensation(s: &str) -> Result<OffsetCompensationArg, String> {
    if s == "auto" {
        return Ok(OffsetCompensationArg(None));
    }
    match s.parse::<f32>() {
        Ok(k) if (0.0..=1.0).contains(&k) => Ok(OffsetCompensationArg(Some(k))),
        _ => Err(format!("'{s}' is not auto or a weight in [0, 1]")),
    }
}

impl FlowParamArgs {
    pub fn params(&self) -> FlowParams {
        FlowParams {
            levels: self.flow_levels,
            min_level_side: self.flow_min_side,
            finest_level: self.flow_finest_level,
            max_work_pixels: self.flow_max_work_pixels,
            window_radius: self.flow_window_radius,
            window_sigma: self.flow_window_sigma,
            iterations: self.flow_iterations,
            regularisation: self.flow_regularisation,
            depth_regularisation: self.flow_depth_regularisation,
            offset_compensation: self.flow_offset_compensation.0,
            coarse_extra_iterations: self.flow_coarse_extra_iterations,
            select_offset: self.flow_select_offset,
            finest_smoothing_iterations: self.flow_finest_smoothing_iterations,
            fb_threshold: self.flow_fb_threshold,
            smoothing_iterations: self.flow_smoothing_iterations,
            smoothing_radius: self.flow_smoothing_radius,
            colour_sigma: self.flow_colour_sigma,
            variational_iterations: self.flow_variational_iterations,
            variational_sweeps: self.flow_variational_sweeps,
            variational_alpha: self.flow_variational_alpha,
            variational_gamma: self.flow_variational_gamma,
            texture_threshold: self.flow_texture_threshold,
            flat_prior: self.flow_flat_prior == FlatPriorArg::Farthest,
            epipolar: self.flow_epipolar != EpipolarArg::Off,
            epipolar_search: self.flow_epipolar == EpipolarArg::Rigid,
            occlusion_fill: self.flow_occlusion_fill == OcclusionFillArg::Colour,
            ..FlowParams::default()
        }
    }
}

#[derive(Args)]
pub struct FlowArgs {
    /// First image (view 0).
    pub a: PathBuf,
    /// Second image (view 1).
    pub b: PathBuf,
    /// Flow A→B (Middlebury .flo).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Flow B→A (.flo).
    #[arg(long, value_name = "BA.flo")]
    pub backward: Option<PathBuf>,
    /// Colour-wheel picture of the A→B flow (PNG).
    #[arg(long, value_name = "AB.png")]
    pub viz: Option<PathBuf>,
    /// Confidence of the A→B flow as a grey PNG (white = consistent both ways).
    #[arg(long, value_name = "C.png")]
    pub confidence: Option<PathBuf>,
    /// Print per-pass GPU times.
    #[arg(long)]
    pub timing: bool,
    #[command(flatten)]
    pub pipeline: super::PipelineArgs,
}

pub fn run(global: &GlobalArgs, args: FlowArgs) -> CliResult {
    super::check_image_outputs(
        args.viz
            .iter()
            .chain(&args.confidence)
            .map(PathBuf::as_path),
    )?;
    super::check_output_folders(
        std::iter::once(&args.output)
            .chain(&args.backward)
            .map(PathBuf::as_path),
    )?;
    let super::Pair { a, b, .. } = super::read_pair(&args.a, &args.b)?;
    let min = closeup::flow::MIN_SIDE;
    if a.width < min || a.height < min {
        return Err(Failure::Runtime(anyhow!(
            "'{}' is {}x{}: optical flow needs at least {min}x{min} pixels",
            args.a.display(),
            a.width,
            a.height
        )));
    }
    let options = args.pipeline.options()?;
    let renderer = global.renderer()?;
    let started = std::time::Instant::now();
    // Colour correction (and registration, when asked) change only what the estimator sees;
    // with registration the flow maps A to B resampled into A's frame.
    let pair = renderer.prepare_pair(&a, &b, &options)?;
    for w in &pair.warnings {
        log::warn!("{w}");
    }
    let out = pair.flow;
    let elapsed = started.elapsed();
    io::write_flo(&args.output, &out.forward).map_err(anyhow::Error::from)?;
    if let Some(path) = &args.backward {
        io::write_flo(path, &out.backward).map_err(anyhow::Error::from)?;
    }
    if let Some(path) = &args.viz {
        io::write_image(
            path,
            &io::flow_to_colour(&out.forward, None),
            io::BitDepth::Eight,
        )
        .map_err(anyhow::Error::from)?;
    }
    if let Some(path) = &args.confidence {
        let mut img = Image::filled(a.width, a.height, [0.0, 0.0, 0.0, 1.0]);
        for (p, &c) in img.pixels.iter_mut().zip(&out.confidence_forward) {
            *p = [c, c, c, 1.0];
        }
        io::write_image(path, &img, io::BitDepth::Eight).map_err(anyhow::Error::from)?;
    }
    if args.timing {
        for t in &out.timings {
            println!("{:<28} {:8.2} ms", t.name, t.gpu_ms);
        }
        println!(
            "{:<28} {:8.2} ms",
            "wall (incl. upload, readback)",
            elapsed.as_secs_f64() * 1e3
        );
    } else if !global.quiet {
        let occluded = out.occlusion_forward.values.iter().filter(|v| **v).count();
        eprintln!(
            "flow {}x{} in {:.0} ms; {:.1}% of pixels fail the forward-backward check",
            a.width,
            a.height,
            elapsed.as_secs_f64() * 1e3,
            100.0 * occluded as f64 / out.occlusion_forward.values.len() as f64
        );
    }
    Ok(())
}

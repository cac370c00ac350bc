//! Argument parsing and the subcommands.

mod bench_cmd;
mod colour_cmd;
mod demo_cmd;
mod eval_cmd;
mod flow_cmd;
mod info;
mod interpolate_cmd;
mod register_cmd;
mod scene_cmd;
mod sequence_cmd;
mod zoom_cmd;

use clap::{Args, Parser, Subcommand};

/// How a command failed: usage errors exit 2, everything else 1.
pub enum Failure {
    Usage(String),
    Runtime(anyhow::Error),
}

impl From<anyhow::Error> for Failure {
    fn from(e: anyhow::Error) -> Self {
        Failure::Runtime(e)
    }
}

impl From<closeup::Error> for Failure {
    fn from(e: closeup::Error) -> Self {
        Failure::Runtime(e.into())
    }
}

pub type CliResult = Result<(), Failure>;

/// `--resample cubic|splat`, as a one-line usage error otherwise.
pub(crate) fn parse_resample(s: &str) -> Result<closeup::views::Resampling, Failure> {
    s.parse()
        .map_err(|e: String| Failure::Usage(format!("--resample: {e}")))
}

/// Rejects, before any work is done, image outputs whose extension names no format closeup
/// writes (PNG, JPEG, TIFF): a usage error, and nothing is written; and those whose folder does
/// not exist (exit 1, as the write itself would fail).
pub(crate) fn check_image_outputs<'a>(
    paths: impl IntoIterator<Item = &'a std::path::Path>,
) -> CliResult {
    // Every extension first: a usage error outranks a runtime one.
    let paths: Vec<&std::path::Path> = paths.into_iter().collect();
    for path in &paths {
        closeup::io::OutputFormat::of_path(path).map_err(|e| Failure::Usage(e.to_string()))?;
    }
    check_output_folders(paths)
}

/// Refuses outputs whose folder does not exist before any work is done (the write would fail
/// the same way, but only after the GPU work).
pub(crate) fn check_output_folders<'a>(
    paths: impl IntoIterator<Item = &'a std::path::Path>,
) -> CliResult {
    for path in paths {
        closeup::io::check_output_folder(path).map_err(anyhow::Error::from)?;
    }
    Ok(())
}

#[derive(Parser)]
#[command(
    name = "closeup",
    version,
    about = "Virtual viewpoints and close-ups from two photographs, by optical flow on the GPU"
)]
pub struct Cli {
    #[command(flatten)]
    pub global: GlobalArgs,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Args, Clone)]
pub struct GlobalArgs {
    /// Use the adapter whose name contains this (case-insensitive); also CLOSEUP_ADAPTER.
    #[arg(long, global = true, value_name = "NAME")]
    pub adapter: Option<String>,
    /// Print only warnings and errors.
    #[arg(long, short, global = true)]
    pub quiet: bool,
}

impl GlobalArgs {
    pub fn renderer(&self) -> anyhow::Result<closeup::Renderer> {
        Ok(closeup::Renderer::new(&closeup::GpuOptions {
            adapter: self.adapter.clone(),
            pipeline_cache: true,
            max_buffer_bytes: None,
        })?)
    }
}

#[derive(Subcommand)]
pub enum Command {
    /// Adapter, backend, driver, and the limits and features that matter here.
    Info(info::InfoArgs),
    /// Render a synthetic ground-truth scene (views, exact flow, occlusion, dolly close-ups).
    Scene(scene_cmd::SceneArgs),
    /// Score the pipeline and the baselines on a scene folder.
    Eval(eval_cmd::EvalArgs),
    /// Offline frame generation: N−1 interpolated frames between consecutive frames.
    Sequence(sequence_cmd::SequenceArgs),
    /// Interpolation speed: per-pass GPU time, wall time per frame, frames per second.
    Bench(bench_cmd::BenchArgs),
    /// The main job on the bundled assets: figures, scores and timings.
    Demo(demo_cmd::DemoArgs),
    /// Optical flow both ways (pyramid Lucas-Kanade on the GPU), confidence and visualisation.
    Flow(flow_cmd::FlowArgs),
    /// Virtual views at t between (or beyond) the two photographs (the paper's Fig. 4).
    Interpolate(interpolate_cmd::InterpolateArgs),
    /// Close-up by flow-driven radial stretch: a camera moved towards a point (the paper's Fig. 5).
    Zoom(zoom_cmd::ZoomArgs),
    /// Colour correction of B towards A (3-section transfer function LUT).
    Colour(colour_cmd::ColourArgs),
    /// Register B onto A's image plane (homography), removing camera rotation.
    Register(register_cmd::RegisterArgs),
}

pub fn run(cli: Cli) -> CliResult {
    match cli.command {
        Command::Info(args) => info::run(&cli.global, args),
        Command::Scene(args) => scene_cmd::run(&cli.global, args),
        Command::Eval(args) => eval_cmd::run(&cli.global, args),
        Command::Demo(args) => demo_cmd::run(&cli.global, args),
        Command::Bench(args) => bench_cmd::run(&cli.global, args),
        Command::Sequence(args) => sequence_cmd::run(&cli.global, args),
        Command::Flow(args) => flow_cmd::run(&cli.global, args),
        Command::Colour(args) => colour_cmd::run(&cli.global, args),
        Command::Register(args) => register_cmd::run(&cli.global, args),
        Command::Interpolate(args) => interpolate_cmd::run(&cli.global, args),
        Command::Zoom(args) => zoom_cmd::run(&cli.global, args),
    }
}

/// The two input images of a pair command, and the bit depth its image outputs are written
/// with: 16-bit where either input is deeper than 8 bits, so their precision is kept.
pub struct Pair {
    pub a: closeup::Image,
    pub b: closeup::Image,
    pub output_depth: closeup::io::BitDepth,
}

/// Reads the two input images of a pair command; they must be the same size.
pub fn read_pair(a: &std::path::Path, b: &std::path::Path) -> Result<Pair, Failure> {
    let read = |p| closeup::io::read_image_with_info(p).map_err(|e| Failure::Runtime(e.into()));
    let (ia, info_a) = read(a)?;
    let (ib, info_b) = read(b)?;
    let output_depth = closeup::io::BitDepth::for_outputs_of(&[info_a.bit_depth, info_b.bit_depth]);
    if (ia.width, ia.height) != (ib.width, ib.height) {
        return Err(Failure::Runtime(anyhow::anyhow!(
            "'{}' is {}x{} but '{}' is {}x{}: the images must be the same size",
            a.display(),
            ia.width,
            ia.height,
            b.display(),
            ib.width,
            ib.height
        )));
    }
    Ok(Pair {
        a: ia,
        b: ib,
        output_depth,
    })
}

/// The pipeline options shared by flow, interpolate, zoom, sequence, eval and bench.
#[derive(Args, Clone)]
pub struct PipelineArgs {
    /// Colour correction (paper §2.2): `flow` corrects only what the flow estimator sees,
    /// `all` the outputs too, `off` none.
    #[arg(long, default_value = "flow", value_name = "flow|all|off")]
    pub colour: String,
    /// Map B's colours to A's (`a`) or both to their mean (`mean`).
    #[arg(long, default_value = "a", value_name = "a|mean")]
    pub colour_to: String,
    /// What the flow's colour correction does after the percentile fit: `auto` refines it from
    /// a first flow's correspondences (one more flow) where the exposures differ and drops it
    /// where they match; `on` always refines; `off` keeps the fit as it is.
    #[arg(long, default_value = "auto", value_name = "auto|on|off")]
    pub colour_refine: String,
    /// Registration (paper §2.1): `off`, `auto` (estimate a homography that removes camera
    /// rotation), or a homography file (3×3 row-major, x_A ~ H·x_B).
    #[arg(long, default_value = "off", value_name = "off|auto|FILE")]
    pub register: String,
    /// How views and close-ups resample the images: `cubic` samples each image once, bicubic,
    /// where the splats map a pixel back to (sharper); `splat` averages the splats' colours over
    /// their bilinear footprints (the paper's splat).
    #[arg(long, default_value = "cubic", value_name = "cubic|splat")]
    pub resample: String,
    #[command(flatten)]
    pub flow: flow_cmd::FlowParamArgs,
}

impl PipelineArgs {
    pub fn options(&self) -> Result<closeup::pipeline::PipelineOptions, Failure> {
        let colour = self
            .colour
            .parse()
            .map_err(|e: String| Failure::Usage(format!("--colour: {e}")))?;
        let colour_target = self
            .colour_to
            .parse()
            .map_err(|e: String| Failure::Usage(format!("--colour-to: {e}")))?;
        let colour_refine = self
            .colour_refine
            .parse()
            .map_err(|e: String| Failure::Usage(format!("--colour-refine: {e}")))?;
        let register: closeup::align::RegisterMode = self
            .register
            .parse()
            .map_err(|e: String| Failure::Usage(format!("--register: {e}")))?;
        if let closeup::align::RegisterMode::File(path) = &register {
            if !path.is_file() {
                return Err(Failure::Runtime(anyhow::anyhow!(
                    "--register '{}': no such homography file (expected off, auto or a file)",
                    path.display()
                )));
            }
        }
        let resampling = parse_resample(&self.resample)?;
        let flow = self.flow.params();
        flow.validate().map_err(|e| Failure::Usage(e.to_string()))?;
        let mut options = closeup::pipeline::PipelineOptions {
            flow,
            colour,
            colour_target,
            colour_refine,
            register,
            ..Default::default()
        };
        options.views.resampling = resampling;
        Ok(options)
    }
}

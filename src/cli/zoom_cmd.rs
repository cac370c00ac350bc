//! `closeup zoom A B --zoom S [--center X,Y] [-t T] -o OUT.png [--simple S.png]
//! [--overlay fig5.png] [--mask M.png] [--hole-fill radial|pyramid]`: the close-up by
//! flow-driven radial stretch.

use std::path::PathBuf;

use clap::Args;
use closeup::io;
use closeup::views::check_t;
use closeup::zoom::{check_centre, check_zoom, ZoomParams};

use super::{CliResult, Failure, GlobalArgs, PipelineArgs};

#[derive(Args)]
pub struct ZoomArgs {
    /// First image (view 0, t = 0).
    pub a: PathBuf,
    /// Second image (view 1, t = 1).
    pub b: PathBuf,
    /// Magnification at the depth of the surface under the centre, in (0, 8].
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub zoom: f32,
    /// Zoom centre in pixels of the view at t ((0, 0) = top-left corner); default: image centre.
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true)]
    pub center: Option<String>,
    /// Position of the view the close-up starts from (0 = A, 1 = B).
    #[arg(
        short = 't',
        long = "t",
        default_value_t = 0.5,
        allow_hyphen_values = true
    )]
    pub t: f32,
    /// Output PNG: the close-up.
    #[arg(short, long, value_name = "OUT.png")]
    pub output: PathBuf,
    /// Also write the simple 2-D magnification of the view at t (the paper's baseline).
    #[arg(long, value_name = "SIMPLE.png")]
    pub simple: Option<PathBuf>,
    /// Also write the 50 % overlay of simple magnification and close-up (the paper's Fig. 5c).
    #[arg(long, value_name = "FIG5.png")]
    pub overlay: Option<PathBuf>,
    /// Also write the foreground mask (A's pixel grid).
    #[arg(long, value_name = "MASK.png")]
    pub mask: Option<PathBuf>,
    /// How the holes the zoom opens are filled: `radial` first from the farther of the two
    /// surfaces that bound a hole on the line through the centre, `pyramid` by the views'
    /// background-biased push-pull alone.
    #[arg(long, value_enum, default_value = "radial")]
    pub hole_fill: HoleFill,
    #[command(flatten)]
    pub pipeline: PipelineArgs,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum HoleFill {
    Radial,
    Pyramid,
}

pub fn run(global: &GlobalArgs, args: ZoomArgs) -> CliResult {
    let usage = |e: closeup::Error| Failure::Usage(e.to_string());
    check_zoom(args.zoom).map_err(usage)?;
    check_t(args.t).map_err(usage)?;
    let centre = match &args.center {
        Some(s) => {
            let (x, y) = io::parse_point(s).map_err(Failure::Usage)?;
            Some([x, y])
        }
        None => None,
    };
    super::check_image_outputs(
        std::iter::once(&args.output)
            .chain(&args.simple)
            .chain(&args.overlay)
            .chain(&args.mask)
            .map(PathBuf::as_path),
    )?;
    let options = args.pipeline.options()?;
    let super::Pair { a, b, output_depth } = super::read_pair(&args.a, &args.b)?;
    // The centre can only be checked against the image once its size is known; it is still a
    // usage error, and nothing has been written yet.
    if let Some(c) = centre {
        check_centre(c, a.width, a.height).map_err(usage)?;
    }
    let renderer = global.renderer()?;
    let started = std::time::Instant::now();
    let params = ZoomParams {
        s: args.zoom,
        centre,
        t: args.t,
        radial_fill: args.hole_fill == HoleFill::Radial,
        ..Default::default()
    };
    let out = renderer.synthesize_closeup(&a, &b, &params, &options)?;
    for (path, image) in [
        (Some(&args.output), &out.image),
        (args.simple.as_ref(), &out.simple),
        (args.overlay.as_ref(), &out.overlay),
    ] {
        if let Some(path) = path {
            io::write_image(path, image, output_depth).map_err(anyhow::Error::from)?;
        }
    }
    if let Some(p) = &args.mask {
        io::write_mask(p, &out.mask).map_err(anyhow::Error::from)?;
    }
    if out.clamped {
        eprintln!(
            "warning: the zoom would reach or pass the nearest surface: the magnification of {} \
             source pixels was clamped",
            out.clamped_pixels
        );
    }
    if !global.quiet {
        eprintln!(
            "close-up x{} about ({}, {}) at t = {} of {}x{} in {:.0} ms (parallax at the centre \
             {:.2} px, {} depth layers)",
            args.zoom,
            out.centre[0],
            out.centre[1],
            args.t,
            a.width,
            a.height,
            started.elapsed().as_secs_f64() * 1e3,
            out.parallax_centre,
            out.thresholds.len() + 1
        );
    }
    Ok(())
}

//! `closeup colour A B -o B_corrected.png [--lut lut.csv] [--to a|mean] [--a-output A.png]`.

use std::path::PathBuf;

use clap::Args;
use closeup::align::ColourTarget;
use closeup::io;

use super::{CliResult, Failure, GlobalArgs};

#[derive(Args)]
pub struct ColourArgs {
    /// Reference image (view 0).
    pub a: PathBuf,
    /// Image to correct (view 1).
    pub b: PathBuf,
    /// Corrected B (PNG).
    #[arg(short, long)]
    pub output: PathBuf,
    /// The LUT of B as CSV: header `index,input,r,g,b`, one row per entry (1024), input =
    /// index/1023, outputs in [0, 1].
    #[arg(long, value_name = "lut.csv")]
    pub lut: Option<PathBuf>,
    /// Map B onto A (`a`), or both onto their mean (`mean`).
    #[arg(long, default_value = "a", value_parser = clap::value_parser!(String))]
    pub to: String,
    /// With `--to mean`: where to write corrected A.
    #[arg(long, value_name = "A.png")]
    pub a_output: Option<PathBuf>,
}

pub fn run(global: &GlobalArgs, args: ColourArgs) -> CliResult {
    let target: ColourTarget = args.to.parse().map_err(Failure::Usage)?;
    super::check_image_outputs(
        std::iter::once(args.output.as_path()).chain(args.a_output.as_deref()),
    )?;
    let (a, info_a) = io::read_image_with_info(&args.a).map_err(anyhow::Error::from)?;
    let (b, info_b) = io::read_image_with_info(&args.b).map_err(anyhow::Error::from)?;
    let output_depth = io::BitDepth::for_outputs_of(&[info_a.bit_depth, info_b.bit_depth]);
    let renderer = global.renderer()?;
    let out = renderer.colour_correct(&a, &b, target)?;
    for w in out.fallbacks() {
        log::warn!("colour: {w}; that channel is left unchanged");
    }
    if let Some(path) = &args.lut {
        io::write_bytes_atomic(path, out.lut_b.to_csv().as_bytes()).map_err(anyhow::Error::from)?;
    }
    io::write_image(&args.output, &out.corrected_b, output_depth).map_err(anyhow::Error::from)?;
    match (&args.a_output, target) {
        (Some(path), ColourTarget::Mean) => {
            io::write_image(path, &out.corrected_a, output_depth).map_err(anyhow::Error::from)?
        }
        (Some(_), ColourTarget::A) => {
            return Err(Failure::Usage(
                "--a-output needs --to mean (A is the reference otherwise)".into(),
            ))
        }
        _ => {}
    }
    if !global.quiet {
        let f = &out.fits_b;
        eprintln!(
            "colour: B slope r {:.3} g {:.3} b {:.3}",
            f[0].b, f[1].b, f[2].b
        );
    }
    Ok(())
}

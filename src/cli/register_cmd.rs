//! `closeup register A B -o B_registered.png [--homography-out H.txt] [--homography H.txt]`.

use std::path::PathBuf;

use clap::Args;
use closeup::align::{self, RegisterParams};
use closeup::io;

use super::{CliResult, GlobalArgs};

#[derive(Args)]
pub struct RegisterArgs {
    /// Reference image (view 0).
    pub a: PathBuf,
    /// Image to register (view 1).
    pub b: PathBuf,
    /// B resampled into A's frame (PNG; alpha 0 where B does not cover A's frame).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Write the homography (3x3 row-major, x_A ~ H x_B, pixel centres at +0.5).
    #[arg(long, value_name = "H.txt")]
    pub homography_out: Option<PathBuf>,
    /// Use this homography instead of estimating one.
    #[arg(long, value_name = "H.txt")]
    pub homography: Option<PathBuf>,
}

pub fn run(global: &GlobalArgs, args: RegisterArgs) -> CliResult {
    super::check_image_outputs([args.output.as_path()])?;
    super::check_output_folders(args.homography_out.as_deref())?;
    let super::Pair { a, b, output_depth } = super::read_pair(&args.a, &args.b)?;
    let renderer = global.renderer()?;
    let h = match &args.homography {
        Some(path) => align::read_homography(path)?,
        None => {
            let reg = renderer.register(&a, &b, &RegisterParams::default())?;
            if let Some(w) = &reg.warning {
                log::warn!("{w}");
            }
            if !global.quiet {
                eprintln!(
                    "register: {:?}, {} corners, {} tracked, inlier ratio {:.3}, rms {:.3} px",
                    reg.model, reg.corners, reg.tracked, reg.inlier_ratio, reg.rms_px
                );
            }
            reg.h
        }
    };
    let out = renderer.apply_registration(&b, &h)?;
    if let Some(path) = &args.homography_out {
        align::write_homography(path, &h)?;
    }
    io::write_image(&args.output, &out, output_depth).map_err(anyhow::Error::from)?;
    Ok(())
}

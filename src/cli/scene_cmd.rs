use std::path::PathBuf;

use anyhow::anyhow;
use clap::Args;

use super::{CliResult, GlobalArgs};

#[derive(Args)]
pub struct SceneArgs {
    /// Scene name: layers, floor, thin, flat, exposure, moving.
    name: String,
    /// Output folder (created if missing; its parent must exist).
    #[arg(short, long)]
    output: PathBuf,
    /// Image size.
    #[arg(long, default_value = "640x480", value_name = "WxH")]
    size: String,
}

pub fn run(global: &GlobalArgs, args: SceneArgs) -> CliResult {
    // Parsed here rather than by clap so a bad size is a runtime error (exit 1) naming the value.
    let (width, height) =
        closeup::io::parse_size(&args.size).map_err(|e| anyhow!("--size '{}': {e}", args.size))?;
    let summary = closeup::scene::write_scene(&args.name, &args.output, width, height)
        .map_err(closeup::Error::from)?;
    if !global.quiet {
        println!(
            "scene '{}' {}x{}: {} files in {} (rendered in {:.2} s)",
            summary.name,
            summary.width,
            summary.height,
            summary.files.len(),
            summary.dir.display(),
            summary.render_seconds
        );
    }
    Ok(())
}

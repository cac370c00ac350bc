use std::path::PathBuf;

use anyhow::anyhow;
use clap::Args;

use closeup::pipeline::GpuInterpolator;
use closeup::sequence::{
    is_video_path, open_input, parse_range, run_sequence, CutPolicy, Output, SequenceOptions,
};

use super::{CliResult, Failure, GlobalArgs, PipelineArgs};

#[derive(Args)]
pub struct SequenceArgs {
    /// A folder of numbered frames (PNG, JPEG or TIFF) or a video file (read through ffmpeg).
    input: PathBuf,
    /// A folder for numbered PNG frames, or a video file (by extension: .mp4, .mkv, …).
    #[arg(short, long)]
    output: PathBuf,
    /// Output frames per input interval: N·(k−1)+1 frames out for k in.
    #[arg(long)]
    factor: u32,
    /// Process only the pairs START..END (pair i joins frames i and i + 1; END exclusive);
    /// slices written to one folder join without gaps or duplicates.
    #[arg(long, value_name = "START..END")]
    range: Option<String>,
    /// Redo frames that already exist (by default a rerun resumes).
    #[arg(long)]
    overwrite: bool,
    /// What to output across a detected scene cut.
    #[arg(long, value_enum, default_value = "hold")]
    on_cut: CutPolicy,
    /// Frame rate of a folder input, for a video output.
    #[arg(long, default_value = "25")]
    fps: u32,
    #[command(flatten)]
    pipeline: PipelineArgs,
}

pub fn run(global: &GlobalArgs, args: SequenceArgs) -> CliResult {
    if args.factor == 0 || args.factor > 64 {
        return Err(Failure::Usage(format!(
            "--factor {}: must be between 1 and 64",
            args.factor
        )));
    }
    let range = match &args.range {
        Some(r) => Some(parse_range(r).map_err(|e| Failure::Usage(format!("--range {e}")))?),
        None => None,
    };
    let pipeline = args.pipeline.options()?;
    let input = open_input(&args.input)?;
    let output = if is_video_path(&args.output) {
        Output::Video(args.output.clone())
    } else {
        Output::Folder(args.output.clone())
    };
    if let Output::Folder(dir) = &output {
        let parent = dir.parent().filter(|p| !p.as_os_str().is_empty());
        if let Some(parent) = parent {
            if !parent.is_dir() {
                return Err(anyhow!(
                    "cannot write '{}': folder '{}' does not exist",
                    dir.display(),
                    parent.display()
                )
                .into());
            }
        }
    }
    let renderer = global.renderer()?;
    let mut interpolator = GpuInterpolator::new(&renderer, pipeline);
    let options = SequenceOptions {
        factor: args.factor,
        range,
        overwrite: args.overwrite,
        on_cut: args.on_cut,
        progress: !global.quiet,
        fps: (args.fps.max(1), 1),
    };
    let summary = run_sequence(&input, &output, &options, &mut interpolator)?;
    if !global.quiet {
        println!(
            "{} input frames, {} pairs interpolated, {} pairs already done, {} frames written to {} in {:.1} s ({:.2} frames/s)",
            summary.input_frames,
            summary.pairs_processed,
            summary.pairs_skipped_existing,
            summary.frames_written,
            args.output.display(),
            summary.seconds,
            summary.frames_written as f64 / summary.seconds.max(1e-9)
        );
        if let (Some(r100), Some(r1000)) = (summary.rss_at_100, summary.rss_at_1000) {
            println!(
                "memory: {:.1} MiB resident at output frame 100, {:.1} MiB at frame 1000",
                r100 as f64 / 1048576.0,
                r1000 as f64 / 1048576.0
            );
        }
        if summary.cuts.is_empty() {
            println!("no scene cuts detected");
        } else {
            let list: Vec<String> = summary
                .cuts
                .iter()
                .map(|i| format!("{}→{}", i, i + 1))
                .collect();
            println!(
                "scene cuts ({}, handled by --on-cut {:?}): {}",
                summary.cuts.len(),
                args.on_cut,
                list.join(", ")
            );
        }
    }
    Ok(())
}

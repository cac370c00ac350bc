use std::path::PathBuf;

use clap::Args;

use closeup::eval::scene_eval::{baseline_rows, pipeline_rows, EvalReport, SceneData};

use super::{CliResult, GlobalArgs, PipelineArgs};

#[derive(Args)]
pub struct EvalArgs {
    /// A scene folder written by `closeup scene`.
    dir: PathBuf,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
    /// Score only the baselines (no GPU needed).
    #[arg(long)]
    baselines_only: bool,
    /// The pipeline being scored takes the same options as flow, interpolate and zoom.
    #[command(flatten)]
    pipeline: PipelineArgs,
}

pub fn run(global: &GlobalArgs, args: EvalArgs) -> CliResult {
    let options = args.pipeline.options()?;
    let data = SceneData::load(&args.dir)?;
    let mut rows = baseline_rows(&data);
    if !args.baselines_only {
        let renderer = global.renderer()?;
        rows.extend(pipeline_rows(&renderer, &data, &options)?);
    }
    let report = EvalReport::new(&data, rows);
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(anyhow::Error::from)?
        );
    } else {
        print!("{}", report.to_text());
    }
    Ok(())
}

use std::path::PathBuf;

use clap::Args;

use closeup::eval::scene_eval::{baseline_rows, pipeline_rows, EvalReport, SceneData};
use closeup::pipeline::PipelineOptions;

use super::{CliResult, GlobalArgs};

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
}

pub fn run(global: &GlobalArgs, args: EvalArgs) -> CliResult {
    let data = SceneData::load(&args.dir)?;
    let mut rows = baseline_rows(&data);
    if !args.baselines_only {
        let renderer = global.renderer()?;
        rows.extend(pipeline_rows(
            &renderer,
            &data,
            &PipelineOptions::for_video(),
        )?);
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

use std::path::PathBuf;

use clap::Args;

use closeup::eval::scene_eval::{baseline_rows, EvalReport, SceneData};

use super::{CliResult, GlobalArgs};

#[derive(Args)]
pub struct EvalArgs {
    /// A scene folder written by `closeup scene`.
    dir: PathBuf,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

pub fn run(_global: &GlobalArgs, args: EvalArgs) -> CliResult {
    let data = SceneData::load(&args.dir)?;
    let rows = baseline_rows(&data);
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

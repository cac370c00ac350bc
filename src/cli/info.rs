use clap::Args;

use super::{CliResult, GlobalArgs};

#[derive(Args)]
pub struct InfoArgs {
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(global: &GlobalArgs, args: InfoArgs) -> CliResult {
    let renderer = global.renderer()?;
    let report = renderer.gpu().report();
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(anyhow::Error::from)?
        );
        return Ok(());
    }
    println!("adapter        {}", report.name);
    println!("backend        {}", report.backend);
    println!("device type    {}", report.device_type);
    println!("driver         {} {}", report.driver, report.driver_info);
    println!("timestamps     {}", yes_no(report.timestamp_queries));
    println!("pipeline cache {}", yes_no(report.pipeline_cache));
    println!("subgroups      {}", yes_no(report.subgroups));
    println!(
        "max 2-D texture           {}",
        report.max_texture_dimension_2d
    );
    println!(
        "max storage binding       {} MiB",
        report.max_storage_buffer_binding_size >> 20
    );
    println!(
        "max buffer                {} MiB",
        report.max_buffer_size >> 20
    );
    println!(
        "max workgroup invocations {}",
        report.max_compute_invocations_per_workgroup
    );
    println!(
        "max workgroups per dim    {}",
        report.max_compute_workgroups_per_dimension
    );
    println!(
        "max storage buffers/stage {}",
        report.max_storage_buffers_per_shader_stage
    );
    println!(
        "workgroup storage         {} KiB",
        report.max_compute_workgroup_storage_size >> 10
    );
    Ok(())
}

fn yes_no(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

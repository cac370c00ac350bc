//! The `closeup` command line: a thin layer over the library.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    // Mesa's Vulkan drivers probe for a Wayland display and print an error line when
    // XDG_RUNTIME_DIR is unset (headless machines, CI); an empty directory keeps them quiet.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    let level = if args.global.quiet { "warn" } else { "info" };
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or(format!(
        "closeup={level},wgpu_core=error,wgpu_hal=error,naga=error"
    )))
    .format_timestamp(None)
    .format_target(false)
    .init();
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(cli::Failure::Usage(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
        Err(cli::Failure::Runtime(err)) => {
            // `{:#}` keeps anyhow's context chain on one line.
            eprintln!("error: {err:#}");
            ExitCode::from(1)
        }
    }
}

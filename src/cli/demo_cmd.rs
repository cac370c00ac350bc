use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use clap::Args;

use closeup::eval::scene_eval::{baseline_rows, EvalReport, SceneData};

use super::{CliResult, GlobalArgs};

#[derive(Args)]
pub struct DemoArgs {
    /// Output folder (created if missing).
    #[arg(short, long, default_value = "out/demo")]
    output: PathBuf,
    /// The bundled assets (real frames with their licence notes).
    #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/assets"))]
    assets: PathBuf,
}

struct Step {
    name: &'static str,
    seconds: f64,
}

pub fn run(global: &GlobalArgs, args: DemoArgs) -> CliResult {
    let started = Instant::now();
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("cannot create '{}'", args.output.display()))?;
    let mut steps = Vec::new();
    let mut outputs: Vec<PathBuf> = Vec::new();

    // A synthetic scene with exact ground truth, scored against the baselines.
    let t = Instant::now();
    let scene_dir = args.output.join("scene_layers");
    closeup::scene::write_scene("layers", &scene_dir, 640, 480).map_err(closeup::Error::from)?;
    steps.push(Step {
        name: "render scene 'layers' 640x480",
        seconds: t.elapsed().as_secs_f64(),
    });
    outputs.push(scene_dir.clone());

    let t = Instant::now();
    let data = SceneData::load(&scene_dir)?;
    let report = EvalReport::new(&data, baseline_rows(&data));
    let eval_path = scene_dir.join("eval.json");
    let json = serde_json::to_string_pretty(&report).context("eval report")?;
    closeup::io::write_bytes_atomic(&eval_path, json.as_bytes()).map_err(closeup::Error::from)?;
    outputs.push(eval_path);
    let flow_viz = args.output.join("layers_flow_01_truth.png");
    closeup::io::write_png(&flow_viz, &closeup::io::flow_to_colour(&data.flow_01, None))
        .map_err(closeup::Error::from)?;
    outputs.push(flow_viz);
    steps.push(Step {
        name: "score baselines",
        seconds: t.elapsed().as_secs_f64(),
    });

    // The GPU is exercised on the real frames, so the demo shows which adapter ran.
    let t = Instant::now();
    let renderer = global.renderer()?;
    let frame = args.assets.join("bbb/frame_050.png");
    let image = closeup::io::read_image(&frame).map_err(closeup::Error::from)?;
    let levels = renderer.gaussian_pyramid(&image.luma(), image.width, image.height, 16, 6)?;
    let coarsest = levels.last().expect("at least one level");
    let pyramid_png = args.output.join("bbb_050_pyramid_coarsest.png");
    closeup::io::write_png(&pyramid_png, &grey(coarsest)).map_err(closeup::Error::from)?;
    outputs.push(pyramid_png);
    steps.push(Step {
        name: "GPU pyramid of the real frame",
        seconds: t.elapsed().as_secs_f64(),
    });

    print!("{}", report.to_text());
    println!("adapter: {}", renderer.gpu().info.name);
    println!("timings:");
    for s in &steps {
        println!("  {:<34} {:>7.2} s", s.name, s.seconds);
    }
    println!(
        "  {:<34} {:>7.2} s",
        "total",
        started.elapsed().as_secs_f64()
    );
    println!("outputs:");
    for o in &outputs {
        println!("  {}", display(o));
    }
    Ok(())
}

fn grey(level: &closeup::render::HostLevel) -> closeup::Image {
    closeup::Image {
        width: level.width,
        height: level.height,
        pixels: level.data.iter().map(|&v| [v, v, v, 1.0]).collect(),
    }
}

fn display(p: &Path) -> String {
    p.display().to_string()
}

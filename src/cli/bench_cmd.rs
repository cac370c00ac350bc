use std::path::PathBuf;
use std::time::Instant;

use anyhow::{anyhow, Context};
use clap::Args;
use serde::Serialize;

use closeup::gpu::PassTiming;
use closeup::Image;

use super::{CliResult, Failure, GlobalArgs, PipelineArgs};

#[derive(Args)]
pub struct BenchArgs {
    /// Frame size; the bundled pair is resampled to it.
    #[arg(long, default_value = "1280x720", value_name = "WxH")]
    size: String,
    /// Timed interpolated frames (after the warm-up).
    #[arg(long, default_value = "10")]
    frames: u32,
    /// Untimed frames first (pipeline compilation, allocation, caches).
    #[arg(long, default_value = "2")]
    warmup: u32,
    /// Sustained throughput: preparation of the next pair, GPU work and the consumption of
    /// results overlap on separate threads, as in sequence mode.
    #[arg(long)]
    stream: bool,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// The pair to interpolate (defaults: the bundled Big Buck Bunny frames 50 and 52).
    #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/bbb/frame_050.png"))]
    a: PathBuf,
    #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/bbb/frame_052.png"))]
    b: PathBuf,
    /// The same pipeline flags as `interpolate` (colour, resampling, flow), so that the
    /// settings a job will run with are the ones timed; `--register` must stay `off`.
    #[command(flatten)]
    pipeline: PipelineArgs,
}

/// The `--json` object (documented in the README).
#[derive(Serialize)]
struct BenchReport {
    adapter: String,
    backend: String,
    width: u32,
    height: u32,
    frames: u32,
    mode: &'static str,
    /// Sum of the timed passes per frame; `null` when the adapter has no timestamp queries.
    gpu_ms_per_frame: Option<f64>,
    /// GPU time of the flow (both directions) per frame.
    flow_gpu_ms: Option<f64>,
    /// Wall time per interpolated frame, upload and readback included.
    wall_ms_per_frame: f64,
    fps: f64,
    timestamps: bool,
    passes: Vec<PassTiming>,
}

fn add_timings(total: &mut Vec<PassTiming>, frame: &[PassTiming]) {
    for p in frame {
        match total.iter_mut().find(|q| q.name == p.name) {
            Some(q) => q.gpu_ms += p.gpu_ms,
            None => total.push(p.clone()),
        }
    }
}

pub fn run(global: &GlobalArgs, args: BenchArgs) -> CliResult {
    let (width, height) = closeup::io::parse_size(&args.size)
        .map_err(|e| Failure::Usage(format!("--size '{}': {e}", args.size)))?;
    if args.frames == 0 {
        return Err(Failure::Usage("--frames must be at least 1".into()));
    }
    let options = args.pipeline.options()?;
    // The benchmark times the real-time path, which keeps everything on the GPU between the
    // passes; registration is a host step of its own (`interpolate --register`).
    if options.register != closeup::align::RegisterMode::Off {
        return Err(Failure::Usage(format!(
            "--register {}: bench times the GPU-resident interpolation, which does not register \
             (video frames share one image plane); time `interpolate --register` instead",
            args.pipeline.register
        )));
    }
    let a = closeup::io::read_image(&args.a).map_err(closeup::Error::from)?;
    let b = closeup::io::read_image(&args.b).map_err(closeup::Error::from)?;
    let (a, b) = (a.resized(width, height), b.resized(width, height));
    let renderer = global.renderer()?;
    renderer
        .gpu()
        .check_size(width, height, closeup::views::MAX_BINDING_BYTES_PER_PIXEL)
        .map_err(closeup::Error::from)?;
    let ts = [0.5f32];

    let frame = |a: &Image, b: &Image| -> closeup::Result<(Vec<Image>, Vec<PassTiming>)> {
        renderer.interpolate_resident(a, b, &ts, &options)
    };
    for _ in 0..args.warmup {
        frame(&a, &b)?;
    }

    let mut passes: Vec<PassTiming> = Vec::new();
    let started = Instant::now();
    if args.stream {
        // Producer: a fresh copy of the pair per frame (what decoding hands over); consumer:
        // 8-bit quantisation (what encoding needs). Both overlap the GPU work of other frames.
        let (pair_tx, pair_rx) = std::sync::mpsc::sync_channel::<(Image, Image)>(2);
        let (view_tx, view_rx) = std::sync::mpsc::sync_channel::<Image>(2);
        let n = args.frames;
        std::thread::scope(|scope| -> CliResult {
            let (a_ref, b_ref) = (&a, &b);
            scope.spawn(move || {
                for _ in 0..n {
                    if pair_tx.send((a_ref.clone(), b_ref.clone())).is_err() {
                        break;
                    }
                }
            });
            let consumer = scope.spawn(move || {
                let mut checksum = 0u64;
                for view in view_rx.iter() {
                    checksum += view
                        .pixels
                        .iter()
                        .map(|p| closeup::io::quantise8(p[0]) as u64)
                        .sum::<u64>();
                }
                checksum
            });
            for (pa, pb) in pair_rx.iter() {
                let (mut views, timings) = frame(&pa, &pb)?;
                add_timings(&mut passes, &timings);
                if view_tx.send(views.remove(0)).is_err() {
                    break;
                }
            }
            drop(view_tx);
            consumer
                .join()
                .map_err(|_| Failure::Runtime(anyhow!("result consumer panicked")))?;
            Ok(())
        })?;
    } else {
        for _ in 0..args.frames {
            let (_, timings) = frame(&a, &b)?;
            add_timings(&mut passes, &timings);
        }
    }
    let wall_ms = started.elapsed().as_secs_f64() * 1e3 / args.frames as f64;
    for p in &mut passes {
        p.gpu_ms /= args.frames as f64;
    }
    let timestamps = renderer.gpu().has_timestamps() && !passes.is_empty();
    let gpu_total = timestamps.then(|| passes.iter().map(|p| p.gpu_ms).sum::<f64>());
    let flow_total = timestamps.then(|| {
        passes
            .iter()
            .filter(|p| p.name.starts_with("flow"))
            .map(|p| p.gpu_ms)
            .sum::<f64>()
    });
    let report = BenchReport {
        adapter: renderer.gpu().info.name.clone(),
        backend: format!("{:?}", renderer.gpu().info.backend),
        width,
        height,
        frames: args.frames,
        mode: if args.stream { "stream" } else { "sequential" },
        gpu_ms_per_frame: gpu_total,
        flow_gpu_ms: flow_total,
        wall_ms_per_frame: wall_ms,
        fps: 1e3 / wall_ms,
        timestamps,
        passes,
    };
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).context("bench report")?
        );
        return Ok(());
    }
    println!(
        "{}x{} on {} ({}), {} frames after {} warm-up, {}",
        width, height, report.adapter, report.backend, args.frames, args.warmup, report.mode
    );
    println!(
        "wall {:.2} ms/frame ({:.2} frames/s, upload and readback included)",
        wall_ms, report.fps
    );
    match gpu_total {
        Some(g) => {
            println!("GPU {g:.2} ms/frame from timestamp queries:");
            for p in &report.passes {
                println!("  {:<32} {:>9.2} ms", p.name, p.gpu_ms);
            }
        }
        None => println!("no timestamp queries on this adapter: wall time only"),
    }
    Ok(())
}

//! Scores the LK flow on the synthetic scenes and times it, beside OpenCV DIS run by
//! scripts/dis_flow.py on the same files.
//!
//! ```text
//! cargo run --release --example flow_eval -- score DIR [WxH]   # writes DIR/<scene>/view_0.png, view_1.png
//! python3 scripts/dis_flow.py DIR/<scene>                      # writes dis_01.flo, dis_10.flo
//! cargo run --release --example flow_eval -- score DIR [WxH]   # again: now scores DIS too
//! cargo run --release --example flow_eval -- bench DIR [WxH] [N]
//! ```

use std::path::Path;

use closeup::eval::flow_errors;
use closeup::flow::{FlowParams, Normalise};
use closeup::scene::{render_scene, scene_names};
use closeup::{io, FlowField, GpuOptions, Image, Mask, Renderer};

fn size_arg(s: Option<&String>, default: (u32, u32)) -> (u32, u32) {
    s.map(|s| io::parse_size(s).expect("size WxH"))
        .unwrap_or(default)
}

struct Gt {
    flow_01: FlowField,
    flow_10: FlowField,
    occ_01: Mask,
    occ_10: Mask,
}

type Cached = (Image, Image, FlowField, FlowField, Mask, Mask);

/// The scene as written by an earlier run (views as 8-bit PNG, exactly what DIS reads too).
fn load_cached(folder: &Path, w: u32, h: u32) -> Option<Cached> {
    let a = io::read_image(folder.join("view_0.png")).ok()?;
    if (a.width, a.height) != (w, h) {
        return None;
    }
    Some((
        a,
        io::read_image(folder.join("view_1.png")).ok()?,
        io::read_flo(folder.join("gt_01.flo")).ok()?,
        io::read_flo(folder.join("gt_10.flo")).ok()?,
        io::read_mask_png(folder.join("occ_01.png")).ok()?,
        io::read_mask_png(folder.join("occ_10.png")).ok()?,
    ))
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map(String::as_str).unwrap_or("score");
    let dir = Path::new(args.get(2).map(String::as_str).unwrap_or("/tmp/flow_eval"));
    let renderer = Renderer::new(&GpuOptions {
        adapter: std::env::var("CLOSEUP_ADAPTER").ok(),
        pipeline_cache: true,
        max_buffer_bytes: None,
    })?;
    // Overrides for comparing settings without a rebuild.
    let mut params = FlowParams::default();
    if let Some(v) = std::env::var("FLOW_FINEST")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        params.finest_level = v;
    }
    match std::env::var("FLOW_NORMALISE").as_deref() {
        Ok("off") => params.normalise = Normalise::Off,
        Ok("histogram") => params.normalise = Normalise::Histogram,
        Ok("meanstd") => params.normalise = Normalise::MeanStd,
        _ => {}
    }
    // FLOW_SET="iterations=5,select_offset=3": numeric overrides of any of these fields.
    if let Ok(set) = std::env::var("FLOW_SET") {
        for kv in set.split(',').filter(|s| !s.is_empty()) {
            let (k, v) = kv.split_once('=').expect("FLOW_SET: key=value");
            let v: f64 = v.parse().expect("FLOW_SET: a number");
            match k {
                "levels" => params.levels = v as u32,
                "min_level_side" => params.min_level_side = v as u32,
                "finest_level" => params.finest_level = v as u32,
                "max_work_pixels" => params.max_work_pixels = v as u32,
                "window_radius" => params.window_radius = v as u32,
                "window_sigma" => params.window_sigma = v as f32,
                "iterations" => params.iterations = v as u32,
                "coarse_extra_iterations" => params.coarse_extra_iterations = v as u32,
                "regularisation" => params.regularisation = v as f32,
                "max_step" => params.max_step = v as f32,
                "select_offset" => params.select_offset = v as u32,
                "refine_iterations" => params.refine_iterations = v as u32,
                "fb_threshold" => params.fb_threshold = v as f32,
                "smoothing_iterations" => params.smoothing_iterations = v as u32,
                "finest_smoothing_iterations" => params.finest_smoothing_iterations = v as u32,
                "smoothing_radius" => params.smoothing_radius = v as u32,
                "smoothing_sigma" => params.smoothing_sigma = v as f32,
                "colour_sigma" => params.colour_sigma = v as f32,
                "texture_threshold" => params.texture_threshold = v as f32,
                other => anyhow::bail!("FLOW_SET: unknown field '{other}'"),
            }
        }
    }
    println!("{params:?}");
    match mode {
        "score" => {
            let (w, h) = size_arg(args.get(3), (640, 480));
            println!(
                "{:<10} {:>9} {:>9} {:>9} {:>9}   (AEPE px on non-occluded pixels, {w}x{h})",
                "scene", "ours 01", "ours 10", "DIS 01", "DIS 10"
            );
            for name in scene_names() {
                let folder = dir.join(name);
                let cached = load_cached(&folder, w, h);
                let (a, b, gt01, gt10, occ01, occ10) = match cached {
                    Some(c) => c,
                    None => {
                        // Rendering is slow (supersampled ray casting), so the scene is kept.
                        let s = render_scene(name, w, h)?;
                        std::fs::create_dir_all(&folder)?;
                        let (a, b) = (s.view(0.0).unwrap().clone(), s.view(1.0).unwrap().clone());
                        io::write_png(folder.join("view_0.png"), &a)?;
                        io::write_png(folder.join("view_1.png"), &b)?;
                        io::write_flo(folder.join("gt_01.flo"), &s.flow_01)?;
                        io::write_flo(folder.join("gt_10.flo"), &s.flow_10)?;
                        io::write_mask_png(folder.join("occ_01.png"), &s.occ_01)?;
                        io::write_mask_png(folder.join("occ_10.png"), &s.occ_10)?;
                        load_cached(&folder, w, h).expect("just written")
                    }
                };
                let (a, b) = (&a, &b);
                let scene = Gt {
                    flow_01: gt01,
                    flow_10: gt10,
                    occ_01: occ01,
                    occ_10: occ10,
                };
                let out = renderer.flow(a, b, &params)?;
                io::write_flo(folder.join("ours_01.flo"), &out.forward)?;
                io::write_flo(folder.join("ours_10.flo"), &out.backward)?;
                let e01 = flow_errors(&out.forward, &scene.flow_01, Some(&scene.occ_01));
                let e10 = flow_errors(&out.backward, &scene.flow_10, Some(&scene.occ_10));
                let dis = |file: &str, gt, occ| {
                    io::read_flo(folder.join(file))
                        .ok()
                        .filter(|f| (f.width, f.height) == (w, h))
                        .map(|f| format!("{:9.3}", flow_errors(&f, gt, Some(occ)).aepe))
                        .unwrap_or_else(|| format!("{:>9}", "-"))
                };
                println!(
                    "{:<10} {:9.3} {:9.3} {} {}   outliers(>3px) ours {:.2}%",
                    name,
                    e01.aepe,
                    e10.aepe,
                    dis("dis_01.flo", &scene.flow_01, &scene.occ_01),
                    dis("dis_10.flo", &scene.flow_10, &scene.occ_10),
                    100.0 * e01.outlier_rate
                );
            }
        }
        "bench" => {
            let (w, h) = size_arg(args.get(3), (1280, 720));
            let runs: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(5);
            let scene = render_scene("layers", w, h)?;
            let (a, b) = (scene.view(0.0).unwrap(), scene.view(1.0).unwrap());
            let folder = dir.join(format!("bench_{w}x{h}"));
            std::fs::create_dir_all(&folder)?;
            io::write_png(folder.join("view_0.png"), a)?;
            io::write_png(folder.join("view_1.png"), b)?;
            // The first run compiles pipelines and allocates the per-size pool.
            renderer.flow(a, b, &params)?;
            let mut walls = Vec::new();
            let mut last = None;
            for _ in 0..runs {
                let t = std::time::Instant::now();
                let out = renderer.flow(a, b, &params)?;
                walls.push(t.elapsed().as_secs_f64() * 1e3);
                last = Some(out);
            }
            walls.sort_by(f64::total_cmp);
            let out = last.unwrap();
            let gpu_total: f64 = out.timings.iter().map(|t| t.gpu_ms).sum();
            for t in &out.timings {
                println!("  {:<26} {:8.1} ms", t.name, t.gpu_ms);
            }
            println!(
                "ours, both directions, {w}x{h}: median wall {:.1} ms (min {:.1}), GPU passes {:.1} ms",
                walls[walls.len() / 2],
                walls[0],
                gpu_total
            );
        }
        other => anyhow::bail!("unknown mode '{other}' (score | bench)"),
    }
    Ok(())
}

//! `closeup demo`: the paper's figures on the bundled assets, with scores and timings.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use serde::Serialize;

use closeup::eval::scene_eval::{baseline_rows, view_row, EvalReport, EvalRow, SceneData};
use closeup::pipeline::{PipelineOptions, PreparedPair};
use closeup::views::overlay_fig4;
use closeup::zoom::{ZoomOutput, ZoomParams};
use closeup::{Image, Renderer};

use super::{CliResult, GlobalArgs};

#[derive(Args)]
pub struct DemoArgs {
    /// Output folder (created if missing).
    #[arg(short, long, default_value = "out/demo")]
    output: PathBuf,
    /// The bundled assets (real frames with their licence notes).
    #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/assets"))]
    assets: PathBuf,
    /// Size the real frames are processed at (the bundled ones are 1280x720).
    #[arg(long, default_value = "640x360", value_name = "WxH")]
    real_size: String,
}

#[derive(Serialize)]
struct Step {
    name: String,
    seconds: f64,
}

#[derive(Serialize)]
struct DemoReport {
    adapter: String,
    scene: EvalReport,
    real: Vec<EvalRow>,
    timings: Vec<Step>,
    outputs: Vec<String>,
}

const FIG4_TS: [f32; 3] = [0.25, 0.5, 0.75];

struct Demo<'a> {
    renderer: &'a Renderer,
    out: PathBuf,
    outputs: Vec<String>,
    steps: Vec<Step>,
}

impl Demo<'_> {
    fn write(&mut self, name: &str, image: &Image) -> anyhow::Result<()> {
        let path = self.out.join(name);
        closeup::io::write_png(&path, image)?;
        self.outputs.push(path.display().to_string());
        Ok(())
    }

    fn timed<T>(
        &mut self,
        name: &str,
        f: impl FnOnce(&mut Self) -> anyhow::Result<T>,
    ) -> anyhow::Result<T> {
        let started = Instant::now();
        let value = f(self)?;
        self.steps.push(Step {
            name: name.to_string(),
            seconds: started.elapsed().as_secs_f64(),
        });
        Ok(value)
    }

    /// Fig. 4: three views and their tinted overlay.
    fn fig4(&mut self, tag: &str, pair: &PreparedPair) -> anyhow::Result<Vec<Image>> {
        let views = self
            .renderer
            .views_of_pair(pair, &FIG4_TS, &PipelineOptions::for_video())?;
        for (t, view) in FIG4_TS.iter().zip(&views) {
            self.write(&format!("fig4_{tag}_view_{t}.png"), view)?;
        }
        self.write(&format!("fig4_{tag}_overlay.png"), &overlay_fig4(&views)?)?;
        Ok(views)
    }

    /// Fig. 5: simple magnification, the close-up, and their 50 % overlay.
    fn fig5(&mut self, tag: &str, pair: &PreparedPair, s: f32) -> anyhow::Result<ZoomOutput> {
        let params = ZoomParams {
            s,
            t: 0.5,
            ..Default::default()
        };
        let out = self
            .renderer
            .closeup_of_pair(pair, &params, &PipelineOptions::for_video())?;
        self.write(&format!("fig5_{tag}_simple.png"), &out.simple)?;
        self.write(&format!("fig5_{tag}_closeup.png"), &out.image)?;
        self.write(&format!("fig5_{tag}_overlay.png"), &out.overlay)?;
        Ok(out)
    }
}

fn read(path: &Path) -> anyhow::Result<Image> {
    Ok(closeup::io::read_image(path)?)
}

pub fn run(global: &GlobalArgs, args: DemoArgs) -> CliResult {
    let started = Instant::now();
    let (rw, rh) = closeup::io::parse_size(&args.real_size)
        .map_err(|e| super::Failure::Usage(format!("--real-size '{}': {e}", args.real_size)))?;
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("cannot create '{}'", args.output.display()))?;
    let renderer = global.renderer()?;
    let mut demo = Demo {
        renderer: &renderer,
        out: args.output.clone(),
        outputs: Vec::new(),
        steps: Vec::new(),
    };

    // A synthetic scene with exact ground truth.
    let scene_dir = args.output.join("scene_layers");
    demo.timed("render scene 'layers' 640x480 (CPU)", |_| {
        closeup::scene::write_scene("layers", &scene_dir, 640, 480)?;
        Ok(())
    })?;
    demo.outputs.push(scene_dir.display().to_string());
    let data = SceneData::load(&scene_dir)?;
    let mut rows = baseline_rows(&data);
    let pair = demo.timed("flow both ways on 'layers' (colour-corrected)", |d| {
        Ok(d.renderer.prepare_pair(
            data.view_a(),
            data.view_b(),
            &PipelineOptions::for_video().with_depth_fill(),
        )?)
    })?;
    let views = demo.timed("Fig. 4 on 'layers' (3 views)", |d| d.fig4("layers", &pair))?;
    for (t, view) in FIG4_TS.iter().zip(&views) {
        if let Some(truth) = data.view_at(*t as f64) {
            rows.push(view_row("closeup", *t as f64, view, truth));
        }
    }
    // Fig. 5 at the image centre, against the dolly ground truth of the same zoom.
    const SCENE_ZOOM: f32 = 2.0;
    let closeup = demo.timed("Fig. 5 on 'layers' (x2 close-up)", |d| {
        d.fig5("layers", &pair, SCENE_ZOOM)
    })?;
    let centre = [data.meta.width / 2, data.meta.height / 2];
    if let Some((z, truth)) = data
        .meta
        .zooms
        .iter()
        .zip(&data.zooms)
        .find(|(z, _)| z.s as f32 == SCENE_ZOOM && [z.cx, z.cy] == centre)
    {
        for (method, image) in [
            ("closeup zoom", &closeup.image),
            ("simple magnification", &closeup.simple),
        ] {
            let mut row = EvalRow::new("zoom", &format!("{method} (Fig. 5)"));
            row.s = Some(z.s);
            row.cx = Some(z.cx);
            row.cy = Some(z.cy);
            row.t = Some(z.t);
            row.psnr = Some(closeup::eval::psnr(image, truth, None));
            row.ssim = Some(closeup::eval::ssim(image, truth));
            rows.push(row);
        }
    }
    let scene_report = EvalReport::new(&data, rows);

    // The real pair: Big Buck Bunny frames 50 and 52, with 51 as the truth of t = 0.5.
    let bbb = args.assets.join("bbb");
    let (a, b, truth) = (
        read(&bbb.join("frame_050.png"))?,
        read(&bbb.join("frame_052.png"))?,
        read(&bbb.join("frame_051.png"))?,
    );
    let (a, b, truth) = (a.resized(rw, rh), b.resized(rw, rh), truth.resized(rw, rh));
    let real_pair = demo.timed(
        &format!("flow both ways on Big Buck Bunny {rw}x{rh}"),
        |d| {
            Ok(d.renderer
                .prepare_pair(&a, &b, &PipelineOptions::for_video().with_depth_fill())?)
        },
    )?;
    let real_views = demo.timed("Fig. 4 on Big Buck Bunny (3 views)", |d| {
        d.fig4("bbb", &real_pair)
    })?;
    demo.timed("Fig. 5 on Big Buck Bunny (x1.5 close-up)", |d| {
        d.fig5("bbb", &real_pair, 1.5)
    })?;
    let mut real = vec![
        view_row("closeup", 0.5, &real_views[1], &truth),
        view_row(
            "cross-fade",
            0.5,
            &closeup::eval::cross_fade(&a, &b, 0.5),
            &truth,
        ),
    ];
    for r in &mut real {
        r.method = format!("{} (bbb 050+052 vs 051)", r.method);
    }

    let report = DemoReport {
        adapter: renderer.gpu().info.name.clone(),
        scene: scene_report,
        real,
        timings: demo.steps,
        outputs: demo.outputs,
    };
    let json_path = args.output.join("scores.json");
    closeup::io::write_bytes_atomic(
        &json_path,
        serde_json::to_string_pretty(&report)
            .context("scores")?
            .as_bytes(),
    )
    .map_err(closeup::Error::from)?;

    print!("{}", report.scene.to_text());
    println!("real frames:");
    for r in &report.real {
        println!(
            "  {:<44} PSNR {:.2} dB  SSIM {:.4}",
            r.method,
            r.psnr.unwrap_or(f64::NAN),
            r.ssim.unwrap_or(f64::NAN)
        );
    }
    println!("adapter: {}", report.adapter);
    println!("timings:");
    for s in &report.timings {
        println!("  {:<44} {:>7.2} s", s.name, s.seconds);
    }
    println!(
        "  {:<44} {:>7.2} s",
        "total",
        started.elapsed().as_secs_f64()
    );
    println!("outputs (scores in {}):", json_path.display());
    for o in &report.outputs {
        println!("  {o}");
    }
    Ok(())
}

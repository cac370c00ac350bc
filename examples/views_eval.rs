//! View PSNR of the pipeline on `closeup scene` folders (the mean over their inner views) and on
//! the bundled Big Buck Bunny pair (`bbb`: frames 50 and 52 against 51), one line for all.
//! `cargo run --release --example views_eval -- SCENE_DIR... [bbb]`.
//! For ablations of the flow's occlusion fill: VIEWS_NO_FILL=1 turns the fill off,
//! VIEWS_DUMP=DIR writes the pipeline's flows as `DIR/<name>_01.flo` and `<name>_10.flo`, and
//! VIEWS_FLO_DIR=DIR renders the views from DIR's flows instead (the pipeline's confidence is
//! kept), so that a fill computed elsewhere (scripts/occlusion_fill_rules.py) can be scored in
//! the same views. Scene folders run without registration, as `closeup eval` does; `bbb` with
//! the pipeline's defaults, as `closeup interpolate` does. PSNR is of the float images, so it
//! can differ in the second decimal from a score of the written PNGs.
use closeup::align::RegisterMode;
use closeup::eval::psnr;
use closeup::eval::scene_eval::SceneData;
use closeup::pipeline::PipelineOptions;
use closeup::{GpuOptions, Image, Renderer};
use std::path::Path;

/// A pair, the views between it with their truth, and the options to render them with.
struct Case {
    name: String,
    a: Image,
    b: Image,
    ts: Vec<f32>,
    truths: Vec<Image>,
    options: PipelineOptions,
}

fn load(arg: &str) -> anyhow::Result<Case> {
    if arg == "bbb" {
        let frame = |i: u32| closeup::io::read_image(format!("assets/bbb/frame_05{i}.png"));
        return Ok(Case {
            name: "bbb".into(),
            a: frame(0)?,
            b: frame(2)?,
            ts: vec![0.5],
            truths: vec![frame(1)?],
            options: PipelineOptions::default(),
        });
    }
    let dir = Path::new(arg);
    let data = SceneData::load(dir)?;
    let (ts, truths) = data
        .inner_views()
        .map(|(t, view)| (t as f32, view.clone()))
        .unzip();
    Ok(Case {
        name: dir
            .file_name()
            .map_or(arg.to_string(), |f| f.to_string_lossy().into_owned()),
        a: data.view_a().clone(),
        b: data.view_b().clone(),
        ts,
        truths,
        options: PipelineOptions {
            register: RegisterMode::Off,
            ..Default::default()
        },
    })
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.is_empty() {
        anyhow::bail!("usage: views_eval SCENE_DIR... [bbb]");
    }
    let renderer = Renderer::new(&GpuOptions {
        adapter: Some("llvmpipe".into()),
        pipeline_cache: true,
        max_buffer_bytes: None,
    })?;
    let dump = std::env::var_os("VIEWS_DUMP");
    let flo_dir = std::env::var_os("VIEWS_FLO_DIR");
    let mut line = String::new();
    for arg in &args {
        let mut case = load(arg)?;
        case.options.flow.occlusion_fill = std::env::var_os("VIEWS_NO_FILL").is_none();
        let mut pair = renderer.prepare_pair(&case.a, &case.b, &case.options)?;
        let name = &case.name;
        if let Some(dir) = &dump {
            let dir = Path::new(dir);
            std::fs::create_dir_all(dir)?;
            closeup::io::write_flo(dir.join(format!("{name}_01.flo")), &pair.flow.forward)?;
            closeup::io::write_flo(dir.join(format!("{name}_10.flo")), &pair.flow.backward)?;
        }
        if let Some(dir) = &flo_dir {
            let dir = Path::new(dir);
            pair.flow.forward = closeup::io::read_flo(dir.join(format!("{name}_01.flo")))?;
            pair.flow.backward = closeup::io::read_flo(dir.join(format!("{name}_10.flo")))?;
        }
        let views = renderer.views_of_pair(&pair, &case.ts, &case.options)?;
        let mean = views
            .iter()
            .zip(&case.truths)
            .map(|(view, truth)| psnr(view, truth, None))
            .sum::<f64>()
            / views.len().max(1) as f64;
        line += &format!(" {name}={mean:.3}");
    }
    println!("{}", line.trim_start());
    Ok(())
}

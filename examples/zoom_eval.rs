//! Close-up scores on the synthetic scenes: per scene, the mean PSNR over its zooms of simple
//! magnification of the true view at t, of the close-up from estimated flow and from the exact
//! flow. `cargo run --release --example zoom_eval -- [WxH] [scene or scene dir ...]`;
//! ZOOM_CLOSING and ZOOM_SMOOTH override the closing and smoothing radii, ZOOM_MIN_LAYER the
//! smallest share of the pixels a parallax layer needs, ZOOM_RIDGE the smoothing's plane-fit
//! ridge (negative: the mean), ZOOM_AGREE_PX and ZOOM_AGREE_REL its agreement tolerance, for
//! ablations; ZOOM_NO_OCC_FILL=1 turns the flow's occlusion fill off, ZOOM_NO_DEPTH_FILL=1 its
//! depth fill (the parallax then comes from the views' flows), ZOOM_NO_RADIAL=1 the close-up's
//! radial hole fill (the push-pull alone fills its holes), ZOOM_FLOW_REG the flow's (views')
//! LK regularisation. ZOOM_THRESHOLDS=1 prints
//! the layer thresholds of both close-ups. ZOOM_DUMP=1 writes the images to target/zoom_eval,
//! with the pipeline's flows (`<scene>_01.flo`, `<scene>_10.flo`; the depth fill's as
//! `<scene>_depth01.flo`, `<scene>_depth10.flo`), their confidences and each close-up's smoothed
//! parallax of A (`.f32`: raw little-endian f32, row-major).
//! ZOOM_FLO_DIR=DIR drives the estimated close-ups with DIR's `<scene>_01.flo` and
//! `<scene>_10.flo` instead (the pipeline's confidence is kept), and their parallax with DIR's
//! depth flows where it holds them (else with the same two), so that a flow modified elsewhere
//! can be scored in the same model. ZOOM_NO_CONF=1 drives the estimated close-ups without the
//! flow's confidence, as the true flow's are.
use closeup::align::RegisterMode;
use closeup::eval::scene_eval::SceneData;
use closeup::eval::{psnr, simple_magnify};
use closeup::pipeline::PipelineOptions;
use closeup::views::ViewParams;
use closeup::zoom::{ZoomOutput, ZoomParams};
use closeup::{GpuOptions, Renderer};

fn main() -> anyhow::Result<()> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    // A leading size is one that parses as WxH: a scene name or folder may hold an 'x' too
    // (`exposure`).
    let size = args.first().and_then(|a| closeup::io::parse_size(a).ok());
    let (w, h) = match size {
        Some(size) => {
            args.remove(0);
            size
        }
        None => (640, 480),
    };
    let names: Vec<String> = if args.is_empty() {
        closeup::scene::scene_names()
            .iter()
            .map(|s| s.to_string())
            .collect()
    } else {
        args
    };
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<u32>().ok());
    let env_f32 = |k: &str, default: f32| {
        std::env::var(k)
            .ok()
            .and_then(|v| v.parse::<f32>().ok())
            .unwrap_or(default)
    };
    let defaults = ZoomParams::default();
    let r = Renderer::new(&GpuOptions {
        adapter: Some("llvmpipe".into()),
        pipeline_cache: true,
        max_buffer_bytes: None,
    })?;
    let vp = ViewParams::default();
    let mut all = [0.0f64; 3];
    for name in &names {
        // A directory is a scene as `closeup scene` wrote it (8-bit PNGs, what `closeup eval`
        // scores); a name renders the scene in floating point.
        let data = if std::path::Path::new(name).is_dir() {
            SceneData::load(std::path::Path::new(name))?
        } else {
            let s = closeup::scene::render_scene(name, w, h)?;
            SceneData {
                meta: s.meta.clone(),
                views: s.views.clone(),
                flow_01: s.flow_01.clone(),
                flow_10: s.flow_10.clone(),
                occ_01: s.occ_01.clone(),
                occ_10: s.occ_10.clone(),
                zooms: s.zooms.clone(),
            }
        };
        let name = &std::path::Path::new(name)
            .file_name()
            .map_or(name.clone(), |f| f.to_string_lossy().into_owned());
        let (a, b) = (data.view_a(), data.view_b());
        let started = std::time::Instant::now();
        // The pipeline's flow with colour correction, as `closeup eval` by default: without
        // registration, whose homography would put the flow in a frame the zooms below (of the
        // unregistered views) do not share.
        let mut options = PipelineOptions {
            register: RegisterMode::Off,
            ..Default::default()
        };
        options.flow.occlusion_fill = std::env::var_os("ZOOM_NO_OCC_FILL").is_none();
        options.flow.regularisation = env_f32("ZOOM_FLOW_REG", options.flow.regularisation);
        // The close-up's parallax from the depth fill, as `closeup zoom` and `closeup eval`;
        // ZOOM_NO_DEPTH_FILL=1 takes it from the views' flows instead.
        options.flow.depth_fill = std::env::var_os("ZOOM_NO_DEPTH_FILL").is_none();
        let mut pair = r.prepare_pair(a, b, &options)?;
        let dump = std::env::var_os("ZOOM_DUMP").is_some();
        let dump_dir = std::path::Path::new("target/zoom_eval");
        if dump {
            std::fs::create_dir_all(dump_dir)?;
            let f = &pair.flow;
            closeup::io::write_flo(dump_dir.join(format!("{name}_01.flo")), &f.forward)?;
            closeup::io::write_flo(dump_dir.join(format!("{name}_10.flo")), &f.backward)?;
            if let Some([depth_ab, depth_ba]) = f.depth() {
                closeup::io::write_flo(dump_dir.join(format!("{name}_depth01.flo")), depth_ab)?;
                closeup::io::write_flo(dump_dir.join(format!("{name}_depth10.flo")), depth_ba)?;
            }
            write_f32(
                &dump_dir.join(format!("{name}_conf01.f32")),
                &f.confidence_forward,
            )?;
            write_f32(
                &dump_dir.join(format!("{name}_conf10.f32")),
                &f.confidence_backward,
            )?;
        }
        if let Some(dir) = std::env::var_os("ZOOM_FLO_DIR") {
            let dir = std::path::Path::new(&dir);
            pair.flow.forward = closeup::io::read_flo(dir.join(format!("{name}_01.flo")))?;
            pair.flow.backward = closeup::io::read_flo(dir.join(format!("{name}_10.flo")))?;
            // The files drive the parallax too, unless the folder holds depth flows of its own.
            let depth = |d: &str| -> anyhow::Result<Option<closeup::types::FlowField>> {
                let path = dir.join(format!("{name}_depth{d}.flo"));
                Ok(if path.exists() {
                    Some(closeup::io::read_flo(path)?)
                } else {
                    None
                })
            };
            pair.flow.depth_forward = depth("01")?;
            pair.flow.depth_backward = depth("10")?;
        }
        let flow = &pair.flow;
        let flow_s = started.elapsed().as_secs_f64();
        let mut sums = [0.0f64; 3];
        for (z, truth) in data.meta.zooms.iter().zip(&data.zooms) {
            let p = ZoomParams {
                s: z.s as f32,
                centre: Some([z.cx as f32, z.cy as f32]),
                t: z.t as f32,
                closing_radius: env("ZOOM_CLOSING"),
                smooth_radius: env("ZOOM_SMOOTH"),
                min_layer_fraction: env_f32("ZOOM_MIN_LAYER", defaults.min_layer_fraction),
                agree_px: env_f32("ZOOM_AGREE_PX", defaults.agree_px),
                agree_rel: env_f32("ZOOM_AGREE_REL", defaults.agree_rel),
                fit_ridge: env_f32("ZOOM_RIDGE", defaults.fit_ridge),
                radial_fill: std::env::var_os("ZOOM_NO_RADIAL").is_none(),
                ..Default::default()
            };
            let mid = data.view_at(z.t).expect("view at t");
            let simple = simple_magnify(mid, z.s as f32, z.cx as f32, z.cy as f32);
            let t0 = std::time::Instant::now();
            let est: ZoomOutput = r.zoom_from_flow_and_depth(
                a,
                b,
                [&flow.forward, &flow.backward],
                flow.depth(),
                if std::env::var_os("ZOOM_NO_CONF").is_some() {
                    [None, None]
                } else {
                    [
                        Some(&flow.confidence_forward),
                        Some(&flow.confidence_backward),
                    ]
                },
                &p,
                &vp,
            )?;
            let est_s = t0.elapsed().as_secs_f64();
            let gt = r.zoom_from_flow(a, b, &data.flow_01, &data.flow_10, None, None, &p, &vp)?;
            let row = [
                psnr(&simple, truth, None),
                psnr(&est.image, truth, None),
                psnr(&gt.image, truth, None),
            ];
            println!(
                "{name:<9} s={} c=({},{}) simple {:6.2}  est {:6.2}  gt {:6.2}  (pc est {:.2} gt {:.2}, layers {} / {}, clamped {} / {}, {:.2} s)",
                z.s, z.cx, z.cy, row[0], row[1], row[2], est.parallax_centre, gt.parallax_centre,
                est.thresholds.len() + 1, gt.thresholds.len() + 1, est.clamped_pixels, gt.clamped_pixels, est_s
            );
            if std::env::var_os("ZOOM_THRESHOLDS").is_some() {
                println!(
                    "  thresholds est {:?} gt {:?}",
                    est.thresholds, gt.thresholds
                );
            }
            if dump {
                let d = dump_dir;
                let tag = format!("{name}_{}_{}_{}", z.s, z.cx, z.cy);
                closeup::io::write_png(d.join(format!("{tag}_est.png")), &est.image)?;
                closeup::io::write_png(d.join(format!("{tag}_gt.png")), &gt.image)?;
                closeup::io::write_png(d.join(format!("{tag}_truth.png")), truth)?;
                closeup::io::write_png(d.join(format!("{tag}_simple.png")), &simple)?;
                closeup::io::write_png(d.join(format!("{tag}_overlay.png")), &est.overlay)?;
                closeup::io::write_mask_png(d.join(format!("{tag}_mask.png")), &est.mask)?;
                write_f32(&d.join(format!("{tag}_est_parallax.f32")), &est.parallax)?;
                write_f32(&d.join(format!("{tag}_gt_parallax.f32")), &gt.parallax)?;
            }
            for k in 0..3 {
                sums[k] += row[k];
            }
        }
        let k = data.meta.zooms.len().max(1) as f64;
        println!(
            "{name:<9} MEAN over {} zooms: simple {:6.2}  est {:6.2} ({:+.2})  gt {:6.2} ({:+.2})  est-gt {:+.2}   [flow {:.1} s]",
            data.meta.zooms.len(), sums[0] / k, sums[1] / k, (sums[1] - sums[0]) / k, sums[2] / k,
            (sums[2] - sums[0]) / k, (sums[1] - sums[2]) / k, flow_s
        );
        for i in 0..3 {
            all[i] += sums[i] / k;
        }
    }
    let k = names.len() as f64;
    println!(
        "ALL MEAN simple {:.2} est {:.2} gt {:.2}",
        all[0] / k,
        all[1] / k,
        all[2] / k
    );
    Ok(())
}

fn write_f32(path: &std::path::Path, values: &[f32]) -> std::io::Result<()> {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(path, bytes)
}

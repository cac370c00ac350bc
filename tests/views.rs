//! Virtual views: the GPU against the plain-Rust reference, identity at t = 0 / 1, determinism,
//! accuracy floors with ground-truth flow, occlusion order under independent motion, and the
//! `interpolate` command's bad inputs.

mod common;

use closeup::eval::psnr;
use closeup::scene::{render_scene, RenderedScene};
use closeup::views::reference::cpu_view;
use closeup::views::{overlay_fig4, Resampling, ViewParams};
use closeup::{FlowField, Image, Mask};

fn mean_inner_psnr(scene: &RenderedScene, views: &[Image]) -> f64 {
    let truth = [&scene.views[1], &scene.views[2], &scene.views[3]];
    views
        .iter()
        .zip(truth)
        .map(|(v, g)| psnr(v, g, None))
        .sum::<f64>()
        / 3.0
}

/// Smooth texture defined everywhere, so shifted copies are exact.
fn texture(x: f32, y: f32, seed: f32) -> [f32; 4] {
    let v = |k: f32| {
        0.5 + 0.25 * ((x * 0.31 + seed * k).sin() * (y * 0.23 - k).cos())
            + 0.15 * ((x + 2.0 * y) * 0.11 + seed + k).sin()
    };
    [
        v(1.0),
        v(2.0),
        v(3.0),
        0.5 + 0.4 * (x * 0.05 + y * 0.07 + seed).sin(),
    ]
}

/// A background moving by `bg` and a square moving by `fg` from A to B, with a square-shaped
/// alpha pattern; exact flows both ways (the square wins where it covers).
fn two_layer_pair(w: u32, h: u32) -> (Image, Image, FlowField, FlowField) {
    let (bg, fg) = ([1.5f32, 0.25f32], [-4.25f32, 2.0f32]);
    let (sx0, sy0, side) = (14.0f32, 9.0f32, 16.0f32);
    let in_square = |x: f32, y: f32, s: f32| {
        x >= sx0 + s * fg[0]
            && x < sx0 + side + s * fg[0]
            && y >= sy0 + s * fg[1]
            && y < sy0 + side + s * fg[1]
    };
    let mut a = Image::filled(w, h, [0.0; 4]);
    let mut b = a.clone();
    let mut fab = FlowField::zeros(w, h);
    let mut fba = FlowField::zeros(w, h);
    for y in 0..h {
        for x in 0..w {
            let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
            let i = (y * w + x) as usize;
            if in_square(px, py, 0.0) {
                a.pixels[i] = texture(px - sx0, py - sy0, 7.0);
                fab.vectors[i] = fg;
            } else {
                a.pixels[i] = texture(px, py, 1.0);
                fab.vectors[i] = bg;
            }
            if in_square(px, py, 1.0) {
                b.pixels[i] = texture(px - fg[0] - sx0, py - fg[1] - sy0, 7.0);
                fba.vectors[i] = [-fg[0], -fg[1]];
            } else {
                b.pixels[i] = texture(px - bg[0], py - bg[1], 1.0);
                fba.vectors[i] = [-bg[0], -bg[1]];
            }
        }
    }
    (a, b, fab, fba)
}

fn max_diff(x: &Image, y: &Image) -> f32 {
    x.pixels
        .iter()
        .zip(&y.pixels)
        .flat_map(|(p, q)| (0..4).map(move |c| (p[c] - q[c]).abs()))
        .fold(0.0, f32::max)
}

#[test]
fn gpu_matches_reference() {
    let (w, h) = (48, 36);
    let (a, b, fab, fba) = two_layer_pair(w, h);
    let n = (w * h) as usize;
    let conf_ab: Vec<f32> = (0..n)
        .map(|i| 0.3 + 0.7 * ((i * 37 % 101) as f32 / 100.0))
        .collect();
    let conf_ba: Vec<f32> = (0..n)
        .map(|i| 0.2 + 0.8 * ((i * 53 % 97) as f32 / 96.0))
        .collect();
    let ts = [0.0, 0.3, 0.5, 0.8, 1.0, -0.4, 1.3];
    // The default leaves confidence out of the fusion weights; 1 puts it fully in. Both ways
    // of resampling.
    for (fusion_confidence, resampling) in [
        (0.0, Resampling::Cubic),
        (1.0, Resampling::Cubic),
        (0.0, Resampling::Splat),
        (1.0, Resampling::Splat),
    ] {
        let params = ViewParams {
            fusion_confidence,
            resampling,
            ..ViewParams::default()
        };
        let gpu = common::renderer()
            .views_from_flow(
                &a,
                &b,
                &fab,
                &fba,
                Some(&conf_ab),
                Some(&conf_ba),
                &ts,
                &params,
            )
            .unwrap();
        for (&t, g) in ts.iter().zip(&gpu) {
            let cpu = cpu_view(&a, &b, &fab, &fba, &conf_ab, &conf_ba, t, &params);
            let d = max_diff(g, &cpu);
            assert!(
                d <= 1.0 / 255.0,
                "{resampling:?}, fusion confidence {fusion_confidence}, t = {t}: GPU and \
                 reference differ by {d}"
            );
        }
    }
}

#[test]
fn t0_and_t1_reproduce_the_inputs() {
    let scene = render_scene("layers", 160, 120).unwrap();
    let views = common::gt_views(&scene, &[0.0, 1.0]);
    let p0 = psnr(&views[0], &scene.views[0], None);
    let p1 = psnr(&views[1], &scene.views[4], None);
    assert!(p0 >= 45.0 && p1 >= 45.0, "t=0: {p0:.2} dB, t=1: {p1:.2} dB");
    // Alpha is splatted too.
    let (a, b, fab, fba) = two_layer_pair(40, 32);
    let v = common::renderer()
        .views_from_flow(
            &a,
            &b,
            &fab,
            &fba,
            None,
            None,
            &[0.0],
            &ViewParams::default(),
        )
        .unwrap();
    assert!(
        max_diff(&v[0], &a) < 1e-3,
        "alpha or colour changed at t = 0"
    );
}

#[test]
fn output_is_deterministic() {
    let scene = render_scene("moving", 128, 96).unwrap();
    let dir = std::env::temp_dir().join(format!("closeup-views-det-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut bytes = Vec::new();
    for run in 0..2 {
        let v = common::gt_views(&scene, &[0.5]);
        let path = dir.join(format!("run{run}.png"));
        closeup::io::write_png(&path, &v[0]).unwrap();
        bytes.push(std::fs::read(&path).unwrap());
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(bytes[0] == bytes[1], "two runs gave different PNGs");
}

#[test]
fn ground_truth_flow_reaches_the_floor_on_layers() {
    // Measured 44.8 dB at 640x480 (see measure_scenes_with_ground_truth_flow); at this size
    // 160x120 the floor is a regression guard set below what it measures.
    let scene = render_scene("layers", 160, 120).unwrap();
    let views = common::gt_views(&scene, &[0.25, 0.5, 0.75]);
    let mean = mean_inner_psnr(&scene, &views);
    eprintln!("layers 160x120, ground-truth flow: mean PSNR {mean:.2} dB");
    assert!(mean >= 36.0, "mean PSNR {mean:.2} dB");
}

/// Pixels of the view at t where the near mover is in front in the ground truth (its depth 3 is
/// the smallest in the scene): the interpolated view must show the near layer there, not the
/// faster far layer passing behind it.
#[test]
fn near_layer_stays_in_front_on_moving() {
    let (w, h) = (192, 144);
    let scene = render_scene("moving", w, h).unwrap();
    let views = common::gt_views(&scene, &[0.5]);
    let truth = &scene.views[2];
    // Near-layer region at t = 0.5: the near mover's pixels of A (depth < 4) moved by half their
    // flow; a pixel counts when both A's and B's near regions agree it is near.
    let near = |depth: &[f32], flow: &FlowField, s: f32| {
        let mut m = vec![false; (w * h) as usize];
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) as usize;
                if depth[i] < 4.0 {
                    let f = flow.vectors[i];
                    let tx = (x as f32 + 0.5 + s * f[0]).floor() as i64;
                    let ty = (y as f32 + 0.5 + s * f[1]).floor() as i64;
                    if tx >= 0 && ty >= 0 && tx < w as i64 && ty < h as i64 {
                        m[(ty as u32 * w + tx as u32) as usize] = true;
                    }
                }
            }
        }
        m
    };
    let na = near(&scene.depth_0, &scene.flow_01, 0.5);
    let nb = near(&scene.depth_1, &scene.flow_10, 0.5);
    let exclude = Mask {
        width: w,
        height: h,
        values: na.iter().zip(&nb).map(|(a, b)| !(*a && *b)).collect(),
    };
    let inside = exclude.values.iter().filter(|v| !**v).count();
    assert!(inside > 200, "near region too small: {inside}");
    let p = psnr(&views[0], truth, Some(&exclude));
    eprintln!("moving: PSNR on the near layer's {inside} pixels {p:.2} dB");
    assert!(
        p >= 35.0,
        "near layer PSNR {p:.2} dB: the far layer wins the depth test"
    );
}

#[test]
fn overlay_tints_each_view() {
    let grey = Image::filled(4, 4, [0.5, 0.5, 0.5, 1.0]);
    let o = overlay_fig4(&[grey.clone(), grey.clone(), grey]).unwrap();
    let want = (1.0 + 0.5 + 0.5) / 3.0;
    for c in 0..3 {
        assert!((o.pixels[0][c] - want).abs() < 1e-6);
    }
    assert!(overlay_fig4(&[]).is_err());
}

#[test]
fn interpolate_rejects_bad_input() {
    let dir = std::env::temp_dir().join(format!("closeup-views-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let a = dir.join("a.png");
    let b = dir.join("b.png");
    let small = dir.join("small.png");
    closeup::io::write_png(&a, &Image::filled(32, 24, [0.2, 0.4, 0.6, 1.0])).unwrap();
    closeup::io::write_png(&b, &Image::filled(32, 24, [0.2, 0.4, 0.6, 1.0])).unwrap();
    closeup::io::write_png(&small, &Image::filled(24, 24, [0.2, 0.4, 0.6, 1.0])).unwrap();
    let out = dir.join("out_{t}.png").to_string_lossy().into_owned();
    let fixed = dir.join("out.png").to_string_lossy().into_owned();
    let (a, b, small) = (
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        small.to_str().unwrap(),
    );
    let cases: [(&[&str], i32); 6] = [
        (&["interpolate", a, b, "-t", "0.5,x", "-o", &out], 2),
        (
            &[
                "interpolate",
                a,
                b,
                "-t",
                "0.5",
                "-o",
                &out,
                "--resample",
                "nearest",
            ],
            2,
        ),
        (&["interpolate", a, b, "-t", "1.6", "-o", &out], 2),
        (&["interpolate", a, b, "-t", "-0.75", "-o", &out], 2),
        (&["interpolate", a, b, "-t", "0.25,0.5", "-o", &fixed], 2),
        (&["interpolate", a, small, "-t", "0.5", "-o", &out], 1),
    ];
    for (args, code) in cases {
        let r = common::closeup_cli(args);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(code), "{args:?}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{args:?}: {stderr}");
    }
    let written: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("out"))
        .collect();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(written.is_empty(), "wrote {written:?}");
}

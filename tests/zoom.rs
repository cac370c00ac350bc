//! Close-ups: s = 1 reproduces the view, the close-up beats simple magnification against the
//! dolly ground truth with exact flow, the layers' smoothing matches its reference, clamping
//! stays finite, a golden image, and the `zoom` command's bad inputs.

mod common;

use closeup::eval::{psnr, simple_magnify};
use closeup::flow::{FlowOutput, FlowParams};
use closeup::scene::{render_scene, RenderedScene};
use closeup::views::ViewParams;
use closeup::zoom::{
    cpu_parallax_histogram, cpu_smoothed_parallax, layer_thresholds, ZoomOutput, ZoomParams,
    HIST_STEPS, PARALLAX_BINS,
};
use closeup::Image;

const W: u32 = 160;
const H: u32 = 120;

fn scene(name: &str) -> RenderedScene {
    render_scene(name, W, H).expect("render scene")
}

fn gt_zoom(s: &RenderedScene, params: &ZoomParams) -> ZoomOutput {
    common::renderer()
        .zoom_from_flow(
            &s.views[0],
            &s.views[4],
            &s.flow_01,
            &s.flow_10,
            None,
            None,
            params,
            &ViewParams::default(),
        )
        .expect("close-up from ground-truth flow")
}

/// A close-up from estimated flow, its confidence the smoothing's weights.
fn estimated_zoom(a: &Image, b: &Image, flow: &FlowOutput, params: &ZoomParams) -> ZoomOutput {
    common::renderer()
        .zoom_from_flow(
            a,
            b,
            &flow.forward,
            &flow.backward,
            Some(&flow.confidence_forward),
            Some(&flow.confidence_backward),
            params,
            &ViewParams::default(),
        )
        .expect("close-up from estimated flow")
}

/// A close-up from hand-made images and their exact flows (confidence 1).
fn exact_zoom(
    a: &Image,
    b: &Image,
    flow_ab: &closeup::FlowField,
    flow_ba: &closeup::FlowField,
    params: &ZoomParams,
) -> ZoomOutput {
    common::renderer()
        .zoom_from_flow(
            a,
            b,
            flow_ab,
            flow_ba,
            None,
            None,
            params,
            &ViewParams::default(),
        )
        .expect("close-up from exact flow")
}

fn all_finite(img: &Image) -> bool {
    img.pixels.iter().flatten().all(|v| v.is_finite())
}

#[test]
fn zoom_one_reproduces_the_view() {
    let s = scene("layers");
    let r = common::renderer();
    for t in [0.5f32, 0.25] {
        let params = ZoomParams {
            s: 1.0,
            t,
            centre: Some([40.0, 90.0]),
            ..Default::default()
        };
        let out = gt_zoom(&s, &params);
        let view = common::gt_views(&s, &[t]).remove(0);
        assert!(!out.clamped);
        // The unmagnified targets are the view's own splat positions, so this is exact.
        assert_eq!(out.image.pixels, view.pixels, "t = {t}");
        assert_eq!(out.view.pixels, view.pixels, "t = {t}");
        assert_eq!(out.simple.pixels, view.pixels, "t = {t}");
    }
    // And through the estimated flow, against `interpolate`.
    let (a, b) = (&s.views[0], &s.views[4]);
    let params = ZoomParams {
        s: 1.0,
        ..Default::default()
    };
    let options = closeup::pipeline::PipelineOptions::for_video();
    let out = r.synthesize_closeup(a, b, &params, &options).unwrap();
    let view = r
        .synthesize_views(a, b, &[0.5], &options)
        .unwrap()
        .remove(0);
    let p = psnr(&out.image, &view, None);
    assert!(p >= 50.0, "PSNR {p} dB against interpolate");
}

#[test]
fn ground_truth_flow_beats_simple_magnification() {
    let mut gains = Vec::new();
    for name in ["layers", "floor"] {
        let s = scene(name);
        for (z, truth) in s.meta.zooms.iter().zip(&s.zooms) {
            let params = ZoomParams {
                s: z.s as f32,
                centre: Some([z.cx as f32, z.cy as f32]),
                t: z.t as f32,
                ..Default::default()
            };
            let out = gt_zoom(&s, &params);
            let mid = s.view(z.t).unwrap();
            let simple = simple_magnify(mid, z.s as f32, z.cx as f32, z.cy as f32);
            let gain = psnr(&out.image, truth, None) - psnr(&simple, truth, None);
            eprintln!("{name} s={} c=({},{}): +{gain:.2} dB", z.s, z.cx, z.cy);
            gains.push(gain);
        }
    }
    let mean = gains.iter().sum::<f64>() / gains.len() as f64;
    eprintln!("mean gain {mean:.2} dB over {} zooms", gains.len());
    assert!(mean >= MIN_MEAN_GAIN_DB, "mean gain {mean:.2} dB");
}

/// Measured 9.86 dB mean over these 11 zooms at 160×120; a regression guard set below it.
const MIN_MEAN_GAIN_DB: f64 = 6.0;

/// The GPU's layers, closing and region-guided smoothing of the parallax against
/// `cpu_smoothed_parallax`, on estimated flow with its confidence (the smoothing's weights), so
/// that the layers' edges are ragged and the weights vary. The depth test's tolerance is set
/// below the flow's noise, so that the smoothing both keeps members out for disagreeing with a
/// pixel and falls back to its layer's mean for pixels that agree with too few.
#[test]
fn gpu_smoothed_parallax_matches_reference() {
    let r = common::renderer();
    let s = render_scene("layers", 320, 240).expect("render scene");
    let (a, b) = (&s.views[0], &s.views[4]);
    let flow = r.flow(a, b, &FlowParams::default()).expect("flow");
    let params = ZoomParams {
        closing_radius: Some(3),
        smooth_radius: Some(4),
        agree_px: 0.05,
        agree_rel: 0.005,
        ..ZoomParams::default()
    };
    let out = estimated_zoom(a, b, &flow, &params);
    assert!(
        !out.thresholds.is_empty(),
        "layers has several depth layers"
    );
    let smoothed_with = |agree: [f32; 2]| {
        cpu_smoothed_parallax(
            &flow.forward,
            &flow.backward,
            Some(&flow.confidence_forward),
            Some(&flow.confidence_backward),
            out.direction,
            &out.thresholds,
            3,
            4,
            agree,
            params.fit_ridge,
        )
    };
    let reference = smoothed_with([params.agree_px, params.agree_rel]);
    let n = out.parallax.len();
    let worst = out
        .parallax
        .iter()
        .zip(&reference[..n])
        .map(|(g, c)| (g - c).abs())
        .fold(0.0f32, f32::max);
    assert!(
        worst <= 1e-3,
        "GPU vs reference smoothed parallax: {worst} px"
    );
    // The smoothing did something: against the raw parallax along the direction.
    let moved = flow
        .forward
        .vectors
        .iter()
        .zip(&reference[..n])
        .filter(|(v, p)| {
            let raw = v[0] * out.direction[0] + v[1] * out.direction[1];
            (raw - **p).abs() > 0.05
        })
        .count();
    assert!(
        moved > n / 100,
        "the smoothing moved only {moved} of {n} parallaxes"
    );
    // The agreement test did something: against the plain mean over each layer's members.
    let plain = smoothed_with([f32::INFINITY, 0.0]);
    let kept_apart = plain
        .iter()
        .zip(&reference)
        .filter(|(p, q)| (**p - **q).abs() > 0.05)
        .count();
    assert!(
        kept_apart > n / 100,
        "the agreement test changed only {kept_apart} of {} parallaxes",
        2 * n
    );
}

/// The GPU's parallax histogram against `cpu_parallax_histogram`, through the thresholds the
/// host reads from it, on `thin` at 320×240 with estimated flow: its 1–2 px poles and wires are
/// nearly all boundary, where the flow blends their motion with the background's, so that the
/// ramps the histogram counts at a sixteenth are many there. The poles must make a layer.
#[test]
fn gpu_parallax_histogram_matches_reference() {
    let r = common::renderer();
    let s = render_scene("thin", 320, 240).expect("render scene");
    let (a, b) = (&s.views[0], &s.views[4]);
    let flow = r.flow(a, b, &FlowParams::default()).expect("flow");
    let params = ZoomParams::default();
    let out = estimated_zoom(a, b, &flow, &params);
    let range = flow
        .forward
        .vectors
        .iter()
        .chain(&flow.backward.vectors)
        .map(|v| (v[0] * v[0] + v[1] * v[1]).sqrt())
        .fold(0.0f32, f32::max);
    let counts = cpu_parallax_histogram(
        &flow.forward,
        &flow.backward,
        out.direction,
        range,
        PARALLAX_BINS,
    );
    let pixels = 2 * flow.forward.vectors.len() as u64;
    let total: u64 = counts.iter().map(|&c| u64::from(c)).sum();
    let steps = u64::from(HIST_STEPS);
    let ramps = (pixels * steps - total) / (steps - 1);
    assert!(
        ramps > pixels / 100,
        "only {ramps} of {pixels} pixels lie on ramps between surfaces"
    );
    let reference = layer_thresholds(&counts, -range, range, params.min_layer_fraction);
    assert!(!out.thresholds.is_empty(), "the poles make no layer");
    assert_eq!(
        out.thresholds.len(),
        reference.len(),
        "{:?} vs {reference:?}",
        out.thresholds
    );
    // The largest |F| is the GPU's length(), which may differ from the host's in the last bit.
    let bin = 2.0 * range / PARALLAX_BINS as f32;
    for (g, c) in out.thresholds.iter().zip(&reference) {
        assert!(
            (g - c).abs() <= 2.0 * bin,
            "GPU vs reference thresholds: {:?} vs {reference:?}",
            out.thresholds
        );
    }
}

#[test]
fn clamping_stays_finite_and_is_reported() {
    let s = scene("layers");
    // The centre on the far wall with the largest zoom: the dolly would pass the near layers.
    let far = (0..W * H)
        .min_by(|&i, &j| {
            let d = |k: u32| -(s.depth_0[k as usize]);
            d(i).total_cmp(&d(j))
        })
        .unwrap();
    let (fx, fy) = (far % W, far / W);
    let params = ZoomParams {
        s: 8.0,
        centre: Some([fx as f32 + 0.5, fy as f32 + 0.5]),
        max_magnification: 8.0,
        ..Default::default()
    };
    let out = gt_zoom(&s, &params);
    assert!(
        out.clamped && out.clamped_pixels > 0,
        "{:?}",
        out.clamped_pixels
    );
    for img in [&out.image, &out.simple, &out.overlay] {
        assert!(all_finite(img));
    }
    // Zoom out and a flat pair (no parallax at all) stay finite too.
    let out = gt_zoom(
        &s,
        &ZoomParams {
            s: 0.25,
            ..Default::default()
        },
    );
    assert!(all_finite(&out.image));
    let flat = Image::filled(W, H, [0.3, 0.5, 0.7, 1.0]);
    let zero = closeup::FlowField::zeros(W, H);
    let out = exact_zoom(&flat, &flat, &zero, &zero, &ZoomParams::default());
    assert!(all_finite(&out.image) && !out.clamped);
    assert_eq!(out.parallax_centre, 0.0);
}

/// A near rectangle in front of a flat far surface, both of constant colour, with their exact
/// flows (A→B −24 px on the rectangle, −16 px elsewhere): a dolly magnifies the rectangle more
/// than the surface, which opens a band above its top edge that neither view sees. The band
/// must be filled from the far side. The last far row's splats only graze the band's first
/// row, too lightly for the depth test; that pixel's surface is unknown, and it once walled
/// the band off from the far surface, so the band was filled with the rectangle's colour.
#[test]
fn the_band_a_dolly_opens_above_a_near_edge_is_filled_from_behind() {
    const FAR: [f32; 4] = [0.78, 0.72, 0.6, 1.0];
    const NEAR: [f32; 4] = [0.3, 0.36, 0.42, 1.0];
    let (w, h) = (96u32, 96u32);
    let (x0, x1, y0, y1) = (20i32, 76i32, 56u32, 90u32);
    // The rectangle spans [x0, x1) at t = 0.5: 12 px further right in A, 12 px left in B.
    let pair = |shift: i32, sign: f32| {
        let mut img = Image::filled(w, h, FAR);
        let mut flow = closeup::FlowField::zeros(w, h);
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) as usize;
                let near = (y0..y1).contains(&y) && (x0 + shift..x1 + shift).contains(&(x as i32));
                if near {
                    img.pixels[i] = NEAR;
                }
                flow.vectors[i] = [sign * if near { 24.0 } else { 16.0 }, 0.0];
            }
        }
        (img, flow)
    };
    let (a, flow_ab) = pair(12, -1.0);
    let (b, flow_ba) = pair(-12, 1.0);
    // Magnifications 1.5 (far) and 2 (near) for s = 1.5; the others move the band across the
    // hole pyramid's cells and the far rows' landing points across pixels.
    for (s, cy) in [
        (1.5f32, 40.0f32),
        (1.5, 41.0),
        (1.5, 42.5),
        (1.4, 40.0),
        (1.6, 43.0),
    ] {
        let params = ZoomParams {
            s,
            centre: Some([48.0, cy]),
            ..Default::default()
        };
        let out = exact_zoom(&a, &b, &flow_ab, &flow_ba, &params);
        assert!(
            (out.parallax_centre - 16.0).abs() < 0.1,
            "{}",
            out.parallax_centre
        );
        // Last far row (centre y0 − 0.5) and first near row (y0 + 0.5), magnified about c.
        let m_near = 1.0 / (1.0 - 1.5 * (1.0 - 1.0 / s));
        let band_top = cy + s * (y0 as f32 - 0.5 - cy) + s;
        let band_bottom = cy + m_near * (y0 as f32 + 0.5 - cy) - m_near;
        assert!(
            band_bottom - band_top >= 3.0,
            "s {s}: band {band_top}..{band_bottom}"
        );
        for y in band_top.ceil() as u32..band_bottom.floor() as u32 {
            // Beside x = 16 and 80 A's and B's far pixels hidden in the other view land in the
            // band and cover it (their fringe samples across the rectangle's edge in the source).
            for x in 16..w - 16 {
                let p = out.image.pixels[(y * w + x) as usize];
                let off = (0..3).map(|c| (p[c] - FAR[c]).abs()).fold(0.0f32, f32::max);
                assert!(
                    off < 0.05,
                    "s {s}, c (48, {cy}): band pixel ({x}, {y}) is {p:?}, not the far surface"
                );
            }
        }
    }
}

/// Three fronto-parallel layers of constant colour with their exact flows: a far wall
/// (parallax 4 px), a middle panel at the top right (12 px) and a near panel on the left (18 px)
/// that hides the middle panel's left end. Zooming in on the middle panel pushes the near
/// panel's edge away from the centre further than the middle panel's, which uncovers a strip
/// that neither view sees: the middle panel continues there. The push-pull alone fills it from
/// the farthest surface around, the wall below; the radial fill takes the middle panel.
#[test]
fn a_zoom_fills_what_it_uncovers_from_the_surface_behind_the_occluder() {
    const WALL: [f32; 4] = [0.45, 0.6, 0.45, 1.0];
    const MIDDLE: [f32; 4] = [0.3, 0.5, 0.75, 1.0];
    const NEAR: [f32; 4] = [0.75, 0.4, 0.55, 1.0];
    let (w, h) = (128u32, 96u32);
    struct Layer {
        parallax: f32,
        /// Extent in the view at t, [x0, x1) × [y0, y1).
        rect: [i32; 4],
        colour: [f32; 4],
    }
    // Nearest first: a pixel shows the first layer that covers it.
    let layers = [
        Layer {
            parallax: 18.0,
            rect: [0, 56, 0, 96],
            colour: NEAR,
        },
        Layer {
            parallax: 12.0,
            rect: [40, 128, 0, 60],
            colour: MIDDLE,
        },
        Layer {
            parallax: 4.0,
            rect: [-100, 300, -100, 300],
            colour: WALL,
        },
    ];
    // A sees every layer half its parallax to the right of where the view at t does, B to the
    // left; the flow of a pixel is that of the nearest layer covering it.
    let view = |side: f32| {
        let mut img = Image::filled(w, h, WALL);
        let mut flow = closeup::FlowField::zeros(w, h);
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                let i = (y as u32 * w + x as u32) as usize;
                for layer in &layers {
                    let [x0, x1, y0, y1] = layer.rect;
                    let shift = side * layer.parallax / 2.0;
                    let xt = x as f32 + 0.5 - shift;
                    if xt >= x0 as f32 && xt < x1 as f32 && (y0..y1).contains(&y) {
                        img.pixels[i] = layer.colour;
                        flow.vectors[i] = [-2.0 * shift, 0.0];
                        break;
                    }
                }
            }
        }
        (img, flow)
    };
    let (a, flow_ab) = view(1.0);
    let (b, flow_ba) = view(-1.0);
    let zoom = |radial_fill: bool| {
        let params = ZoomParams {
            s: 1.5,
            centre: Some([90.0, 30.0]),
            radial_fill,
            ..Default::default()
        };
        exact_zoom(&a, &b, &flow_ab, &flow_ba, &params)
    };
    let (radial, pyramid) = (zoom(true), zoom(false));
    assert!(
        (radial.parallax_centre - 12.0).abs() < 0.1,
        "{}",
        radial.parallax_centre
    );
    // The near panel's edge (x = 56 at t) lands at 90 + 2 (56 − 90) = 22, the middle panel's
    // first visible column at 90 + 1.5 (56 − 90) = 39; the middle panel's bottom edge at
    // 30 + 1.5 (60 − 30) = 75.
    let error = |img: &Image| {
        let mut sum = 0.0f32;
        let mut count = 0;
        for y in 4..70u32 {
            for x in 25..36u32 {
                let p = img.pixels[(y * w + x) as usize];
                sum += (0..3).map(|c| (p[c] - MIDDLE[c]).abs()).sum::<f32>() / 3.0;
                count += 1;
            }
        }
        sum / count as f32
    };
    let (e_radial, e_pyramid) = (error(&radial.image), error(&pyramid.image));
    assert!(
        e_radial < 0.02 && e_radial * 4.0 < e_pyramid,
        "mean error on the uncovered strip: radial {e_radial}, push-pull alone {e_pyramid}"
    );
}

#[test]
fn golden_layers_closeup() {
    let s = scene("layers");
    let z = &s.meta.zooms[1];
    let params = ZoomParams {
        s: z.s as f32,
        centre: Some([z.cx as f32, z.cy as f32]),
        t: z.t as f32,
        ..Default::default()
    };
    let out = gt_zoom(&s, &params);
    common::golden::check(&format!("zoom_layers_{W}x{H}_{}", z.s), &out.image, 1);
}

#[test]
fn zoom_rejects_bad_input() {
    let dir = std::env::temp_dir().join(format!("closeup-zoom-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let a = dir.join("a.png");
    let b = dir.join("b.png");
    closeup::io::write_png(&a, &Image::filled(32, 24, [0.2, 0.4, 0.6, 1.0])).unwrap();
    closeup::io::write_png(&b, &Image::filled(32, 24, [0.2, 0.4, 0.6, 1.0])).unwrap();
    let out = dir.join("out.png").to_string_lossy().into_owned();
    let simple = dir.join("out_simple.png").to_string_lossy().into_owned();
    let (a, b) = (a.to_str().unwrap(), b.to_str().unwrap());
    let cases: [&[&str]; 7] = [
        &["zoom", a, b, "--zoom", "0", "-o", &out],
        &["zoom", a, b, "--zoom", "-2", "-o", &out],
        &["zoom", a, b, "--zoom", "8.5", "-o", &out],
        &["zoom", a, b, "--zoom", "nan", "-o", &out],
        &[
            "zoom", a, b, "--zoom", "2", "--center", "40,10", "-o", &out, "--simple", &simple,
        ],
        &["zoom", a, b, "--zoom", "2", "--center", "-1,10", "-o", &out],
        &["zoom", a, b, "--zoom", "2", "--center", "x", "-o", &out],
    ];
    for args in cases {
        let r = common::closeup_cli(args);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{args:?}: {stderr}");
    }
    let written: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("out"))
        .collect();
    assert!(written.is_empty(), "wrote {written:?}");
    // And a good run writes every output.
    let overlay = dir.join("out_fig5.png").to_string_lossy().into_owned();
    let mask = dir.join("out_mask.png").to_string_lossy().into_owned();
    let r = common::closeup_cli(&[
        "zoom",
        a,
        b,
        "--zoom",
        "2",
        "--center",
        "10,12",
        "-o",
        &out,
        "--simple",
        &simple,
        "--overlay",
        &overlay,
        "--mask",
        &mask,
    ]);
    assert_eq!(
        r.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    for p in [&out, &simple, &overlay, &mask] {
        assert!(std::path::Path::new(p).exists(), "{p}");
    }
    // Both hole fillings run; an unknown one is a usage error.
    for (fill, code) in [("pyramid", 0), ("radial", 0), ("sideways", 2)] {
        let r =
            common::closeup_cli(&["zoom", a, b, "--zoom", "2", "--hole-fill", fill, "-o", &out]);
        assert_eq!(
            r.status.code(),
            Some(code),
            "{fill}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

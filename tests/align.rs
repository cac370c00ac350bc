//! Colour correction and registration (issue 4): each GPU pass against its reference, the LUT's
//! properties, and the accuracy floors on the synthetic scenes.

mod common;

use closeup::align::colour::{self, apply_lut_cpu, histograms_cpu, ChannelFit, Lut};
use closeup::align::colour_refine::{joint_histograms_cpu, refined_luts, JOINT_BINS};
use closeup::align::homography::{self, apply, from_rows, parse_homography, Match};
use closeup::align::register::{warp_homography_cpu, FittedModel, RegisterParams};
use closeup::align::{ColourPlan, ColourRefine, ColourTarget};
use closeup::eval::{backward_warp, flow_errors};
use closeup::flow::FlowParams;
use closeup::pipeline::PipelineOptions;
use closeup::{Image, Mask};
use glam::{DMat3, DVec2};

fn textured(w: u32, h: u32, seed: f32) -> Image {
    let g = common::pattern(w, h, seed);
    let g2 = common::pattern(w, h, seed + 1.7);
    let mut img = Image::filled(w, h, [0.0, 0.0, 0.0, 1.0]);
    for (i, p) in img.pixels.iter_mut().enumerate() {
        let x = (i as u32 % w) as f32;
        let y = (i as u32 / w) as f32;
        // Blobs and checks add the corners a smooth pattern lacks.
        let check = if ((x / 9.0).floor() + (y / 7.0).floor()) as i32 % 2 == 0 {
            0.15
        } else {
            0.0
        };
        let v = (g[i] * 0.8 + check).clamp(0.0, 1.0);
        *p = [
            v,
            (g2[i] * 0.9 + check * 0.5).clamp(0.0, 1.0),
            1.0 - v * 0.7,
            1.0,
        ];
    }
    img
}

fn max_diff(a: &Image, b: &Image) -> f32 {
    a.pixels
        .iter()
        .zip(&b.pixels)
        .flat_map(|(p, q)| (0..4).map(move |c| (p[c] - q[c]).abs()))
        .fold(0.0, f32::max)
}

#[test]
fn histogram_and_lut_match_reference() {
    let r = common::renderer();
    let img = textured(203, 117, 0.4);
    let gpu = r.colour_histograms(&img).unwrap();
    assert_eq!(gpu, histograms_cpu(&img, colour::BINS));
    let fits = [
        ChannelFit::fit([0.1, 0.8], [0.15, 0.9]),
        ChannelFit::fit([0.2, 0.7], [0.1, 0.9]),
        ChannelFit::fit([0.05, 0.9], [0.2, 0.6]),
    ];
    assert!(fits.iter().all(|f| f.fallback.is_none()));
    let lut = Lut::from_fits(&fits, colour::LUT_ENTRIES);
    let out = r.apply_lut(&img, &lut).unwrap();
    let reference = apply_lut_cpu(&img, &lut);
    let d = max_diff(&out, &reference);
    assert!(d <= 1.0 / 255.0, "GPU vs reference LUT: {d}");
}

#[test]
fn transfer_function_is_monotone_continuous_and_anchored() {
    let cases = [
        ([0.1, 0.8], [0.15, 0.9]),
        ([0.2, 0.7], [0.1, 0.95]),
        ([0.05, 0.95], [0.05, 0.95]),
        ([0.3, 0.6], [0.25, 0.75]),
        // Clipped shadows in the target: r1 at 0 is moved one bin inside.
        ([0.1, 0.8], [0.0, 0.85]),
    ];
    for (s, t) in cases {
        let f = ChannelFit::fit(s, t);
        assert_eq!(f.eval(0.0), 0.0, "{s:?}->{t:?}");
        assert!((f.eval(1.0) - 1.0).abs() < 1e-12);
        if f.fallback.is_none() {
            assert!((f.eval(f.s1) - f.r1).abs() < 1e-12);
            assert!((f.eval(f.s2) - f.r2).abs() < 1e-12);
            // Slopes match at the joins (one-sided finite differences).
            let e = 1e-7;
            for x in [f.s1, f.s2] {
                let left = (f.eval(x) - f.eval(x - e)) / e;
                let right = (f.eval(x + e) - f.eval(x)) / e;
                assert!(
                    (left - right).abs() < 1e-3 * left.abs().max(1.0),
                    "slope at {x}"
                );
            }
        }
        let lut = Lut::from_fits(&[f; 3], colour::LUT_ENTRIES);
        for ch in &lut.channels {
            assert!(ch.windows(2).all(|p| p[1] >= p[0]), "monotone");
            // Continuity: no step larger than the steepest slope allows over one entry.
            let max_step = ch.windows(2).map(|p| p[1] - p[0]).fold(0.0, f32::max);
            assert!(max_step < 0.05, "jump {max_step} for {s:?}->{t:?}");
        }
    }
    // Degenerate histograms fall back to the identity.
    for (s, t) in [
        ([0.5, 0.5], [0.2, 0.8]),
        ([0.2, 0.8], [0.4, 0.4]),
        ([0.0, 1.0], [0.45, 0.47]),
    ] {
        let f = ChannelFit::fit(s, t);
        assert!(f.fallback.is_some());
        assert_eq!(f.eval(0.37), 0.37);
    }
    let f = ChannelFit::fit([f64::NAN, 0.5], [0.1, 0.9]);
    assert!(f.fallback.is_some());
}

#[test]
fn same_image_is_unchanged_and_flat_image_is_safe() {
    let r = common::renderer();
    let img = textured(96, 64, 1.1);
    for target in [ColourTarget::A, ColourTarget::Mean] {
        let out = r.colour_correct(&img, &img, target).unwrap();
        assert!(max_diff(&out.corrected_b, &img) <= 1.0 / 255.0);
        assert!(max_diff(&out.corrected_a, &img) <= 1.0 / 255.0);
    }
    let flat = Image::filled(64, 48, [0.4, 0.4, 0.4, 1.0]);
    let out = r.colour_correct(&img, &flat, ColourTarget::A).unwrap();
    assert_eq!(out.fallbacks().len(), 3);
    assert!(max_diff(&out.corrected_b, &flat) <= 1.0 / 255.0);
}

/// Mean absolute RGB difference between A and B pulled back into A's frame by the true flow, on
/// pixels the truth marks as visible in both.
fn aligned_mad(a: &Image, b: &Image, flow: &closeup::FlowField, occ: &Mask) -> f64 {
    let warped = backward_warp(b, flow);
    let (mut sum, mut n) = (0.0f64, 0usize);
    for (i, (p, q)) in a.pixels.iter().zip(&warped.pixels).enumerate() {
        if occ.values[i] {
            continue;
        }
        for c in 0..3 {
            sum += (p[c] - q[c]).abs() as f64;
        }
        n += 3;
    }
    sum / n as f64
}

#[test]
fn exposure_scene_colour_and_flow() {
    let r = common::renderer();
    let scene = closeup::scene::render_scene("exposure", 640, 480).unwrap();
    let (a, b) = (&scene.views[0], &scene.views[4]);
    let before = aligned_mad(a, b, &scene.flow_01, &scene.occ_01);
    let corrected = r.colour_correct(a, b, ColourTarget::A).unwrap();
    assert!(
        corrected.fallbacks().is_empty(),
        "{:?}",
        corrected.fallbacks()
    );
    let after = aligned_mad(a, &corrected.corrected_b, &scene.flow_01, &scene.occ_01);
    let mean = r.colour_correct(a, b, ColourTarget::Mean).unwrap();
    let after_mean = aligned_mad(
        &mean.corrected_a,
        &mean.corrected_b,
        &scene.flow_01,
        &scene.occ_01,
    );
    eprintln!(
        "exposure MAD: uncorrected {before:.4}, to A {after:.4} ({:.1}% lower), to mean {after_mean:.4}",
        100.0 * (1.0 - after / before)
    );
    assert!(after <= 0.4 * before, "MAD {before} -> {after}");
    assert!(
        after_mean <= 0.4 * before,
        "MAD (mean) {before} -> {after_mean}"
    );

    // The flow AEPE the pipeline gets (`--colour flow`), with the percentile fit alone and with
    // the flow-aligned refinement that is the default for a pair whose exposures differ.
    let raw = r.flow(a, b, &FlowParams::default()).unwrap();
    let e_raw = flow_errors(&raw.forward, &scene.flow_01, Some(&scene.occ_01));
    let pipeline_aepe = |a: &Image, b: &Image, truth: &closeup::scene::RenderedScene, refine| {
        let options = PipelineOptions {
            colour_refine: refine,
            ..PipelineOptions::for_video()
        };
        let pair = r.prepare_pair(a, b, &options).unwrap();
        assert!(pair.warnings.is_empty(), "{:?}", pair.warnings);
        flow_errors(&pair.flow.forward, &truth.flow_01, Some(&truth.occ_01)).aepe
    };
    let e_fitted = pipeline_aepe(a, b, &scene, ColourRefine::Off);
    let e_refined = pipeline_aepe(a, b, &scene, ColourRefine::Auto);
    let layers = closeup::scene::render_scene("layers", 640, 480).unwrap();
    let e_l = pipeline_aepe(
        &layers.views[0],
        &layers.views[4],
        &layers,
        ColourRefine::Auto,
    );
    eprintln!(
        "AEPE: exposure uncorrected {:.3}, percentile fit {e_fitted:.3}, refined {e_refined:.3}, \
         layers {e_l:.3}",
        e_raw.aepe
    );
    assert!(
        e_fitted < e_raw.aepe,
        "{e_fitted} vs uncorrected {}",
        e_raw.aepe
    );
    assert!(
        e_refined < e_fitted,
        "{e_refined} vs the fit alone {e_fitted}"
    );
    // Issue 4: "within 10 % of the AEPE on layers".
    assert!(e_refined <= 1.1 * e_l, "{e_refined} vs layers {e_l}");
}

/// The joint histograms of corresponding colours: the GPU pass against its reference, and the
/// refined LUT recovering a known tone curve from them.
#[test]
fn joint_histograms_match_reference_and_recover_a_tone_curve() {
    let r = common::renderer();
    let (w, h) = (96, 72);
    let a = textured(w, h, 0.9);
    // B: A moved by a known sub-pixel shift under another exposure, so each pixel of A has its
    // partner in B at (x, y) + shift.
    let shift = [1.25f32, -0.5];
    let curve = |v: f32, c: usize| 0.8 * v.powf([1.3, 1.2, 0.9][c]);
    let uniform_flow = |v: [f32; 2]| closeup::FlowField {
        width: w,
        height: h,
        vectors: vec![v; (w * h) as usize],
    };
    let a_shifted = backward_warp(&a, &uniform_flow([-shift[0], -shift[1]]));
    let mut b = a_shifted.clone();
    for p in &mut b.pixels {
        for (c, v) in p.iter_mut().take(3).enumerate() {
            *v = curve(*v, c);
        }
    }
    let flow = uniform_flow(shift);
    // Leave out a band, as the forward–backward check would.
    let mask = |left_out: &dyn Fn(u32) -> bool| Mask {
        width: w,
        height: h,
        values: (0..w * h).map(left_out).collect(),
    };
    let occluded = mask(&|i| (i % w) < 5);
    let gpu = r.colour_joint_histograms(&a, &b, &flow, &occluded).unwrap();
    let cpu = joint_histograms_cpu(&a, &b, &flow, &occluded, JOINT_BINS);
    assert_eq!(gpu.pairs(), cpu.pairs());
    // f32 bilinear sums may round a value across a bin edge on one side only.
    let moved: u64 = (0..3)
        .flat_map(|c| gpu.channels[c].iter().zip(&cpu.channels[c]))
        .map(|(&x, &y)| x.abs_diff(y) as u64)
        .sum();
    assert!(
        moved * 100 <= 3 * gpu.pairs(),
        "{moved} of {} counts differ",
        gpu.pairs()
    );
    // Pairs whose partner falls outside B, or in the left-out band, are not counted.
    let inside = (5..w)
        .filter(|&x| x as f32 + shift[0] <= (w - 1) as f32)
        .count() as u64
        * (0..h).filter(|&y| y as f32 + shift[1] >= 0.0).count() as u64;
    assert_eq!(cpu.pairs(), inside);

    let identity = Lut::identity(colour::LUT_ENTRIES);
    let pixels = (w * h) as u64;
    let (lut_a, lut_b) =
        refined_luts(&gpu, ColourTarget::A, (&identity, &identity), pixels).unwrap();
    assert_eq!(lut_a, identity);
    for c in 0..3 {
        assert!(
            lut_b.channels[c].windows(2).all(|p| p[0] <= p[1]),
            "monotone"
        );
        assert_eq!(lut_b.channels[c][0], 0.0);
        assert_eq!(*lut_b.channels[c].last().unwrap(), 1.0);
    }
    // Over the pixels, B through the refined LUT is A's colour again.
    let restored = apply_lut_cpu(&b, &lut_b);
    let mut worst = 0.0f32;
    let mut sum = 0.0f64;
    for (p, q) in restored.pixels.iter().zip(&a_shifted.pixels) {
        for c in 0..3 {
            worst = worst.max((p[c] - q[c]).abs());
            sum += (p[c] - q[c]).abs() as f64;
        }
    }
    let mean = sum / (3 * w * h) as f64;
    eprintln!("tone curve recovered: mean error {mean:.5}, worst {worst:.4}");
    assert!(mean <= 1.5 / 255.0, "mean {mean}");

    // Identical images: the refinement leaves the colours where they are.
    let zero = closeup::FlowField::zeros(w, h);
    let none = mask(&|_| false);
    let same = r.colour_joint_histograms(&a, &a, &zero, &none).unwrap();
    for target in [ColourTarget::A, ColourTarget::Mean] {
        let (la, lb) = refined_luts(&same, target, (&identity, &identity), pixels).unwrap();
        let change = la.max_change().max(lb.max_change());
        assert!(
            change <= 1.0 / 255.0,
            "{target:?}: A = B moves colours by {change}"
        );
    }
    // Inputs of different sizes are an error, not a panic.
    let short = closeup::FlowField::zeros(w, h - 1);
    assert!(r
        .colour_joint_histograms(&a, &b, &short, &occluded)
        .is_err());
    // A flow that found no partners keeps the fit, and says why.
    let all = mask(&|_| true);
    let empty = r.colour_joint_histograms(&a, &b, &flow, &all).unwrap();
    let why = refined_luts(&empty, ColourTarget::A, (&identity, &identity), pixels).unwrap_err();
    assert!(why.contains("too few consistent pixel pairs"), "{why}");
}

#[test]
fn colour_refine_mode_follows_the_fit() {
    let identity = Lut::identity(colour::LUT_ENTRIES);
    let fits = [ChannelFit::fit([0.1, 0.8], [0.12, 0.85]); 3];
    let moved = Lut::from_fits(&fits, colour::LUT_ENTRIES);
    assert!(moved.max_change() > 0.02);
    let barely = Lut::from_fits(
        &[ChannelFit::fit([0.1, 0.8], [0.102, 0.802]); 3],
        colour::LUT_ENTRIES,
    );
    assert!(barely.max_change() > 0.0 && barely.max_change() < 0.01);
    let cases = [
        (ColourRefine::Auto, &identity, ColourPlan::Identity),
        (ColourRefine::Auto, &barely, ColourPlan::Identity),
        (ColourRefine::Auto, &moved, ColourPlan::Refine),
        (ColourRefine::On, &identity, ColourPlan::Refine),
        (ColourRefine::Off, &moved, ColourPlan::Fit),
        (ColourRefine::Off, &barely, ColourPlan::Fit),
    ];
    for (mode, lut_b, expected) in cases {
        assert_eq!(
            mode.plan(&[&identity, lut_b]),
            expected,
            "{mode} with B's fit moving colours by {}",
            lut_b.max_change()
        );
    }
    for s in ["auto", "on", "off"] {
        assert_eq!(s.parse::<ColourRefine>().unwrap().to_string(), s);
    }
    assert!("yes".parse::<ColourRefine>().is_err());
}

#[test]
fn warp_matches_reference() {
    let r = common::renderer();
    let img = textured(120, 90, 0.2);
    let m = from_rows([[0.98, 0.05, 3.0], [-0.04, 1.03, -5.0], [1e-4, -2e-4, 1.0]]);
    let gpu = r.warp_homography(&img, &m, 110, 95).unwrap();
    let cpu = warp_homography_cpu(&img, &m, 110, 95);
    let d = max_diff(&gpu, &cpu);
    assert!(d <= 1.0 / 255.0, "warp GPU vs reference: {d}");
    assert!(
        gpu.pixels.iter().any(|p| p[3] == 0.0),
        "outside pixels are transparent"
    );
}

fn about_centre(w: u32, h: u32, deg: f64, scale: f64, perspective: [f64; 2]) -> DMat3 {
    let (c, s) = (
        deg.to_radians().cos() * scale,
        deg.to_radians().sin() * scale,
    );
    let (cx, cy) = (w as f64 / 2.0, h as f64 / 2.0);
    let t = from_rows([[1.0, 0.0, cx], [0.0, 1.0, cy], [0.0, 0.0, 1.0]]);
    let rs = from_rows([
        [c, -s, 0.0],
        [s, c, 0.0],
        [perspective[0], perspective[1], 1.0],
    ]);
    let ti = from_rows([[1.0, 0.0, -cx], [0.0, 1.0, -cy], [0.0, 0.0, 1.0]]);
    t * rs * ti
}

#[test]
fn recovers_known_homography() {
    let r = common::renderer();
    let (w, h) = (256, 192);
    let a = textured(w, h, 0.7);
    // B is A seen through H⁻¹, so x_A ~ H·x_B with H the true registration.
    let truth = about_centre(w, h, 3.0, 1.05, [1.5e-4, -1e-4]);
    let b = r.warp_homography(&a, &truth, w, h).unwrap();
    let reg = r.register(&a, &b, &RegisterParams::default()).unwrap();
    assert_eq!(reg.model, FittedModel::Homography, "{reg:?}");
    let corners = [
        (0.0, 0.0),
        (w as f64, 0.0),
        (w as f64, h as f64),
        (0.0, h as f64),
    ];
    let err = corners
        .iter()
        .map(|&(x, y)| {
            let p = DVec2::new(x, y);
            apply(&reg.h, p)
                .unwrap()
                .distance(apply(&truth, p).unwrap())
        })
        .fold(0.0, f64::max);
    eprintln!(
        "known homography: {} corners, {} tracked, inlier ratio {:.3}, rms {:.3} px, corner error {err:.3} px",
        reg.corners, reg.tracked, reg.inlier_ratio, reg.rms_px
    );
    assert!(err <= 0.3, "corner reprojection error {err}");
    // Registering B with the recovered H gives back A inside the covered area.
    let back = r.apply_registration(&b, &reg.h).unwrap();
    let (mut s, mut n) = (0.0, 0);
    for (p, q) in back.pixels.iter().zip(&a.pixels) {
        if p[3] == 1.0 {
            s += (p[0] - q[0]).abs() as f64;
            n += 1;
        }
    }
    assert!(
        s / (n as f64) < 0.02,
        "registered B differs from A by {}",
        s / n as f64
    );
}

#[test]
fn registration_keeps_parallax_under_rotation() {
    let r = common::renderer();
    let (w, h) = (320, 240);
    let scene = closeup::scene::render_scene("layers", w, h).unwrap();
    let (a, b) = (&scene.views[0], &scene.views[4]);
    let roll = about_centre(w, h, 2.0, 1.0, [0.0, 0.0]);
    // B_rot(p) = B(roll·p): B rotated by -2° about the centre.
    let b_rot = r.warp_homography(b, &roll, w, h).unwrap();
    let params = FlowParams::default();
    let reg = r.register(a, &b_rot, &RegisterParams::default()).unwrap();
    let registered = r.apply_registration(&b_rot, &reg.h).unwrap();
    // Compare where the rotated B still covers the true match (the lost corners have no data).
    let mut occ = scene.occ_01.clone();
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let [dx, dy] = scene.flow_01.get(x, y);
            let q = registered.sample_bilinear(x as f32 + 0.5 + dx, y as f32 + 0.5 + dy);
            if q[3] < 1.0 || registered.pixels[i][3] < 1.0 {
                occ.values[i] = true;
            }
        }
    }
    let plain = r.flow(a, b, &params).unwrap();
    let e_plain = flow_errors(&plain.forward, &scene.flow_01, Some(&occ));
    let rotated = r.flow(a, &b_rot, &params).unwrap();
    let e_rot = flow_errors(&rotated.forward, &scene.flow_01, Some(&occ));
    let fixed = r.flow(a, &registered, &params).unwrap();
    let e_fixed = flow_errors(&fixed.forward, &scene.flow_01, Some(&occ));
    // The floor set by resampling alone: B_rot registered by the exact homography (two bilinear
    // resamplings of B in all).
    let exact = r.apply_registration(&b_rot, &roll).unwrap();
    let e_exact = flow_errors(
        &r.flow(a, &exact, &params).unwrap().forward,
        &scene.flow_01,
        Some(&occ),
    );
    eprintln!(
        "rotation 2°: model {:?}, inlier ratio {:.3}, rms {:.3} px; AEPE unrotated {:.3}, rotated {:.3}, registered {:.3} (exact homography {:.3})",
        reg.model, reg.inlier_ratio, reg.rms_px, e_plain.aepe, e_rot.aepe, e_fixed.aepe, e_exact.aepe
    );
    let (rot, t, focal) = reg.pose.expect("the rotation model reports its pose");
    let w_rec = homography::rotation_to_vector(&rot);
    eprintln!(
        "recovered rotation (deg) x {:.3} y {:.3} z {:.3}, t {t:.3}, focal {focal}, pan {:.2} px",
        w_rec.x.to_degrees(),
        w_rec.y.to_degrees(),
        w_rec.z.to_degrees(),
        w_rec.y * focal
    );
    assert_eq!(reg.model, FittedModel::Rotation);
    assert!(
        e_fixed.aepe <= 1.2 * e_plain.aepe,
        "{} vs {}",
        e_fixed.aepe,
        e_plain.aepe
    );

    // The unrotated pair needs no registration: it is a pure translation.
    let none = r.register(a, b, &RegisterParams::default()).unwrap();
    let moved = homography::corner_displacement(&none.h, w, h);
    eprintln!(
        "unrotated pair: model {:?}, inlier ratio {:.3}, pose {:?}, corner displacement {moved:.3} px",
        none.model,
        none.inlier_ratio,
        none.pose
            .map(|(r, t, _)| (homography::rotation_to_vector(&r) * 180.0 / std::f64::consts::PI, t))
    );
    assert!(moved < 1.0, "{none:?}");
}

#[test]
fn degenerate_and_bad_inputs() {
    let r = common::renderer();
    let flat = Image::filled(64, 48, [0.3, 0.3, 0.3, 1.0]);
    let reg = r
        .register(&flat, &flat, &RegisterParams::default())
        .unwrap();
    assert!(reg.is_identity());
    assert!(reg.warning.is_some());
    assert!(parse_homography("1 0 0 0 1 0 0 0").is_err());
    assert!(parse_homography("1 0 0 0 1 0 0 0 x").is_err());
    assert!(parse_homography("1 2 3 2 4 6 0 0 1").is_err(), "singular");
    assert!(parse_homography("1 0 0 0 1 0 0 0 inf").is_err());
    let h = parse_homography("1 0 2\n0 1 -3\n0 0 1\n").unwrap();
    let m = Match {
        from: DVec2::new(1.0, 1.0),
        to: DVec2::new(3.0, -2.0),
    };
    assert!(homography::reprojection_error(&h, &m) < 1e-12);
}

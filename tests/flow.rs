//! Dense and sparse LK flow: the GPU against the plain-Rust reference, accuracy floors on a small
//! synthetic two-layer scene, determinism, and bad inputs.

mod common;

use closeup::eval::flow_errors;
use closeup::flow::reference::{
    cpu_epipolar, cpu_epipolar_search, cpu_flat_prior, cpu_lk_level, cpu_occlusion_check,
    cpu_occlusion_fill, cpu_variational, Epipole,
};
use closeup::flow::{FlowParams, Normalise, TrackStatus, FILL_RELIABLE_FROM, OCCLUDED_BELOW};
use closeup::{FlowField, Image, Mask};

/// Texture with structure at several scales and orientations, defined everywhere so it can be
/// shifted by sub-pixel amounts exactly.
fn texture(x: f32, y: f32, seed: f32) -> f32 {
    let mut v = 0.5;
    let mut amp = 0.18;
    let mut f = 0.09;
    for k in 0..5 {
        let a = seed + k as f32 * 1.7;
        let (c, s) = (a.cos(), a.sin());
        v += amp * ((c * x + s * y) * f + a * 3.1).sin() * ((-s * x + c * y) * f * 0.7 + a).cos();
        amp *= 0.75;
        f *= 1.6;
    }
    v.clamp(0.0, 1.0)
}

fn grey(w: u32, h: u32, f: impl Fn(f32, f32) -> f32) -> Image {
    let mut img = Image::filled(w, h, [0.0, 0.0, 0.0, 1.0]);
    for y in 0..h {
        for x in 0..w {
            let v = f(x as f32 + 0.5, y as f32 + 0.5);
            img.set(x, y, [v, v, v, 1.0]);
        }
    }
    img
}

/// A background moving by `bg` and a brighter textured square moving by `fg`; exact flow A→B
/// and the occlusion mask (pixels of A not visible in B).
fn two_layers(w: u32, h: u32) -> (Image, Image, FlowField, Mask) {
    let bg = [1.25f32, 0.5];
    let fg = [-2.0f32, 1.5];
    let (x0, y0, side) = (w as f32 * 0.3, h as f32 * 0.3, w.min(h) as f32 * 0.4);
    let inside = |x: f32, y: f32| x >= x0 && x < x0 + side && y >= y0 && y < y0 + side;
    let at = |x: f32, y: f32, t: f32| {
        let (fx, fy) = (x - t * fg[0], y - t * fg[1]);
        if inside(fx, fy) {
            0.25 + 0.7 * texture(fx, fy, 2.0)
        } else {
            0.8 * texture(x - t * bg[0], y - t * bg[1], 0.4)
        }
    };
    let a = grey(w, h, |x, y| at(x, y, 0.0));
    let b = grey(w, h, |x, y| at(x, y, 1.0));
    let mut flow = FlowField::zeros(w, h);
    let mut occ = Mask {
        width: w,
        height: h,
        values: vec![false; (w * h) as usize],
    };
    for y in 0..h {
        for x in 0..w {
            let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
            let i = (y * w + x) as usize;
            let on_fg = inside(px, py);
            let f = if on_fg { fg } else { bg };
            flow.vectors[i] = f;
            let (qx, qy) = (px + f[0], py + f[1]);
            let covered = !on_fg && inside(qx - fg[0], qy - fg[1]);
            let outside = qx < 0.0 || qy < 0.0 || qx > w as f32 || qy > h as f32;
            occ.values[i] = covered || outside;
        }
    }
    (a, b, flow, occ)
}

/// Largest difference of either component between two flows, in pixels.
fn max_component_difference(a: &[[f32; 2]], b: &[[f32; 2]]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p[0] - q[0]).abs().max((p[1] - q[1]).abs()))
        .fold(0.0f32, f32::max)
}

#[test]
fn gpu_lk_step_matches_reference() {
    let r = common::renderer();
    let (w, h) = (53, 41);
    let a = grey(w, h, |x, y| texture(x, y, 0.3));
    let b = grey(w, h, |x, y| texture(x - 0.7, y + 0.4, 0.3));
    let params = FlowParams {
        levels: 1,
        iterations: 3,
        select_offset: 0,
        smoothing_iterations: 0,
        variational_iterations: 0,
        // The reference works on the luma as given.
        normalise: Normalise::Off,
        ..FlowParams::default()
    };
    let out = r.flow(&a, &b, &params).unwrap();
    let init = vec![[0.0f32; 2]; (w * h) as usize];
    let reference = cpu_lk_level(&a.luma(), &b.luma(), w, h, &init, &params);
    let max_err = max_component_difference(&out.forward.vectors, &reference);
    assert!(
        max_err <= 0.05,
        "GPU vs reference LK: max error {max_err} px"
    );
    // The step really moved the flow towards the truth, so the comparison is not trivial.
    let mean_u: f32 = reference.iter().map(|f| f[0]).sum::<f32>() / reference.len() as f32;
    assert!(mean_u > 0.4, "reference flow barely moved: mean u {mean_u}");
}

/// With a brightness offset between the views (what an inexact exposure correction leaves), the
/// offset-compensated solve matches its reference on the GPU and is what removes the bias that
/// the offset puts into plain LK.
#[test]
fn offset_compensated_lk_matches_reference_and_removes_the_offset_bias() {
    let r = common::renderer();
    let (w, h) = (53, 41);
    let truth = [0.7f32, -0.4];
    let a = grey(w, h, |x, y| texture(x, y, 0.3));
    let b = grey(w, h, |x, y| texture(x - truth[0], y - truth[1], 0.3) + 0.05);
    let mean_error = |flow: &[[f32; 2]]| {
        flow.iter()
            .map(|f| ((f[0] - truth[0]).powi(2) + (f[1] - truth[1]).powi(2)).sqrt())
            .sum::<f32>()
            / flow.len() as f32
    };
    let init = vec![[0.0f32; 2]; (w * h) as usize];
    let mut errors = Vec::new();
    for kappa in [0.0f32, 1.0] {
        let params = FlowParams {
            levels: 1,
            iterations: 4,
            select_offset: 0,
            smoothing_iterations: 0,
            variational_iterations: 0,
            offset_compensation: Some(kappa),
            normalise: Normalise::Off,
            // The bare LK step: the fill would rewrite the pixels whose two directions disagree.
            occlusion_fill: false,
            ..FlowParams::default()
        };
        let out = r.flow(&a, &b, &params).unwrap();
        let reference = cpu_lk_level(&a.luma(), &b.luma(), w, h, &init, &params);
        let max_err = max_component_difference(&out.forward.vectors, &reference);
        assert!(
            max_err <= 0.05,
            "offset weight {kappa}: GPU vs reference LK max error {max_err} px"
        );
        errors.push(mean_error(&reference));
    }
    assert!(
        errors[1] < 0.5 * errors[0],
        "compensation should remove most of the offset's bias: error {} px plain, {} px compensated",
        errors[0],
        errors[1]
    );
}

#[test]
fn gpu_variational_refinement_matches_reference() {
    let r = common::renderer();
    let (w, h) = (53, 41);
    // Two surfaces moving differently: the refinement has edges to respect and data to follow.
    let shift = |x: f32| if x < 26.0 { (0.6, 0.2) } else { (-0.4, 0.5) };
    let a = grey(w, h, |x, y| texture(x, y, 0.3));
    let b = grey(w, h, |x, y| {
        let (dx, dy) = shift(x);
        texture(x - dx, y - dy, 0.3)
    });
    let params = FlowParams {
        levels: 1,
        iterations: 2,
        select_offset: 0,
        smoothing_iterations: 0,
        variational_iterations: 2,
        variational_sweeps: 3,
        normalise: Normalise::Off,
        ..FlowParams::default()
    };
    let init = vec![[0.0f32; 2]; (w * h) as usize];
    let (la, lb) = (a.luma(), b.luma());
    let mut refined = Vec::new();
    // Without and with a strong gradient-constancy term, so that its terms are compared too.
    for variational_gamma in [0.0, 0.5] {
        let params = FlowParams {
            variational_gamma,
            ..params.clone()
        };
        let out = r.flow(&a, &b, &params).unwrap();
        let lk = cpu_lk_level(&la, &lb, w, h, &init, &params);
        let reference = cpu_variational(&la, &lb, w, h, &lk, &out.confidence_forward, &params);
        let max_err = max_component_difference(&out.forward.vectors, &reference);
        assert!(
            max_err <= 0.05,
            "GPU vs reference variational refinement (gamma {variational_gamma}): max error {max_err} px"
        );
        // The refinement changed the flow, so the comparison is not the LK test again.
        let moved = max_component_difference(&lk, &reference);
        assert!(
            moved > 0.05,
            "the refinement barely changed the flow: {moved} px"
        );
        refined.push(reference);
    }
    let gamma_moved = max_component_difference(&refined[0], &refined[1]);
    assert!(
        gamma_moved > 0.01,
        "the gradient term barely changed the flow: {gamma_moved} px"
    );
}

/// A constant background (its motion cannot be seen), a constant panel in front of it moving by
/// 5 px and a textured panel by 7 px: whole-pixel shifts, so that A and B are exact.
fn flat_panels(w: u32, h: u32) -> (Image, Image) {
    let at = |x: f32, y: f32, t: f32| {
        let (tx, ty) = (x - 7.0 * t, y);
        if (0.55..0.85).contains(&(tx / w as f32)) && (0.2..0.7).contains(&(ty / h as f32)) {
            return 0.2 + 0.6 * texture(tx, ty, 1.1);
        }
        let px = x - 5.0 * t;
        if (0.15..0.45).contains(&(px / w as f32)) && (0.3..0.8).contains(&(y / h as f32)) {
            return 0.3;
        }
        0.7
    };
    (
        grey(w, h, |x, y| at(x, y, 0.0)),
        grey(w, h, |x, y| at(x, y, 1.0)),
    )
}

#[test]
fn gpu_flat_prior_matches_reference() {
    let r = common::renderer();
    let (w, h) = (150, 110);
    let (a, b) = flat_panels(w, h);
    // The epipolar correction and the occlusion fill run after the prior; off here, so that the
    // GPU's prior alone is compared.
    let params = |flat_prior| FlowParams {
        normalise: Normalise::Off,
        flat_prior,
        epipolar: false,
        occlusion_fill: false,
        ..FlowParams::default()
    };
    let without = r.flow(&a, &b, &params(false)).unwrap();
    let with = r.flow(&a, &b, &params(true)).unwrap();
    let reference = cpu_flat_prior(&a.luma(), w, h, &without.forward.vectors);
    let max_err = max_component_difference(&with.forward.vectors, &reference);
    assert!(
        max_err <= 1e-4,
        "GPU vs reference flat prior: max error {max_err} px"
    );
    let reference_back = cpu_flat_prior(&b.luma(), w, h, &without.backward.vectors);
    let max_err = max_component_difference(&with.backward.vectors, &reference_back);
    assert!(
        max_err <= 1e-4,
        "GPU vs reference flat prior B→A: max error {max_err} px"
    );
    // The prior changed the flow of the flat areas, so this is not the plain flow compared again.
    let moved = max_component_difference(&without.forward.vectors, &reference);
    assert!(moved > 0.5, "the prior barely changed the flow: {moved} px");
}

/// A flat area bounded above by an edge parallel to the motion and on the left by one across
/// it. The parallel edge's flow (its length carried in by the smoothing, here 3 px) is smaller
/// than the crossing edge's (5 px, the area's own): the area must take the crossing edge's, as
/// the parallel edge measured nothing of the motion's length.
#[test]
fn flat_prior_ignores_edges_parallel_to_the_motion() {
    let (w, h) = (40u32, 40u32);
    let mut luma = vec![0.3f32; (w * h) as usize];
    let mut flow = vec![[-1.0f32, 0.0]; (w * h) as usize];
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            if x < 10 {
                luma[i] = 0.0;
            } else if y < 10 {
                luma[i] = 0.8;
            }
            if x < 12 {
                flow[i] = [-5.0, 0.0];
            } else if y < 12 {
                flow[i] = [-3.0, 0.0];
            }
        }
    }
    let out = cpu_flat_prior(&luma, w, h, &flow);
    let inside = out[(25 * w + 25) as usize];
    assert!(
        (inside[0] + 5.0).abs() < 1e-6 && inside[1].abs() < 1e-6,
        "the flat area took {inside:?}"
    );
}

/// Two flat areas meeting at an edge: the pixels of the flat colour in the textured cells
/// beside the edge take their area's flow instead of their own blend, except the pixel next
/// to the edge, which keeps the flow the edge's pixels are consistent with.
#[test]
fn flat_prior_reaches_the_flat_side_of_an_edge() {
    let (w, h) = (48u32, 16u32);
    // In the 4 px cell 16..19, whose pixels 17 and 18 see the edge: it offers its flow.
    let edge = 18;
    let luma: Vec<f32> = (0..w * h)
        .map(|i| if i % w < edge { 0.3 } else { 0.8 })
        .collect();
    let flow: Vec<[f32; 2]> = (0..w * h)
        .map(|i| match i % w {
            x if x < 16 => [-5.0, 0.0],
            x if x < edge => [-6.0, 0.0],
            _ => [-7.0, 0.0],
        })
        .collect();
    let out = cpu_flat_prior(&luma, w, h, &flow);
    let row = 8 * w as usize;
    let area = out[row + 5];
    assert!(area != [-5.0, 0.0], "the flat area kept its own flow");
    assert_eq!(out[row + 16], area, "a flat-coloured pixel beside the edge");
    assert_eq!(out[row + 17], [-6.0, 0.0], "the pixel next to the edge");
}

/// A→B AEPE of `a`, `b` (a scene's views 0 and 1, possibly altered) on the scene's non-occluded
/// pixels.
fn forward_aepe(
    r: &closeup::Renderer,
    a: &Image,
    b: &Image,
    scene: &closeup::scene::RenderedScene,
    params: &FlowParams,
) -> f64 {
    let out = r.flow(a, b, params).unwrap();
    flow_errors(&out.forward, &scene.flow_01, Some(&scene.occ_01)).aepe
}

#[test]
fn flat_prior_lowers_the_flow_error_of_flat_areas() {
    let r = common::renderer();
    let scene = closeup::scene::render_scene("flat", 320, 240).unwrap();
    // As written to PNG: 8 bits make its faint areas exactly constant (in float they keep a
    // texture of about ±1.5 levels).
    let as_png = |img: &Image| {
        let mut q = img.clone();
        for p in &mut q.pixels {
            for c in &mut p[..3] {
                *c = closeup::io::quantise8(*c) as f32 / 255.0;
            }
        }
        q
    };
    let (a, b) = (as_png(&scene.views[0]), as_png(&scene.views[4]));
    let aepe = |flat_prior| {
        let params = FlowParams {
            flat_prior,
            ..FlowParams::default()
        };
        forward_aepe(r, &a, &b, &scene, &params)
    };
    let (without, with) = (aepe(false), aepe(true));
    eprintln!("flat 320x240 AEPE: prior off {without:.4} px, on {with:.4} px");
    assert!(with < 0.6 * without, "{with} vs {without}");
}

#[test]
fn gradient_constancy_lowers_the_flow_error_of_a_scene() {
    let r = common::renderer();
    let scene = closeup::scene::render_scene("layers", 320, 240).unwrap();
    let aepe = |variational_gamma| {
        let params = FlowParams {
            variational_gamma,
            ..FlowParams::default()
        };
        forward_aepe(r, &scene.views[0], &scene.views[4], &scene, &params)
    };
    let (without, with) = (aepe(0.0), aepe(0.3));
    eprintln!("layers 320x240 AEPE: gamma 0 {without:.4} px, gamma 0.3 {with:.4} px");
    assert!(with < 0.95 * without, "{with} vs {without}");
}

#[test]
fn occlusion_mask_marks_occlusions_not_weak_texture() {
    let r = common::renderer();
    let scene = closeup::scene::render_scene("layers", 320, 240).unwrap();
    let out = r
        .flow(&scene.views[0], &scene.views[4], &FlowParams::default())
        .unwrap();
    let (precision, recall) =
        closeup::eval::mask_precision_recall(&out.occlusion_forward, &scene.occ_01);
    // The mask the confidence alone would give (it carries a texture factor too).
    let by_confidence = closeup::flow::mask_below_threshold(&out.confidence_forward, 320, 240);
    let (p_conf, r_conf) = closeup::eval::mask_precision_recall(&by_confidence, &scene.occ_01);
    eprintln!(
        "layers 320x240 occlusion: precision {precision:.3}, recall {recall:.3} \
         (confidence below 1/e: {p_conf:.3}, {r_conf:.3})"
    );
    assert!(precision > 0.6, "precision {precision}");
    assert!(recall > 0.4, "recall {recall}");
    assert!(precision > 2.0 * p_conf, "{precision} vs {p_conf}");
}

#[test]
fn two_layer_scene_accuracy_floor() {
    let r = common::renderer();
    let (a, b, gt, occ) = two_layers(160, 120);
    let out = r.flow(&a, &b, &FlowParams::default()).unwrap();
    let e = flow_errors(&out.forward, &gt, Some(&occ));
    eprintln!(
        "two layers 160x120: AEPE {:.3} px, outliers {:.4}",
        e.aepe, e.outlier_rate
    );
    // Measured 0.023 px with the defaults (LK at full resolution, candidate selection, fill;
    // 0.11 with LK at half resolution).
    assert!(e.aepe < 0.25, "AEPE {}", e.aepe);
    assert!(e.outlier_rate < 0.05, "outliers {}", e.outlier_rate);
    // Backward flow of this scene: the negated layer motions.
    let mean_bu: f32 =
        out.backward.vectors.iter().map(|f| f[0]).sum::<f32>() / out.backward.vectors.len() as f32;
    assert!(mean_bu < -0.3, "backward flow mean u {mean_bu}");
    // Most truly occluded pixels fail the forward–backward check.
    let (mut hit, mut total) = (0, 0);
    for (o, est) in occ.values.iter().zip(&out.occlusion_forward.values) {
        if *o {
            total += 1;
            hit += usize::from(*est);
        }
    }
    assert!(
        total > 0 && hit * 3 >= total,
        "occlusion recall {hit}/{total}"
    );
}

/// A pan: everything moves 20 px left, so the leftmost 20 columns of A leave the frame in B.
/// Those pixels have nothing to match; their flow must stay that of the surface they belong to
/// (what a view at t splats them by), not run away from the border: matched against the
/// replicated border column, LK used to push them out by 40–120 px. Measured at 160×120: mean
/// error 1.33 px, worst 4.7 (1.84 and 7.1 without the epipolar correction; before the border
/// handling 8.3 and 46). They freeze where their window leaves the frame and the fill brings the
/// inner flow only a few pixels out, hence the loose bounds.
#[test]
fn pixels_leaving_the_frame_keep_their_surface_flow() {
    let r = common::renderer();
    let (w, h) = (160, 120);
    let shift = 20.0;
    let a = grey(w, h, |x, y| texture(x, y, 1.1));
    let b = grey(w, h, |x, y| texture(x + shift, y, 1.1));
    let out = r.flow(&a, &b, &FlowParams::default()).unwrap();
    let (mut sum, mut worst, mut n) = (0.0f32, 0.0f32, 0);
    for y in 0..h {
        for x in 0..shift as u32 {
            let f = out.forward.vectors[(y * w + x) as usize];
            let e = ((f[0] + shift).powi(2) + f[1].powi(2)).sqrt();
            sum += e;
            worst = worst.max(e);
            n += 1;
        }
    }
    let mean = sum / n as f32;
    eprintln!("pan of {shift} px: leaving pixels' flow error mean {mean:.3} px, worst {worst:.3}");
    assert!(mean < 2.5, "mean error {mean} px where A leaves the frame");
    assert!(
        worst < 10.0,
        "worst error {worst} px where A leaves the frame"
    );
}

#[test]
fn flow_is_bit_identical_across_runs() {
    let r = common::renderer();
    let (a, b, _, _) = two_layers(96, 72);
    let params = FlowParams::default();
    let one = r.flow(&a, &b, &params).unwrap();
    let two = r.flow(&a, &b, &params).unwrap();
    let bits = |f: &FlowField| -> Vec<u32> {
        f.vectors
            .iter()
            .flat_map(|v| [v[0].to_bits(), v[1].to_bits()])
            .collect()
    };
    assert_eq!(bits(&one.forward), bits(&two.forward));
    assert_eq!(bits(&one.backward), bits(&two.backward));
    let cbits = |c: &[f32]| c.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        cbits(&one.confidence_forward),
        cbits(&two.confidence_forward)
    );
}

#[test]
fn sparse_tracker_follows_translation() {
    let r = common::renderer();
    let (w, h) = (128, 96);
    let a = grey(w, h, |x, y| texture(x, y, 1.1));
    let b = grey(w, h, |x, y| texture(x - 3.25, y - 1.5, 1.1));
    let mut points = Vec::new();
    for j in 1..6 {
        for i in 1..8 {
            points.push([i as f32 * 16.0, j as f32 * 16.0]);
        }
    }
    // One point beyond the right edge after the motion, and one far outside.
    points.push([126.0, 50.0]);
    let tracked = r
        .track_points(&a, &b, &points, &FlowParams::default())
        .unwrap();
    assert_eq!(tracked.len(), points.len());
    let mut good = 0;
    for (p, t) in points.iter().zip(&tracked) {
        if t.status == TrackStatus::Tracked {
            let (dx, dy) = (t.position[0] - p[0] - 3.25, t.position[1] - p[1] - 1.5);
            assert!((dx * dx + dy * dy).sqrt() < 0.1, "{p:?} → {:?}", t.position);
            good += 1;
        }
    }
    assert!(good >= 30, "only {good} of {} tracked", points.len());
    assert_ne!(tracked.last().unwrap().status, TrackStatus::Tracked);
}

#[test]
fn bad_inputs_are_errors() {
    let r = common::renderer();
    let a = Image::filled(32, 32, [0.5; 4]);
    let b = Image::filled(33, 32, [0.5; 4]);
    let e = r.flow(&a, &b, &FlowParams::default()).unwrap_err();
    assert!(e.to_string().contains("differ in size"), "{e}");
    let tiny = Image::filled(15, 40, [0.5; 4]);
    let e = r.flow(&tiny, &tiny, &FlowParams::default()).unwrap_err();
    assert!(e.to_string().contains("too small"), "{e}");
    let bad = FlowParams {
        window_sigma: f32::NAN,
        ..FlowParams::default()
    };
    assert!(r.flow(&a, &a, &bad).is_err());
}

#[test]
fn record_into_matches_host_wrapper() {
    use closeup::flow::{FlowPasses, FlowTargets};
    let r = common::renderer();
    let (a, b, _, _) = two_layers(96, 72);
    let params = FlowParams::default();
    let host = r.flow(&a, &b, &params).unwrap();
    let gpu = r.gpu();
    let (w, h) = (a.width, a.height);
    let n = (w * h) as u64;
    let luma_a = gpu.storage_buffer_init("test luma A", &a.luma());
    let luma_b = gpu.storage_buffer_init("test luma B", &b.luma());
    let bufs = [
        gpu.storage_buffer("test forward", n * 8),
        gpu.storage_buffer("test backward", n * 8),
        gpu.storage_buffer("test confidence forward", n * 4),
        gpu.storage_buffer("test confidence backward", n * 4),
    ];
    let colour_a = gpu.storage_buffer_init("test colour A", &a.pixels);
    let colour_b = gpu.storage_buffer_init("test colour B", &b.pixels);
    let targets = FlowTargets {
        forward: &bufs[0],
        backward: &bufs[1],
        confidence_forward: &bufs[2],
        confidence_backward: &bufs[3],
        colour: [&colour_a, &colour_b],
        consistency: None,
        depth: None,
    };
    let passes = r.pass_set::<FlowPasses>().unwrap();
    let mut encoder = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
    passes
        .record_into(
            gpu,
            &mut encoder,
            &luma_a,
            &luma_b,
            w,
            h,
            &params,
            None,
            &targets,
        )
        .unwrap();
    gpu.queue.submit([encoder.finish()]);
    let fwd: Vec<[f32; 2]> = gpu.read_buffer(&bufs[0]).unwrap();
    let bwd: Vec<[f32; 2]> = gpu.read_buffer(&bufs[1]).unwrap();
    let conf: Vec<f32> = gpu.read_buffer(&bufs[2]).unwrap();
    let bits = |v: &[[f32; 2]]| -> Vec<u32> {
        v.iter()
            .flat_map(|f| [f[0].to_bits(), f[1].to_bits()])
            .collect()
    };
    assert_eq!(bits(&fwd), bits(&host.forward.vectors));
    assert_eq!(bits(&bwd), bits(&host.backward.vectors));
    assert_eq!(
        conf.iter().map(|c| c.to_bits()).collect::<Vec<_>>(),
        host.confidence_forward
            .iter()
            .map(|c| c.to_bits())
            .collect::<Vec<_>>()
    );
    // Buffers too small for the size are an error, not a GPU validation failure.
    let mut encoder = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
    let e = passes
        .record_into(
            gpu,
            &mut encoder,
            &luma_a,
            &luma_b,
            w + 8,
            h,
            &params,
            None,
            &targets,
        )
        .unwrap_err();
    assert!(e.to_string().contains("too small"), "{e}");
}

/// The automatic offset weight: half for an identity (or nearly identity) colour correction, as
/// for a bare flow call, full for an exposure difference, never outside [0, 1].
#[test]
fn automatic_offset_compensation_follows_the_colour_correction() {
    use closeup::align::colour::{ChannelFit, Lut, LUT_ENTRIES};
    use closeup::flow::{offset_compensation_for, OFFSET_COMPENSATION_EQUAL_EXPOSURE};
    let identity = Lut::identity(LUT_ENTRIES);
    let equal = OFFSET_COMPENSATION_EQUAL_EXPOSURE;
    assert!(equal > 0.0 && equal < 1.0);
    assert_eq!(offset_compensation_for(&[&identity, &identity]), equal);
    assert_eq!(FlowParams::default().offset_weight(), equal);
    let lut = |source: [f64; 2], target: [f64; 2]| {
        Lut::from_fits(&[ChannelFit::fit(source, target); 3], LUT_ENTRIES)
    };
    // Percentiles moved by under a level (parallax changes them that much).
    let nearly = lut([0.2, 0.8], [0.202, 0.801]);
    assert_eq!(offset_compensation_for(&[&identity, &nearly]), equal);
    // Percentiles of a darker, more contrasty exposure mapped back onto the other view's.
    let exposure = lut([0.12, 0.6], [0.2, 0.8]);
    assert_eq!(offset_compensation_for(&[&identity, &exposure]), 1.0);
    let between = lut([0.2, 0.8], [0.225, 0.82]);
    let k = offset_compensation_for(&[&between, &identity]);
    assert!(
        k > equal && k < 1.0,
        "a moderate correction gives a partial weight, got {k}"
    );
}

/// B lit by a horizontal ramp (×0.9 at the left edge to ×1.1 at the right), as vignetting or a
/// light off to one side does: a global colour LUT cannot remove it, so the flow itself must
/// tolerate a local brightness offset. With the offset compensation at full strength LK did,
/// but the candidate selection compared absolute brightness and snapped pixels to wrong
/// neighbours' flows: 3.25 px AEPE on this pair before its cost was made offset-invariant, 0.20
/// after (from PNG files through the CLI: 3.1 and 0.27, DIS-medium 1.02).
#[test]
fn flow_tolerates_a_lighting_ramp() {
    let r = common::renderer();
    let (w, h) = (320, 240);
    let scene = closeup::scene::render_scene("layers", w, h).unwrap();
    let mut lit = scene.views[4].clone();
    for y in 0..h {
        for x in 0..w {
            let gain = 0.9 + 0.2 * x as f32 / (w - 1) as f32;
            let [cr, cg, cb, ca] = lit.get(x, y);
            lit.set(
                x,
                y,
                [
                    (cr * gain).min(1.0),
                    (cg * gain).min(1.0),
                    (cb * gain).min(1.0),
                    ca,
                ],
            );
        }
    }
    let params = FlowParams {
        offset_compensation: Some(1.0),
        ..FlowParams::default()
    };
    let out = r.flow(&scene.views[0], &lit, &params).unwrap();
    let e = flow_errors(&out.forward, &scene.flow_01, Some(&scene.occ_01));
    eprintln!(
        "layers 320x240, B under a ×0.9…×1.1 ramp: AEPE {:.3} px",
        e.aepe
    );
    assert!(e.aepe < 0.5, "AEPE {}", e.aepe);
}

#[test]
fn gpu_epipolar_correction_matches_reference() {
    let r = common::renderer();
    let scene = closeup::scene::render_scene("thin", 320, 240).unwrap();
    let (a, b) = (&scene.views[0], &scene.views[4]);
    // The occlusion fill runs after the correction, and the search after the projection: off,
    // so that the projection alone is compared.
    let params = |epipolar| FlowParams {
        normalise: Normalise::Off,
        epipolar,
        epipolar_search: false,
        occlusion_fill: false,
        ..FlowParams::default()
    };
    let without = r.flow(a, b, &params(false)).unwrap();
    let with = r.flow(a, b, &params(true)).unwrap();
    let (w, h) = (a.width, a.height);
    for (label, luma, before, after) in [
        ("A→B", a.luma(), &without.forward, &with.forward),
        ("B→A", b.luma(), &without.backward, &with.backward),
    ] {
        let (reference, epipole) = cpu_epipolar(&luma, w, h, &before.vectors);
        let epipole = epipole.expect("the scene moves");
        assert!(
            epipole.consistent > 0.8,
            "{label}: a rigid scene's share of consistent vectors is {}",
            epipole.consistent
        );
        // A vector at one of the thresholds may fall either side (f32 sums on the GPU, f64 in
        // the reference): a few pixels may differ, the rest agree to rounding.
        assert_nearly_all_match(label, &after.vectors, &reference, 1e-3);
        let moved = count_apart(&before.vectors, &reference, 0.1);
        assert!(
            moved as f64 >= 0.01 * reference.len() as f64,
            "{label}: the correction moved only {moved} vectors"
        );
    }
}

#[test]
fn gpu_epipolar_search_matches_reference() {
    let r = common::renderer();
    let scene = closeup::scene::render_scene("thin", 320, 240).unwrap();
    let (a, b) = (&scene.views[0], &scene.views[4]);
    let params = |epipolar, epipolar_search| FlowParams {
        normalise: Normalise::Off,
        epipolar,
        epipolar_search,
        occlusion_fill: false,
        ..FlowParams::default()
    };
    let unprojected = r.flow(a, b, &params(false, false)).unwrap();
    let projected = r.flow(a, b, &params(true, false)).unwrap();
    let searched = r.flow(a, b, &params(true, true)).unwrap();
    let (w, h) = (a.width, a.height);
    let (luma_a, luma_b) = (a.luma(), b.luma());
    for (label, template, target, before, projected, after) in [
        (
            "A→B",
            &luma_a,
            &luma_b,
            &unprojected.forward,
            &projected.forward,
            &searched.forward,
        ),
        (
            "B→A",
            &luma_b,
            &luma_a,
            &unprojected.backward,
            &projected.backward,
            &searched.backward,
        ),
    ] {
        let epipole = cpu_epipolar(template, w, h, &before.vectors)
            .1
            .expect("the scene moves");
        let reference = cpu_epipolar_search(template, target, w, h, &projected.vectors, &epipole);
        // A candidate whose cost ties another's to rounding may win on either side.
        assert_nearly_all_match(label, &after.vectors, &reference, 1e-3);
        let moved = count_apart(&projected.vectors, &reference, 0.4);
        assert!(
            moved as f64 >= 0.002 * reference.len() as f64,
            "{label}: the search moved only {moved} vectors"
        );
    }
}

#[test]
fn the_thin_structure_search_refines_a_bar_to_sub_pixel() {
    // A dark bar two pixels wide before a textured background, moving 5.5 px left where the
    // background moves 2; the bar's vectors arrive 0.4 px short, as the LK can leave them, too
    // little for the whole-pixel search to move them. (A bar whose edges fall mid-pixel keeps a
    // bias under bilinear sampling, up to about 0.37 px at 1.5 px wide: not claimed here.)
    let (w, h) = (64u32, 24u32);
    let (bar_from, bar_width, bar_flow, background_flow) = (30.0f32, 2.0f32, -5.5f32, -2.0f32);
    let view = |bar_at: f32, shift: f32| -> Vec<f32> {
        let mut luma = Vec::with_capacity((w * h) as usize);
        for y in 0..h {
            for x in 0..w {
                let (x0, x1) = (x as f32, x as f32 + 1.0);
                let cover = (x1.min(bar_at + bar_width) - x0.max(bar_at)).clamp(0.0, 1.0);
                // Texture in [0.3, 0.8]: the bar is the minority of every patch it is in.
                let background = 0.3 + 0.5 * texture(x as f32 + 0.5 - shift, y as f32 + 0.5, 1.0);
                luma.push(cover * 0.02 + (1.0 - cover) * background);
            }
        }
        luma
    };
    let template = view(bar_from, 0.0);
    let target = view(bar_from + bar_flow, background_flow);
    let on_bar = |x: u32| (30..32).contains(&x);
    let flow: Vec<[f32; 2]> = (0..w * h)
        .map(|i| {
            let on = on_bar(i % w);
            [if on { bar_flow + 0.4 } else { background_flow }, 0.0]
        })
        .collect();
    // Motion along x: the epipole at infinity on the x axis.
    let epipole = Epipole {
        point: [1.0, 0.0, 0.0],
        consistent: 1.0,
    };
    let searched = cpu_epipolar_search(&template, &target, w, h, &flow, &epipole);
    for y in 0..h {
        for x in 30..32 {
            let f = searched[(y * w + x) as usize];
            assert!(
                (f[0] - bar_flow).abs() < 0.1 && f[1].abs() < 1e-4,
                "bar pixel ({x}, {y}): {f:?}, the bar moves {bar_flow}"
            );
        }
    }
}

#[test]
fn depth_flows_of_their_own_estimate_leave_the_views_flows_alone() {
    let r = common::renderer();
    let scene = closeup::scene::render_scene("flat", 160, 120).unwrap();
    let (a, b) = (&scene.views[0], &scene.views[4]);
    let views = r.flow(a, b, &FlowParams::default()).unwrap();
    let with_depth = FlowParams {
        depth_fill: true,
        ..FlowParams::default()
    };
    assert_ne!(with_depth.depth_regularisation, with_depth.regularisation);
    let both = r.flow(a, b, &with_depth).unwrap();
    assert_eq!(both.forward.vectors, views.forward.vectors);
    assert_eq!(both.backward.vectors, views.backward.vectors);
    assert_eq!(both.confidence_forward, views.confidence_forward);
    // The depth flows are the second estimate's, not the views' refilled.
    let same_estimate = r
        .flow(
            a,
            b,
            &FlowParams {
                depth_regularisation: with_depth.regularisation,
                ..with_depth.clone()
            },
        )
        .unwrap();
    let [depth, _] = both.depth().expect("depth flows asked for");
    let [refilled, _] = same_estimate.depth().expect("depth flows asked for");
    assert!(count_apart(&depth.vectors, &refilled.vectors, 0.05) > 0);
    // Timed apart where the adapter has timestamps.
    assert!(views.timings.is_empty() || both.timings.iter().any(|t| t.name.starts_with("depth ")));
}

/// How many vectors of `a` and `b` differ by more than `by` px in either component.
fn count_apart(a: &[[f32; 2]], b: &[[f32; 2]], by: f32) -> usize {
    a.iter()
        .zip(b)
        .filter(|(p, q)| (p[0] - q[0]).abs().max((p[1] - q[1]).abs()) > by)
        .count()
}

/// At most 0.2 % of the GPU's vectors differ from the reference's by more than `by` px.
fn assert_nearly_all_match(label: &str, gpu: &[[f32; 2]], reference: &[[f32; 2]], by: f32) {
    let differ = count_apart(gpu, reference, by);
    eprintln!(
        "{label}: {differ} of {} vectors differ from the reference",
        reference.len()
    );
    assert!(
        differ as f64 <= 0.002 * reference.len() as f64,
        "{label}: {differ} of {} vectors differ from the reference",
        reference.len()
    );
}

/// The default flow of `a` → `b` (LK stopping at the first level of at most `max_work_pixels`),
/// with or without the epipolar correction and its search.
fn flow_with_epipolar(
    r: &closeup::Renderer,
    a: &Image,
    b: &Image,
    (epipolar, epipolar_search): (bool, bool),
    max_work_pixels: u32,
) -> closeup::flow::FlowOutput {
    let params = FlowParams {
        epipolar,
        epipolar_search,
        max_work_pixels,
        ..FlowParams::default()
    };
    r.flow(a, b, &params).unwrap()
}

/// On `thin` at `w`×`h`, with LK stopping at the first level of at most `max_work_pixels`: the
/// epipolar correction set to `comparison.after` (projection, search) must take the AEPE of the
/// wires and poles (more than `min_near` pixels visible in both views (geometrically: the
/// scene's occlusion mask also marks the mixed pixels of 1 px wires) moving more than 2 px
/// beyond the background, the median motion) below `comparison.factor` times what it is with
/// `comparison.before`, and lower the AEPE of all visible pixels.
struct EpipolarComparison {
    before: (bool, bool),
    after: (bool, bool),
    factor: f64,
}

fn assert_epipolar_correction_helps_on_thin(
    w: u32,
    h: u32,
    max_work_pixels: u32,
    min_near: usize,
    comparison: EpipolarComparison,
) {
    let r = common::renderer();
    let scene = closeup::scene::render_scene("thin", w, h).unwrap();
    let (a, b) = (&scene.views[0], &scene.views[4]);
    let truth = &scene.flow_01;
    let mut speeds: Vec<f32> = truth.vectors.iter().map(|v| v[0].hypot(v[1])).collect();
    speeds.sort_by(f32::total_cmp);
    let background = speeds[speeds.len() / 2];
    let near: Vec<bool> = truth
        .vectors
        .iter()
        .zip(&scene.geometric_occ_01.values)
        .map(|(v, &occluded)| !occluded && v[0].hypot(v[1]) > background + 2.0)
        .collect();
    let errors = |setting| {
        let out = flow_with_epipolar(r, a, b, setting, max_work_pixels);
        let (mut sum, mut count) = (0.0f64, 0usize);
        for ((e, t), &n) in out.forward.vectors.iter().zip(&truth.vectors).zip(&near) {
            if n {
                sum += ((e[0] - t[0]) as f64).hypot((e[1] - t[1]) as f64);
                count += 1;
            }
        }
        let all = flow_errors(&out.forward, truth, Some(&scene.geometric_occ_01)).aepe;
        (sum / count.max(1) as f64, all, count)
    };
    let (near_off, all_off, count) = errors(comparison.before);
    let (near_on, all_on, _) = errors(comparison.after);
    eprintln!(
        "thin {w}x{h}, LK up to {max_work_pixels} px, {:?} -> {:?}: AEPE of {count} near pixels \
         {near_off:.3} -> {near_on:.3} px, of all visible {all_off:.4} -> {all_on:.4} px",
        comparison.before, comparison.after
    );
    assert!(count > min_near, "only {count} near pixels");
    assert!(
        near_on < comparison.factor * near_off,
        "near structures: {near_off} -> {near_on} px"
    );
    assert!(
        all_on < all_off,
        "all visible pixels: {all_off} -> {all_on} px"
    );
}

#[test]
fn epipolar_correction_recovers_the_motion_along_thin_structures() {
    assert_epipolar_correction_helps_on_thin(
        320,
        240,
        FlowParams::default().max_work_pixels,
        500,
        EpipolarComparison {
            before: (false, false),
            after: (true, true),
            factor: 0.8,
        },
    );
}

/// The search after the projection: a wire nearly parallel to the baseline, whose background
/// motion the projection keeps, finds its own along its epipolar line.
#[test]
fn epipolar_search_recovers_the_motion_of_wires_along_the_baseline() {
    assert_epipolar_correction_helps_on_thin(
        640,
        480,
        FlowParams::default().max_work_pixels,
        2000,
        EpipolarComparison {
            before: (true, false),
            after: (true, true),
            factor: 0.8,
        },
    );
}

/// With LK at half resolution the correction gets an upsampled flow, its noise twice as many
/// pixels, and its estimate's thresholds follow (`epipolar_params`' work scale): it must still
/// run and help there. (`thin` is clean enough that its gate opened with the full-resolution
/// thresholds too, 2.657 -> 0.953 px; the real pair that shut it is in `epipolar_params`' doc.)
#[test]
fn epipolar_correction_runs_on_a_flow_solved_at_half_resolution() {
    assert_epipolar_correction_helps_on_thin(
        640,
        480,
        100_000,
        2000,
        EpipolarComparison {
            before: (false, false),
            after: (true, true),
            factor: 0.8,
        },
    );
}

#[test]
fn epipolar_correction_leaves_independent_motion_alone() {
    let r = common::renderer();
    // Two layers moving apart: no single epipole explains them, so the flow stays as it was.
    let scene = closeup::scene::render_scene("moving", 320, 240).unwrap();
    let (a, b) = (&scene.views[0], &scene.views[4]);
    let (off, on) = (
        flow_with_epipolar(
            r,
            a,
            b,
            (false, false),
            FlowParams::default().max_work_pixels,
        ),
        flow_with_epipolar(r, a, b, (true, true), FlowParams::default().max_work_pixels),
    );
    assert_eq!(off.forward.vectors, on.forward.vectors);
    assert_eq!(off.backward.vectors, on.backward.vectors);
}

/// `moving` at 320×240 (fast movers over a still background: wide bands of each view are
/// hidden in the other) and its default flows without and with the occlusion fill.
fn moving_flows_without_and_with_fill() -> (
    closeup::scene::RenderedScene,
    closeup::flow::FlowOutput,
    closeup::flow::FlowOutput,
) {
    let scene = closeup::scene::render_scene("moving", 320, 240).unwrap();
    let (without, with) = flows_without_and_with_fill(&scene.views[0], &scene.views[4]);
    (scene, without, with)
}

/// The default flows of `a` → `b` without and with the occlusion fill (and the depth fill, of
/// the same estimate: the depth regularisation the views').
fn flows_without_and_with_fill(
    a: &Image,
    b: &Image,
) -> (closeup::flow::FlowOutput, closeup::flow::FlowOutput) {
    let r = common::renderer();
    let params = |occlusion_fill| FlowParams {
        occlusion_fill,
        depth_fill: occlusion_fill,
        depth_regularisation: FlowParams::default().regularisation,
        ..FlowParams::default()
    };
    (
        r.flow(a, b, &params(false)).unwrap(),
        r.flow(a, b, &params(true)).unwrap(),
    )
}

/// The GPU's occlusion fill of `a` → `b`'s default flows (or, with `depth`, its depth fill)
/// against `cpu_occlusion_fill` of the same flows without it; returns the share of the vectors
/// the fill changed, A→B and B→A.
///
/// Only a pixel whose check is right at the occlusion threshold or at the reliable donors' one
/// may be classified otherwise on the GPU (exp there and on the host differ in the last bits),
/// and it changes only itself and the occluded pixels on its eight lines: every other vector
/// must be the reference's.
fn assert_occlusion_fill_matches_reference(
    a: &Image,
    b: &Image,
    without: &closeup::flow::FlowOutput,
    with: &closeup::flow::FlowOutput,
    depth: bool,
) -> [f64; 2] {
    let (w, h) = (a.width, a.height);
    let flows = [&without.forward.vectors[..], &without.backward.vectors[..]];
    let fb_threshold = FlowParams::default().fb_threshold;
    let reference = cpu_occlusion_fill(flows, [&a.pixels, &b.pixels], w, h, fb_threshold, depth);
    let checks = cpu_occlusion_check(flows, w, h, fb_threshold);
    let (forward, backward) = if depth {
        let filled = |f: &Option<FlowField>| f.clone().expect("the depth fill was asked for");
        (filled(&with.depth_forward), filled(&with.depth_backward))
    } else {
        (with.forward.clone(), with.backward.clone())
    };
    let pairs = [
        ("A→B", &without.forward, &forward, &reference[0], &checks[0]),
        (
            "B→A",
            &without.backward,
            &backward,
            &reference[1],
            &checks[1],
        ),
    ];
    pairs.map(|(label, before, after, reference, check)| {
        let at = |i: usize| ((i % w as usize) as i64, (i / w as usize) as i64);
        let borderline: Vec<(i64, i64)> = (0..check.len())
            .filter(|&i| {
                (check[i] - OCCLUDED_BELOW).abs() < 1e-5
                    || (depth && (check[i] - FILL_RELIABLE_FROM).abs() < 1e-5)
            })
            .map(at)
            .collect();
        let on_a_borderline_line = |(x, y): (i64, i64)| {
            borderline
                .iter()
                .any(|&(bx, by)| bx == x || by == y || bx - by == x - y || bx + by == x + y)
        };
        let unexplained = (0..reference.len())
            .filter(|&i| {
                let (p, q) = (after.vectors[i], reference[i]);
                (p[0] - q[0]).abs().max((p[1] - q[1]).abs()) > 1e-4
            })
            .filter(|&i| !on_a_borderline_line(at(i)))
            .count();
        assert_eq!(
            unexplained,
            0,
            "{label}: {unexplained} vectors differ from the reference away from the {} pixels \
             at the check's threshold",
            borderline.len()
        );
        count_apart(&before.vectors, reference, 0.5) as f64 / reference.len() as f64
    })
}

#[test]
fn gpu_occlusion_fill_matches_reference() {
    // The fill is the last step: without it the flows are the fill's input.
    let (scene, without, with) = moving_flows_without_and_with_fill();
    let (a, b) = (&scene.views[0], &scene.views[4]);
    for depth in [false, true] {
        let filled = assert_occlusion_fill_matches_reference(a, b, &without, &with, depth);
        for (label, share) in ["A→B", "B→A"].into_iter().zip(filled) {
            assert!(
                share >= 0.01,
                "{label} (depth fill {depth}): the fill changed only {share} of the vectors"
            );
        }
    }
    // The reliable donors are other pixels than the first clear ones often enough to matter.
    let differ = count_apart(
        &with.forward.vectors,
        &with.depth_forward.as_ref().unwrap().vectors,
        0.5,
    );
    assert!(
        differ > 100,
        "the depth fill differs from the fill at {differ} pixels only"
    );
}

#[test]
fn gpu_occlusion_fill_matches_reference_where_most_pixels_are_occluded() {
    // B is A turned upside down: almost nothing matches, so most pixels fail the check and the
    // scans meet long runs of occluded pixels, across the ends of their segments. A wide and a
    // tall image, neither side a whole number of segments, so that every family of lines has
    // short and long lines and partial segments.
    for (w, h) in [(160, 120), (90, 150)] {
        let scene = closeup::scene::render_scene("thin", w, h).unwrap();
        let a = &scene.views[0];
        let mut b = a.clone();
        b.pixels.reverse();
        let (without, with) = flows_without_and_with_fill(a, &b);
        let occluded = with.occlusion_forward.values.iter().filter(|&&o| o).count() as f64
            / with.occlusion_forward.values.len() as f64;
        assert!(
            occluded > 0.3,
            "{w}×{h}: only {occluded} of the pixels failed the check"
        );
        assert_occlusion_fill_matches_reference(a, &b, &without, &with, false);
        assert_occlusion_fill_matches_reference(a, &b, &without, &with, true);
    }
}

#[test]
fn occlusion_fill_gives_occluded_pixels_their_surface_motion() {
    let (scene, off, on) = moving_flows_without_and_with_fill();
    let (w, h) = (
        scene.views[0].width as usize,
        scene.views[0].height as usize,
    );
    for (label, truth, hidden, off, on) in [
        (
            "A→B",
            &scene.flow_01,
            &scene.geometric_occ_01,
            &off.forward,
            &on.forward,
        ),
        (
            "B→A",
            &scene.flow_10,
            &scene.geometric_occ_10,
            &off.backward,
            &on.backward,
        ),
    ] {
        // Hidden in the other view, as opposed to leaving its frame.
        let inside = |i: usize, v: [f32; 2]| {
            let (x, y) = ((i % w) as f32 + 0.5 + v[0], (i / w) as f32 + 0.5 + v[1]);
            x >= 0.0 && y >= 0.0 && x <= w as f32 && y <= h as f32
        };
        let aepe = |flow: &FlowField, occluded: bool| {
            let (mut sum, mut count) = (0.0f64, 0usize);
            for (i, (v, t)) in flow.vectors.iter().zip(&truth.vectors).enumerate() {
                if hidden.values[i] == occluded && (!occluded || inside(i, *t)) {
                    sum += ((v[0] - t[0]) as f64).hypot((v[1] - t[1]) as f64);
                    count += 1;
                }
            }
            assert!(count > 0);
            sum / count as f64
        };
        let (hidden_off, hidden_on) = (aepe(off, true), aepe(on, true));
        let (visible_off, visible_on) = (aepe(off, false), aepe(on, false));
        eprintln!(
            "{label}: hidden pixels {hidden_off:.3} -> {hidden_on:.3} px, visible {visible_off:.3} -> {visible_on:.3} px"
        );
        // Measured: A→B 11.20 -> 3.55 px, B→A 5.99 -> 3.86 (visible 0.246 -> 0.213, 0.266 ->
        // 0.234). What is left sits mostly on mixed edge pixels and where the nearest
        // neighbour of the same colour is another surface.
        assert!(
            hidden_on < 0.75 * hidden_off,
            "{label}: hidden pixels' AEPE {hidden_off:.3} -> {hidden_on:.3} px"
        );
        assert!(
            visible_on <= 1.05 * visible_off,
            "{label}: visible pixels' AEPE {visible_off:.3} -> {visible_on:.3} px"
        );
    }
}

/// One row of occluded, clear and reliable pixels for `cpu_occlusion_fill`, in the middle of a
/// three-row image: each entry is the pixel's colour, its forward–backward error (in units of
/// the threshold: 0 reliable, 0.5 clear but not reliable, 2 occluded) and the sign of its
/// vertical flow, which sends it to a pixel centre of B's row above or below (whose B→A flow is
/// set to give that error) and tells afterwards whose flow a filled pixel took. A's other rows
/// go to B's middle row, whose flow sends nothing back: occluded, they are no donors, so only
/// the row's own ±x lines offer any.
fn fill_of_row(row: &[([f32; 3], f32, f32)], reliable_first: bool) -> Vec<f32> {
    let w = row.len();
    let mut ab: Vec<[f32; 2]> = (0..3 * w)
        .map(|i| if i < w { [0.0, 1.0] } else { [0.0, -1.0] })
        .collect();
    let mut ba = vec![[3.0f32, 0.0]; 3 * w];
    let mut colour_a = vec![[0.5, 0.5, 0.5, 1.0]; 3 * w];
    for (x, &(rgb, error, sign)) in row.iter().enumerate() {
        ab[w + x] = [0.0, sign];
        let target = if sign > 0.0 { 2 * w + x } else { x };
        ba[target] = [error, -sign];
        colour_a[w + x] = [rgb[0], rgb[1], rgb[2], 1.0];
    }
    let colour_b = vec![[0.5, 0.5, 0.5, 1.0]; 3 * w];
    let [forward, _] = cpu_occlusion_fill(
        [&ab, &ba],
        [&colour_a, &colour_b],
        w as u32,
        3,
        1.0,
        reliable_first,
    );
    forward[w..2 * w].iter().map(|v| v[1]).collect()
}

#[test]
fn the_depth_fill_prefers_a_reliable_donor_of_the_pixels_own_colour_only() {
    let (red, blue, bluish) = ([0.9, 0.1, 0.1], [0.1, 0.1, 0.9], [0.15, 0.1, 0.9]);
    let mid = 10;
    // 21 pixels: an occluded blue one in the middle of clear but unreliable blue ones (7 to 13,
    // flow +1), between reliable pixels of colour `outer` (flow −1). Returns the middle pixel's
    // vertical flow after the depth fill and after the views' fill.
    let fills = |outer: [f32; 3]| {
        let row: Vec<_> = (0..21)
            .map(|x| match x {
                x if x == mid => (blue, 2.0, 1.0),
                7..=13 => (blue, 0.5, 1.0),
                _ => (outer, 0.0, -1.0),
            })
            .collect();
        (fill_of_row(&row, true)[mid], fill_of_row(&row, false)[mid])
    };
    // A faint blue surface between red ones: the nearest reliable pixels on the line are red,
    // the surface's own pixels are next to it.
    assert_eq!(fills(red), (1.0, 1.0), "took the red surface's flow");
    // A reliable pixel of nearly the pixel's colour a little farther on beats a clear one of
    // its very colour beside it (the smeared band by an occlusion), where the views' fill takes
    // the nearer colour.
    assert_eq!(
        fills(bluish),
        (-1.0, 1.0),
        "kept the smeared neighbour's flow"
    );
}

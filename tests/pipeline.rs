//! The GPU-resident interpolation (one encoder per frame) against the host-staged pipeline.

mod common;

use closeup::pipeline::PipelineOptions;

#[test]
fn resident_interpolation_matches_the_staged_pipeline() {
    let r = common::renderer();
    let scene = closeup::scene::render_scene("exposure", 160, 120).unwrap();
    let (a, b) = (&scene.views[0], scene.views.last().unwrap());
    let ts = [0.25, 0.5, 0.75];
    for colour in ["flow", "all", "off"] {
        let options = PipelineOptions {
            colour: colour.parse().unwrap(),
            ..PipelineOptions::for_video()
        };
        let pair = r.prepare_pair(a, b, &options).unwrap();
        let staged = r.views_of_pair(&pair, &ts, &options).unwrap();
        let (resident, timings) = r.interpolate_resident(a, b, &ts, &options).unwrap();
        assert_eq!(resident.len(), 3);
        for (k, (x, y)) in staged.iter().zip(&resident).enumerate() {
            let p = closeup::eval::psnr(x, y, None);
            assert!(
                p >= 60.0,
                "--colour {colour}, view {k}: {p} dB between the two paths"
            );
        }
        if r.gpu().has_timestamps() {
            assert!(timings.iter().any(|t| t.name.starts_with("flow")));
            assert!(timings.iter().any(|t| t.name.starts_with("views")));
        }
    }
    let registering = PipelineOptions::default();
    assert!(r.interpolate_resident(a, b, &ts, &registering).is_err());
}

/// 2560×1440 needs 236 MB for a 64-byte-a-pixel buffer, beyond lavapipe's 128 MiB storage
/// binding limit; with no binding wider than 16 bytes a pixel it fits (up to 3840×2160). Ten
/// views of 59 MB each are more than one 512 MiB batch holds, so they come back in two. On
/// adapters with larger limits this checks only that the interpolation is right.
#[test]
fn interpolates_many_views_of_frames_beyond_two_megapixels() {
    let (w, h) = (2560u32, 1440u32);
    let shift = 4.0f32;
    let colour_at = |x: f32, y: f32| -> [f32; 4] {
        let v = |k: f32| 0.5 + 0.25 * (x * 0.045 + k).sin() * (y * 0.035 - k).cos();
        [v(0.0), v(1.3), v(2.1), 1.0]
    };
    let image = |dx: f32| closeup::Image {
        width: w,
        height: h,
        pixels: (0..h)
            .flat_map(|y| (0..w).map(move |x| (x as f32 + dx, y as f32)))
            .map(|(x, y)| colour_at(x, y))
            .collect(),
    };
    // B sees the pattern moved left by `shift` pixels; the view at t by t times that.
    let (a, b) = (image(0.0), image(shift));
    let ts: Vec<f32> = (1..=10).map(|k| k as f32 / 10.0).collect();
    let (views, _) = common::renderer()
        .interpolate_resident(&a, &b, &ts, &PipelineOptions::for_video())
        .unwrap();
    assert_eq!(views.len(), ts.len());
    for (&t, view) in ts.iter().zip(&views) {
        let p = closeup::eval::psnr(view, &image(t * shift), None);
        assert!(p >= 35.0, "{w}x{h} view at t = {t}: {p:.2} dB");
    }
}

/// The bundled real frames 050 and 052, cropped to 640×360 around the bunny, interpolated at
/// t = 0.5 and scored against 051: the bicubic resampling keeps detail that the splats' tent
/// average blurs (at full size 37.81 against 37.41 dB, and more at smaller sizes, where the
/// same detail spans fewer pixels).
#[test]
fn cubic_resampling_beats_the_splat_average_on_real_frames() {
    use closeup::views::Resampling;
    let read = |name: &str| {
        let full = common::bundled_frame(name);
        let (w, h) = (640, 360);
        let mut crop = closeup::Image::filled(w, h, [0.0; 4]);
        for y in 0..h {
            for x in 0..w {
                crop.set(x, y, full.get(x + 320, y + 180));
            }
        }
        crop
    };
    let (a, truth, b) = (
        read("frame_050.png"),
        read("frame_051.png"),
        read("frame_052.png"),
    );
    let r = common::renderer();
    let score = |resampling| {
        let mut options = PipelineOptions::for_video();
        options.views.resampling = resampling;
        let (views, _) = r.interpolate_resident(&a, &b, &[0.5], &options).unwrap();
        closeup::eval::psnr(&views[0], &truth, None)
    };
    let (cubic, splat) = (score(Resampling::Cubic), score(Resampling::Splat));
    assert!(
        cubic >= splat + 0.2,
        "cubic {cubic:.2} dB against splat {splat:.2} dB"
    );
}

#[test]
fn a_cut_to_a_shot_of_the_same_colours_is_detected_and_motion_is_not() {
    // The flow finds enough similar colours in the same frame mirrored or turned over to halve
    // the photometric error, but it finds them inconsistently both ways.
    use closeup::pipeline::GpuInterpolator;
    use closeup::sequence::PairInterpolator;
    let read = |name: &str| common::bundled_frame(name).resized(320, 180);
    let (a, next) = (read("frame_050.png"), read("frame_051.png"));
    let transformed = |map: &dyn Fn(u32, u32) -> (u32, u32)| {
        let mut out = a.clone();
        for y in 0..a.height {
            for x in 0..a.width {
                let (sx, sy) = map(x, y);
                out.set(x, y, a.get(sx, sy));
            }
        }
        out
    };
    let (w, h) = (a.width, a.height);
    let mirrored = transformed(&|x, y| (w - 1 - x, y));
    let turned_over = transformed(&|x, y| (w - 1 - x, h - 1 - y));
    // A pan of 15 px (60 px at the clip's 1280×720), the border replicated.
    let panned = transformed(&|x, y| ((x + 15).min(w - 1), y));
    let r = common::renderer();
    let mut interpolator = GpuInterpolator::new(r, PipelineOptions::for_video());
    for (name, b, cut) in [
        ("the next frame", &next, false),
        ("a pan", &panned, false),
        ("the frame mirrored", &mirrored, true),
        ("the frame turned over", &turned_over, true),
    ] {
        let out = interpolator.interpolate(&a, b, &[0.5]).unwrap();
        let score = interpolator.last_score.unwrap();
        assert_eq!(out.cut, cut, "{name}: {score:?}");
        assert_eq!(out.frames.len(), if cut { 0 } else { 1 }, "{name}");
    }
}

/// Every pass of the close-up and of the views, flow included, binds and allocates at most 16
/// bytes a pixel, as the size check assumes: on an adapter whose storage binding limit and
/// largest buffer are 16 bytes a pixel of the frame, both run, and a frame one row taller
/// fails the size check with one line instead of a GPU error. (A close-up bound both views'
/// row sums of the smoothing, 32 bytes a pixel, in one buffer: at 3840×2160 lavapipe refused
/// it. It also read its four images back through one buffer of 64 bytes a pixel.)
#[test]
fn the_passes_bind_no_more_than_the_size_check_allows() {
    let (w, h) = (320u32, 240u32);
    let r = common::renderer_with_buffer_limit(w as u64 * h as u64 * 16);
    let scene = closeup::scene::render_scene("layers", w, h).unwrap();
    let (a, b) = (&scene.views[0], scene.views.last().unwrap());
    let options = PipelineOptions::default();
    let zoom = closeup::zoom::ZoomParams::default();
    let out = r
        .synthesize_closeup(a, b, &zoom, &options)
        .unwrap_or_else(|e| panic!("close-up at the limit: {e}"));
    assert!(out.image.pixels.iter().flatten().all(|v| v.is_finite()));
    let pair = r.prepare_pair(a, b, &options).unwrap();
    r.views_of_pair(&pair, &[0.5], &options)
        .unwrap_or_else(|e| panic!("views at the limit: {e}"));

    let taller = closeup::scene::render_scene("layers", w, h + 1).unwrap();
    let (a, b) = (&taller.views[0], taller.views.last().unwrap());
    let err = r
        .synthesize_closeup(a, b, &zoom, &options)
        .expect_err("a frame beyond the limit")
        .to_string();
    assert!(
        err.contains("binding limit") && !err.contains('\n'),
        "one line naming the limit: {err}"
    );
}

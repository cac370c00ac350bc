//! Offline frame generation: frame-count parity, slices that join, resuming, cut policy.
//! A cheap CPU interpolator stands in for the GPU pipeline here; the pipeline itself is tested
//! elsewhere.

use std::path::{Path, PathBuf};

use closeup::sequence::{
    numbered_frames, output_frame_name, run_sequence, CutPolicy, Input, Interpolated, Output,
    PairInterpolator, SequenceOptions,
};
use closeup::Image;

struct Fade {
    calls: usize,
    cut_when_different: bool,
}

impl PairInterpolator for Fade {
    fn interpolate(&mut self, a: &Image, b: &Image, ts: &[f32]) -> closeup::Result<Interpolated> {
        self.calls += 1;
        let cut = self.cut_when_different && (a.pixels[0][0] - b.pixels[0][0]).abs() > 0.3;
        Ok(Interpolated {
            frames: if cut {
                Vec::new()
            } else {
                ts.iter()
                    .map(|&t| closeup::eval::cross_fade(a, b, t))
                    .collect()
            },
            cut,
        })
    }
}

fn dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn make_frames(dir: &Path, values: &[f32]) {
    for (i, &v) in values.iter().enumerate() {
        // Names whose numbers sort differently as text than as numbers.
        let img = Image::filled(24, 16, [v, 1.0 - v, 0.5, 1.0]);
        closeup::io::write_png(dir.join(format!("in_{}.png", i * 5)), &img).unwrap();
    }
}

fn options(factor: u32) -> SequenceOptions {
    SequenceOptions {
        factor,
        range: None,
        overwrite: false,
        on_cut: CutPolicy::Hold,
        progress: false,
        fps: (25, 1),
    }
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    v.sort();
    v
}

fn fade() -> Fade {
    Fade {
        calls: 0,
        cut_when_different: false,
    }
}

#[test]
fn factor_n_gives_n_times_k_minus_1_plus_1_frames_in_order() {
    let input = dir("seq_parity_in");
    make_frames(&input, &[0.0, 0.2, 0.4, 0.6, 0.8]);
    let frames = numbered_frames(&input).unwrap();
    assert!(
        frames[2].ends_with("in_10.png"),
        "numeric order: {frames:?}"
    );
    let out = dir("seq_parity_out");
    let summary = run_sequence(
        &Input::Frames(frames),
        &Output::Folder(out.clone()),
        &options(3),
        &mut fade(),
    )
    .unwrap();
    assert_eq!(summary.frames_written, 3 * 4 + 1);
    let expected: Vec<String> = (0..13).map(output_frame_name).collect();
    assert_eq!(listing(&out), expected);
    // Frame 4 is one third of the way from input 1 to input 2.
    let f4 = closeup::io::read_image(out.join(output_frame_name(4))).unwrap();
    assert!((f4.pixels[0][0] - (0.2 + 0.2 / 3.0)).abs() < 1.0 / 255.0);
    let last = closeup::io::read_image(out.join(output_frame_name(12))).unwrap();
    assert!((last.pixels[0][0] - 0.8).abs() < 1.0 / 255.0);
}

#[test]
fn slices_join_without_gaps_or_duplicates() {
    let input = dir("seq_slices_in");
    make_frames(&input, &[0.0, 0.1, 0.3, 0.5, 0.6, 0.9]);
    let frames = numbered_frames(&input).unwrap();
    let whole = dir("seq_slices_whole");
    run_sequence(
        &Input::Frames(frames.clone()),
        &Output::Folder(whole.clone()),
        &options(2),
        &mut fade(),
    )
    .unwrap();
    let joined = dir("seq_slices_joined");
    let mut total = 0;
    for (k, range) in [0..2, 2..3, 3..usize::MAX].into_iter().enumerate() {
        let part = joined.join(format!("part{k}"));
        let mut opts = options(2);
        opts.range = Some(range);
        let s = run_sequence(
            &Input::Frames(frames.clone()),
            &Output::Folder(part.clone()),
            &opts,
            &mut fade(),
        )
        .unwrap();
        total += s.frames_written;
        for name in listing(&part) {
            let target = joined.join(&name);
            assert!(!target.exists(), "{name} written by two slices");
            std::fs::rename(part.join(&name), target).unwrap();
        }
        std::fs::remove_dir(&part).unwrap();
    }
    assert_eq!(total, 2 * 5 + 1);
    assert_eq!(listing(&joined), listing(&whole));
    for name in listing(&whole) {
        assert_eq!(
            std::fs::read(whole.join(&name)).unwrap(),
            std::fs::read(joined.join(&name)).unwrap(),
            "{name}"
        );
    }
}

#[test]
fn existing_outputs_are_kept_unless_overwrite() {
    let input = dir("seq_resume_in");
    make_frames(&input, &[0.0, 0.25, 0.5, 0.75]);
    let frames = numbered_frames(&input).unwrap();
    let out = dir("seq_resume_out");
    let mut interp = fade();
    run_sequence(
        &Input::Frames(frames.clone()),
        &Output::Folder(out.clone()),
        &options(2),
        &mut interp,
    )
    .unwrap();
    assert_eq!(interp.calls, 3);
    std::fs::remove_file(out.join(output_frame_name(3))).unwrap();
    let mut interp = fade();
    let s = run_sequence(
        &Input::Frames(frames.clone()),
        &Output::Folder(out.clone()),
        &options(2),
        &mut interp,
    )
    .unwrap();
    assert_eq!(
        interp.calls, 1,
        "only the pair with a missing frame is redone"
    );
    assert_eq!(s.pairs_skipped_existing, 2);
    assert_eq!(listing(&out).len(), 7);
    let mut opts = options(2);
    opts.overwrite = true;
    let mut interp = fade();
    run_sequence(
        &Input::Frames(frames),
        &Output::Folder(out),
        &opts,
        &mut interp,
    )
    .unwrap();
    assert_eq!(interp.calls, 3);
}

#[test]
fn cuts_are_held_or_blended_and_reported() {
    let input = dir("seq_cut_in");
    make_frames(&input, &[0.1, 0.2, 0.9, 0.95]);
    let frames = numbered_frames(&input).unwrap();
    for policy in [CutPolicy::Hold, CutPolicy::Blend] {
        let out = dir(&format!("seq_cut_out_{policy:?}"));
        let mut opts = options(2);
        opts.on_cut = policy;
        let mut interp = Fade {
            calls: 0,
            cut_when_different: true,
        };
        let s = run_sequence(
            &Input::Frames(frames.clone()),
            &Output::Folder(out.clone()),
            &opts,
            &mut interp,
        )
        .unwrap();
        assert_eq!(s.cuts, vec![1]);
        let mid = closeup::io::read_image(out.join(output_frame_name(3))).unwrap();
        let expected = match policy {
            CutPolicy::Hold => 0.2,
            CutPolicy::Blend => 0.55,
        };
        assert!(
            (mid.pixels[0][0] - expected).abs() < 1.5 / 255.0,
            "{policy:?}"
        );
    }
}

#[test]
fn frames_of_different_sizes_are_an_error() {
    let input = dir("seq_sizes_in");
    closeup::io::write_png(input.join("a_1.png"), &Image::filled(24, 16, [0.0; 4])).unwrap();
    closeup::io::write_png(input.join("a_2.png"), &Image::filled(20, 16, [0.0; 4])).unwrap();
    let out = dir("seq_sizes_out");
    let err = run_sequence(
        &Input::Frames(numbered_frames(&input).unwrap()),
        &Output::Folder(out),
        &options(2),
        &mut fade(),
    )
    .expect_err("sizes differ");
    assert!(err.to_string().contains("20x16"), "{err}");
}

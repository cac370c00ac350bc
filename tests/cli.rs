//! The command line end to end: outputs, exit codes, and one-line errors for bad input.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::closeup_cli as closeup;

fn temp_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A failed run: the exit code, and exactly one `error:` line on stderr (log lines aside).
fn assert_one_line_error(out: &Output, code: i32) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(code), "stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    let lines: Vec<&str> = stderr
        .lines()
        .filter(|l| !l.starts_with("[INFO") && !l.starts_with("[WARN"))
        .collect();
    assert_eq!(lines.len(), 1, "expected one error line, got: {stderr}");
    assert!(lines[0].starts_with("error: "), "{stderr}");
    lines[0].to_string()
}

/// The command succeeded; otherwise the failure shows its stderr.
fn assert_success(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    names.sort();
    names
}

#[test]
fn info_names_the_adapter() {
    let out = closeup(&["info", "--json"]);
    assert_success(&out);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("info --json is JSON");
    let name = json["name"].as_str().unwrap().to_lowercase();
    let wanted = std::env::var("CLOSEUP_ADAPTER").unwrap_or_else(|_| "llvmpipe".into());
    assert!(name.contains(&wanted.to_lowercase()), "adapter {name}");
    assert!(json["backend"].is_string());
    assert!(json["max_storage_buffer_binding_size"].as_u64().unwrap() > 0);
}

#[test]
fn unknown_adapter_is_a_one_line_error() {
    let out = closeup(&["info", "--adapter", "no-such-adapter-anywhere"]);
    let line = assert_one_line_error(&out, 1);
    assert!(line.contains("no-such-adapter-anywhere"), "{line}");
}

#[test]
fn scene_writes_the_design_layout_and_eval_scores_it() {
    let dir = temp_dir("cli_scene_layers");
    let scene = dir.join("layers");
    let out = closeup(&[
        "scene",
        "layers",
        "-o",
        scene.to_str().unwrap(),
        "--size",
        "160x120",
    ]);
    assert_success(&out);
    let names = files_in(&scene);
    for required in [
        "view_0.png",
        "view_0.25.png",
        "view_0.5.png",
        "view_0.75.png",
        "view_1.png",
        "flow_01.flo",
        "flow_10.flo",
        "occ_01.png",
        "occ_10.png",
        "scene.json",
    ] {
        assert!(
            names.iter().any(|n| n == required),
            "{required} missing: {names:?}"
        );
    }
    let zooms = names.iter().filter(|n| n.starts_with("zoom_")).count();
    assert!(zooms >= 3, "{names:?}");
    assert!(
        names.iter().all(|n| !n.starts_with('.')),
        "temporary files left: {names:?}"
    );

    let out = closeup(&["eval", scene.to_str().unwrap(), "--json"]);
    assert_success(&out);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("eval --json");
    let rows = json["rows"].as_array().expect("rows");
    let methods: Vec<&str> = rows.iter().map(|r| r["method"].as_str().unwrap()).collect();
    for m in ["cross-fade", "simple magnification", "zero flow"] {
        assert!(methods.contains(&m), "{m} missing from {methods:?}");
    }
    // The pipeline options reach the scored pipeline: without candidate selection the flow's
    // AEPE changes; an unknown option value is a usage error.
    let closeup_aepe = |json: &serde_json::Value| -> Vec<f64> {
        json["rows"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|r| r["task"] == "flow" && r["method"] == "closeup")
            .map(|r| r["aepe"].as_f64().unwrap())
            .collect()
    };
    let out = closeup(&[
        "eval",
        scene.to_str().unwrap(),
        "--json",
        "--flow-select-offset",
        "0",
    ]);
    assert_success(&out);
    let no_select: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (default, changed) = (closeup_aepe(&json), closeup_aepe(&no_select));
    assert_eq!(default.len(), 2);
    assert_ne!(default, changed);
    let bad = closeup(&["eval", scene.to_str().unwrap(), "--colour", "sometimes"]);
    assert_one_line_error(&bad, 2);
}

#[test]
fn scene_bad_inputs_are_one_line_errors_and_write_nothing() {
    let dir = temp_dir("cli_scene_bad");
    let missing_parent = dir.join("no/such/parent/out");
    let out = closeup(&["scene", "layers", "-o", missing_parent.to_str().unwrap()]);
    let line = assert_one_line_error(&out, 1);
    assert!(line.contains("no/such/parent"), "{line}");
    assert!(!dir.join("no").exists());

    let target = dir.join("unknown");
    let out = closeup(&["scene", "no-such-scene", "-o", target.to_str().unwrap()]);
    let line = assert_one_line_error(&out, 1);
    assert!(
        line.contains("no-such-scene") && line.contains("layers"),
        "{line}"
    );
    assert!(!target.exists());

    let target = dir.join("zero");
    let out = closeup(&[
        "scene",
        "layers",
        "-o",
        target.to_str().unwrap(),
        "--size",
        "0x0",
    ]);
    assert_one_line_error(&out, 1);
    assert!(!target.exists());
}

#[test]
fn eval_of_a_missing_folder_is_a_one_line_error() {
    let out = closeup(&["eval", "/definitely/not/a/scene/folder"]);
    let line = assert_one_line_error(&out, 1);
    assert!(line.contains("/definitely/not/a/scene/folder"), "{line}");
}

#[test]
fn usage_errors_exit_2() {
    let out = closeup(&["scene"]);
    assert_eq!(out.status.code(), Some(2));
    let out = closeup(&["no-such-command"]);
    assert_eq!(out.status.code(), Some(2));
}

fn write_test_image(path: &Path, width: u32, height: u32, seed: f32) {
    let mut img = closeup::Image::filled(width, height, [0.0, 0.0, 0.0, 1.0]);
    for y in 0..height {
        for x in 0..width {
            let v = 0.5 + 0.3 * ((x as f32 * 0.3 + seed).sin() * (y as f32 * 0.2).cos());
            img.set(x, y, [v, 1.0 - v, 0.5, 1.0]);
        }
    }
    closeup::io::write_png(path, &img).unwrap();
}

#[test]
fn flow_bad_inputs_are_one_line_errors() {
    let dir = temp_dir("cli_flow_bad");
    let (a, b, small) = (dir.join("a.png"), dir.join("b.png"), dir.join("small.png"));
    write_test_image(&a, 64, 48, 0.0);
    write_test_image(&b, 60, 48, 0.5);
    write_test_image(&small, 15, 15, 0.0);
    let out = dir.join("ab.flo");
    let o = out.to_str().unwrap();
    let line = assert_one_line_error(
        &closeup(&["flow", a.to_str().unwrap(), b.to_str().unwrap(), "-o", o]),
        1,
    );
    assert!(line.contains("a.png") && line.contains("b.png"), "{line}");
    let missing = dir.join("missing.png");
    let line = assert_one_line_error(
        &closeup(&[
            "flow",
            a.to_str().unwrap(),
            missing.to_str().unwrap(),
            "-o",
            o,
        ]),
        1,
    );
    assert!(line.contains("missing.png"), "{line}");
    let line = assert_one_line_error(
        &closeup(&[
            "flow",
            small.to_str().unwrap(),
            small.to_str().unwrap(),
            "-o",
            o,
        ]),
        1,
    );
    assert!(line.contains("16"), "{line}");
    assert!(!out.exists());
}

/// An output into a folder that does not exist is refused before anything is read or computed
/// (the inputs here do not exist either, and the error is the output's), naming the folder.
#[test]
fn outputs_into_a_missing_folder_are_refused_first() {
    let dir = temp_dir("cli_missing_out_folder");
    let a = dir.join("none_a.png");
    let b = dir.join("none_b.png");
    let (a, b) = (a.to_str().unwrap(), b.to_str().unwrap());
    let gone = dir.join("gone");
    let into = |name: &str| gone.join(name).to_str().unwrap().to_string();
    let ok = dir.join("ok.png");
    let ok = ok.to_str().unwrap();
    let ok_flo = dir.join("ok.flo");
    let ok_flo = ok_flo.to_str().unwrap();
    let cases: Vec<Vec<String>> = vec![
        vec!["interpolate", a, b, "-t", "0.5", "-o", &into("v.png")],
        vec![
            "zoom",
            a,
            b,
            "--zoom",
            "2",
            "-o",
            ok,
            "--mask",
            &into("m.png"),
        ],
        vec!["flow", a, b, "-o", &into("ab.flo")],
        vec!["flow", a, b, "-o", ok_flo, "--backward", &into("ba.flo")],
        vec![
            "register",
            a,
            b,
            "-o",
            ok,
            "--homography-out",
            &into("h.txt"),
        ],
        vec!["colour", a, b, "-o", &into("c.png")],
    ]
    .into_iter()
    .map(|c| c.into_iter().map(String::from).collect())
    .collect();
    for case in cases {
        let refs: Vec<&str> = case.iter().map(String::as_str).collect();
        let line = assert_one_line_error(&closeup(&refs), 1);
        assert!(
            line.contains("gone") && line.contains("does not exist") && !line.contains("none_"),
            "{refs:?}: {line}"
        );
    }
    // A usage error (an extension closeup cannot write) still outranks the missing folder.
    let v = into("v.png");
    let line = assert_one_line_error(
        &closeup(&["zoom", a, b, "--zoom", "2", "-o", &v, "--mask", "m.bmp"]),
        2,
    );
    assert!(line.contains("m.bmp"), "{line}");
    assert_eq!(files_in(&dir), Vec::<String>::new());
}

#[test]
fn flow_writes_flo_viz_and_confidence() {
    let dir = temp_dir("cli_flow_ok");
    let (a, b) = (dir.join("a.png"), dir.join("b.png"));
    write_test_image(&a, 64, 48, 0.0);
    write_test_image(&b, 64, 48, 0.3);
    let p = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let out = closeup(&[
        "flow",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "-o",
        &p("ab.flo"),
        "--backward",
        &p("ba.flo"),
        "--viz",
        &p("ab.png"),
        "--confidence",
        &p("c.png"),
    ]);
    assert_success(&out);
    let flow = closeup::io::read_flo(dir.join("ab.flo")).unwrap();
    assert_eq!((flow.width, flow.height), (64, 48));
    closeup::io::read_flo(dir.join("ba.flo")).unwrap();
    closeup::io::read_image(dir.join("ab.png")).unwrap();
    closeup::io::read_image(dir.join("c.png")).unwrap();
    // The pipeline options apply to the flow command too: an unknown mode is a usage error
    // that writes nothing, a known one runs.
    let bad = closeup(&[
        "flow",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "-o",
        &p("bad.flo"),
        "--colour",
        "sometimes",
    ]);
    assert_one_line_error(&bad, 2);
    assert!(!dir.join("bad.flo").exists());
    let bad_refine = closeup(&[
        "flow",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "-o",
        &p("bad.flo"),
        "--colour-refine",
        "twice",
    ]);
    assert_one_line_error(&bad_refine, 2);
    assert!(!dir.join("bad.flo").exists());
    let off = closeup(&[
        "flow",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "-o",
        &p("off.flo"),
        "--colour",
        "off",
    ]);
    assert_success(&off);
    closeup::io::read_flo(dir.join("off.flo")).unwrap();
}

#[test]
fn colour_and_register_bad_inputs() {
    let dir = temp_dir("cli_align_bad");
    let (a, b) = (dir.join("a.png"), dir.join("b.png"));
    write_test_image(&a, 64, 48, 0.0);
    write_test_image(&b, 64, 48, 0.2);
    let out = dir.join("out.png");
    let o = out.to_str().unwrap();
    let bad_to = closeup(&[
        "colour",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "-o",
        o,
        "--to",
        "sideways",
    ]);
    assert_eq!(bad_to.status.code(), Some(2));
    // A malformed (two rows) and a singular homography file.
    for (name, text) in [
        ("h_bad.txt", "1 0 0\n0 1 0\n"),
        ("h_singular.txt", "1 2 3\n2 4 6\n0 0 1\n"),
    ] {
        let file = dir.join(name);
        std::fs::write(&file, text).unwrap();
        let line = assert_one_line_error(
            &closeup(&[
                "register",
                a.to_str().unwrap(),
                b.to_str().unwrap(),
                "-o",
                o,
                "--homography",
                file.to_str().unwrap(),
            ]),
            1,
        );
        assert!(line.contains(name), "{line}");
    }
    assert!(!out.exists());
}

#[test]
fn sequence_bad_inputs() {
    let dir = temp_dir("cli_sequence_bad");
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    let missing = dir.join("no_such_input");
    let line = assert_one_line_error(
        &closeup(&[
            "sequence",
            missing.to_str().unwrap(),
            "-o",
            o,
            "--factor",
            "2",
        ]),
        1,
    );
    assert!(line.contains("no_such_input"), "{line}");
    let frames = dir.join("frames");
    std::fs::create_dir_all(&frames).unwrap();
    write_test_image(&frames.join("f_1.png"), 32, 24, 0.0);
    write_test_image(&frames.join("f_2.png"), 32, 24, 0.1);
    let f = frames.to_str().unwrap();
    assert_eq!(
        closeup(&["sequence", f, "-o", o, "--factor", "0"])
            .status
            .code(),
        Some(2)
    );
    assert_eq!(
        closeup(&["sequence", f, "-o", o, "--factor", "2", "--range", "3..1"])
            .status
            .code(),
        Some(2)
    );
    // A video input without ffmpeg on PATH is a clear error, not a hang or a panic.
    let video = dir.join("clip.mp4");
    std::fs::write(&video, b"not really a video").unwrap();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_closeup"));
    cmd.args([
        "sequence",
        video.to_str().unwrap(),
        "-o",
        o,
        "--factor",
        "2",
    ])
    .env("PATH", dir.join("empty-path"));
    let line = assert_one_line_error(&cmd.output().unwrap(), 1);
    assert!(line.contains("ffmpeg"), "{line}");
    assert!(!out.exists());
}

#[test]
fn bench_json_has_the_documented_fields() {
    let out = closeup(&[
        "bench", "--size", "64x48", "--frames", "1", "--warmup", "0", "--json", "--quiet",
    ]);
    assert_success(&out);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("bench --json");
    for key in [
        "adapter",
        "width",
        "height",
        "frames",
        "gpu_ms_per_frame",
        "wall_ms_per_frame",
        "fps",
        "passes",
    ] {
        assert!(json.get(key).is_some(), "{key} missing: {json}");
    }
    assert_eq!(json["width"], 64);
    assert!(json["wall_ms_per_frame"].as_f64().unwrap() > 0.0);
    let passes = json["passes"].as_array().unwrap();
    if json["timestamps"] == true {
        assert!(passes
            .iter()
            .any(|p| p["name"].as_str().unwrap().starts_with("flow")));
        assert!(passes
            .iter()
            .any(|p| p["name"].as_str().unwrap().starts_with("views")));
    }
}

/// `bench` takes the pipeline's flags, so that what it times is what a job would run: a flow
/// without the variational refinement has no such pass in its profile, and a bad flow
/// parameter is a usage error as it is for `interpolate`.
#[test]
fn bench_times_the_pipeline_it_is_given() {
    let passes = |extra: &[&str]| -> Option<Vec<String>> {
        let mut args = vec![
            "bench", "--size", "64x48", "--frames", "1", "--warmup", "0", "--json", "--quiet",
        ];
        args.extend_from_slice(extra);
        let out = closeup(&args);
        assert_success(&out);
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("bench --json");
        (json["timestamps"] == true).then(|| {
            json["passes"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| p["name"].as_str().unwrap().to_string())
                .collect()
        })
    };
    let has_variational = |names: &[String]| names.iter().any(|n| n == "flow variational");
    if let Some(names) = passes(&[]) {
        assert!(has_variational(&names), "{names:?}");
        let names = passes(&["--flow-variational-iterations", "0", "--resample", "splat"]).unwrap();
        assert!(!has_variational(&names), "{names:?}");
    }
    let line = assert_one_line_error(
        &closeup(&["bench", "--size", "64x48", "--flow-levels", "0"]),
        2,
    );
    assert!(line.contains("levels"), "{line}");
    let line = assert_one_line_error(
        &closeup(&["bench", "--size", "64x48", "--register", "auto"]),
        2,
    );
    assert!(line.contains("--register"), "{line}");
}

/// Bits per channel of a PNG on disk.
fn png_depth(path: &Path) -> closeup::io::BitDepth {
    closeup::io::read_image_with_info(path).unwrap().1.bit_depth
}

/// `closeup interpolate A B -t 0.5 -o OUT -q`, which must succeed.
fn interpolate_at_half(a: &Path, b: &Path, out: &Path) {
    let s = |p: &Path| p.to_str().unwrap().to_string();
    assert_success(&closeup(&[
        "interpolate",
        &s(a),
        &s(b),
        "-t",
        "0.5",
        "-o",
        &s(out),
        "-q",
    ]));
}

/// A pair of 8-bit PNGs in `dir` and the same pair as 16-bit images in the format `ext16`.
fn eight_and_sixteen_bit_pairs(dir: &Path, ext16: &str) -> [(PathBuf, PathBuf); 2] {
    let (a8, b8) = (dir.join("a8.png"), dir.join("b8.png"));
    write_test_image(&a8, 48, 40, 0.0);
    write_test_image(&b8, 48, 40, 0.7);
    let (a16, b16) = (
        dir.join(format!("a16.{ext16}")),
        dir.join(format!("b16.{ext16}")),
    );
    for (src, dst) in [(&a8, &a16), (&b8, &b16)] {
        let img = closeup::io::read_image(src).unwrap();
        closeup::io::write_image(dst, &img, closeup::io::BitDepth::Sixteen).unwrap();
    }
    [(a8, b8), (a16, b16)]
}

#[test]
fn outputs_keep_sixteen_bit_inputs_sixteen_bit() {
    use closeup::io::BitDepth;
    let dir = temp_dir("cli_bit_depth");
    let [(a8, b8), (a16, b16)] = eight_and_sixteen_bit_pairs(&dir, "png");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    for (a, b, depth) in [
        (&a8, &b8, BitDepth::Eight),
        (&a16, &b16, BitDepth::Sixteen),
        // One deeper input is enough for the outputs to keep its precision.
        (&a8, &b16, BitDepth::Sixteen),
    ] {
        let view = dir.join("view.png");
        let zoom = dir.join("zoom.png");
        let simple = dir.join("simple.png");
        interpolate_at_half(a, b, &view);
        let out = closeup(&[
            "zoom",
            &s(a),
            &s(b),
            "--zoom",
            "1.5",
            "-o",
            &s(&zoom),
            "--simple",
            &s(&simple),
            "-q",
        ]);
        assert_success(&out);
        for p in [&view, &zoom, &simple] {
            assert_eq!(
                png_depth(p),
                depth,
                "{} from {} and {}",
                p.display(),
                s(a),
                s(b)
            );
        }
    }
    // Sequence mode: the input frames' depth, and the original frames kept exactly.
    let frames = dir.join("frames");
    std::fs::create_dir_all(&frames).unwrap();
    std::fs::copy(&a16, frames.join("f_0.png")).unwrap();
    std::fs::copy(&b16, frames.join("f_1.png")).unwrap();
    let seq = dir.join("seq");
    let out = closeup(&[
        "sequence",
        &s(&frames),
        "-o",
        &s(&seq),
        "--factor",
        "2",
        "--quiet",
    ]);
    assert_success(&out);
    let written = files_in(&seq);
    assert_eq!(written.len(), 3, "{written:?}");
    for name in &written {
        assert_eq!(png_depth(&seq.join(name)), BitDepth::Sixteen, "{name}");
    }
    let first = closeup::io::read_image(seq.join(&written[0])).unwrap();
    assert_eq!(first, closeup::io::read_image(&a16).unwrap());
}

#[test]
fn outputs_take_the_format_their_extension_names() {
    use closeup::io::BitDepth;
    let dir = temp_dir("cli_formats");
    // 16-bit TIFF inputs: read, and kept 16-bit in a TIFF output.
    let [(a8, b8), (a16, b16)] = eight_and_sixteen_bit_pairs(&dir, "tif");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let (view_tif, view_jpg) = (dir.join("view.tif"), dir.join("view.jpg"));
    for (a, b, view) in [(&a16, &b16, &view_tif), (&a8, &b8, &view_jpg)] {
        interpolate_at_half(a, b, view);
    }
    assert_eq!(&std::fs::read(&view_tif).unwrap()[..2], b"II");
    let (_, info) = closeup::io::read_image_with_info(&view_tif).unwrap();
    assert_eq!(info.bit_depth, BitDepth::Sixteen);
    assert_eq!(&std::fs::read(&view_jpg).unwrap()[..2], &[0xFF, 0xD8]);
    // An extension that names no format is a usage error before any work, for every output.
    let before = files_in(&dir);
    for args in [
        vec!["interpolate", "A", "B", "-t", "0.5", "-o", "out.bmp"],
        vec![
            "interpolate",
            "A",
            "B",
            "-t",
            "0.5",
            "-o",
            "o.png",
            "--overlay",
            "f.gif",
        ],
        vec![
            "zoom", "A", "B", "--zoom", "2", "-o", "z.png", "--mask", "m.webp",
        ],
        vec!["flow", "A", "B", "-o", "ab.flo", "--viz", "v.exr"],
        vec!["colour", "A", "B", "-o", "c.bmp"],
        vec!["register", "A", "B", "-o", "r.ppm"],
    ] {
        let args: Vec<String> = args
            .iter()
            .map(|&x| match x {
                "A" => s(&a8),
                "B" => s(&b8),
                name if name.contains('.') && !name.starts_with('0') => s(&dir.join(name)),
                other => other.to_string(),
            })
            .collect();
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let line = assert_one_line_error(&closeup(&refs), 2);
        assert!(line.contains("use .png, .jpg or .tif"), "{line}");
        assert_eq!(files_in(&dir), before, "{refs:?} wrote something");
    }
}

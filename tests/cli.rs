//! The command line end to end: outputs, exit codes, and one-line errors for bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn closeup(args: &[&str]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_closeup"));
    cmd.args(args);
    if std::env::var_os("CLOSEUP_ADAPTER").is_none() {
        cmd.env("CLOSEUP_ADAPTER", "llvmpipe");
    }
    cmd.output().expect("run closeup")
}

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
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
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
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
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
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("eval --json");
    let rows = json["rows"].as_array().expect("rows");
    let methods: Vec<&str> = rows.iter().map(|r| r["method"].as_str().unwrap()).collect();
    for m in ["cross-fade", "simple magnification", "zero flow"] {
        assert!(methods.contains(&m), "{m} missing from {methods:?}");
    }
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

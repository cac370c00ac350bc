//! Shared test context: one renderer per test binary, preferring the CPU adapter (lavapipe) so
//! golden images are compared on the driver that blessed them, and logging which adapter ran.
#![allow(dead_code)]

pub mod golden;

use std::sync::OnceLock;

use closeup::{GpuOptions, Renderer};

/// Runs the `closeup` binary on the CPU adapter (unless `CLOSEUP_ADAPTER` says otherwise), as
/// the golden images were blessed there.
pub fn closeup_cli(args: &[&str]) -> std::process::Output {
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_closeup"));
    cmd.args(args);
    if std::env::var_os("CLOSEUP_ADAPTER").is_none() {
        cmd.env("CLOSEUP_ADAPTER", "llvmpipe");
    }
    cmd.output().expect("run closeup")
}

/// A bundled Big Buck Bunny frame (assets/bbb, 1280×720), e.g. `"frame_050.png"`.
pub fn bundled_frame(name: &str) -> closeup::Image {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets/bbb")
        .join(name);
    closeup::io::read_image(path).unwrap()
}

/// A renderer of its own on the test adapter whose storage binding limit and largest buffer
/// are capped at `bytes`: an adapter smaller than lavapipe, to check what the passes bind and
/// allocate against the size check they make.
#[allow(dead_code)]
pub fn renderer_with_buffer_limit(bytes: u64) -> Renderer {
    // The shared renderer's first use sets the environment up, once for every test thread.
    renderer();
    Renderer::new(&test_gpu_options(Some(bytes)))
        .unwrap_or_else(|e| panic!("test GPU context with a {bytes}-byte buffer limit: {e}"))
}

fn test_gpu_options(max_buffer_bytes: Option<u64>) -> GpuOptions {
    let adapter = std::env::var("CLOSEUP_TEST_ADAPTER").unwrap_or_else(|_| "llvmpipe".into());
    GpuOptions {
        adapter: Some(adapter),
        pipeline_cache: true,
        max_buffer_bytes,
    }
}

pub fn renderer() -> &'static Renderer {
    static RENDERER: OnceLock<Renderer> = OnceLock::new();
    RENDERER.get_or_init(|| {
        // Keeps Mesa's Wayland probe quiet on headless machines (see src/main.rs).
        if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
            std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
        }
        let renderer = Renderer::new(&test_gpu_options(None))
            .unwrap_or_else(|e| panic!("test GPU context: {e}"));
        eprintln!("tests run on adapter: {}", renderer.gpu().info.name);
        renderer
    })
}

/// A deterministic smooth test pattern in [0, 1].
pub fn pattern(width: u32, height: u32, seed: f32) -> Vec<f32> {
    let mut out = Vec::with_capacity((width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let (fx, fy) = (x as f32, y as f32);
            let v = 0.5
                + 0.2 * (fx * 0.21 + seed).sin() * (fy * 0.17 - seed).cos()
                + 0.15 * ((fx + 2.0 * fy) * 0.05 + seed * 3.0).sin()
                + 0.1 * ((fx * fx + fy * fy).sqrt() * 0.3).cos();
            out.push(v.clamp(0.0, 1.0));
        }
    }
    out
}

/// A scene's views at `ts` rendered from its exact flows (A = view 0, B = view 1).
pub fn gt_views(scene: &closeup::scene::RenderedScene, ts: &[f32]) -> Vec<closeup::Image> {
    renderer()
        .views_from_flow(
            &scene.views[0],
            &scene.views[4],
            &scene.flow_01,
            &scene.flow_10,
            None,
            None,
            ts,
            &closeup::views::ViewParams::default(),
        )
        .expect("views from ground-truth flow")
}

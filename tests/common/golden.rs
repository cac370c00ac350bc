//! Golden-image comparison. Goldens live in tests/golden/NAME.png. On a mismatch the test writes
//! target/golden/NAME-actual.png and NAME-diff.png (|difference| × 16) and fails.
//! `CLOSEUP_BLESS=1 cargo test --release` rewrites the goldens from the current output.

use std::path::PathBuf;

use closeup::Image;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Compares `image` (quantised to 8 bits as it would be written) with the golden `name`.
/// `max_diff` is the largest per-channel difference allowed, in 8-bit steps (0 = exact).
pub fn check(name: &str, image: &Image, max_diff: u8) {
    let golden_path = root().join("tests/golden").join(format!("{name}.png"));
    if std::env::var_os("CLOSEUP_BLESS").is_some_and(|v| v != "0") {
        closeup::io::write_png(&golden_path, image).expect("write golden");
        eprintln!("blessed {}", golden_path.display());
        return;
    }
    let golden = closeup::io::read_image(&golden_path)
        .unwrap_or_else(|e| panic!("{e}; run with CLOSEUP_BLESS=1 to create the golden image"));
    let actual = quantised(image);
    let mut worst = 0u8;
    let mut bad = 0usize;
    let same_size = golden.width == actual.width && golden.height == actual.height;
    let mut diff = Image::filled(actual.width, actual.height, [0.0, 0.0, 0.0, 1.0]);
    if same_size {
        for (i, (g, a)) in golden.pixels.iter().zip(&actual.pixels).enumerate() {
            let mut px = [0.0, 0.0, 0.0, 1.0];
            for c in 0..4 {
                let d = (closeup::io::quantise8(g[c]) as i32 - closeup::io::quantise8(a[c]) as i32)
                    .unsigned_abs() as u8;
                worst = worst.max(d);
                if c < 3 {
                    px[c] = (d as f32 * 16.0 / 255.0).min(1.0);
                }
            }
            if px[..3].iter().any(|&v| v > 0.0) {
                bad += 1;
            }
            diff.pixels[i] = px;
        }
    }
    if !same_size || worst > max_diff {
        let out = root().join("target/golden");
        std::fs::create_dir_all(&out).expect("create target/golden");
        let actual_path = out.join(format!("{name}-actual.png"));
        let diff_path = out.join(format!("{name}-diff.png"));
        closeup::io::write_png(&actual_path, image).expect("write actual");
        if same_size {
            closeup::io::write_png(&diff_path, &diff).expect("write diff");
        }
        panic!(
            "golden '{name}' mismatch: {} (worst channel difference {worst}, {bad} pixels differ, \
             allowed {max_diff}); wrote {} and {}; CLOSEUP_BLESS=1 re-blesses",
            if same_size {
                "pixels differ".to_string()
            } else {
                format!(
                    "size {}x{} vs golden {}x{}",
                    actual.width, actual.height, golden.width, golden.height
                )
            },
            actual_path.display(),
            diff_path.display()
        );
    }
}

fn quantised(image: &Image) -> Image {
    let mut out = image.clone();
    for p in &mut out.pixels {
        for v in p.iter_mut() {
            *v = closeup::io::quantise8(*v) as f32 / 255.0;
        }
    }
    out
}

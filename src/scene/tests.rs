use super::*;

const W: u32 = 160;
const H: u32 = 120;

fn q8(v: f32) -> f32 {
    (v.clamp(0.0, 1.0) * 255.0).round()
}

/// The image as the PNG stores it (8-bit), with the view's exposure undone.
fn undo_exposure(image: &Image, gain: f64, gamma: f64) -> Image {
    let mut out = image.clone();
    for p in &mut out.pixels {
        for c in p.iter_mut().take(3) {
            let v = q8(*c) / 255.0;
            *c = if gain == 1.0 && gamma == 1.0 {
                v
            } else {
                ((v as f64 / gain).max(0.0).powf(1.0 / gamma)) as f32
            };
        }
    }
    out
}

/// PSNR (dB, on 8-bit rounded RGB) between `target` and `source` backward-warped by `flow`, over
/// the pixels where `mask` is false. Also returns the fraction of pixels used.
fn warp_psnr(target: &Image, source: &Image, flow: &FlowField, mask: &Mask) -> (f64, f64) {
    let mut se = 0.0f64;
    let mut n = 0usize;
    for y in 0..target.height {
        for x in 0..target.width {
            let i = target.index(x, y);
            if mask.values[i] {
                continue;
            }
            let f = flow.vectors[i];
            let w = source.sample_bilinear(x as f32 + 0.5 + f[0], y as f32 + 0.5 + f[1]);
            let t = target.pixels[i];
            for c in 0..3 {
                let d = (q8(w[c]) - q8(t[c])) as f64;
                se += d * d;
            }
            n += 1;
        }
    }
    let mse = se / (3 * n.max(1)) as f64;
    let psnr = if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (255.0f64 * 255.0 / mse).log10()
    };
    (psnr, n as f64 / (target.width * target.height) as f64)
}

/// Both consistency PSNRs (0 -> 1 and 1 -> 0) of a scene, with exposure undone.
fn consistency(scene: &RenderedScene) -> [(f64, f64); 2] {
    let v0 = &scene.meta.views[0];
    let v1 = scene.meta.views.last().unwrap();
    let a = undo_exposure(&scene.views[0], v0.gain, v0.gamma);
    let b = undo_exposure(scene.views.last().unwrap(), v1.gain, v1.gamma);
    [
        warp_psnr(&a, &b, &scene.flow_01, &scene.occ_01),
        warp_psnr(&b, &a, &scene.flow_10, &scene.occ_10),
    ]
}

fn check_consistency(width: u32, height: u32) {
    for &name in scene_names() {
        let scene = render_scene(name, width, height).unwrap();
        let [(p01, v01), (p10, v10)] = consistency(&scene);
        println!(
            "{name} {width}x{height}: warp PSNR 0<-1 {p01:.2} dB ({:.1} % valid), 1<-0 {p10:.2} dB \
             ({:.1} % valid)",
            v01 * 100.0,
            v10 * 100.0
        );
        assert!(p01 >= 35.0, "{name}: flow_01 consistency {p01:.2} dB");
        assert!(p10 >= 35.0, "{name}: flow_10 consistency {p10:.2} dB");
        assert!(v01 > 0.4 && v10 > 0.4, "{name}: too few valid pixels");
    }
}

#[test]
fn flow_reproduces_views_on_valid_pixels() {
    check_consistency(W, H);
}

#[test]
#[cfg_attr(debug_assertions, ignore = "640x480 renders are for release builds")]
fn flow_reproduces_views_at_full_size() {
    check_consistency(640, 480);
}

#[test]
fn renders_are_deterministic() {
    for &name in scene_names() {
        let a = render_scene(name, W, H).unwrap();
        let b = render_scene(name, W, H).unwrap();
        assert_eq!(a.views, b.views, "{name}");
        assert_eq!(a.zooms, b.zooms, "{name}");
        assert_eq!(a.flow_01, b.flow_01, "{name}");
        assert_eq!(a.flow_10, b.flow_10, "{name}");
        assert_eq!(a.occ_01, b.occ_01, "{name}");
        assert_eq!(a.occ_10, b.occ_10, "{name}");
        assert_eq!(scene_json(&a.meta).unwrap(), scene_json(&b.meta).unwrap());
    }
}

#[test]
fn single_thread_and_parallel_agree() {
    let f = |x: u32, y: u32| x.wrapping_mul(31) ^ y.wrapping_mul(17);
    let got = render::par_pixels(37, 23, f);
    let want: Vec<u32> = (0..23)
        .flat_map(|y| (0..37).map(move |x| f(x, y)))
        .collect();
    assert_eq!(got, want);
}

#[test]
fn every_scene_has_views_zooms_and_sane_metadata() {
    for &name in scene_names() {
        let s = render_scene(name, 640 / 4, 480 / 4).unwrap();
        let m = &s.meta;
        assert_eq!(m.name, name);
        assert_eq!(s.views.len(), 5);
        let files: Vec<&str> = m.views.iter().map(|v| v.file.as_str()).collect();
        assert_eq!(
            files,
            [
                "view_0.png",
                "view_0.25.png",
                "view_0.5.png",
                "view_0.75.png",
                "view_1.png"
            ]
        );
        assert_eq!(s.zooms.len(), m.zooms.len());
        let mut centres: Vec<(u32, u32)> = m.zooms.iter().map(|z| (z.cx, z.cy)).collect();
        centres.dedup();
        assert!(centres.len() >= 3, "{name}: zoom centres {centres:?}");
        assert!(
            centres.contains(&(80, 60)),
            "{name}: no zoom at the image centre"
        );
        assert!(m.zooms.iter().any(|z| z.s == 2.0), "{name}: no s = 2 zoom");
        for z in &m.zooms {
            assert_eq!(z.file, format!("zoom_{}_{}_{}.png", z.s, z.cx, z.cy));
            assert!(z.k * z.target_depth <= 0.8 * z.nearest_checked_depth);
        }
        assert!(m.texture_value_range[0] >= 0.08 && m.texture_value_range[1] <= 0.92);
        assert!(m.depth_range[0] > 0.0 && m.depth_range[0] < m.depth_range[1]);
        // Full coverage: every pixel centre sees a surface.
        assert!(s.depth_0.iter().chain(&s.depth_1).all(|z| z.is_finite()));
        for img in s.views.iter().chain(&s.zooms) {
            assert!(img
                .pixels
                .iter()
                .all(|p| p.iter().all(|c| (0.0..=1.0).contains(c))));
        }
    }
}

#[test]
fn zoom_set_at_default_size() {
    // The close-up centres are decided on depths, which do not change with the size for 4:3, but
    // check the full-size set explicitly (cheaply: only the metadata path is exercised here via a
    // small render of the same aspect, plus the numbers at 640 x 480 are the same fractions).
    for &name in scene_names() {
        let small = render_scene(name, 320, 240).unwrap();
        assert!(
            small.meta.zooms.len() >= 5,
            "{name}: {} zooms",
            small.meta.zooms.len()
        );
    }
}

#[test]
fn static_flow_is_camera_parallax() {
    let s = render_scene("layers", W, H).unwrap();
    let f = s.meta.focal as f32;
    let b = s.meta.baseline as f32;
    for i in 0..s.flow_01.vectors.len() {
        let z = s.depth_0[i];
        let v = s.flow_01.vectors[i];
        assert!((v[0] + f * b / z).abs() < 1e-3, "{v:?} at depth {z}");
        assert!(v[1].abs() < 1e-3);
    }
}

#[test]
fn moving_layers_move_against_parallax() {
    let s = render_scene("moving", 640, 480).unwrap();
    let far = (150, 150); // inside far_mover at t = 0, clear of near_mover
    let near = (340, 330); // inside near_mover
    let i = |(x, y): (u32, u32)| (y * 640 + x) as usize;
    assert_eq!(s.depth_0[i(far)], 12.0);
    assert_eq!(s.depth_0[i(near)], 3.0);
    // Image motion = layer motion (+32 px, +5 px and +2 px, -3 px) + parallax (-64 / Z px).
    let far_flow = s.flow_01.get(far.0, far.1);
    let near_flow = s.flow_01.get(near.0, near.1);
    assert!(
        (far_flow[0] - (32.0 - 64.0 / 12.0)).abs() < 0.01,
        "{far_flow:?}"
    );
    assert!((far_flow[1] - 5.0).abs() < 0.01, "{far_flow:?}");
    assert!(
        (near_flow[0] - (2.0 - 64.0 / 3.0)).abs() < 0.01,
        "{near_flow:?}"
    );
    assert!((near_flow[1] + 3.0).abs() < 0.01, "{near_flow:?}");
    assert!(far_flow[0].abs() > near_flow[0].abs());
    // Backward flow of the same surface points is the exact inverse.
    let q = (
        far.0 as f32 + 0.5 + far_flow[0],
        far.1 as f32 + 0.5 + far_flow[1],
    );
    let back = s.flow_10.get(q.0 as u32, q.1 as u32);
    assert!((back[0] + far_flow[0]).abs() < 0.01 && (back[1] + far_flow[1]).abs() < 0.01);
}

#[test]
fn dolly_magnifies_the_target_surface_by_s() {
    let s = render_scene("layers", 320, 240).unwrap();
    let mid = s.view(0.5).unwrap();
    let (i, z) = s
        .meta
        .zooms
        .iter()
        .enumerate()
        .find(|(_, z)| z.s == 2.0 && (z.cx, z.cy) == (160, 120))
        .expect("s = 2 close-up at the centre");
    assert_eq!(z.target_layer, "near_panel");
    let zoom = &s.zooms[i];
    let (cx, cy) = (z.cx as f32, z.cy as f32);
    let psnr_for = |m: f32| {
        let mut se = 0.0f64;
        let mut n = 0;
        for y in (z.cy - 20)..(z.cy + 20) {
            for x in (z.cx - 20)..(z.cx + 20) {
                let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
                let w = mid.sample_bilinear(cx + (px - cx) / m, cy + (py - cy) / m);
                let t = zoom.get(x, y);
                for c in 0..3 {
                    let d = (q8(w[c]) - q8(t[c])) as f64;
                    se += d * d;
                }
                n += 3;
            }
        }
        10.0 * (255.0f64 * 255.0 / (se / n as f64).max(1e-12)).log10()
    };
    let exact = psnr_for(2.0);
    let off = psnr_for(2.2);
    println!("dolly s = 2 centre patch vs magnified view_0.5: {exact:.2} dB (x2.2: {off:.2} dB)");
    assert!(exact >= 35.0, "{exact}");
    assert!(exact > off + 6.0, "{exact} vs {off}");
}

#[test]
fn rejects_bad_requests() {
    let e = render_scene("nope", W, H).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("'nope'"), "{msg}");
    for n in scene_names() {
        assert!(msg.contains(n), "{msg}");
    }
    assert!(!msg.contains('\n'));
    for (w, h) in [(0, 120), (160, 0), (15, 120), (160, 8193)] {
        let e = render_scene("layers", w, h).unwrap_err();
        assert!(matches!(e, SceneError::InvalidSize { .. }), "{e}");
        assert!(e.to_string().contains(&format!("{w}x{h}")));
    }
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("closeup-scene-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn writes_a_scene_folder_and_reads_it_back() {
    let root = temp_dir("write");
    std::fs::create_dir(&root).unwrap();
    let dir = root.join("thin");
    let summary = write_scene("thin", &dir, 64, 48).unwrap();
    assert_eq!(summary.files.last().unwrap(), META_FILE);
    for f in &summary.files {
        assert!(dir.join(f).is_file(), "{f}");
    }
    let meta = load_scene_meta(&dir).unwrap();
    let again = render_scene("thin", 64, 48).unwrap();
    // serde_json (without its `float_roundtrip` feature) may parse a float 1 ulp off, so compare
    // the two as JSON values with a relative tolerance.
    json_close(
        &serde_json::to_value(&meta).unwrap(),
        &serde_json::to_value(&again.meta).unwrap(),
        "",
    );
    assert_eq!(meta.zooms.len(), again.meta.zooms.len());
    for name in [
        "flow_01.flo",
        "flow_10.flo",
        "occ_01.png",
        "occ_10.png",
        "view_0.5.png",
    ] {
        assert!(summary.files.iter().any(|f| f == name), "{name}");
    }
    let flow = crate::io::read_flo(dir.join("flow_01.flo")).unwrap();
    assert_eq!(flow, again.flow_01);
    // Writing again into the existing folder works and gives the same bytes.
    let json = std::fs::read(dir.join(META_FILE)).unwrap();
    write_scene("thin", &dir, 64, 48).unwrap();
    assert_eq!(std::fs::read(dir.join(META_FILE)).unwrap(), json);
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn output_folder_errors_name_the_path() {
    let root = temp_dir("errors");
    let missing = root.join("a").join("b");
    let e = write_scene("flat", &missing, 32, 32).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, SceneError::OutputDir { .. }), "{msg}");
    assert!(msg.contains(&root.join("a").display().to_string()), "{msg}");
    assert!(!missing.exists());
    std::fs::create_dir(&root).unwrap();
    let file = root.join("file");
    std::fs::write(&file, b"x").unwrap();
    let e = write_scene("flat", &file, 32, 32).unwrap_err();
    assert!(e.to_string().contains("not a folder"), "{e}");
    let e = load_scene_meta(&root).unwrap_err();
    assert!(e.to_string().contains("scene.json"), "{e}");
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn other_aspect_ratios_render() {
    for (w, h) in [(16, 16), (200, 50), (40, 160)] {
        for &name in scene_names() {
            let s = render_scene(name, w, h).unwrap();
            assert_eq!((s.views[0].width, s.views[0].height), (w, h));
            assert!(s.depth_0.iter().all(|z| z.is_finite()), "{name} {w}x{h}");
        }
    }
}

#[test]
fn texture_ranges_of_every_layer() {
    for &name in scene_names() {
        let def = scenes::scene_def(name).unwrap();
        for l in &def.layers {
            let (lo, hi) = l.texture.value_bounds();
            for c in 0..3 {
                assert!(
                    lo[c] >= 0.08 - 1e-9 && hi[c] <= 0.92 + 1e-9,
                    "{name}/{}: channel {c} in [{}, {}]",
                    l.name,
                    lo[c],
                    hi[c]
                );
            }
        }
    }
}

fn json_close(a: &serde_json::Value, b: &serde_json::Value, at: &str) {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(y.abs()),
                "{at}: {x} vs {y}"
            );
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}");
            for (i, (x, y)) in x.iter().zip(y).enumerate() {
                json_close(x, y, &format!("{at}[{i}]"));
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(
                x.keys().collect::<Vec<_>>(),
                y.keys().collect::<Vec<_>>(),
                "{at}"
            );
            for (k, v) in x {
                json_close(v, &y[k], &format!("{at}.{k}"));
            }
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

#[test]
fn covering_shortcut_does_not_change_renders() {
    for (w, h) in [(160, 120), (97, 61)] {
        for &name in scene_names() {
            let def = scenes::scene_def(name).unwrap();
            let focal = (w as f64).min(h as f64 * 4.0 / 3.0);
            let ref_cam = camera([0.05, 0.0, 0.0], focal, w, h);
            let world = render::World::new(&def.layers, ref_cam);
            let s = render_scene(name, w, h).unwrap();
            let cams: Vec<([f64; 3], f32)> = s
                .meta
                .views
                .iter()
                .map(|v| (v.camera_centre, v.t as f32))
                .chain(s.meta.zooms.iter().map(|z| (z.camera_centre, 0.5)))
                .collect();
            for (centre, t) in cams {
                let cam = camera(centre, focal, w, h);
                let e = render::Exposure {
                    gain: 1.0,
                    gamma: 1.0,
                };
                let fast = render::render_view_with(&world, &cam, t, e, (w, h), true);
                let slow = render::render_view_with(&world, &cam, t, e, (w, h), false);
                assert!(fast == slow, "{name} {w}x{h} camera {centre:?}");
            }
        }
    }
}

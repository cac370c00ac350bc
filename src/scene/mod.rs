//! Synthetic ground-truth scenes (DESIGN §4).
//!
//! Textured planar layers are ray cast on the CPU with 4 x 4 supersampling from pinhole cameras
//! looking down +z. Views lie on a baseline along +x at t = 0, 0.25, 0.5, 0.75, 1 (camera centre
//! `t * baseline`; view 0 is image A, view 1 is image B). For each scene this module produces the
//! views, the exact flow both ways between views 0 and 1 with occlusion / validity masks, and
//! dolly-in close-ups from the t = 0.5 camera, plus a [`SceneMeta`] that records every parameter
//! (written as `scene.json`).
//!
//! Output is a pure function of (name, width, height): bit-identical run to run, whatever the
//! number of threads.
//!
//! ```no_run
//! let scene = closeup::scene::render_scene("layers", 640, 480).unwrap();
//! assert_eq!(scene.views.len(), 5);
//! closeup::scene::write_scene("layers", std::path::Path::new("out/layers"), 640, 480).unwrap();
//! ```

mod meta;
mod render;
mod scenes;
mod texture;

#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::{DVec3, Vec2, Vec3};

pub use meta::{
    Bounds, ExposureMeta, FlowMeta, LayerKind, LayerMeta, SceneMeta, ViewMeta, ZoomMeta,
    SCENE_FORMAT_VERSION,
};
pub use texture::{Pattern, TextureSpec};

use crate::io::IoError;
use crate::types::{FlowField, Image, Mask};
use render::{Camera, Exposure, World};

/// The views rendered on the baseline.
pub const VIEW_TIMES: [f64; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];
/// Smallest accepted side, in pixels.
pub const MIN_SIDE: u32 = 16;
/// Largest accepted side, in pixels.
pub const MAX_SIDE: u32 = 8192;
/// Name of the metadata file in a scene folder.
pub const META_FILE: &str = "scene.json";

/// A close-up is kept only if `k * target_depth <= ZOOM_DEPTH_MARGIN * nearest_checked_depth`.
const ZOOM_DEPTH_MARGIN: f64 = 0.8;

/// Why a scene could not be rendered, written or read. `Display` is one line.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("unknown scene '{name}' (valid scenes: {})", scene_names().join(", "))]
    UnknownScene { name: String },
    #[error(
        "invalid scene size {width}x{height}: each side must be between {MIN_SIDE} and {MAX_SIDE} pixels"
    )]
    InvalidSize { width: u32, height: u32 },
    #[error("output folder '{}': {reason}", path.display())]
    OutputDir { path: PathBuf, reason: String },
    #[error(transparent)]
    Io(#[from] IoError),
    #[error("scene metadata '{}': {reason}", path.display())]
    Meta { path: PathBuf, reason: String },
}

/// The names `render_scene` / `write_scene` accept, in a fixed order.
pub fn scene_names() -> &'static [&'static str] {
    scenes::NAMES
}

/// A rendered scene, in memory.
#[derive(Clone, Debug)]
pub struct RenderedScene {
    pub meta: SceneMeta,
    /// One image per entry of `meta.views` (same order: t = 0, 0.25, 0.5, 0.75, 1).
    pub views: Vec<Image>,
    pub flow_01: FlowField,
    pub flow_10: FlowField,
    /// The masks written to `occ_01.png` / `occ_10.png`: occluded or not reproducible by warping
    /// (see [`SceneMeta::occlusion_mask`]).
    pub occ_01: Mask,
    pub occ_10: Mask,
    /// Purely geometric occlusion (hidden in the other view or outside its frame), a subset of
    /// `occ_01` / `occ_10`; not written to the folder.
    pub geometric_occ_01: Mask,
    pub geometric_occ_10: Mask,
    /// Depth (Z, world units) at each pixel centre of view 0 and view 1.
    pub depth_0: Vec<f32>,
    pub depth_1: Vec<f32>,
    /// One image per entry of `meta.zooms`.
    pub zooms: Vec<Image>,
}

impl RenderedScene {
    /// The view at `t`, if it was rendered.
    pub fn view(&self, t: f64) -> Option<&Image> {
        self.meta
            .views
            .iter()
            .position(|v| (v.t - t).abs() < 1e-9)
            .map(|i| &self.views[i])
    }
}

/// What [`write_scene`] wrote.
#[derive(Clone, Debug)]
pub struct SceneSummary {
    pub name: String,
    pub dir: PathBuf,
    pub width: u32,
    pub height: u32,
    /// File names inside `dir`, in the order they were written (`scene.json` last).
    pub files: Vec<String>,
    /// Wall-clock seconds spent rendering (not written anywhere).
    pub render_seconds: f64,
}

fn check_request(name: &str, width: u32, height: u32) -> Result<scenes::SceneDef, SceneError> {
    let def = scenes::scene_def(name).ok_or_else(|| SceneError::UnknownScene {
        name: name.to_string(),
    })?;
    let ok = |s: u32| (MIN_SIDE..=MAX_SIDE).contains(&s);
    if !ok(width) || !ok(height) {
        return Err(SceneError::InvalidSize { width, height });
    }
    Ok(def)
}

fn exposure_at(def: &scenes::SceneDef, t: f64) -> (f64, f64) {
    (1.0 + t * (def.gain_1 - 1.0), 1.0 + t * (def.gamma_1 - 1.0))
}

fn camera(centre: [f64; 3], focal: f64, width: u32, height: u32) -> Camera {
    Camera {
        centre: Vec3::new(centre[0] as f32, centre[1] as f32, centre[2] as f32),
        focal: focal as f32,
        principal: Vec2::new(width as f32 / 2.0, height as f32 / 2.0),
    }
}

/// Renders scene `name` at `width x height` in memory.
pub fn render_scene(name: &str, width: u32, height: u32) -> Result<RenderedScene, SceneError> {
    let def = check_request(name, width, height)?;
    Ok(render_def(name, &def, width, height))
}

fn render_def(name: &str, def: &scenes::SceneDef, width: u32, height: u32) -> RenderedScene {
    let (wf, hf) = (width as f64, height as f64);
    let focal = wf.min(hf * 4.0 / 3.0);
    let principal = [wf / 2.0, hf / 2.0];
    let centre_at = |t: f64| [t * def.baseline, 0.0, 0.0];
    let mid_centre = centre_at(0.5);
    let world = World::new(&def.layers, camera(mid_centre, focal, width, height));

    // Views.
    let mut views = Vec::new();
    let mut view_meta = Vec::new();
    let mut info_0 = Vec::new();
    let mut info_1 = Vec::new();
    for &t in &VIEW_TIMES {
        let (gain, gamma) = exposure_at(def, t);
        let cam = camera(centre_at(t), focal, width, height);
        let exposure = Exposure {
            gain: gain as f32,
            gamma: gamma as f32,
        };
        let (image, info) = render::render_view(&world, &cam, t as f32, exposure, width, height);
        if t == 0.0 {
            info_0 = info;
        } else if t == 1.0 {
            info_1 = info;
        }
        views.push(image);
        view_meta.push(ViewMeta {
            t,
            file: format!("view_{t}.png"),
            camera_centre: centre_at(t),
            gain,
            gamma,
        });
    }

    // Flow both ways.
    let cam_0 = camera(centre_at(0.0), focal, width, height);
    let cam_1 = camera(centre_at(1.0), focal, width, height);
    let f01 = render::compute_flow(
        &world,
        (&cam_0, 0.0, &info_0),
        (&cam_1, 1.0, &info_1),
        width,
        height,
    );
    let f10 = render::compute_flow(
        &world,
        (&cam_1, 1.0, &info_1),
        (&cam_0, 0.0, &info_0),
        width,
        height,
    );

    // Close-ups from the middle camera.
    let cam_mid = camera(mid_centre, focal, width, height);
    let mid_hits = render::centre_hits(&world, &cam_mid, 0.5, width, height);
    let (mid_gain, mid_gamma) = exposure_at(def, 0.5);
    let mid_exposure = Exposure {
        gain: mid_gain as f32,
        gamma: mid_gamma as f32,
    };
    let mut zooms = Vec::new();
    let mut zoom_meta = Vec::new();
    let c_mid = DVec3::from(mid_centre);
    for fc in &def.zoom_centres {
        let cx = (fc[0] * wf).round() as u32;
        let cy = (fc[1] * hf).round() as u32;
        let dir = DVec3::new(
            (cx as f64 - principal[0]) / focal,
            (cy as f64 - principal[1]) / focal,
            1.0,
        );
        let Some((layer, z_p, p)) = render::cast_meta(&def.layers, c_mid, dir, 0.5) else {
            continue;
        };
        for &s in &def.zoom_scales {
            let k = 1.0 - 1.0 / s;
            let nearest = nearest_fronto_depth(def, &mid_hits, width, height, [cx, cy], s);
            if k * z_p > ZOOM_DEPTH_MARGIN * nearest {
                continue;
            }
            let centre = c_mid + (p - c_mid) * k;
            let cam = camera(centre.to_array(), focal, width, height);
            let (image, _) = render::render_view(&world, &cam, 0.5, mid_exposure, width, height);
            zooms.push(image);
            zoom_meta.push(ZoomMeta {
                s,
                cx,
                cy,
                t: 0.5,
                file: format!("zoom_{s}_{cx}_{cy}.png"),
                k,
                camera_centre: centre.to_array(),
                target_point: p.to_array(),
                target_depth: z_p,
                target_layer: def.layers[layer].name.clone(),
                nearest_checked_depth: nearest,
            });
        }
    }

    // Ranges.
    let (mut zmin, mut zmax) = (f64::INFINITY, 0.0f64);
    for &z in f01
        .depth
        .iter()
        .chain(f10.depth.iter())
        .chain(mid_hits.iter().map(|(z, _)| z))
    {
        if z.is_finite() {
            zmin = zmin.min(z as f64);
            zmax = zmax.max(z as f64);
        }
    }
    let (mut tlo, mut thi) = (1.0f64, 0.0f64);
    for l in &def.layers {
        let (lo, hi) = l.texture.value_bounds();
        for c in 0..3 {
            tlo = tlo.min(lo[c]);
            thi = thi.max(hi[c]);
        }
    }
    let round6 = |v: f64| (v * 1e6).round() / 1e6;

    let meta = SceneMeta {
        version: SCENE_FORMAT_VERSION,
        name: name.to_string(),
        description: def.description.to_string(),
        width,
        height,
        focal,
        principal_point: principal,
        coordinates: meta::text::COORDINATES.to_string(),
        camera_model: meta::text::CAMERA_MODEL.to_string(),
        baseline: def.baseline,
        baseline_direction: [1.0, 0.0, 0.0],
        supersampling: render::SUPERSAMPLING,
        views: view_meta,
        flow: FlowMeta {
            flow_01: "flow_01.flo".to_string(),
            flow_10: "flow_10.flo".to_string(),
            occ_01: "occ_01.png".to_string(),
            occ_10: "occ_10.png".to_string(),
            definition: meta::text::FLOW_DEFINITION.to_string(),
        },
        occlusion_mask: meta::text::OCCLUSION_MASK.to_string(),
        layers: def.layers.clone(),
        motion_model: meta::text::MOTION_MODEL.to_string(),
        exposure: ExposureMeta {
            model: meta::text::EXPOSURE_MODEL.to_string(),
            gain_0: 1.0,
            gamma_0: 1.0,
            gain_1: def.gain_1,
            gamma_1: def.gamma_1,
            interpolation: meta::text::EXPOSURE_INTERPOLATION.to_string(),
        },
        zooms: zoom_meta,
        zoom_model: meta::text::ZOOM_MODEL.to_string(),
        depth_range: [round6(zmin), round6(zmax)],
        parallax_range_px: [
            round6(focal * def.baseline / zmin),
            round6(focal * def.baseline / zmax),
        ],
        texture_band_limit: texture::band_limit_description(),
        texture_value_range: [round6(tlo), round6(thi)],
    };

    RenderedScene {
        meta,
        views,
        flow_01: f01.flow,
        flow_10: f10.flow,
        occ_01: f01.invalid,
        occ_10: f10.invalid,
        geometric_occ_01: f01.occluded,
        geometric_occ_10: f10.occluded,
        depth_0: f01.depth,
        depth_1: f10.depth,
        zooms,
    }
}

/// Nearest depth of a fronto-parallel layer among the middle view's pixel centres that plain
/// magnification by `s` about `c` keeps in the frame (infinity if there are none).
fn nearest_fronto_depth(
    def: &scenes::SceneDef,
    mid_hits: &[(f32, u16)],
    width: u32,
    height: u32,
    c: [u32; 2],
    s: f64,
) -> f64 {
    let (cx, cy) = (c[0] as f64, c[1] as f64);
    let (x0, x1) = (cx - cx / s, cx + (width as f64 - cx) / s);
    let (y0, y1) = (cy - cy / s, cy + (height as f64 - cy) / s);
    let mut nearest = f64::INFINITY;
    for y in 0..height {
        let py = y as f64 + 0.5;
        if py < y0 || py > y1 {
            continue;
        }
        for x in 0..width {
            let px = x as f64 + 0.5;
            if px < x0 || px > x1 {
                continue;
            }
            let (z, layer) = mid_hits[(y * width + x) as usize];
            if layer != render::NO_LAYER
                && def.layers[layer as usize].kind == LayerKind::FrontoParallel
            {
                nearest = nearest.min(z as f64);
            }
        }
    }
    nearest
}

/// Makes sure `dir` is a folder: creates it if missing, but not its parents.
fn prepare_dir(dir: &Path) -> Result<(), SceneError> {
    let err = |reason: String| SceneError::OutputDir {
        path: dir.to_path_buf(),
        reason,
    };
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => Ok(()),
        Ok(_) => Err(err("exists and is not a folder".to_string())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            let parent = match dir.parent() {
                Some(p) if !p.as_os_str().is_empty() => p,
                _ => Path::new("."),
            };
            if !parent.is_dir() {
                return Err(err(format!(
                    "parent folder '{}' does not exist",
                    parent.display()
                )));
            }
            std::fs::create_dir(dir).map_err(|e| err(os_message(&e)))
        }
        Err(e) => Err(err(os_message(&e))),
    }
}

fn os_message(e: &std::io::Error) -> String {
    let s = e.to_string();
    match s.rfind(" (os error ") {
        Some(i) if s.ends_with(')') => s[..i].to_string(),
        _ => s,
    }
}

/// Renders scene `name` at `width x height` and writes its folder (layout in DESIGN §4): the
/// views, `flow_01.flo`, `flow_10.flo`, `occ_01.png`, `occ_10.png`, the close-ups and, last,
/// `scene.json`. `dir` is created if missing (its parent must exist). Every file is written
/// atomically.
pub fn write_scene(
    name: &str,
    dir: &Path,
    width: u32,
    height: u32,
) -> Result<SceneSummary, SceneError> {
    let def = check_request(name, width, height)?;
    prepare_dir(dir)?;
    let start = Instant::now();
    let scene = render_def(name, &def, width, height);
    let render_seconds = start.elapsed().as_secs_f64();
    let json = scene_json(&scene.meta)?;

    let mut files = Vec::new();
    for (v, image) in scene.meta.views.iter().zip(&scene.views) {
        crate::io::write_png(dir.join(&v.file), image)?;
        files.push(v.file.clone());
    }
    let f = &scene.meta.flow;
    crate::io::write_flo(dir.join(&f.flow_01), &scene.flow_01)?;
    crate::io::write_flo(dir.join(&f.flow_10), &scene.flow_10)?;
    crate::io::write_mask_png(dir.join(&f.occ_01), &scene.occ_01)?;
    crate::io::write_mask_png(dir.join(&f.occ_10), &scene.occ_10)?;
    files.extend([&f.flow_01, &f.flow_10, &f.occ_01, &f.occ_10].map(|s| s.clone()));
    for (z, image) in scene.meta.zooms.iter().zip(&scene.zooms) {
        crate::io::write_png(dir.join(&z.file), image)?;
        files.push(z.file.clone());
    }
    crate::io::write_bytes_atomic(dir.join(META_FILE), json.as_bytes())?;
    files.push(META_FILE.to_string());

    Ok(SceneSummary {
        name: name.to_string(),
        dir: dir.to_path_buf(),
        width,
        height,
        files,
        render_seconds,
    })
}

/// `scene.json` text for `meta` (pretty, fields in struct order, trailing newline).
pub fn scene_json(meta: &SceneMeta) -> Result<String, SceneError> {
    let mut s = serde_json::to_string_pretty(meta).map_err(|e| SceneError::Meta {
        path: PathBuf::from(META_FILE),
        reason: e.to_string(),
    })?;
    s.push('\n');
    Ok(s)
}

/// Reads `DIR/scene.json` back.
pub fn load_scene_meta(dir: &Path) -> Result<SceneMeta, SceneError> {
    let path = dir.join(META_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| SceneError::Meta {
        path: path.clone(),
        reason: os_message(&e),
    })?;
    let meta: SceneMeta = serde_json::from_str(&text).map_err(|e| SceneError::Meta {
        path: path.clone(),
        reason: format!("not a valid scene.json: {e}"),
    })?;
    if meta.version != SCENE_FORMAT_VERSION {
        return Err(SceneError::Meta {
            path,
            reason: format!(
                "format version {} (this build reads version {SCENE_FORMAT_VERSION})",
                meta.version
            ),
        });
    }
    Ok(meta)
}

//! The `scene.json` schema: every parameter a scene was rendered with.
//!
//! Field order is the struct order (serde derives), so the file is byte-identical run to run.

use serde::{Deserialize, Serialize};

use super::texture::TextureSpec;

/// Version of the scene folder format; bumped when the layout or the meaning of a field changes.
pub const SCENE_FORMAT_VERSION: u32 = 1;

/// Everything `scene.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneMeta {
    pub version: u32,
    pub name: String,
    pub description: String,
    pub width: u32,
    pub height: u32,
    /// Focal length in pixels (`min(width, 4 height / 3)`, so a 4:3 frame sees the same scene at
    /// any size).
    pub focal: f64,
    /// Principal point in pixel coordinates (the image centre).
    pub principal_point: [f64; 2],
    pub coordinates: String,
    pub camera_model: String,
    /// Distance between the view-0 and view-1 camera centres (world units).
    pub baseline: f64,
    pub baseline_direction: [f64; 3],
    /// Supersamples per pixel side (a fixed `n x n` stratified grid at `(i + 0.5) / n`).
    pub supersampling: u32,
    pub views: Vec<ViewMeta>,
    pub flow: FlowMeta,
    /// What `true` (white) means in `occ_01.png` / `occ_10.png`.
    pub occlusion_mask: String,
    pub layers: Vec<LayerMeta>,
    pub motion_model: String,
    pub exposure: ExposureMeta,
    pub zooms: Vec<ZoomMeta>,
    pub zoom_model: String,
    /// Smallest and largest depth (Z from the camera plane, world units) over the pixel centres of
    /// views 0, 0.5 and 1.
    pub depth_range: [f64; 2],
    /// `focal * baseline / depth` for the two ends of `depth_range`: the camera-parallax range in
    /// pixels (largest first), not counting layer motion.
    pub parallax_range_px: [f64; 2],
    pub texture_band_limit: String,
    /// Every texture value lies in this range per channel before the exposure is applied.
    pub texture_value_range: [f64; 2],
}

impl SceneMeta {
    /// The view rendered at `t`, if there is one.
    pub fn view(&self, t: f64) -> Option<&ViewMeta> {
        self.views.iter().find(|v| (v.t - t).abs() < 1e-9)
    }
}

/// One rendered view on the baseline.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ViewMeta {
    pub t: f64,
    pub file: String,
    /// Camera centre `t * baseline * baseline_direction`.
    pub camera_centre: [f64; 3],
    /// Exposure of this view: `value' = gain * value^gamma`.
    pub gain: f64,
    pub gamma: f64,
}

/// The ground-truth flow and occlusion files.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FlowMeta {
    pub flow_01: String,
    pub flow_10: String,
    pub occ_01: String,
    pub occ_10: String,
    pub definition: String,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LayerKind {
    /// A plane `Z = depth`, parallel to the image plane.
    FrontoParallel,
    /// Any other plane (a floor, a side wall).
    Slanted,
}

/// The extent of a layer in its plane coordinates `(u, v)` (world units from `origin` along
/// `axis_u`, `axis_v`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Bounds {
    Infinite,
    Rect {
        u_min: f64,
        u_max: f64,
        v_min: f64,
        v_max: f64,
    },
    /// Points within `half_width` of the segment `start`–`end` (a wire).
    Strip {
        start: [f64; 2],
        end: [f64; 2],
        half_width: f64,
    },
}

/// One textured planar layer. Its position at time `t` is `origin + t * motion`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LayerMeta {
    pub name: String,
    pub kind: LayerKind,
    /// For fronto-parallel layers: Z of the plane (constant; motion is in x and y only).
    pub depth: Option<f64>,
    /// Plane origin at t = 0 (world).
    pub origin: [f64; 3],
    pub axis_u: [f64; 3],
    pub axis_v: [f64; 3],
    /// Unit normal, facing the cameras.
    pub normal: [f64; 3],
    pub bounds: Bounds,
    /// World displacement from t = 0 to t = 1 (zero for static layers).
    pub motion: [f64; 3],
    pub texture: TextureSpec,
}

/// Exposure of each view: `value' = gain(t) * value^gamma(t)` on R, G, B.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExposureMeta {
    pub model: String,
    pub gain_0: f64,
    pub gamma_0: f64,
    pub gain_1: f64,
    pub gamma_1: f64,
    pub interpolation: String,
}

/// One dolly-in close-up.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ZoomMeta {
    /// Magnification at the depth of the surface under the centre.
    pub s: f64,
    /// Centre in pixel coordinates of the t = 0.5 view (integers, so file names are clean).
    pub cx: u32,
    pub cy: u32,
    pub t: f64,
    pub file: String,
    /// `1 - 1/s`: the fraction of the way the camera moves towards `target_point`.
    pub k: f64,
    pub camera_centre: [f64; 3],
    /// The surface point under `(cx, cy)` seen from the t = 0.5 camera.
    pub target_point: [f64; 3],
    pub target_depth: f64,
    pub target_layer: String,
    /// Nearest depth of a fronto-parallel layer within the region of the t = 0.5 view that plain
    /// magnification by `s` about the centre would show; `k * target_depth` is at most 0.8 of it.
    pub nearest_checked_depth: f64,
}

/// Human-readable descriptions that go into `scene.json`.
pub(crate) mod text {
    pub const COORDINATES: &str = "pixel (i, j) has its centre at (i + 0.5, j + 0.5); (0, 0) is \
        the top-left corner; world x right, y down, z forward (the viewing direction)";
    pub const CAMERA_MODEL: &str = "pinhole, no rotation, looking down +z: a point X seen from \
        centre C projects to principal_point + focal * (X - C).xy / (X - C).z";
    pub const FLOW_DEFINITION: &str = "flow_01(p) = position in view 1 of the surface point seen \
        at pixel centre p of view 0 (moved with its layer from t = 0 to t = 1) minus p; flow_10 \
        likewise from view 1 to view 0; defined for every pixel, occluded ones included";
    pub const OCCLUSION_MASK: &str = "white (true) = occluded or not reproducible by warping: the \
        surface point at the pixel centre is hidden in the other view (its ray from the other \
        camera hits another layer first) or projects outside the other frame, or the pixel's \
        supersamples straddle more than one surface (mixed pixel), or the projected position has \
        a bilinear neighbour (the 2x2 pixels around it, which must all lie inside the frame) that \
        is mixed or shows another layer. Black (false) pixels satisfy \
        view_0(p) = view_1.sample_bilinear(p + flow_01(p)) up to resampling and quantisation \
        (after undoing the exposure)";
    pub const MOTION_MODEL: &str = "layer position at time t = origin + t * motion; the view at t \
        uses camera centre t * baseline and layer positions at time t; close-ups use t = 0.5";
    pub const EXPOSURE_MODEL: &str = "value' = gain * value^gamma on R, G and B of each view, \
        applied after supersampling; alpha is 1";
    pub const EXPOSURE_INTERPOLATION: &str = "gain(t) = gain_0 + t (gain_1 - gain_0), gamma(t) = \
        gamma_0 + t (gamma_1 - gamma_0)";
    pub const ZOOM_MODEL: &str = "dolly-in from the t = 0.5 camera C towards the surface point P \
        under image position c: centre C + k (P - C) with k = 1 - 1/s, same orientation and \
        focal, layers at t = 0.5, exposure of t = 0.5. A surface at depth Z (from C) is magnified \
        about c by Z / (Z - k Z_P), exactly s at P's depth. Slanted infinite planes (floors, side \
        walls) may partly pass behind the moved camera; the camera never crosses a surface since \
        it moves along the unobstructed ray towards P";
}

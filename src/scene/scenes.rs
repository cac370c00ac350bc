//! The scene catalogue.
//!
//! Geometry is in world units and does not depend on the image size; the focal length in pixels
//! is `min(width, 4 height / 3)`, so a 4:3 frame of any size sees the same picture (and flow in
//! pixels scales with the width). Layer rectangles are designed in normalised image coordinates
//! of the t = 0.5 camera, `((x - C.x) / Z, y / Z)`: the 4:3 frame spans [-0.5, 0.5] x
//! [-0.375, 0.375]. Sizes "in px" below mean pixels of the 640 x 480 render.

use super::meta::{Bounds, LayerKind, LayerMeta};
use super::texture::{Pattern, TextureSpec};

/// Every scene, in a fixed order.
pub(crate) const NAMES: &[&str] = &["layers", "floor", "thin", "flat", "exposure", "moving"];

/// Distance between the camera centres of view 0 and view 1 (along +x).
const BASELINE: f64 = 0.1;
/// x of the t = 0.5 camera.
const MID_X: f64 = BASELINE / 2.0;
/// Focal length of the 640-wide render, for sizes given in its pixels.
const F640: f64 = 640.0;

/// A scene before rendering.
pub(crate) struct SceneDef {
    pub description: &'static str,
    pub baseline: f64,
    pub layers: Vec<LayerMeta>,
    /// Exposure of view 1 (view 0 has gain 1, gamma 1).
    pub gain_1: f64,
    pub gamma_1: f64,
    /// Close-up centres as fractions of (width, height), rounded to whole pixels.
    pub zoom_centres: Vec<[f64; 2]>,
    pub zoom_scales: Vec<f64>,
}

pub(crate) fn scene_def(name: &str) -> Option<SceneDef> {
    match name {
        "layers" => Some(layers()),
        "floor" => Some(floor()),
        "thin" => Some(thin()),
        "flat" => Some(flat()),
        "exposure" => Some(exposure()),
        "moving" => Some(moving()),
        _ => None,
    }
}

#[allow(clippy::too_many_arguments)]
fn tex(
    seed: u32,
    base: [f64; 3],
    a: [f64; 3],
    b: [f64; 3],
    cell: f64,
    octaves: u32,
    pattern: Pattern,
    pattern_colour: [f64; 3],
) -> TextureSpec {
    TextureSpec {
        seed,
        base,
        noise_cell: cell,
        noise_octaves: octaves,
        noise_gain: 0.65,
        noise_colour_a: a,
        noise_colour_b: b,
        pattern,
        pattern_colour,
    }
}

/// A faint texture: a nearly uniform colour with about ±1.5 8-bit levels of noise.
fn faint(seed: u32, base: [f64; 3], cell: f64) -> TextureSpec {
    tex(
        seed,
        base,
        [0.004, 0.004, 0.004],
        [0.002, 0.0015, 0.0025],
        cell,
        3,
        Pattern::None,
        [0.0; 3],
    )
}

/// A fronto-parallel rectangle at depth `z`, spanning normalised image coordinates `u` x `v` of
/// the t = 0.5 camera at its t = 0.5 position.
fn rect(name: &str, z: f64, u: [f64; 2], v: [f64; 2], texture: TextureSpec) -> LayerMeta {
    LayerMeta {
        name: name.to_string(),
        kind: LayerKind::FrontoParallel,
        depth: Some(z),
        origin: [0.0, 0.0, z],
        axis_u: [1.0, 0.0, 0.0],
        axis_v: [0.0, 1.0, 0.0],
        normal: [0.0, 0.0, -1.0],
        bounds: Bounds::Rect {
            u_min: MID_X + u[0] * z,
            u_max: MID_X + u[1] * z,
            v_min: v[0] * z,
            v_max: v[1] * z,
        },
        motion: [0.0; 3],
        texture,
    }
}

/// An infinite fronto-parallel plane at depth `z`.
fn wall(name: &str, z: f64, texture: TextureSpec) -> LayerMeta {
    LayerMeta {
        bounds: Bounds::Infinite,
        ..rect(name, z, [0.0, 0.0], [0.0, 0.0], texture)
    }
}

/// A vertical pole at depth `z`, centred on normalised `u`, `width_px` wide, spanning `v`.
fn pole(name: &str, z: f64, u: f64, width_px: f64, v: [f64; 2], texture: TextureSpec) -> LayerMeta {
    let half = width_px / F640 / 2.0;
    rect(name, z, [u - half, u + half], v, texture)
}

/// A straight wire at depth `z` between normalised points `a` and `b`, `width_px` thick.
fn wire(
    name: &str,
    z: f64,
    a: [f64; 2],
    b: [f64; 2],
    width_px: f64,
    texture: TextureSpec,
) -> LayerMeta {
    LayerMeta {
        bounds: Bounds::Strip {
            start: [MID_X + a[0] * z, a[1] * z],
            end: [MID_X + b[0] * z, b[1] * z],
            half_width: width_px / F640 * z / 2.0,
        },
        ..rect(name, z, [0.0, 0.0], [0.0, 0.0], texture)
    }
}

/// Gives a fronto-parallel layer a motion of `(dx_px, dy_px)` image pixels (at 640 wide) between
/// t = 0 and t = 1, keeping its t = 0.5 position.
fn moving_layer(mut layer: LayerMeta, dx_px: f64, dy_px: f64) -> LayerMeta {
    let z = layer.origin[2];
    let m = [dx_px * z / F640, dy_px * z / F640, 0.0];
    layer.motion = m;
    layer.origin = [-0.5 * m[0], -0.5 * m[1], z];
    layer
}

fn layer_set() -> Vec<LayerMeta> {
    vec![
        wall(
            "background",
            20.0,
            tex(
                101,
                [0.45, 0.5, 0.42],
                [0.16, 0.13, 0.1],
                [0.06, 0.09, 0.14],
                2.0,
                5,
                Pattern::None,
                [0.0; 3],
            ),
        ),
        rect(
            "far_panel",
            10.0,
            [-0.46, 0.06],
            [-0.32, 0.18],
            tex(
                102,
                [0.62, 0.46, 0.32],
                [0.14, 0.11, 0.07],
                [0.05, 0.08, 0.1],
                1.0,
                5,
                Pattern::Stripes {
                    period: 0.6,
                    angle_deg: 30.0,
                },
                [0.08, 0.06, 0.05],
            ),
        ),
        rect(
            "mid_panel",
            5.0,
            [-0.08, 0.42],
            [-0.34, 0.08],
            tex(
                103,
                [0.36, 0.52, 0.6],
                [0.1, 0.08, 0.1],
                [0.06, 0.1, 0.05],
                0.5,
                5,
                Pattern::Checker { period: 0.35 },
                [0.12, 0.1, 0.09],
            ),
        ),
        rect(
            "post",
            3.4,
            [0.3, 0.37],
            [-0.5, 0.28],
            tex(
                104,
                [0.7, 0.66, 0.52],
                [0.08, 0.07, 0.08],
                [0.04, 0.05, 0.03],
                0.25,
                4,
                Pattern::Stripes {
                    period: 0.08,
                    angle_deg: 90.0,
                },
                [0.1, 0.1, 0.08],
            ),
        ),
        rect(
            "near_panel",
            2.4,
            [-0.3, 0.1],
            [-0.2, 0.26],
            tex(
                105,
                [0.55, 0.36, 0.43],
                [0.18, 0.11, 0.1],
                [0.05, 0.1, 0.13],
                0.2,
                5,
                Pattern::Checker { period: 0.12 },
                [0.06, 0.05, 0.06],
            ),
        ),
    ]
}

const SCALES: [f64; 2] = [1.5, 2.0];

fn layers() -> SceneDef {
    SceneDef {
        description: "four fronto-parallel textured panels at depths 10, 5, 3.4 and 2.4 over a \
            background at 20 (parallax about 3 to 27 px at 640 wide), with strong occlusion",
        baseline: BASELINE,
        layers: layer_set(),
        gain_1: 1.0,
        gamma_1: 1.0,
        zoom_centres: vec![[0.5, 0.5], [0.3, 0.35], [0.72, 0.4]],
        zoom_scales: SCALES.to_vec(),
    }
}

fn exposure() -> SceneDef {
    SceneDef {
        description: "the layers scene with a different exposure in view 1: gain 0.75, gamma \
            1.25 (value' = gain * value^gamma)",
        gain_1: 0.75,
        gamma_1: 1.25,
        ..layers()
    }
}

fn floor() -> SceneDef {
    let floor = LayerMeta {
        name: "floor".to_string(),
        kind: LayerKind::Slanted,
        depth: None,
        origin: [0.0, 1.0, 0.0],
        axis_u: [1.0, 0.0, 0.0],
        axis_v: [0.0, 0.0, 1.0],
        normal: [0.0, -1.0, 0.0],
        bounds: Bounds::Infinite,
        motion: [0.0; 3],
        texture: tex(
            201,
            [0.55, 0.46, 0.36],
            [0.14, 0.1, 0.08],
            [0.05, 0.08, 0.1],
            1.0,
            5,
            Pattern::Checker { period: 0.5 },
            [0.12, 0.1, 0.08],
        ),
    };
    let side = LayerMeta {
        name: "left_wall".to_string(),
        kind: LayerKind::Slanted,
        depth: None,
        origin: [-1.6, 0.0, 0.0],
        axis_u: [0.0, 0.0, 1.0],
        axis_v: [0.0, 1.0, 0.0],
        normal: [1.0, 0.0, 0.0],
        bounds: Bounds::Infinite,
        motion: [0.0; 3],
        texture: tex(
            202,
            [0.4, 0.5, 0.56],
            [0.12, 0.1, 0.12],
            [0.08, 0.06, 0.04],
            0.8,
            5,
            Pattern::Stripes {
                period: 0.6,
                angle_deg: 0.0,
            },
            [0.08, 0.08, 0.1],
        ),
    };
    let back = wall(
        "back_wall",
        12.0,
        tex(
            203,
            [0.6, 0.58, 0.5],
            [0.15, 0.12, 0.1],
            [0.06, 0.08, 0.12],
            1.5,
            5,
            Pattern::Checker { period: 0.8 },
            [0.08, 0.08, 0.07],
        ),
    );
    SceneDef {
        description: "continuous depth: a ground plane 1 unit below the cameras receding \
            towards the horizon, a receding left side wall and a back wall at depth 12 (no holes)",
        baseline: BASELINE,
        layers: vec![floor, side, back],
        gain_1: 1.0,
        gamma_1: 1.0,
        zoom_centres: vec![[0.5, 0.5], [0.3, 0.35], [0.6, 0.8]],
        zoom_scales: SCALES.to_vec(),
    }
}

fn thin() -> SceneDef {
    let dark = |seed| {
        tex(
            seed,
            [0.2, 0.18, 0.16],
            [0.04, 0.035, 0.03],
            [0.02, 0.02, 0.03],
            0.1,
            3,
            Pattern::None,
            [0.0; 3],
        )
    };
    let light = |seed| {
        tex(
            seed,
            [0.84, 0.8, 0.34],
            [0.04, 0.05, 0.08],
            [0.03, 0.03, 0.05],
            0.1,
            3,
            Pattern::None,
            [0.0; 3],
        )
    };
    let layers = vec![
        wall(
            "background",
            4.5,
            tex(
                301,
                [0.5, 0.5, 0.5],
                [0.22, 0.18, 0.14],
                [0.1, 0.14, 0.2],
                0.35,
                5,
                Pattern::Checker { period: 0.2 },
                [0.06, 0.06, 0.05],
            ),
        ),
        pole("pole_1", 2.9, -0.33, 3.0, [-0.5, 0.5], dark(302)),
        pole("pole_2", 3.2, -0.12, 2.0, [-0.25, 0.5], dark(303)),
        pole("pole_3", 3.0, 0.08, 4.0, [-0.5, 0.5], dark(304)),
        pole("pole_4", 3.5, 0.3, 2.5, [-0.5, 0.5], dark(305)),
        wire("wire_1", 3.1, [-0.6, -0.2], [0.6, -0.12], 2.0, light(306)),
        wire("wire_2", 3.3, [-0.6, 0.05], [0.6, 0.22], 3.0, light(307)),
        wire("wire_3", 2.95, [-0.2, -0.5], [0.45, 0.5], 2.0, light(308)),
    ];
    SceneDef {
        description: "poles (2 to 4 px wide at 640) and wires (2 to 3 px) at depths 2.9 to 3.5 \
            in front of a strongly textured background at 4.5",
        baseline: BASELINE,
        layers,
        gain_1: 1.0,
        gamma_1: 1.0,
        zoom_centres: vec![[0.5, 0.5], [0.3, 0.35], [0.65, 0.6]],
        zoom_scales: SCALES.to_vec(),
    }
}

fn flat() -> SceneDef {
    let layers = vec![
        wall("background", 8.0, faint(401, [0.62, 0.64, 0.66], 2.0)),
        rect(
            "faint_panel",
            4.0,
            [-0.42, 0.18],
            [-0.3, 0.3],
            faint(402, [0.78, 0.72, 0.6], 1.0),
        ),
        rect(
            "faint_near_panel",
            2.7,
            [-0.36, -0.04],
            [0.1, 0.34],
            faint(403, [0.3, 0.36, 0.42], 0.5),
        ),
        rect(
            "textured_panel",
            3.2,
            [0.06, 0.34],
            [-0.12, 0.22],
            tex(
                404,
                [0.5, 0.42, 0.4],
                [0.2, 0.15, 0.1],
                [0.08, 0.12, 0.14],
                0.25,
                5,
                Pattern::Checker { period: 0.15 },
                [0.06, 0.05, 0.05],
            ),
        ),
        rect(
            "textured_far_panel",
            6.0,
            [0.22, 0.46],
            [-0.34, -0.1],
            tex(
                405,
                [0.42, 0.5, 0.38],
                [0.16, 0.14, 0.12],
                [0.06, 0.08, 0.1],
                0.5,
                5,
                Pattern::Stripes {
                    period: 0.3,
                    angle_deg: 60.0,
                },
                [0.08, 0.08, 0.06],
            ),
        ),
    ];
    SceneDef {
        description: "large almost uniform areas (texture about ±1.5 8-bit levels) at depths 8, \
            4 and 2.7 mixed with two textured panels at 3.2 and 6",
        baseline: BASELINE,
        layers,
        gain_1: 1.0,
        gamma_1: 1.0,
        zoom_centres: vec![[0.5, 0.5], [0.3, 0.35], [0.7, 0.55]],
        zoom_scales: SCALES.to_vec(),
    }
}

fn moving() -> SceneDef {
    let layers = vec![
        wall(
            "background",
            20.0,
            tex(
                601,
                [0.48, 0.46, 0.5],
                [0.15, 0.12, 0.1],
                [0.06, 0.1, 0.14],
                2.0,
                5,
                Pattern::None,
                [0.0; 3],
            ),
        ),
        moving_layer(
            rect(
                "far_mover",
                12.0,
                [-0.34, 0.02],
                [-0.3, 0.12],
                tex(
                    602,
                    [0.64, 0.5, 0.32],
                    [0.14, 0.1, 0.08],
                    [0.05, 0.08, 0.1],
                    1.2,
                    5,
                    Pattern::Stripes {
                        period: 0.7,
                        angle_deg: 45.0,
                    },
                    [0.08, 0.06, 0.05],
                ),
            ),
            32.0,
            5.0,
        ),
        moving_layer(
            rect(
                "mid_mover",
                6.0,
                [0.14, 0.42],
                [-0.33, 0.04],
                tex(
                    603,
                    [0.34, 0.5, 0.62],
                    [0.1, 0.1, 0.1],
                    [0.06, 0.08, 0.05],
                    0.6,
                    5,
                    Pattern::Checker { period: 0.4 },
                    [0.1, 0.09, 0.08],
                ),
            ),
            6.0,
            -4.0,
        ),
        moving_layer(
            rect(
                "near_mover",
                3.0,
                [-0.16, 0.2],
                [-0.08, 0.3],
                tex(
                    604,
                    [0.56, 0.38, 0.46],
                    [0.18, 0.1, 0.1],
                    [0.05, 0.1, 0.12],
                    0.25,
                    5,
                    Pattern::Checker { period: 0.15 },
                    [0.06, 0.05, 0.06],
                ),
            ),
            2.0,
            -3.0,
        ),
    ];
    SceneDef {
        description: "independently moving layers: a far layer (depth 12) moving +32 px, +5 px \
            between t = 0 and 1, a mid layer (6) moving +6, -4 px and a near layer (3) moving +2, \
            -3 px (at 640 wide), on top of camera parallax, over a static background at 20; the \
            far layer's image motion exceeds the near one's, and the near layer occludes it",
        baseline: BASELINE,
        layers,
        gain_1: 1.0,
        gamma_1: 1.0,
        zoom_centres: vec![[0.5, 0.5], [0.42, 0.6], [0.75, 0.3]],
        zoom_scales: SCALES.to_vec(),
    }
}

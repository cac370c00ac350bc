//! The standard Middlebury flow visualisation (Baker et al., `colorcode.cpp` of the Middlebury
//! flow-code), so that our `--viz` images read like every flow paper's figures: hue is the
//! direction, saturation the magnitude, white is zero motion.

use crate::types::{FlowField, Image};

// Segment lengths of the colour wheel, chosen by Baker et al. to be perceptually even.
const RY: usize = 15;
const YG: usize = 6;
const GC: usize = 4;
const CB: usize = 11;
const BM: usize = 13;
const MR: usize = 6;
const NCOLS: usize = RY + YG + GC + CB + BM + MR;

/// The 55-colour Middlebury wheel as 8-bit RGB: red → yellow → green → cyan → blue → magenta →
/// red, each ramp `floor(255 * i / n)` as in the reference code.
pub fn flow_colour_wheel() -> [[u8; 3]; NCOLS] {
    let ramp = |i: usize, n: usize| (255 * i / n) as u8;
    let mut wheel = [[0u8; 3]; NCOLS];
    let mut k = 0;
    for i in 0..RY {
        wheel[k] = [255, ramp(i, RY), 0];
        k += 1;
    }
    for i in 0..YG {
        wheel[k] = [255 - ramp(i, YG), 255, 0];
        k += 1;
    }
    for i in 0..GC {
        wheel[k] = [0, 255, ramp(i, GC)];
        k += 1;
    }
    for i in 0..CB {
        wheel[k] = [0, 255 - ramp(i, CB), 255];
        k += 1;
    }
    for i in 0..BM {
        wheel[k] = [ramp(i, BM), 0, 255];
        k += 1;
    }
    for i in 0..MR {
        wheel[k] = [255, 0, 255 - ramp(i, MR)];
        k += 1;
    }
    wheel
}

/// Colours a flow field with the Middlebury wheel.
///
/// Vectors are divided by `max_magnitude`, or when `None` by the largest valid magnitude in the
/// field, as Middlebury's `color_flow` does (`flow_vis` adds 1e-5 to it; we do not). A zero or
/// invalid normaliser is replaced by 1, so a zero field is white. Normalised
/// magnitudes above 1 (possible only with an explicit `max_magnitude`) keep their hue at full
/// saturation, dimmed by 0.75, as in the reference. Non-finite vectors and Middlebury
/// unknown-flow markers are black. Each channel is `floor(255 * c) / 255`, so a PNG written from
/// the result has exactly the bytes of the reference (verified against its numpy port on a grid of
/// vectors). Alpha is 1.
pub fn flow_to_colour(flow: &FlowField, max_magnitude: Option<f32>) -> Image {
    let valid = |[u, v]: [f32; 2]| {
        u.is_finite()
            && v.is_finite()
            && u.abs() <= super::FLO_UNKNOWN_THRESHOLD
            && v.abs() <= super::FLO_UNKNOWN_THRESHOLD
    };
    let max_rad = match max_magnitude {
        Some(m) => m as f64,
        None => flow
            .vectors
            .iter()
            .filter(|&&uv| valid(uv))
            .map(|&[u, v]| ((u as f64).powi(2) + (v as f64).powi(2)).sqrt())
            .fold(0.0, f64::max),
    };
    let max_rad = if max_rad.is_finite() && max_rad > 0.0 {
        max_rad
    } else {
        1.0
    };

    let wheel = flow_colour_wheel();
    let pixels = flow
        .vectors
        .iter()
        .map(|&uv| {
            if !valid(uv) {
                return [0.0, 0.0, 0.0, 1.0];
            }
            let (u, v) = (uv[0] as f64 / max_rad, uv[1] as f64 / max_rad);
            let rgb = wheel_colour(&wheel, u, v);
            [rgb[0], rgb[1], rgb[2], 1.0]
        })
        .collect();
    Image {
        width: flow.width,
        height: flow.height,
        pixels,
    }
}

/// `computeColor` of the reference for a normalised vector, in f64 and with the same operation
/// order as its common numpy port (`flow_vis`), so the final floor() lands on the same side.
fn wheel_colour(wheel: &[[u8; 3]; NCOLS], u: f64, v: f64) -> [f32; 3] {
    let rad = (u * u + v * v).sqrt();
    let a = (-v).atan2(-u) / std::f64::consts::PI;
    let fk = (a + 1.0) / 2.0 * (NCOLS - 1) as f64;
    let k0 = (fk.floor() as usize).min(NCOLS - 1);
    let k1 = (k0 + 1) % NCOLS;
    let f = fk - k0 as f64;
    let mut out = [0.0f32; 3];
    for (c, o) in out.iter_mut().enumerate() {
        let col0 = wheel[k0][c] as f64 / 255.0;
        let col1 = wheel[k1][c] as f64 / 255.0;
        let mut col = (1.0 - f) * col0 + f * col1;
        if rad <= 1.0 {
            col = 1.0 - rad * (1.0 - col);
        } else {
            col *= 0.75;
        }
        *o = ((255.0 * col).floor() / 255.0) as f32;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bytes(p: [f32; 4]) -> [u8; 3] {
        [0, 1, 2].map(|c| (p[c] * 255.0).round() as u8)
    }

    fn single(u: f32, v: f32, max: Option<f32>) -> [u8; 3] {
        let flow = FlowField {
            width: 1,
            height: 1,
            vectors: vec![[u, v]],
        };
        bytes(flow_to_colour(&flow, max).pixels[0])
    }

    #[test]
    fn wheel_matches_reference_table() {
        let w = flow_colour_wheel();
        assert_eq!(w.len(), 55);
        assert_eq!(w[0], [255, 0, 0]);
        assert_eq!(w[1], [255, 17, 0]);
        assert_eq!(w[14], [255, 238, 0]);
        assert_eq!(w[15], [255, 255, 0]);
        assert_eq!(w[16], [213, 255, 0]);
        assert_eq!(w[21], [0, 255, 0]);
        assert_eq!(w[25], [0, 255, 255]);
        assert_eq!(w[36], [0, 0, 255]);
        assert_eq!(w[49], [255, 0, 255]);
        assert_eq!(w[54], [255, 0, 43]);
    }

    #[test]
    fn directions_follow_middlebury_convention() {
        // Values computed with the numpy port of the reference (flow_vis), normaliser 1.
        assert_eq!(single(0.0, 0.0, None), [255, 255, 255]);
        // +u (rightwards): a = atan2(0, -1)/pi = 1 → wheel end/start, red.
        assert_eq!(single(1.0, 0.0, Some(1.0)), [255, 0, 0]);
        // -u (leftwards): a = 0 → fk = 27, between cyan and blue.
        assert_eq!(single(-1.0, 0.0, Some(1.0)), [0, 209, 255]);
        // +v (downwards): a = -1/2 → fk = 13.5, orange-yellow.
        assert_eq!(single(0.0, 1.0, Some(1.0)), [255, 229, 0]);
        // -v (upwards): a = 1/2 → fk = 40.5, blue-violet.
        assert_eq!(single(0.0, -1.0, Some(1.0)), [88, 0, 255]);
        // Half magnitude: halfway to white.
        assert_eq!(single(0.5, 0.0, Some(1.0)), [255, 127, 127]);
        // Beyond the range: dimmed by 0.75.
        assert_eq!(single(2.0, 0.0, Some(1.0)), [191, 0, 0]);
        // Oblique vectors: the numpy port's output, within the ±1 its floor() allows.
        for ((u, v), want) in [
            ((-0.625, 0.25), [83, 255, 200]),
            ((0.375, -0.75), [180, 41, 254]),
            ((-0.5, -0.5), [74, 111, 255]),
            ((0.125, 0.875), [255, 214, 29]),
        ] {
            let got = single(u, v, Some(1.0));
            for c in 0..3 {
                assert!(
                    got[c].abs_diff(want[c]) <= 1,
                    "({u}, {v}): {got:?} vs {want:?}"
                );
            }
        }
    }

    #[test]
    fn normalises_by_max_and_blacks_out_invalid() {
        let flow = FlowField {
            width: 4,
            height: 1,
            vectors: vec![[4.0, 0.0], [2.0, 0.0], [f32::NAN, 0.0], [1e10, 1e10]],
        };
        let img = flow_to_colour(&flow, None);
        assert_eq!(bytes(img.pixels[0]), [255, 0, 0]);
        assert_eq!(bytes(img.pixels[1]), [255, 127, 127]);
        assert_eq!(bytes(img.pixels[2]), [0, 0, 0]);
        assert_eq!(bytes(img.pixels[3]), [0, 0, 0]);
        assert!(img.pixels.iter().all(|p| p[3] == 1.0));
        // A zero field is white rather than NaN.
        let img = flow_to_colour(&FlowField::zeros(2, 2), None);
        assert!(img.pixels.iter().all(|p| *p == [1.0; 4]));
    }
}

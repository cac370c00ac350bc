//! Naive CPU methods the pipeline must beat in the eval table: they show what the flow buys.

use crate::types::{FlowField, Image};

/// Per-channel linear blend `(1 - t) * a + t * b`, alpha included: the "no motion" interpolator.
///
/// # Panics
/// If the sizes differ.
pub fn cross_fade(a: &Image, b: &Image, t: f32) -> Image {
    assert!(
        (a.width, a.height) == (b.width, b.height),
        "cross_fade: size mismatch {}x{} vs {}x{}",
        a.width,
        a.height,
        b.width,
        b.height
    );
    let pixels = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .map(|(pa, pb)| std::array::from_fn(|c| (1.0 - t) * pa[c] + t * pb[c]))
        .collect();
    Image {
        width: a.width,
        height: a.height,
        pixels,
    }
}

/// Magnifies `img` by `s` about the continuous point `(cx, cy)` (pixel coordinates, top-left
/// corner at (0, 0)), keeping the size: the output pixel with centre `q` is `img` sampled
/// bilinearly at `c + (q - c) / s`, clamped to the border. This is the "digital zoom" a close-up
/// is compared with.
///
/// # Panics
/// If `s` is not finite and positive.
pub fn simple_magnify(img: &Image, s: f32, cx: f32, cy: f32) -> Image {
    assert!(
        s.is_finite() && s > 0.0,
        "simple_magnify: scale must be positive, got {s}"
    );
    let mut out = Image::filled(img.width, img.height, [0.0; 4]);
    for y in 0..img.height {
        let qy = y as f32 + 0.5;
        let sy = cy + (qy - cy) / s;
        for x in 0..img.width {
            let qx = x as f32 + 0.5;
            out.set(x, y, img.sample_bilinear(cx + (qx - cx) / s, sy));
        }
    }
    out
}

/// Backward warp: `out(p) = img(p + flow(p))` with `p` the pixel centre, sampled bilinearly and
/// clamped to the border. With `flow` the flow from the output frame to `img`, this is the
/// baseline that ignores occlusions.
///
/// # Panics
/// If the sizes differ.
pub fn backward_warp(img: &Image, flow: &FlowField) -> Image {
    assert!(
        (img.width, img.height) == (flow.width, flow.height),
        "backward_warp: size mismatch {}x{} vs {}x{}",
        img.width,
        img.height,
        flow.width,
        flow.height
    );
    let mut out = Image::filled(img.width, img.height, [0.0; 4]);
    for y in 0..img.height {
        for x in 0..img.width {
            let [dx, dy] = flow.get(x, y);
            let p = [x as f32 + 0.5 + dx, y as f32 + 0.5 + dy];
            out.set(x, y, img.sample_bilinear(p[0], p[1]));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(w: u32, h: u32) -> Image {
        let mut img = Image::filled(w, h, [0.0; 4]);
        for y in 0..h {
            for x in 0..w {
                img.set(x, y, [x as f32 / 16.0, y as f32 / 16.0, 0.5, 1.0]);
            }
        }
        img
    }

    #[test]
    fn cross_fade_endpoints_and_middle() {
        let a = Image::filled(2, 2, [0.0, 0.2, 1.0, 1.0]);
        let b = Image::filled(2, 2, [1.0, 0.6, 0.0, 0.0]);
        assert_eq!(cross_fade(&a, &b, 0.0), a);
        assert_eq!(cross_fade(&a, &b, 1.0), b);
        let m = cross_fade(&a, &b, 0.5).get(1, 1);
        for (got, want) in m.iter().zip([0.5, 0.4, 0.5, 0.5]) {
            assert!((got - want).abs() < 1e-6);
        }
    }

    #[test]
    fn magnify_by_one_is_identity_and_centre_is_fixed() {
        let img = ramp(8, 6);
        assert_eq!(simple_magnify(&img, 1.0, 3.3, 2.1), img);
        // Magnifying by 2 about the centre of pixel (4, 3): that pixel is unchanged, its
        // neighbour one pixel right samples half a pixel right.
        let out = simple_magnify(&img, 2.0, 4.5, 3.5);
        assert_eq!(out.get(4, 3), img.get(4, 3));
        let r = out.get(5, 3);
        assert!((r[0] - 4.5 / 16.0).abs() < 1e-6, "{r:?}");
        assert!((r[1] - 3.0 / 16.0).abs() < 1e-6);
    }

    #[test]
    fn warp_with_zero_flow_is_identity_and_integer_shift_moves() {
        let img = ramp(8, 6);
        assert_eq!(backward_warp(&img, &FlowField::zeros(8, 6)), img);
        let mut flow = FlowField::zeros(8, 6);
        flow.vectors.iter_mut().for_each(|v| *v = [2.0, -1.0]);
        let out = backward_warp(&img, &flow);
        assert_eq!(out.get(1, 3), img.get(3, 2));
        // Beyond the border the sample is clamped.
        assert_eq!(out.get(7, 0), img.get(7, 0));
    }
}

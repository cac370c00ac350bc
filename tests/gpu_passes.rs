//! Each GPU pass against its plain-Rust reference.

mod common;

use closeup::passes::pyramid::{cpu_pyramid_down, level_sizes};

#[test]
fn gaussian_pyramid_matches_reference() {
    let r = common::renderer();
    let (w, h) = (203, 117);
    let img = common::pattern(w, h, 0.3);
    let levels = r.gaussian_pyramid(&img, w, h, 16, 8).unwrap();
    assert_eq!(
        levels
            .iter()
            .map(|l| (l.width, l.height))
            .collect::<Vec<_>>(),
        level_sizes(w, h, 16, 8)
    );
    assert_eq!(levels[0].data, img);
    let mut reference = img.clone();
    let (mut rw, mut rh) = (w, h);
    for level in &levels[1..] {
        let (next, nw, nh) = cpu_pyramid_down(&reference, rw, rh);
        assert_eq!((nw, nh), (level.width, level.height));
        let max_err = next
            .iter()
            .zip(&level.data)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        assert!(max_err < 1e-5, "level {nw}x{nh}: max error {max_err}");
        (reference, rw, rh) = (next, nw, nh);
    }
}

/// A fused close-up with three surfaces (parallax 6, 12, 20), rectangular holes, splat fringes
/// (coverage under the search's minimum) and pixels of unknown surface.
fn fused_with_holes(w: u32, h: u32) -> (Vec<[f32; 4]>, Vec<[f32; 2]>) {
    let mut colour = Vec::new();
    let mut aux = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let (fx, fy) = (x as f32, y as f32);
            let parallax = if x < w / 3 {
                6.0
            } else if y < h / 2 {
                12.0
            } else {
                20.0
            };
            let hole = (20..34).contains(&x) && (10..50).contains(&y)
                || (60..75).contains(&x) && (30..40).contains(&y)
                || (5..15).contains(&x) && (55..68).contains(&y);
            colour.push([
                0.5 + 0.4 * (0.31 * fx).sin(),
                0.5 + 0.4 * (0.17 * fy + 0.05 * fx).cos(),
                parallax / 25.0,
                1.0,
            ]);
            aux.push(if hole {
                [0.0, 0.0]
            } else if (x + 2 * y) % 17 == 0 {
                [0.3, parallax]
            } else if (3 * x + y) % 23 == 0 {
                [0.8, 1.0e6]
            } else {
                [1.0, parallax]
            });
        }
    }
    (colour, aux)
}

/// The GPU's radial fill of `colour` and `aux` (`w`×`h`) against `cpu_radial_fill`, about each
/// (centre, zoom) of `cases`; the reference must fill more than `holes / min_filled_divisor` of
/// the hole pixels, so that the comparison covers the fill.
fn assert_radial_fill_matches_reference(
    colour: &[[f32; 4]],
    aux: &[[f32; 2]],
    (w, h): (u32, u32),
    cases: &[([f32; 2], f32)],
    min_filled_divisor: usize,
) {
    use closeup::views::reference::cpu_radial_fill;
    use closeup::views::{RadialFill, ViewParams};
    let r = common::renderer();
    let holes = aux.iter().filter(|a| a[0] == 0.0).count();
    for &(centre, zoom) in cases {
        let params = RadialFill { centre, zoom }.gpu_params(w, h, &ViewParams::default());
        let (gpu_colour, gpu_aux) = r.radial_fill(colour, aux, &params).unwrap();
        let (cpu_colour, cpu_aux) = cpu_radial_fill(colour, aux, &params);
        let filled = cpu_aux
            .iter()
            .zip(aux)
            .filter(|(after, before)| after != before)
            .count();
        assert!(
            filled > holes / min_filled_divisor,
            "zoom {zoom}: only {filled} of {holes} hole pixels filled"
        );
        // Positions along a line are f32 on both sides; a step that lands exactly on a pixel
        // border may round the other way on the GPU, so a few pixels may differ.
        let differ = (0..colour.len())
            .filter(|&i| {
                let dc = (0..4).any(|c| (gpu_colour[i][c] - cpu_colour[i][c]).abs() > 1e-5);
                let da = (0..2).any(|c| (gpu_aux[i][c] - cpu_aux[i][c]).abs() > 1e-5);
                dc || da
            })
            .count();
        assert!(
            differ * 200 <= holes,
            "zoom {zoom}: {differ} pixels differ from the reference ({holes} holes)"
        );
    }
}

#[test]
fn radial_fill_matches_reference() {
    let (w, h) = (97, 71);
    let (colour, aux) = fused_with_holes(w, h);
    let cases = [
        ([40.3, 33.7], 1.7),
        ([80.6, 12.2], 2.5),
        ([50.1, 60.4], 0.6),
    ];
    assert_radial_fill_matches_reference(&colour, &aux, (w, h), &cases, 2);
}

#[test]
fn radial_fill_matches_reference_across_wide_empty_areas() {
    // Surfaces only in the middle and in a frame along the border, as a zoom out leaves them:
    // the searches from the wide ring of holes between cross many blocks without a surface,
    // which the GPU jumps over.
    let (w, h) = (97, 71);
    let (colour, mut aux) = fused_with_holes(w, h);
    for y in 0..h {
        for x in 0..w {
            let middle = (30..70).contains(&x) && (20..50).contains(&y);
            let frame = x < 3 || y < 3 || x >= w - 3 || y >= h - 3;
            if !middle && !frame {
                aux[(y * w + x) as usize] = [0.0, 0.0];
            }
        }
    }
    let cases = [([48.3, 35.6], 0.5), ([10.2, 60.7], 0.8), ([90.5, 3.5], 0.3)];
    assert_radial_fill_matches_reference(&colour, &aux, (w, h), &cases, 4);
}

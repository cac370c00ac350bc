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

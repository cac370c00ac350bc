//! Golden images (tests/golden/): bit-stable output on lavapipe and of the CPU scene renderer.

mod common;

use closeup::Image;

fn grey_image(width: u32, height: u32, data: &[f32]) -> Image {
    Image {
        width,
        height,
        pixels: data.iter().map(|&v| [v, v, v, 1.0]).collect(),
    }
}

#[test]
fn scene_views_are_golden() {
    let scene = closeup::scene::render_scene("layers", 160, 120).unwrap();
    common::golden::check("scene_layers_160x120_view_0", &scene.views[0], 0);
    common::golden::check(
        "scene_layers_160x120_view_1",
        scene.views.last().unwrap(),
        0,
    );
    let flow = closeup::io::flow_to_colour(&scene.flow_01, None);
    common::golden::check("scene_layers_160x120_flow_01", &flow, 0);
}

#[test]
fn gpu_pyramid_is_golden() {
    let r = common::renderer();
    let (w, h) = (96, 64);
    let img = common::pattern(w, h, 1.7);
    let levels = r.gaussian_pyramid(&img, w, h, 8, 4).unwrap();
    let l = &levels[2];
    common::golden::check(
        "pyramid_level2_24x16",
        &grey_image(l.width, l.height, &l.data),
        0,
    );
}

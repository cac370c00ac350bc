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

fn bbb_pair(width: u32, height: u32) -> (Image, Image) {
    let read = |n: &str| common::bundled_frame(n).resized(width, height);
    (read("frame_050.png"), read("frame_052.png"))
}

#[test]
fn pipeline_views_of_a_scene_are_golden() {
    let r = common::renderer();
    let scene = closeup::scene::render_scene("layers", 160, 120).unwrap();
    let (a, b) = (&scene.views[0], scene.views.last().unwrap());
    let options = closeup::pipeline::PipelineOptions::for_video();
    let views = r
        .synthesize_views(a, b, &[0.25, 0.5, 0.75], &options)
        .unwrap();
    for (t, view) in [0.25, 0.5, 0.75].iter().zip(&views) {
        common::golden::check(&format!("views_layers_160x120_t{t}"), view, 1);
    }
}

#[test]
fn pipeline_on_the_real_frames_is_golden() {
    let r = common::renderer();
    let (a, b) = bbb_pair(192, 108);
    let options = closeup::pipeline::PipelineOptions::for_video();
    // As `closeup zoom` and the demo prepare a pair for a close-up: the views do not see it.
    let pair = r
        .prepare_pair(&a, &b, &options.clone().with_depth_fill())
        .unwrap();
    let views = r.views_of_pair(&pair, &[0.5], &options).unwrap();
    common::golden::check("views_bbb_192x108_t0.5", &views[0], 1);
    let params = closeup::zoom::ZoomParams {
        s: 1.5,
        ..Default::default()
    };
    let zoom = r.closeup_of_pair(&pair, &params, &options).unwrap();
    common::golden::check("zoom_bbb_192x108_s1.5", &zoom.image, 1);
}

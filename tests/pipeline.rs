//! The GPU-resident interpolation (one encoder per frame) against the host-staged pipeline.

mod common;

use closeup::pipeline::PipelineOptions;

#[test]
fn resident_interpolation_matches_the_staged_pipeline() {
    let r = common::renderer();
    let scene = closeup::scene::render_scene("exposure", 160, 120).unwrap();
    let (a, b) = (&scene.views[0], scene.views.last().unwrap());
    let ts = [0.25, 0.5, 0.75];
    for colour in ["flow", "all", "off"] {
        let options = PipelineOptions {
            colour: colour.parse().unwrap(),
            ..PipelineOptions::for_video()
        };
        let pair = r.prepare_pair(a, b, &options).unwrap();
        let staged = r.views_of_pair(&pair, &ts, &options).unwrap();
        let (resident, timings) = r.interpolate_resident(a, b, &ts, &options).unwrap();
        assert_eq!(resident.len(), 3);
        for (k, (x, y)) in staged.iter().zip(&resident).enumerate() {
            let p = closeup::eval::psnr(x, y, None);
            assert!(
                p >= 60.0,
                "--colour {colour}, view {k}: {p} dB between the two paths"
            );
        }
        if r.gpu().has_timestamps() {
            assert!(timings.iter().any(|t| t.name.starts_with("flow")));
            assert!(timings.iter().any(|t| t.name.starts_with("views")));
        }
    }
    let registering = PipelineOptions::default();
    assert!(r.interpolate_resident(a, b, &ts, &registering).is_err());
}

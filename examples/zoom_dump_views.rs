//! Writes the raw f32 bytes of `views_from_flow` (ground-truth flow, scene `layers`, 160×120,
//! t = 0.25, 0.5, 0.75) to the path given, so a change to the splat shaders can be checked for
//! bit-identical interpolation by comparing two dumps.
use closeup::views::ViewParams;
use closeup::{GpuOptions, Renderer};

fn main() -> anyhow::Result<()> {
    let path = std::env::args()
        .nth(1)
        .expect("usage: zoom_dump_views OUT.bin");
    let r = Renderer::new(&GpuOptions {
        adapter: Some("llvmpipe".into()),
        pipeline_cache: true,
        max_buffer_bytes: None,
    })?;
    let mut bytes = Vec::new();
    for name in ["layers", "moving"] {
        let s = closeup::scene::render_scene(name, 160, 120)?;
        let a = &s.views[0];
        let b = s.views.last().unwrap();
        let views = r.views_from_flow(
            a,
            b,
            &s.flow_01,
            &s.flow_10,
            None,
            None,
            &[0.25, 0.5, 0.75],
            &ViewParams::default(),
        )?;
        for v in &views {
            bytes.extend_from_slice(bytemuck::cast_slice(&v.pixels));
        }
    }
    std::fs::write(path, bytes)?;
    Ok(())
}

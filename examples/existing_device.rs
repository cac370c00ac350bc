//! Using closeup inside an application that already owns a wgpu device (as with vello): the
//! application creates the device and queue, hands them to `Renderer::from_device`, and closeup
//! records its passes on them.
//!
//! Run: `cargo run --release --example existing_device [A.png B.png OUT.png]`
//! Without arguments it renders a small synthetic scene and synthesises its middle view.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    // The application's own set-up.
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        ..Default::default()
    }))?;
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("application device"),
        required_limits: adapter.limits(),
        ..Default::default()
    }))?;
    let renderer = closeup::Renderer::from_device(device, queue, adapter.get_info());
    println!("closeup renders on {}", renderer.gpu().info.name);

    let args: Vec<String> = std::env::args().skip(1).collect();
    let (a, b, truth, out) = match args.as_slice() {
        [a, b, out] => (
            closeup::io::read_image(a)?,
            closeup::io::read_image(b)?,
            None,
            out.clone(),
        ),
        [] => {
            let scene = closeup::scene::render_scene("layers", 320, 240)?;
            let truth = scene.view(0.5).cloned();
            let mut views = scene.views;
            let b = views.pop().expect("views");
            let a = views.swap_remove(0);
            (a, b, truth, "existing_device_view_0.5.png".to_string())
        }
        _ => return Err("usage: existing_device [A.png B.png OUT.png]".into()),
    };
    let options = closeup::pipeline::PipelineOptions::for_video();
    let views = renderer.synthesize_views(&a, &b, &[0.5], &options)?;
    closeup::io::write_png(&out, &views[0])?;
    println!("wrote {out}");
    if let Some(truth) = truth {
        println!(
            "PSNR against the true middle view: {:.2} dB",
            closeup::eval::psnr(&views[0], &truth, None)
        );
    }
    Ok(())
}

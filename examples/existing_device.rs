//! Using closeup inside an application that already owns a wgpu device (as with vello): the
//! application creates the device and queue, hands them to `Renderer::from_device`, and closeup
//! records its passes on them.
//!
//! Run: `cargo run --release --example existing_device [IMAGE.png]`

fn main() -> Result<(), Box<dyn std::error::Error>> {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    // The application's own set-up.
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        force_fallback_adapter: false,
        compatible_surface: None,
    }))?;
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("application device"),
        required_limits: adapter.limits(),
        ..Default::default()
    }))?;
    let renderer = closeup::Renderer::from_device(device, queue, adapter.get_info());
    println!("closeup renders on {}", renderer.gpu().info.name);

    let image = match std::env::args().nth(1) {
        Some(path) => closeup::io::read_image(&path)?,
        None => {
            // A synthetic gradient when no image is given, so the example runs anywhere.
            let mut img = closeup::Image::filled(320, 240, [0.0, 0.0, 0.0, 1.0]);
            for y in 0..240 {
                for x in 0..320 {
                    let v = ((x as f32 * 0.1).sin() * (y as f32 * 0.07).cos() + 1.0) / 2.0;
                    img.set(x, y, [v, v, v, 1.0]);
                }
            }
            img
        }
    };
    let luma = image.luma();
    let levels = renderer.gaussian_pyramid(&luma, image.width, image.height, 16, 8)?;
    for (i, level) in levels.iter().enumerate() {
        let mean = level.data.iter().map(|&v| v as f64).sum::<f64>() / level.data.len() as f64;
        println!(
            "level {i}: {}x{}, mean luma {mean:.4}",
            level.width, level.height
        );
    }
    Ok(())
}

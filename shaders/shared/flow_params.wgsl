// Parameters shared by every flow pass (pulled in with `#import flow_params`).
// Keep in sync with `FlowLevelParams` in src/gpu_data.rs.
struct FlowLevelParams {
    width: u32,
    height: u32,
    coarse_width: u32,
    coarse_height: u32,
    radius: u32,
    fill_radius: u32,
    count: u32,
    iterations: u32,
    sigma: f32,
    lambda: f32,
    max_step: f32,
    fb_threshold: f32,
    colour_sigma: f32,
    fill_sigma: f32,
    min_eigen: f32,
    _pad1: f32,
}

// Normalised Gaussian weight of offset k for a window of `radius` taps each side. Normalising
// makes `lambda` a per-pixel regulariser independent of the window size.
fn window_weight(k: i32, radius: u32, sigma: f32) -> f32 {
    var total = 0.0;
    for (var j = -i32(radius); j <= i32(radius); j++) {
        total += exp(-f32(j * j) / (2.0 * sigma * sigma));
    }
    return exp(-f32(k * k) / (2.0 * sigma * sigma)) / total;
}

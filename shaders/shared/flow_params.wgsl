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
    // Candidate offset of flow_select, in pixels of the level.
    offset: u32,
    // Weight κ of the brightness-offset compensation in flow_solve (0 = plain LK, 1 = full).
    offset_weight: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
    // Normalised 1-D Gaussian of the LK window by |offset| (0..=16), and the fill's spatial
    // Gaussian by |offset| (0..=8): computed once on the host, since `exp` per tap per pixel
    // dominated the whole pipeline on lavapipe.
    window: array<vec4<f32>, 5>,
    fill_window: array<vec4<f32>, 3>,
}

fn window_weight(k: i32) -> f32 {
    let a = u32(abs(k));
    return params.window[a / 4u][a % 4u];
}

fn fill_weight(k: i32) -> f32 {
    let a = u32(abs(k));
    return params.fill_window[a / 4u][a % 4u];
}

// The nine-tap window centred on a[c] of twelve consecutive samples (four outputs per
// invocation read a[0..12] and centre on 4..7), in one place for every separable window pass.
fn window_at2(a: array<vec2<f32>, 12>, c: u32) -> vec2<f32> {
    let k = params.window[0];
    let k4 = params.window[1].x;
    return k.x * a[c] + k.y * (a[c - 1u] + a[c + 1u]) + k.z * (a[c - 2u] + a[c + 2u])
        + k.w * (a[c - 3u] + a[c + 3u]) + k4 * (a[c - 4u] + a[c + 4u]);
}

fn window_at4(a: array<vec4<f32>, 12>, c: u32) -> vec4<f32> {
    let k = params.window[0];
    let k4 = params.window[1].x;
    return k.x * a[c] + k.y * (a[c - 1u] + a[c + 1u]) + k.z * (a[c - 2u] + a[c + 2u])
        + k.w * (a[c - 3u] + a[c + 3u]) + k4 * (a[c - 4u] + a[c + 4u]);
}

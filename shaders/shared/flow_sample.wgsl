// Bilinear sample of the flow's target image at a continuous position, borders clamped (pulled in
// with `#import flow_sample`). The importing pass declares `params: FlowLevelParams` and
// `target_img: array<f32>`.

fn sample_target(pos: vec2<f32>) -> f32 {
    let w = params.width;
    let h = params.height;
    // Clamp first so that wild flow cannot overflow the integer conversion.
    let f = clamp(pos - vec2<f32>(0.5), vec2<f32>(-1.0), vec2<f32>(f32(w), f32(h)));
    let f0 = floor(f);
    let a = f - f0;
    let x0 = i32(f0.x);
    let y0 = i32(f0.y);
    let p00 = target_img[clamp_xy(x0, y0, w, h)];
    let p10 = target_img[clamp_xy(x0 + 1, y0, w, h)];
    let p01 = target_img[clamp_xy(x0, y0 + 1, w, h)];
    let p11 = target_img[clamp_xy(x0 + 1, y0 + 1, w, h)];
    let top = p00 + (p10 - p00) * a.x;
    let bottom = p01 + (p11 - p01) * a.x;
    return top + (bottom - top) * a.y;
}

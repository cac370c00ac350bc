// Bilinear sampling at a continuous position, borders clamped (pulled in with
// `#import flow_sample`): the taps, and the flow's target image sampled with them. The importing
// pass declares `params` (FlowLevelParams or EpipolarParams: its `width` and `height`) and
// `target_img: array<f32>`.

// The four texels around a continuous position of a level (indices of the top-left, top-right,
// bottom-left, bottom-right texel, borders clamped) and the fractional offset between them.
struct BilinearTaps {
    index: vec4<u32>,
    frac: vec2<f32>,
}

fn bilinear_taps(pos: vec2<f32>) -> BilinearTaps {
    let w = params.width;
    let h = params.height;
    // Clamp first so that wild flow cannot overflow the integer conversion.
    let f = clamp(pos - vec2<f32>(0.5), vec2<f32>(-1.0), vec2<f32>(f32(w), f32(h)));
    let f0 = floor(f);
    let x0 = i32(f0.x);
    let y0 = i32(f0.y);
    return BilinearTaps(
        vec4<u32>(
            clamp_xy(x0, y0, w, h),
            clamp_xy(x0 + 1, y0, w, h),
            clamp_xy(x0, y0 + 1, w, h),
            clamp_xy(x0 + 1, y0 + 1, w, h),
        ),
        f - f0,
    );
}

fn sample_target(pos: vec2<f32>) -> f32 {
    let t = bilinear_taps(pos);
    let a = t.frac;
    let p00 = target_img[t.index.x];
    let p10 = target_img[t.index.y];
    let p01 = target_img[t.index.z];
    let p11 = target_img[t.index.w];
    let top = p00 + (p10 - p00) * a.x;
    let bottom = p01 + (p11 - p01) * a.x;
    return top + (bottom - top) * a.y;
}

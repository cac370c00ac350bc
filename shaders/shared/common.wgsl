// Shared helpers for closeup's compute passes (pulled in with `#import common`).

fn clamp_xy(x: i32, y: i32, w: u32, h: u32) -> u32 {
    let cx = clamp(x, 0, i32(w) - 1);
    let cy = clamp(y, 0, i32(h) - 1);
    return u32(cy) * w + u32(cx);
}

// Whether a continuous position (pixel centres at i + 0.5) lies on the w × h image, edges
// included: the one test of every pass for a target with something to match.
fn inside_image(q: vec2<f32>, w: u32, h: u32) -> bool {
    return q.x >= 0.0 && q.y >= 0.0 && q.x <= f32(w) && q.y <= f32(h);
}

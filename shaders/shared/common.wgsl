// Shared helpers for closeup's compute passes (pulled in with `#import common`).

fn clamp_xy(x: i32, y: i32, w: u32, h: u32) -> u32 {
    let cx = clamp(x, 0, i32(w) - 1);
    let cy = clamp(y, 0, i32(h) - 1);
    return u32(cy) * w + u32(cx);
}

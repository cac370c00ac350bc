// Once per image pair, for the bicubic resampling of the fusion: per source pixel of A (z = 0)
// and B (z = 1), the smallest and largest parallax of the keys over the 4 × 4 texels x − 1 …
// x + 2, y − 1 … y + 2 (the block a bicubic sample with base texel (x, y) reads), so that fusion
// tests whether the block lies on one surface with one load instead of sixteen. Separable:
// `rows` takes the four texels of each row, `columns` four rows of that.
// Packed as (min << 16) | max in 1/16 px, min rounded down and max up so the range only grows;
// a max of 0xffff (4096 px or more) reads as "not one surface".
#import common
#import view_params

@group(0) @binding(0) var<uniform> params: ViewPassParams;
@group(0) @binding(1) var<storage, read> src: array<u32>;
@group(0) @binding(2) var<storage, read_write> dst: array<u32>;

fn pack_range(lo: u32, hi: u32) -> u32 {
    return (min(lo, 0xffffu) << 16u) | min(hi, 0xffffu);
}

@compute @workgroup_size(8, 8, 1)
fn rows(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h || id.z > 1u {
        return;
    }
    let base = id.z * w * h;
    let x = i32(id.x);
    let y = i32(id.y);
    var lo = 0xffffffffu;
    var hi = 0u;
    for (var c = -1; c < 3; c++) {
        let q = key_parallax_q(src[base + clamp_xy(x + c, y, w, h)]);
        lo = min(lo, q);
        hi = max(hi, q);
    }
    // Key parallax is in 1/64 px: 1/16 px here, rounded outwards.
    dst[base + id.y * w + id.x] = pack_range(lo >> 2u, (hi + 3u) >> 2u);
}

@compute @workgroup_size(8, 8, 1)
fn columns(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h || id.z > 1u {
        return;
    }
    let base = id.z * w * h;
    let x = i32(id.x);
    let y = i32(id.y);
    var lo = 0xffffu;
    var hi = 0u;
    for (var r = -1; r < 3; r++) {
        let packed = src[base + clamp_xy(x, y + r, w, h)];
        lo = min(lo, packed >> 16u);
        hi = max(hi, packed & 0xffffu);
    }
    dst[base + id.y * w + id.x] = pack_range(lo, hi);
}

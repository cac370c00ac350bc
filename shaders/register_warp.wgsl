// Resamples B into A's frame by a homography (registration, DESIGN §2.2): output pixel centre p
// samples B at H·p (x_B ~ H·x_A here: the host passes the inverse of the file's B→A matrix).
// Bicubic (Keys, a = −0.5: interpolating, and sharper than bilinear, so a registered image that
// is resampled again downstream keeps its texture), clamped to the border and to [0, 1]. Border
// policy: where H·p falls
// outside B the colour is the clamped border sample (so the flow estimator sees no black edge)
// but alpha is 0, marking the pixel as not covered by B.

// Keep in sync with `WarpParams` in src/gpu_data.rs.
struct WarpParams {
    width: u32,
    height: u32,
    src_width: u32,
    src_height: u32,
    h00: f32,
    h01: f32,
    h02: f32,
    h10: f32,
    h11: f32,
    h12: f32,
    h20: f32,
    h21: f32,
    h22: f32,
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
}

@group(0) @binding(0) var<uniform> params: WarpParams;
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4<f32>>;

fn texel(x: i32, y: i32) -> vec4<f32> {
    let cx = clamp(x, 0, i32(params.src_width) - 1);
    let cy = clamp(y, 0, i32(params.src_height) - 1);
    return src[u32(cy) * params.src_width + u32(cx)];
}

// Keys cubic weights of the taps at offsets -1, 0, 1, 2 for a fraction a in [0, 1).
// Keep in sync with `keys_weights` in src/align/register.rs.
fn keys_weights(a: f32) -> vec4<f32> {
    return vec4<f32>(
        ((-0.5 * a + 1.0) * a - 0.5) * a,
        (1.5 * a - 2.5) * a * a + 1.0,
        ((-1.5 * a + 2.0) * a + 0.5) * a,
        (0.5 * a - 0.5) * a * a,
    );
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    let px = f32(id.x) + 0.5;
    let py = f32(id.y) + 0.5;
    let qw = params.h20 * px + params.h21 * py + params.h22;
    let qx = (params.h00 * px + params.h01 * py + params.h02) / qw;
    let qy = (params.h10 * px + params.h11 * py + params.h12) / qw;
    let sw = f32(params.src_width);
    let sh = f32(params.src_height);
    let inside = qw > 0.0 && qx >= 0.0 && qy >= 0.0 && qx <= sw && qy <= sh;
    // Behind the camera or far outside: clamp the position so the index arithmetic stays sane.
    let fx = clamp(select(0.5, qx, qw > 0.0), -1.0, sw + 1.0) - 0.5;
    let fy = clamp(select(0.5, qy, qw > 0.0), -1.0, sh + 1.0) - 0.5;
    let x0 = floor(fx);
    let y0 = floor(fy);
    let ax = fx - x0;
    let ay = fy - y0;
    let ix = i32(x0);
    let iy = i32(y0);
    let wx = keys_weights(ax);
    let wy = keys_weights(ay);
    var c = vec4<f32>(0.0);
    for (var j = 0; j < 4; j++) {
        let row = wx.x * texel(ix - 1, iy + j - 1) + wx.y * texel(ix, iy + j - 1)
            + wx.z * texel(ix + 1, iy + j - 1) + wx.w * texel(ix + 2, iy + j - 1);
        c += wy[j] * row;
    }
    c = clamp(c, vec4<f32>(0.0), vec4<f32>(1.0));
    if !inside {
        c.a = 0.0;
    }
    dst[id.y * params.width + id.x] = c;
}

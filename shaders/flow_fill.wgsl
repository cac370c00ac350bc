// One direction (horizontal or vertical) of a confidence-weighted joint-bilateral smoothing of
// the flow, guided by the template's luma at this level: unreliable vectors (occlusions, flat
// areas) are replaced by reliable ones of the same-looking surface, and averaging does not cross
// an intensity edge, so motion boundaries stay where the image edges are. Applied separably
// (horizontal then vertical = one iteration), and each invocation produces four outputs along the
// filtered axis, loading each of the 2r + 4 taps once for all four.
#import common
#import flow_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> src: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> confidence: array<f32>;
@group(0) @binding(3) var<storage, read> guide: array<f32>;
@group(0) @binding(4) var<storage, read_write> dst: array<vec2<f32>>;

// Cauchy-like falloffs instead of Gaussians: no `exp` in the inner loop.
fn weight(k: i32, dc: f32, inv_s: f32, inv_c: f32) -> f32 {
    let c = 1.0 / (1.0 + dc * dc * inv_c);
    let s = 1.0 / (1.0 + f32(k * k) * inv_s);
    return select(0.0, s * c * c, abs(k) <= i32(params.fill_radius));
}

// Four outputs starting at `start`, `step` apart (one pixel along x or one row down).
fn fill4(start: vec2<i32>, dir: vec2<i32>, n: u32) {
    let w = params.width;
    let h = params.height;
    let r = i32(params.fill_radius);
    let inv_c = 1.0 / (2.0 * params.colour_sigma * params.colour_sigma);
    let inv_s = 1.0 / (2.0 * params.fill_sigma * params.fill_sigma);
    let i0 = clamp_xy(start.x, start.y, w, h);
    let i1 = clamp_xy(start.x + dir.x, start.y + dir.y, w, h);
    let i2 = clamp_xy(start.x + 2 * dir.x, start.y + 2 * dir.y, w, h);
    let i3 = clamp_xy(start.x + 3 * dir.x, start.y + 3 * dir.y, w, h);
    let g = vec4<f32>(guide[i0], guide[i1], guide[i2], guide[i3]);
    var s0 = vec2<f32>(0.0);
    var s1 = vec2<f32>(0.0);
    var s2 = vec2<f32>(0.0);
    var s3 = vec2<f32>(0.0);
    var t = vec4<f32>(0.0);
    for (var k = -r; k <= r + 3; k++) {
        let j = clamp_xy(start.x + k * dir.x, start.y + k * dir.y, w, h);
        let gj = guide[j];
        let c = max(confidence[j], 1e-3);
        let v = src[j];
        let wq = c * vec4<f32>(
            weight(k, gj - g.x, inv_s, inv_c),
            weight(k - 1, gj - g.y, inv_s, inv_c),
            weight(k - 2, gj - g.z, inv_s, inv_c),
            weight(k - 3, gj - g.w, inv_s, inv_c),
        );
        s0 += wq.x * v;
        s1 += wq.y * v;
        s2 += wq.z * v;
        s3 += wq.w * v;
        t += wq;
    }
    dst[i0] = s0 / t.x;
    if n > 1u {
        dst[i1] = s1 / t.y;
    }
    if n > 2u {
        dst[i2] = s2 / t.z;
    }
    if n > 3u {
        dst[i3] = s3 / t.w;
    }
}

@compute @workgroup_size(8, 8)
fn horizontal(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x * 4u >= params.width || id.y >= params.height {
        return;
    }
    fill4(vec2<i32>(i32(id.x * 4u), i32(id.y)), vec2<i32>(1, 0), min(params.width - id.x * 4u, 4u));
}

@compute @workgroup_size(8, 8)
fn vertical(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y * 4u >= params.height {
        return;
    }
    fill4(vec2<i32>(i32(id.x), i32(id.y * 4u)), vec2<i32>(0, 1), min(params.height - id.y * 4u, 4u));
}

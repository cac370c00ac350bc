// Joint histograms of corresponding colours for the flow-aligned colour refinement (beyond
// DESIGN §2.1): every pixel of A that passed the forward–backward check is paired with B,
// sampled bilinearly where the flow takes it, and the pair (B value, A value) is counted per
// channel. The host reads the conditional medians of A given B off these counts, which is the
// tone curve between the two exposures measured on the scene itself rather than guessed from two
// percentiles. Integer atomics keep the counts exact and independent of scheduling order.

// Keep in sync with `JointHistogramParams` in src/gpu_data.rs.
struct JointHistogramParams {
    width: u32,
    height: u32,
    bins: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: JointHistogramParams;
@group(0) @binding(1) var<storage, read> pixels_a: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> pixels_b: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> flow: array<vec2<f32>>;
// 1 where the forward–backward check failed: those pixels have no trustworthy partner.
@group(0) @binding(4) var<storage, read> occluded: array<u32>;
// bins × bins counts per channel, row = B's bin, column = A's bin.
@group(0) @binding(5) var<storage, read_write> hist: array<atomic<u32>>;

fn bin_of(v: f32, bins: u32) -> u32 {
    // Same expression as the host's `colour::bin_of`.
    return min(u32(clamp(v, 0.0, 1.0) * f32(bins)), bins - 1u);
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h || w < 2u || h < 2u || params.bins < 2u {
        return;
    }
    let i = id.y * w + id.x;
    let a = pixels_a[i];
    if occluded[i] != 0u || a.a <= 0.0 {
        return;
    }
    // A flow vector takes a pixel centre to a point in B's pixel-centre grid, so B's index
    // coordinates are simply (x, y) + F. Partners whose four taps are not all inside B are
    // skipped rather than clamped: a border-replicated colour is not a measurement.
    let q = vec2<f32>(f32(id.x), f32(id.y)) + flow[i];
    if !(q.x >= 0.0 && q.y >= 0.0 && q.x <= f32(w - 1u) && q.y <= f32(h - 1u)) {
        return;
    }
    let q0 = min(vec2<u32>(floor(q)), vec2<u32>(w - 2u, h - 2u));
    let f = q - vec2<f32>(q0);
    let k = q0.y * w + q0.x;
    let b00 = pixels_b[k];
    let b10 = pixels_b[k + 1u];
    let b01 = pixels_b[k + w];
    let b11 = pixels_b[k + w + 1u];
    if min(min(b00.a, b10.a), min(b01.a, b11.a)) <= 0.0 {
        return;
    }
    let top = b00 + (b10 - b00) * f.x;
    let bottom = b01 + (b11 - b01) * f.x;
    let b = top + (bottom - top) * f.y;
    let bins = params.bins;
    for (var c = 0u; c < 3u; c++) {
        let cell = (c * bins + bin_of(b[c], bins)) * bins + bin_of(a[c], bins);
        atomicAdd(&hist[cell], 1u);
    }
}

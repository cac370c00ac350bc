// Per-channel histograms of an RGBA image (colour correction, DESIGN §2.1). Each workgroup counts
// a contiguous run of pixels into workgroup-local atomics and then adds its non-zero bins to the
// global histogram once, so global atomics see at most 3·bins adds per workgroup instead of one
// per pixel. Integer atomics keep the result exact and independent of scheduling order.
// Transparent pixels (alpha = 0, e.g. outside a registered image) are not counted.

// Keep in sync with `ColourParams` in src/gpu_data.rs.
struct ColourParams {
    width: u32,
    height: u32,
    bins: u32,
    per_group: u32,
}

@group(0) @binding(0) var<uniform> params: ColourParams;
@group(0) @binding(1) var<storage, read> pixels: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> hist: array<atomic<u32>>;

const MAX_BINS: u32 = 1024u;
const GROUP: u32 = 256u;

// Workgroup memory is zero-initialised by WGSL's rules, so no clearing pass is needed.
var<workgroup> local_hist: array<atomic<u32>, 3072>;

fn bin_of(v: f32, bins: u32) -> u32 {
    // Same expression as the host reference (`colour::bin_of`): bins is a power of two, so the
    // product is exact and both sides floor to the same bin.
    return min(u32(clamp(v, 0.0, 1.0) * f32(bins)), bins - 1u);
}

@compute @workgroup_size(256)
fn main(
    @builtin(local_invocation_index) li: u32,
    @builtin(workgroup_id) wg: vec3<u32>,
) {
    let bins = clamp(params.bins, 2u, MAX_BINS);
    let n = params.width * params.height;
    let start = wg.x * params.per_group;
    let end = min(start + params.per_group, n);
    for (var i = start + li; i < end; i += GROUP) {
        let p = pixels[i];
        if p.a > 0.0 {
            atomicAdd(&local_hist[bin_of(p.r, bins)], 1u);
            atomicAdd(&local_hist[bins + bin_of(p.g, bins)], 1u);
            atomicAdd(&local_hist[2u * bins + bin_of(p.b, bins)], 1u);
        }
    }
    workgroupBarrier();
    for (var k = li; k < 3u * bins; k += GROUP) {
        let v = atomicLoad(&local_hist[k]);
        if v != 0u {
            atomicAdd(&hist[k], v);
        }
    }
}

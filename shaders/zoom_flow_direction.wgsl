// Votes for the baseline direction: every pixel's F_AB (and −F_BA, which points the same way)
// adds one count to its angle bin, so the dominant direction is the histogram's peak and not a
// mean that a fast independently moving object could drag. Also records the largest |F|, which
// sets the range of the parallax histograms.
#import zoom_params

@group(0) @binding(0) var<uniform> params: ZoomPassParams;
@group(0) @binding(1) var<storage, read> flow_ab: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> flow_ba: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> hist: array<atomic<u32>>;

const PI: f32 = 3.14159265358979;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h || id.z > 1u {
        return;
    }
    let i = id.y * w + id.x;
    let v = select(-flow_ba[i], flow_ab[i], id.z == 0u);
    let mag = length(v);
    // Non-negative floats order like their bit patterns.
    atomicMax(&hist[DIR_BINS], bitcast<u32>(mag));
    if mag < DIR_MIN_FLOW {
        return;
    }
    let a = (atan2(v.y, v.x) + PI) / (2.0 * PI);
    let bin = min(u32(a * f32(DIR_BINS)), DIR_BINS - 1u);
    atomicAdd(&hist[bin], 1u);
}

// Exposure normalisation of a luma on the GPU: mapped to mean 0.5 and standard deviation 0.15,
// exact for a gain and offset between the views and close for a moderate gamma. `partial` sums
// each block of 16384 pixels (fixed order, so the result is deterministic); `apply` reduces those
// sums again in every workgroup (a few loads per invocation) and maps one block.
#import flow_params

const THREADS: u32 = 256u;
const PER_THREAD: u32 = 64u;

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> luma: array<f32>;
@group(0) @binding(2) var<storage, read_write> partials: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> normalised: array<f32>;

var<workgroup> sums: array<vec2<f32>, 256>;

fn reduce(t: u32) -> vec2<f32> {
    workgroupBarrier();
    for (var s = THREADS / 2u; s > 0u; s = s / 2u) {
        if t < s {
            sums[t] = sums[t] + sums[t + s];
        }
        workgroupBarrier();
    }
    return sums[0];
}

@compute @workgroup_size(256)
fn partial(@builtin(local_invocation_index) t: u32, @builtin(workgroup_id) g: vec3<u32>) {
    let n = params.width * params.height;
    var acc = vec2<f32>(0.0);
    let start = g.x * THREADS * PER_THREAD;
    for (var k = 0u; k < PER_THREAD; k++) {
        let i = start + k * THREADS + t;
        if i < n {
            let v = luma[i];
            acc += vec2<f32>(v, v * v);
        }
    }
    sums[t] = acc;
    let total = reduce(t);
    if t == 0u {
        partials[g.x] = total;
    }
}

@compute @workgroup_size(256)
fn apply(@builtin(local_invocation_index) t: u32, @builtin(workgroup_id) g: vec3<u32>) {
    let n = params.width * params.height;
    let blocks = (n + THREADS * PER_THREAD - 1u) / (THREADS * PER_THREAD);
    var acc = vec2<f32>(0.0);
    for (var b = t; b < blocks; b += THREADS) {
        acc += partials[b];
    }
    sums[t] = acc;
    let total = reduce(t);
    let mean = total.x / f32(n);
    let variance = max(total.y / f32(n) - mean * mean, 0.0);
    let scale = 0.15 / max(sqrt(variance), 1e-6);
    let start = g.x * THREADS * PER_THREAD;
    for (var k = 0u; k < PER_THREAD; k++) {
        let i = start + k * THREADS + t;
        if i < n {
            normalised[i] = 0.5 + (luma[i] - mean) * scale;
        }
    }
}

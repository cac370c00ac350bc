// Second splat pass: every splat whose key passes the depth test against the pixel's winner adds
// colour·weight, confidence·weight and weight into its image's fixed-point accumulators with
// integer atomics, so the sums (and the output) do not depend on the order of the threads.
#import view_params

@group(0) @binding(0) var<uniform> params: ViewPassParams;
@group(0) @binding(1) var<storage, read> image_a: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> image_b: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> flow_ab: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> flow_ba: array<vec2<f32>>;
@group(0) @binding(5) var<storage, read> keys: array<u32>;
@group(0) @binding(6) var<storage, read> depth: array<u32>;
@group(0) @binding(7) var<storage, read_write> accum: array<atomic<u32>>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h || id.z > 1u {
        return;
    }
    let i = id.y * w + id.x;
    var pos = vec2<f32>(f32(id.x) + 0.5, f32(id.y) + 0.5);
    var colour: vec4<f32>;
    if id.z == 0u {
        if params.use_a == 0u {
            return;
        }
        pos += params.scale_a * flow_ab[i];
        colour = image_a[i];
    } else {
        if params.use_b == 0u {
            return;
        }
        pos += params.scale_b * flow_ba[i];
        colour = image_b[i];
    }
    if !on_canvas(pos, w, h) {
        return;
    }
    colour = clamp(colour, vec4<f32>(0.0), vec4<f32>(1.0));
    let key = keys[id.z * w * h + i];
    let conf = key_confidence(key);
    let fp = footprint(pos);
    for (var k = 0u; k < 4u; k++) {
        let j = footprint_index(fp, k, w, h);
        let wt = footprint_weight(fp, k);
        if j < 0 || wt <= 0.0 {
            continue;
        }
        if !key_passes(key, depth[u32(j)], params.tol_abs, params.tol_rel) {
            continue;
        }
        let base = u32(j) * ACCUM_STRIDE + id.z * 6u;
        let s = wt * ACCUM_SCALE;
        atomicAdd(&accum[base + 0u], u32(round(colour.x * s)));
        atomicAdd(&accum[base + 1u], u32(round(colour.y * s)));
        atomicAdd(&accum[base + 2u], u32(round(colour.z * s)));
        atomicAdd(&accum[base + 3u], u32(round(colour.w * s)));
        atomicAdd(&accum[base + 4u], u32(round(conf * s)));
        atomicAdd(&accum[base + 5u], u32(round(s)));
    }
}

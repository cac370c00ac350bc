// Depth test of the forward splats: A's pixels at p + scale_a·F_AB(p) and B's at
// p + scale_b·F_BA(p) (or, in target mode, at the per-pixel targets of the close-up) write their
// key with atomicMax into one shared z-buffer over their bilinear footprint. Only footprint
// pixels with at least `depth_min_weight` enter the test, so the thin tails of a foreground
// surface do not claim background pixels beside it.
#import view_params

@group(0) @binding(0) var<uniform> params: ViewPassParams;
@group(0) @binding(1) var<storage, read> flow_ab: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> flow_ba: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read> keys: array<u32>;
@group(0) @binding(4) var<storage, read_write> depth: array<atomic<u32>>;
// Target mode (entry point `targets`) only: per source pixel of A / of B, (target x, target y,
// magnification, unused).
@group(0) @binding(5) var<storage, read> targets_a: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> targets_b: array<vec4<f32>>;

fn depth_test(pos: vec2<f32>, key: u32) {
    let w = params.width;
    let h = params.height;
    if !on_canvas(pos, w, h) {
        return;
    }
    let fp = footprint(pos);
    for (var k = 0u; k < 4u; k++) {
        let j = footprint_index(fp, k, w, h);
        let wt = footprint_weight(fp, k);
        if j >= 0 && wt > 0.0 && wt >= params.depth_min_weight {
            atomicMax(&depth[u32(j)], key);
        }
    }
}

// The depth key of the splat of A's (id.z = 0) or B's (1) pixel, 0 where none is splatted.
fn source_key(id: vec3<u32>) -> u32 {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h || id.z > 1u {
        return 0u;
    }
    if (id.z == 0u && params.use_a == 0u) || (id.z == 1u && params.use_b == 0u) {
        return 0u;
    }
    return keys[id.z * w * h + id.y * w + id.x];
}

// Views: each pixel lands at p + scale·F(p). The close-up's loops live in their own entry point
// (see splat_accumulate).
@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let key = source_key(id);
    if key == 0u {
        return;
    }
    let i = id.y * params.width + id.x;
    var pos = vec2<f32>(f32(id.x) + 0.5, f32(id.y) + 0.5);
    if id.z == 0u {
        pos += params.scale_a * flow_ab[i];
    } else {
        pos += params.scale_b * flow_ba[i];
    }
    depth_test(pos, key);
}

// Close-up (target mode): sub-samples spread over each pixel's magnified footprint at its target.
@compute @workgroup_size(8, 8, 1)
fn targets(@builtin(global_invocation_id) id: vec3<u32>) {
    let key = source_key(id);
    if key == 0u {
        return;
    }
    // Kept in this entry point's bindings so that both take the same buffers in the same order
    // (the host binds them by position).
    _ = &flow_ab;
    _ = &flow_ba;
    let i = id.y * params.width + id.x;
    let dst = select(targets_b[i], targets_a[i], id.z == 0u);
    let m = dst.z;
    let sub = sub_samples(m);
    for (var v = 0u; v < sub; v++) {
        for (var u = 0u; u < sub; u++) {
            depth_test(dst.xy + m * sub_offset(u, v, sub), key);
        }
    }
}

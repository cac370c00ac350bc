// View mode, after the flow splats: at each target pixel q, each image's projected flow F̄ (the
// weighted mean of the flows of its splats that passed the depth test) says where q comes from:
// A at q − scale_a·F̄_AB, B at q − scale_b·F̄_BA. The image is sampled there bilinearly (clamped
// to the border), one interpolation of the source instead of a splat-then-normalise low pass,
// and the colour replaces the flow sums in the accumulator (f32 bits in slots 0..3) for the
// fusion. Where the winning surface is visible in the other image, the same flow also says where
// q lies in that image (B at q + scale_b·F̄_AB, A at q + scale_a·F̄_BA), and the colour blends
// both samples by the fusion weights, as a camera at t sees a surface both images see; the two
// samples' difference B − A feeds the colour transfer of the one-sided pixels. Also writes, for the hole filling, the fused motion M = F̄_AB ≈ −F̄_BA (weighted as
// the fusion weights the two images), zero where nothing landed.
#import view_params

@group(0) @binding(0) var<uniform> params: ViewPassParams;
@group(0) @binding(1) var<storage, read_write> accum: array<u32>;
@group(0) @binding(2) var<storage, read> image_a: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> image_b: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> motion_out: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> depth: array<u32>;
@group(0) @binding(6) var<storage, read_write> diff_out: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> diff_aux_out: array<vec2<f32>>;

// Keep in sync with fuse_views.wgsl.
const CONF_FLOOR: f32 = 0.001;
const UNKNOWN_PARALLAX: f32 = 1.0e6;

fn sample_a(pos: vec2<f32>) -> vec4<f32> {
    let b = bilinear(pos, params.width, params.height);
    return bilinear_mix(b, image_a[b.i00], image_a[b.i10], image_a[b.i01], image_a[b.i11]);
}

fn sample_b(pos: vec2<f32>) -> vec4<f32> {
    let b = bilinear(pos, params.width, params.height);
    return bilinear_mix(b, image_b[b.i00], image_b[b.i10], image_b[b.i01], image_b[b.i11]);
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h {
        return;
    }
    let i = id.y * w + id.x;
    let q = vec2<f32>(f32(id.x) + 0.5, f32(id.y) + 0.5);
    let winner = depth[i];
    let visible = (winner & KEY_VISIBLE) != 0u;
    let wa = params.weight_a;
    let wb = params.weight_b;
    var motion = vec2<f32>(0.0);
    var total = 0.0;
    var diff = vec4<f32>(0.0);
    var coverage = 0.0;
    for (var k = 0u; k < 2u; k++) {
        let base = i * ACCUM_STRIDE + k * 6u;
        let wsum = accum[base + 5u];
        if wsum == 0u {
            continue;
        }
        let norm = ACCUM_SCALE / (FLOW_SCALE * f32(wsum));
        let f = vec2<f32>(f32(bitcast<i32>(accum[base + 0u])), f32(bitcast<i32>(accum[base + 1u]))) * norm;
        let conf = f32(accum[base + 4u]) / f32(wsum);
        let cov = min(f32(wsum) / ACCUM_SCALE, 1.0);
        var c: vec4<f32>;
        var fw: f32;
        if k == 0u {
            c = sample_a(q - params.scale_a * f);
            fw = wa * cov * max(conf, CONF_FLOOR);
            motion += fw * f;
            if visible && wb > 0.0 {
                let other = sample_b(q + params.scale_b * f);
                diff += fw * (other - c);
                c = (wa * c + wb * other) / (wa + wb);
            }
        } else {
            c = sample_b(q - params.scale_b * f);
            fw = wb * cov * max(conf, CONF_FLOOR);
            motion -= fw * f;
            if visible && wa > 0.0 {
                let other = sample_a(q + params.scale_a * f);
                diff += fw * (c - other);
                c = (wa * other + wb * c) / (wa + wb);
            }
        }
        c = clamp(c, vec4<f32>(0.0), vec4<f32>(1.0));
        coverage = max(coverage, cov);
        accum[base + 0u] = bitcast<u32>(c.x);
        accum[base + 1u] = bitcast<u32>(c.y);
        accum[base + 2u] = bitcast<u32>(c.z);
        accum[base + 3u] = bitcast<u32>(c.w);
        total += fw;
    }
    if total > 0.0 {
        motion = motion / total;
    }
    motion_out[i] = vec4<f32>(motion, 0.0, 0.0);
    if visible && total > 0.0 && wa > 0.0 && wb > 0.0 {
        diff_out[i] = diff / total;
        diff_aux_out[i] = vec2<f32>(coverage, f32(key_parallax_q(winner)) / PARALLAX_STEPS);
    } else {
        diff_out[i] = vec4<f32>(0.0);
        diff_aux_out[i] = vec2<f32>(0.0, 0.0);
    }
}

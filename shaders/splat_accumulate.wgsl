// Second splat pass: every splat whose key passes the depth test against the pixel's winner adds
// colour·weight (or, resampling, where the pixel maps back to in its source ·weight),
// confidence·weight and weight into its image's fixed-point accumulators with integer atomics,
// so the sums (and the output) do not depend on the order of the threads.
// In target mode (close-up) each source pixel is splatted as sub-samples spread over its
// magnified footprint, each with the source colour sampled bilinearly at its offset (or,
// resampling, its own source point), so a magnified surface is resampled instead of breaking
// into isolated dots.
#import common
#import view_params

@group(0) @binding(0) var<uniform> params: ViewPassParams;
@group(0) @binding(1) var<storage, read> image_a: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> image_b: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> flow_ab: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> flow_ba: array<vec2<f32>>;
@group(0) @binding(5) var<storage, read> keys: array<u32>;
@group(0) @binding(6) var<storage, read> depth: array<u32>;
// Per target pixel: A's r, g, b, a sums (resampling: displacement x, y and their weight, see
// displacement_q); B's; (A's confidence, A's weight, B's confidence, B's weight). Three buffers
// of 16 bytes a pixel rather than one of 48, so that no binding outgrows the storage binding
// limit up to 3840×2160 on lavapipe (128 MiB).
@group(0) @binding(7) var<storage, read_write> accum_colour_a: array<atomic<u32>>;
@group(0) @binding(8) var<storage, read_write> accum_colour_b: array<atomic<u32>>;
@group(0) @binding(9) var<storage, read_write> accum_weights: array<atomic<u32>>;
// Target mode (entry point `targets`) only: per source pixel of A / of B, (target x, target y,
// magnification, unused).
@group(0) @binding(10) var<storage, read> targets_a: array<vec4<f32>>;
@group(0) @binding(11) var<storage, read> targets_b: array<vec4<f32>>;

// The accumulation's modes, one pipeline each (`AccumulateMode` in src/views/mod.rs, keep in
// sync): the host sets them from the same `ViewPassParams` it uploads. Constants rather than
// branches on the uniform, because on lavapipe the sums a mode never adds still cost much of
// what adding them would. RESAMPLE: `params.resample != 0`; ALPHA_SUM: the colour mode's alpha
// sum (`params.opaque == 0`); CONFIDENCE_SUM: `params.fusion_confidence > 0`.
override RESAMPLE: bool = true;
override ALPHA_SUM: bool = false;
override CONFIDENCE_SUM: bool = false;

fn add_colour(image: u32, c: u32, value: u32) {
    if image == 0u {
        atomicAdd(&accum_colour_a[c], value);
    } else {
        atomicAdd(&accum_colour_b[c], value);
    }
}

// Resample mode: where each tap's target pixel centre `jc` maps back to in the source image,
// relative to `jc` — the splat's source point `src` plus the tap's offset from the landing
// point `pos`, shrunk by the splat's magnification `m` — in 1/DISP_STEPS px, biased to be
// non-negative. Out-of-range values are clamped (a splat on the canvas is never that far).
fn displacement_q(src: vec2<f32>, pos: vec2<f32>, jc: vec2<f32>, m: f32) -> vec2<u32> {
    let range = displacement_range(params.width, params.height);
    let d = clamp(src + (jc - pos) / m - jc, vec2<f32>(-range), vec2<f32>(range));
    return vec2<u32>(round((d + vec2<f32>(range)) * DISP_STEPS));
}

fn accumulate(pos: vec2<f32>, src: vec2<f32>, m: f32, colour_in: vec4<f32>, key: u32, image: u32) {
    let w = params.width;
    let h = params.height;
    if !on_canvas(pos, w, h) {
        return;
    }
    let colour = clamp(colour_in, vec4<f32>(0.0), vec4<f32>(1.0));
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
        let base = u32(j) * 4u;
        let s = wt * ACCUM_SCALE;
        // Both modes add their first three sums through the same atomics.
        var sums: vec3<u32>;
        if RESAMPLE {
            // (Σ s'·dx, Σ s'·dy, Σ s') with a coarser weight s' so that the sums stay in u32
            // (see DISP_WEIGHT_SCALE); every tap that passes counts at least 1.
            let jc = vec2<f32>(f32(fp.x0 + i32(k & 1u)), f32(fp.y0 + i32(k >> 1u))) + vec2<f32>(0.5);
            let q = displacement_q(src, pos, jc, m);
            let sd = max(u32(round(wt * DISP_WEIGHT_SCALE)), 1u);
            sums = vec3<u32>(sd * q.x, sd * q.y, sd);
        } else {
            sums = vec3<u32>(round(colour.xyz * s));
        }
        add_colour(image, base + 0u, sums.x);
        add_colour(image, base + 1u, sums.y);
        add_colour(image, base + 2u, sums.z);
        // Opaque inputs: alpha's sum would equal the weight's; one atomic fewer per tap.
        if !RESAMPLE && ALPHA_SUM {
            add_colour(image, base + 3u, u32(round(colour.w * s)));
        }
        let wbase = base + image * 2u;
        if CONFIDENCE_SUM {
            atomicAdd(&accum_weights[wbase], u32(round(conf * s)));
        }
        atomicAdd(&accum_weights[wbase + 1u], u32(round(s)));
    }
}

// Source colour of image `image` at continuous position `pos`, bilinear, clamped to the border.
fn sample_source(image: u32, pos: vec2<f32>) -> vec4<f32> {
    let w = params.width;
    let h = params.height;
    let s = pos - vec2<f32>(0.5);
    let s0 = floor(s);
    let a = s - s0;
    let x0 = i32(s0.x);
    let y0 = i32(s0.y);
    let i00 = clamp_xy(x0, y0, w, h);
    let i10 = clamp_xy(x0 + 1, y0, w, h);
    let i01 = clamp_xy(x0, y0 + 1, w, h);
    let i11 = clamp_xy(x0 + 1, y0 + 1, w, h);
    var c00: vec4<f32>;
    var c10: vec4<f32>;
    var c01: vec4<f32>;
    var c11: vec4<f32>;
    if image == 0u {
        c00 = image_a[i00];
        c10 = image_a[i10];
        c01 = image_a[i01];
        c11 = image_a[i11];
    } else {
        c00 = image_b[i00];
        c10 = image_b[i10];
        c01 = image_b[i01];
        c11 = image_b[i11];
    }
    let top = c00 + (c10 - c00) * a.x;
    let bottom = c01 + (c11 - c01) * a.x;
    return top + (bottom - top) * a.y;
}

// The splat's own pixel of A (id.z = 0) or B (1): its colour and depth key; `splatted` is false
// where that image takes no part or the invocation lies outside the image.
struct Source {
    colour: vec4<f32>,
    key: u32,
    splatted: bool,
}

fn source(id: vec3<u32>) -> Source {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h || id.z > 1u {
        return Source(vec4<f32>(0.0), 0u, false);
    }
    if (id.z == 0u && params.use_a == 0u) || (id.z == 1u && params.use_b == 0u) {
        return Source(vec4<f32>(0.0), 0u, false);
    }
    let i = id.y * w + id.x;
    var colour: vec4<f32>;
    if id.z == 0u {
        colour = image_a[i];
    } else {
        colour = image_b[i];
    }
    return Source(colour, keys[id.z * w * h + i], true);
}

// Views: each pixel lands at p + scale·F(p). A separate entry point from the close-up's, not a
// branch on a uniform: on lavapipe the close-up's sub-sample loops in the same function halve
// this one's speed even where they are never entered.
@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let s = source(id);
    if !s.splatted {
        return;
    }
    let i = id.y * params.width + id.x;
    let p = vec2<f32>(f32(id.x) + 0.5, f32(id.y) + 0.5);
    var pos = p;
    if id.z == 0u {
        pos += params.scale_a * flow_ab[i];
    } else {
        pos += params.scale_b * flow_ba[i];
    }
    accumulate(pos, p, 1.0, s.colour, s.key, id.z);
}

// Close-up (target mode): each pixel lands at its per-pixel target, as sub-samples spread over its
// magnified footprint.
@compute @workgroup_size(8, 8, 1)
fn targets(@builtin(global_invocation_id) id: vec3<u32>) {
    let s = source(id);
    if !s.splatted {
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
    let p = vec2<f32>(f32(id.x) + 0.5, f32(id.y) + 0.5);
    if sub == 1u {
        accumulate(dst.xy, p, m, s.colour, s.key, id.z);
        return;
    }
    for (var v = 0u; v < sub; v++) {
        for (var u = 0u; u < sub; u++) {
            let d = sub_offset(u, v, sub);
            // Resampling samples the source itself later: no colour needed here.
            var c = s.colour;
            if !RESAMPLE {
                c = sample_source(id.z, p + d);
            }
            accumulate(dst.xy + m * d, p + d, m, c, s.key, id.z);
        }
    }
}

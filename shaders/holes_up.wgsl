// Pull step of the background-biased push-pull hole filling: each fine cell keeps its own colour
// in proportion to its coverage and takes the rest from the (already filled) coarser level,
// interpolated from the 4 nearest coarse cells with bilinear × background-biased weights, so a
// hole is filled from the far side of its border rather than by smearing the foreground.
#import hole_params

@group(0) @binding(0) var<uniform> params: HoleLevelParams;
@group(0) @binding(1) var<storage, read> coarse_colour: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> coarse_aux: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> fine_colour: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> fine_aux: array<vec2<f32>>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.fine_width || id.y >= params.fine_height {
        return;
    }
    let o = id.y * params.fine_width + id.x;
    let own = fine_aux[o];
    if own.x >= 1.0 {
        return;
    }
    // Fine centre (i + 0.5) lies at (i + 0.5) / 2 in coarse pixels.
    let p = (vec2<f32>(f32(id.x), f32(id.y)) + vec2<f32>(0.5)) * 0.5 - vec2<f32>(0.5);
    let b = floor(p);
    let f = p - b;
    let cw = i32(params.coarse_width);
    let ch = i32(params.coarse_height);
    var far = 3.4e38;
    for (var k = 0u; k < 4u; k++) {
        let x = clamp(i32(b.x) + i32(k & 1u), 0, cw - 1);
        let y = clamp(i32(b.y) + i32(k >> 1u), 0, ch - 1);
        let a = coarse_aux[y * cw + x];
        let wx = select(1.0 - f.x, f.x, (k & 1u) == 1u);
        let wy = select(1.0 - f.y, f.y, (k & 2u) == 2u);
        if a.x > 0.0 && wx * wy > 0.0 {
            far = min(far, a.y);
        }
    }
    var c = vec4<f32>(0.0);
    var d = 0.0;
    var total = 0.0;
    for (var k = 0u; k < 4u; k++) {
        let x = clamp(i32(b.x) + i32(k & 1u), 0, cw - 1);
        let y = clamp(i32(b.y) + i32(k >> 1u), 0, ch - 1);
        let j = y * cw + x;
        let a = coarse_aux[j];
        let wx = select(1.0 - f.x, f.x, (k & 1u) == 1u);
        let wy = select(1.0 - f.y, f.y, (k & 2u) == 2u);
        if a.x > 0.0 && wx * wy > 0.0 {
            let wt = wx * wy * a.x * exp(-(a.y - far) / params.background_sigma);
            c += wt * coarse_colour[j];
            d += wt * a.y;
            total += wt;
        }
    }
    if total <= 0.0 {
        return;
    }
    let keep = max(own.x, 0.0);
    let from_coarse = c / total;
    fine_colour[o] = keep * fine_colour[o] + (1.0 - keep) * from_coarse;
    fine_aux[o] = vec2<f32>(1.0, select(d / total, own.y, keep > 0.0));
}

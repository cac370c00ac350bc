// Push step of the background-biased push-pull hole filling: each coarse cell averages its 2×2
// fine cells, weighted by coverage × exp(−(parallax − farthest parallax)/sigma), so a cell that
// holds both a foreground and a background surface passes the background on. Coverage of the
// cell is min(1, Σ coverage); its parallax is the same weighted mean. Pixels of unknown surface
// (`UNKNOWN_PARALLAX`) stay out.
#import hole_params

@group(0) @binding(0) var<uniform> params: HoleLevelParams;
@group(0) @binding(1) var<storage, read> fine_colour: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> fine_aux: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> coarse_colour: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> coarse_aux: array<vec2<f32>>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.coarse_width || id.y >= params.coarse_height {
        return;
    }
    var far = 3.4e38;
    var cov = 0.0;
    for (var k = 0u; k < 4u; k++) {
        let x = min(id.x * 2u + (k & 1u), params.fine_width - 1u);
        let y = min(id.y * 2u + (k >> 1u), params.fine_height - 1u);
        let a = fine_aux[y * params.fine_width + x];
        if known_surface(a) {
            far = min(far, a.y);
            cov += a.x;
        }
    }
    var c = vec4<f32>(0.0);
    var d = 0.0;
    var total = 0.0;
    if cov > 0.0 {
        for (var k = 0u; k < 4u; k++) {
            let x = min(id.x * 2u + (k & 1u), params.fine_width - 1u);
            let y = min(id.y * 2u + (k >> 1u), params.fine_height - 1u);
            let j = y * params.fine_width + x;
            let a = fine_aux[j];
            if known_surface(a) {
                let wt = a.x * exp(-(a.y - far) / params.background_sigma);
                c += wt * fine_colour[j];
                d += wt * a.y;
                total += wt;
            }
        }
    }
    let o = id.y * params.coarse_width + id.x;
    if total > 0.0 {
        coarse_colour[o] = c / total;
        coarse_aux[o] = vec2<f32>(min(cov, 1.0), d / total);
    } else {
        coarse_colour[o] = vec4<f32>(0.0);
        coarse_aux[o] = vec2<f32>(0.0, 0.0);
    }
}

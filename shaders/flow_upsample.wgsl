// Flow of a coarser level, sampled bilinearly at this level's pixel centres and scaled by the
// size ratio (≈ 2), as the initial guess for this level.
#import common
#import flow_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> coarse: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read_write> fine: array<vec2<f32>>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    let cw = params.coarse_width;
    let ch = params.coarse_height;
    let ratio = vec2<f32>(f32(cw) / f32(params.width), f32(ch) / f32(params.height));
    let pos = (vec2<f32>(f32(id.x), f32(id.y)) + vec2<f32>(0.5)) * ratio;
    let f = clamp(pos - vec2<f32>(0.5), vec2<f32>(-1.0), vec2<f32>(f32(cw), f32(ch)));
    let f0 = floor(f);
    let a = f - f0;
    let x0 = i32(f0.x);
    let y0 = i32(f0.y);
    let p00 = coarse[clamp_xy(x0, y0, cw, ch)];
    let p10 = coarse[clamp_xy(x0 + 1, y0, cw, ch)];
    let p01 = coarse[clamp_xy(x0, y0 + 1, cw, ch)];
    let p11 = coarse[clamp_xy(x0 + 1, y0 + 1, cw, ch)];
    let top = p00 + (p10 - p00) * a.x;
    let bottom = p01 + (p11 - p01) * a.x;
    fine[id.y * params.width + id.x] = (top + (bottom - top) * a.y) / ratio;
}

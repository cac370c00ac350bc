// Edge-aware upsampling of the finest solved level's flow and confidence to full resolution in
// one pass (joint-bilateral, guided by the full-resolution luma): each output pixel averages the
// 2×2 coarse vectors around it with bilinear × colour-similarity × confidence weights, so a
// vector does not leak across an intensity edge into the other surface. Four pixels along a row
// per invocation.
#import common
#import flow_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> coarse_flow: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> coarse_confidence: array<f32>;
@group(0) @binding(3) var<storage, read> coarse_guide: array<f32>;
@group(0) @binding(4) var<storage, read> guide: array<f32>;
@group(0) @binding(5) var<storage, read_write> flow: array<vec2<f32>>;
@group(0) @binding(6) var<storage, read_write> confidence: array<f32>;

fn one(x: u32, y: u32, ratio: vec2<f32>, inv_c: f32) {
    let cw = params.coarse_width;
    let ch = params.coarse_height;
    let i = y * params.width + x;
    let g = guide[i];
    let pos = (vec2<f32>(f32(x), f32(y)) + vec2<f32>(0.5)) * ratio;
    let f = clamp(pos - vec2<f32>(0.5), vec2<f32>(-1.0), vec2<f32>(f32(cw), f32(ch)));
    let f0 = floor(f);
    let a = f - f0;
    let x0 = i32(f0.x);
    let y0 = i32(f0.y);
    let j = array<u32, 4>(
        clamp_xy(x0, y0, cw, ch),
        clamp_xy(x0 + 1, y0, cw, ch),
        clamp_xy(x0, y0 + 1, cw, ch),
        clamp_xy(x0 + 1, y0 + 1, cw, ch),
    );
    let bil = vec4<f32>((1.0 - a.x) * (1.0 - a.y), a.x * (1.0 - a.y), (1.0 - a.x) * a.y, a.x * a.y);
    var sum = vec2<f32>(0.0);
    var total = 0.0;
    var csum = 0.0;
    var ctotal = 0.0;
    for (var k = 0u; k < 4u; k++) {
        let dc = coarse_guide[j[k]] - g;
        let c = 1.0 / (1.0 + dc * dc * inv_c);
        let wc = bil[k] * c * c + 1e-6;
        let conf = coarse_confidence[j[k]];
        let wf = wc * max(conf, 1e-3);
        sum += wf * coarse_flow[j[k]];
        total += wf;
        csum += wc * conf;
        ctotal += wc;
    }
    flow[i] = sum / (total * ratio);
    confidence[i] = csum / ctotal;
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let x = id.x * 4u;
    if x >= params.width || id.y >= params.height {
        return;
    }
    let ratio = vec2<f32>(
        f32(params.coarse_width) / f32(params.width),
        f32(params.coarse_height) / f32(params.height),
    );
    let inv_c = 1.0 / (2.0 * params.colour_sigma * params.colour_sigma);
    let n = min(params.width - x, 4u);
    for (var k = 0u; k < n; k++) {
        one(x + k, id.y, ratio, inv_c);
    }
}

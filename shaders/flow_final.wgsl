// Edge-aware upsampling of the finest solved level's flow and confidence to full resolution in
// one pass (joint-bilateral, guided by the full-resolution luma): each output pixel averages the
// 2×2 coarse vectors around it with bilinear × colour-similarity × confidence weights, so a
// vector does not leak across an intensity edge into the other surface. Four pixels along a row
// per invocation; with a coarse level at most half the size their 2×2 neighbourhoods lie in four
// coarse columns, loaded once for all four.
#import common
#import flow_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> coarse_flow: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> coarse_confidence: array<f32>;
@group(0) @binding(3) var<storage, read> coarse_guide: array<f32>;
@group(0) @binding(4) var<storage, read> guide: array<f32>;
@group(0) @binding(5) var<storage, read_write> flow: array<vec2<f32>>;
@group(0) @binding(6) var<storage, read_write> confidence: array<f32>;

// One coarse pixel: flow, confidence, guide luma.
fn coarse(x: i32, y: i32) -> vec4<f32> {
    let j = clamp_xy(x, y, params.coarse_width, params.coarse_height);
    return vec4<f32>(coarse_flow[j], coarse_confidence[j], coarse_guide[j]);
}

fn pick(d: i32, a0: vec4<f32>, a1: vec4<f32>, a2: vec4<f32>, a3: vec4<f32>) -> vec4<f32> {
    return select(select(select(a0, a1, d == 1), a2, d == 2), a3, d == 3);
}

// Running sums: confidence-weighted flow (xy) and its weight (z); colour-weighted confidence
// and its weight are in the second vector.
struct Acc {
    a: vec3<f32>,
    c: vec2<f32>,
}

fn tap(acc: Acc, t: vec4<f32>, wb: f32, g: f32, inv_c: f32) -> Acc {
    let dc = t.w - g;
    let c = 1.0 / (1.0 + dc * dc * inv_c);
    let wc = wb * c * c + 1e-6;
    let wf = wc * max(t.z, 1e-3);
    return Acc(acc.a + vec3<f32>(wf * t.xy, wf), acc.c + vec2<f32>(wc * t.z, wc));
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let x = id.x * 4u;
    if x >= w || id.y >= params.height {
        return;
    }
    let cw = params.coarse_width;
    let ch = params.coarse_height;
    let ratio = vec2<f32>(f32(cw) / f32(w), f32(ch) / f32(params.height));
    let inv_c = 1.0 / (2.0 * params.colour_sigma * params.colour_sigma);
    let fy = clamp((f32(id.y) + 0.5) * ratio.y - 0.5, -1.0, f32(ch));
    let y0 = i32(floor(fy));
    let ay = fy - f32(y0);
    let fx0 = clamp((f32(x) + 0.5) * ratio.x - 0.5, -1.0, f32(cw));
    let c0 = i32(floor(fx0));
    let t0 = coarse(c0, y0);
    let t1 = coarse(c0 + 1, y0);
    let t2 = coarse(c0 + 2, y0);
    let t3 = coarse(c0 + 3, y0);
    let b0 = coarse(c0, y0 + 1);
    let b1 = coarse(c0 + 1, y0 + 1);
    let b2 = coarse(c0 + 2, y0 + 1);
    let b3 = coarse(c0 + 3, y0 + 1);
    for (var k = 0u; k < 4u; k++) {
        if x + k >= w {
            break;
        }
        let i = id.y * w + x + k;
        let g = guide[i];
        let fx = clamp((f32(x + k) + 0.5) * ratio.x - 0.5, -1.0, f32(cw));
        let cx = i32(floor(fx));
        let ax = fx - f32(cx);
        let d = cx - c0;
        var acc = Acc(vec3<f32>(0.0), vec2<f32>(0.0));
        acc = tap(acc, pick(d, t0, t1, t2, t3), (1.0 - ax) * (1.0 - ay), g, inv_c);
        acc = tap(acc, pick(d + 1, t0, t1, t2, t3), ax * (1.0 - ay), g, inv_c);
        acc = tap(acc, pick(d, b0, b1, b2, b3), (1.0 - ax) * ay, g, inv_c);
        acc = tap(acc, pick(d + 1, b0, b1, b2, b3), ax * ay, g, inv_c);
        flow[i] = acc.a.xy / (acc.a.z * ratio);
        confidence[i] = acc.c.x / acc.c.y;
    }
}

// The vertical half of the window sum of the mismatch, then the regularised 2×2 solve
// (G + λI) du = −b, and the flow update, for four pixels down a column per invocation (twelve
// loads of the mismatch instead of nine per pixel). λ keeps flat regions from exploding; the step
// clamp keeps one bad linearisation from throwing a pixel out of its basin.
#import common
#import flow_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> tensor: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> mismatch_h: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> flow: array<vec2<f32>>;

fn at(x: i32, y: i32) -> vec2<f32> {
    return mismatch_h[clamp_xy(x, y, params.width, params.height)];
}

fn update(i: u32, b: vec2<f32>) {
    let g = tensor[i];
    let gxx = g.x + params.lambda;
    let gxy = g.y;
    let gyy = g.z + params.lambda;
    let det = gxx * gyy - gxy * gxy;
    var du = vec2<f32>(-(gyy * b.x - gxy * b.y), -(gxx * b.y - gxy * b.x)) / det;
    let len = length(du);
    if len > params.max_step {
        du = du * (params.max_step / len);
    }
    flow[i] = flow[i] + du;
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y * 4u >= h {
        return;
    }
    let x = i32(id.x);
    let y = i32(id.y * 4u);
    let a = array<vec2<f32>, 12>(
        at(x, y - 4), at(x, y - 3), at(x, y - 2), at(x, y - 1), at(x, y), at(x, y + 1),
        at(x, y + 2), at(x, y + 3), at(x, y + 4), at(x, y + 5), at(x, y + 6), at(x, y + 7),
    );
    let k = params.window[0];
    let k4 = params.window[1].x;
    let base = id.y * 4u * w + id.x;
    let n = min(h - id.y * 4u, 4u);
    update(base, k.x * a[4] + k.y * (a[3] + a[5]) + k.z * (a[2] + a[6]) + k.w * (a[1] + a[7]) + k4 * (a[0] + a[8]));
    if n > 1u {
        update(base + w, k.x * a[5] + k.y * (a[4] + a[6]) + k.z * (a[3] + a[7]) + k.w * (a[2] + a[8]) + k4 * (a[1] + a[9]));
    }
    if n > 2u {
        update(base + 2u * w, k.x * a[6] + k.y * (a[5] + a[7]) + k.z * (a[4] + a[8]) + k.w * (a[3] + a[9]) + k4 * (a[2] + a[10]));
    }
    if n > 3u {
        update(base + 3u * w, k.x * a[7] + k.y * (a[6] + a[8]) + k.z * (a[5] + a[9]) + k.w * (a[4] + a[10]) + k4 * (a[3] + a[11]));
    }
}

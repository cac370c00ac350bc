// The vertical half of the window sum of the mismatch, then the regularised 2×2 solve
// (G + λI) du = −b, and the flow update, for four pixels down a column per invocation (twelve
// loads of the mismatch instead of nine per pixel). λ keeps flat regions from exploding; the step
// clamp keeps one bad linearisation from throwing a pixel out of its basin.
//
// `with_offset` does the same with the four-channel mismatch (Ix·It, Iy·It, It, 0), whose
// horizontal half flow_window_blur summed, for the brightness-offset compensation (weight
// κ = params.offset_weight): each
// window's own brightness offset c is solved for along with du, i.e. Σ w (It + g·du − c)² is
// minimised over both. Eliminating c leaves G' = G − κ ḡḡᵀ and b' = b − κ ḡ·mean(It), with ḡ
// and mean(It) the window means (the weights sum to one). A tone curve that the colour
// correction matched only approximately leaves such an offset in every window, and
// uncompensated it biases du wherever the texture is faint.
#import common
#import flow_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> tensor: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> mismatch_h: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> flow: array<vec2<f32>>;
// `with_offset` binds the four-channel mismatch's horizontal sums at 2 instead, and the
// gradient's mean.
@group(0) @binding(2) var<storage, read> mismatch_h4: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> gradient_mean: array<vec2<f32>>;

fn at(x: i32, y: i32) -> vec2<f32> {
    return mismatch_h[clamp_xy(x, y, params.width, params.height)];
}

fn update(i: u32, b: vec2<f32>) {
    let g = tensor[i];
    solve_and_update(i, g.x, g.y, g.z, b);
}

fn at4(x: i32, y: i32) -> vec4<f32> {
    return mismatch_h4[clamp_xy(x, y, params.width, params.height)];
}

fn update_with_offset(i: u32, sums: vec4<f32>) {
    let g = tensor[i];
    let mean = gradient_mean[i];
    let m = mean * params.offset_weight;
    solve_and_update(i, g.x - m.x * mean.x, g.y - m.x * mean.y, g.z - m.y * mean.y, sums.xy - m * sums.z);
}

fn solve_and_update(i: u32, txx: f32, txy: f32, tyy: f32, b: vec2<f32>) {
    let gxx = txx + params.lambda;
    let gxy = txy;
    let gyy = tyy + params.lambda;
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
    let base = id.y * 4u * w + id.x;
    let n = min(h - id.y * 4u, 4u);
    update(base, window_at2(a, 4u));
    if n > 1u {
        update(base + w, window_at2(a, 5u));
    }
    if n > 2u {
        update(base + 2u * w, window_at2(a, 6u));
    }
    if n > 3u {
        update(base + 3u * w, window_at2(a, 7u));
    }
}

@compute @workgroup_size(8, 8)
fn with_offset(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y * 4u >= h {
        return;
    }
    let x = i32(id.x);
    let y = i32(id.y * 4u);
    let a = array<vec4<f32>, 12>(
        at4(x, y - 4), at4(x, y - 3), at4(x, y - 2), at4(x, y - 1), at4(x, y), at4(x, y + 1),
        at4(x, y + 2), at4(x, y + 3), at4(x, y + 4), at4(x, y + 5), at4(x, y + 6), at4(x, y + 7),
    );
    let base = id.y * 4u * w + id.x;
    let n = min(h - id.y * 4u, 4u);
    update_with_offset(base, window_at4(a, 4u));
    if n > 1u {
        update_with_offset(base + w, window_at4(a, 5u));
    }
    if n > 2u {
        update_with_offset(base + 2u * w, window_at4(a, 6u));
    }
    if n > 3u {
        update_with_offset(base + 3u * w, window_at4(a, 7u));
    }
}

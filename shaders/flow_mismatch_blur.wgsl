// The horizontal half of the LK window applied to the mismatch vector (Ix·It, Iy·It): the same
// nine-tap window as flow_window_blur, but on two channels, so half the loads of the four-channel
// version. flow_solve does the vertical half.
#import common
#import flow_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> src: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec2<f32>>;

fn at(x: i32, y: i32) -> vec2<f32> {
    return src[clamp_xy(x, y, params.width, params.height)];
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    if id.x * 4u >= w || id.y >= params.height {
        return;
    }
    let x = i32(id.x * 4u);
    let y = i32(id.y);
    let a = array<vec2<f32>, 12>(
        at(x - 4, y), at(x - 3, y), at(x - 2, y), at(x - 1, y), at(x, y), at(x + 1, y),
        at(x + 2, y), at(x + 3, y), at(x + 4, y), at(x + 5, y), at(x + 6, y), at(x + 7, y),
    );
    let base = id.y * w + id.x * 4u;
    let n = min(w - id.x * 4u, 4u);
    dst[base] = window_at2(a, 4u);
    if n > 1u {
        dst[base + 1u] = window_at2(a, 5u);
    }
    if n > 2u {
        dst[base + 2u] = window_at2(a, 6u);
    }
    if n > 3u {
        dst[base + 3u] = window_at2(a, 7u);
    }
}

// One separable half of the LK window on two channels: the horizontal half of the mismatch
// (Ix·It, Iy·It) sum that flow_solve completes, and both halves of the template gradient's window
// mean for the offset compensation of flow_solve's `with_offset`. The same nine-tap window as
// flow_window_blur, half its loads.
#import common
#import flow_params

@group(0) @binding(0) var<uniform> params: FlowLevelParams;
@group(0) @binding(1) var<storage, read> src: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec2<f32>>;

fn at(x: i32, y: i32) -> vec2<f32> {
    return src[clamp_xy(x, y, params.width, params.height)];
}

@compute @workgroup_size(8, 8)
fn horizontal(@builtin(global_invocation_id) id: vec3<u32>) {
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

@compute @workgroup_size(8, 8)
fn vertical(@builtin(global_invocation_id) id: vec3<u32>) {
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
    dst[base] = window_at2(a, 4u);
    if n > 1u {
        dst[base + w] = window_at2(a, 5u);
    }
    if n > 2u {
        dst[base + 2u * w] = window_at2(a, 6u);
    }
    if n > 3u {
        dst[base + 3u * w] = window_at2(a, 7u);
    }
}

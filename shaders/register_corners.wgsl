// Corner score for registration (DESIGN §2.2): the smaller eigenvalue of the structure tensor
// (Shi–Tomasi) over a box window. register_cell_best.wgsl then picks the best pixel per cell.
#import common

// Keep in sync with `CornerParams` in src/gpu_data.rs.
struct CornerParams {
    width: u32,
    height: u32,
    radius: u32,
    margin: u32,
    cell: u32,
    cells_x: u32,
    cells_y: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: CornerParams;
@group(0) @binding(1) var<storage, read> luma: array<f32>;
@group(0) @binding(2) var<storage, read_write> score: array<f32>;

fn at(x: i32, y: i32) -> f32 {
    return luma[clamp_xy(x, y, params.width, params.height)];
}

@compute @workgroup_size(8, 8)
fn min_eigen(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h {
        return;
    }
    let i = id.y * w + id.x;
    // Corners near the border cannot be tracked with a full window, so they score 0.
    let m = params.margin;
    if id.x < m || id.y < m || id.x + m >= w || id.y + m >= h {
        score[i] = 0.0;
        return;
    }
    let r = i32(params.radius);
    var sxx = 0.0;
    var sxy = 0.0;
    var syy = 0.0;
    for (var dy = -r; dy <= r; dy++) {
        for (var dx = -r; dx <= r; dx++) {
            let x = i32(id.x) + dx;
            let y = i32(id.y) + dy;
            let gx = 0.5 * (at(x + 1, y) - at(x - 1, y));
            let gy = 0.5 * (at(x, y + 1) - at(x, y - 1));
            sxx += gx * gx;
            sxy += gx * gy;
            syy += gy * gy;
        }
    }
    let area = f32((2 * r + 1) * (2 * r + 1));
    let a = sxx / area;
    let b = sxy / area;
    let c = syy / area;
    let half_diff = 0.5 * (a - c);
    score[i] = 0.5 * (a + c) - sqrt(half_diff * half_diff + b * b);
}

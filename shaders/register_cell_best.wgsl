// The best corner of each grid cell (registration, DESIGN §2.2), so that corners spread over the
// whole image instead of clustering on the most textured object. One invocation per cell.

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
@group(0) @binding(1) var<storage, read> score: array<f32>;
// Per cell: (pixel index or 0xffffffff, bitcast score).
@group(0) @binding(2) var<storage, read_write> best: array<vec2<u32>>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let cells = params.cells_x * params.cells_y;
    if id.x >= cells {
        return;
    }
    let cx = id.x % params.cells_x;
    let cy = id.x / params.cells_x;
    let x0 = cx * params.cell;
    let y0 = cy * params.cell;
    let x1 = min(x0 + params.cell, params.width);
    let y1 = min(y0 + params.cell, params.height);
    var best_i = 0xffffffffu;
    var best_s = 0.0;
    // Row-major scan with a strict comparison: ties go to the first pixel, deterministically.
    for (var y = y0; y < y1; y++) {
        for (var x = x0; x < x1; x++) {
            let i = y * params.width + x;
            let s = score[i];
            if s > best_s {
                best_s = s;
                best_i = i;
            }
        }
    }
    best[id.x] = vec2<u32>(best_i, bitcast<u32>(best_s));
}

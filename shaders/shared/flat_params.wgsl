// Parameters of the flat-area prior (pulled in with `#import flat_params`).
// Keep in sync with `FlatParams` in src/gpu_data.rs.
struct FlatParams {
    // Full-resolution image the flow belongs to.
    width: u32,
    height: u32,
    // Side of a square cell in pixels, and the cell grid.
    cell: u32,
    cells_w: u32,
    cells_h: u32,
    // Pixels around a cell that must be flat too, so that a cell touching an edge is a seed.
    margin: u32,
    // Least sum over a textured cell's pixels of the squared luma gradient along its mean
    // motion (normalised luma) for the cell to offer that motion.
    seed_energy: f32,
    _pad0: u32,
}

// Mean motion (px) below which a cell counts as still and any gradient direction informs.
// Keep in sync with `FLAT_STILL` in src/flow/mod.rs.
const FLAT_STILL: f32 = 1e-3;

// The pixels of cell (cx, cy): x in [x0, x1), y in [y0, y1), as (x0, y0, x1, y1); the last row
// and column of cells may be cut by the image.
fn cell_rect(params: FlatParams, cx: u32, cy: u32) -> vec4<u32> {
    let x0 = cx * params.cell;
    let y0 = cy * params.cell;
    let x1 = min(x0 + params.cell, params.width);
    let y1 = min(y0 + params.cell, params.height);
    return vec4<u32>(x0, y0, x1, y1);
}

// Cell records: `cells[c]` = (1 if flat else 0, the cell's flow, 1 if the cell is textured and
// its gradient along its mean flow reaches `seed_energy`), the flow being the mean, or for a
// cell that informs its pixels' flow weighted by that gradient squared; `state[c]` = (the flow
// the flat cell takes, 1 once it has one, 0).

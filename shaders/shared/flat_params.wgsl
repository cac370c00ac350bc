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
    _pad0: u32,
    _pad1: u32,
}

// Cell records: `cells[c]` = (1 if flat else 0, mean flow of the cell, 0); `state[c]` = (the
// flow the flat cell takes, 1 once it has one, 0).

// Flat-area prior, step 3 of 3: every pixel of a flat cell that was reached takes the cell's
// flow; every other pixel keeps its own. One invocation per cell: most cells of a photograph
// are not flat and return at once.
#import flat_params

@group(0) @binding(0) var<uniform> params: FlatParams;
@group(0) @binding(1) var<storage, read> cells: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> state: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> flow: array<vec2<f32>>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.cells_w || id.y >= params.cells_h {
        return;
    }
    let c = id.y * params.cells_w + id.x;
    let s = state[c];
    if cells[c].x == 0.0 || s.z == 0.0 {
        return;
    }
    let rect = cell_rect(params, id.x, id.y);
    for (var y = rect.y; y < rect.w; y++) {
        for (var x = rect.x; x < rect.z; x++) {
            flow[y * params.width + x] = s.xy;
        }
    }
}

// Flat-area prior, step 3 of 3: every pixel of a flat cell that was reached takes the cell's
// flow. A flat area is the connected set of pixels of its one colour; the cells only make the
// sweeps cheap. So a pixel of a textured cell within two cells of a reached flat cell (the
// margin keeps up to two cells beside an edge textured) belongs to that area and takes its
// flow when it and its four neighbours have exactly the area's luma: the flat side of an
// edge, whose own estimate is a blend with the other side's. The pixels next to the edge
// keep theirs, which the edge's own pixels are consistent with (a disoccluding edge whose
// neighbour moved with the far side would fail the forward-backward check and be filled
// with the far side's motion). Where several cells match, the smallest flow wins, as in the
// sweeps. Every other pixel keeps its own. One invocation per cell.
#import common
#import flat_params

@group(0) @binding(0) var<uniform> params: FlatParams;
@group(0) @binding(1) var<storage, read> cells: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> state: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> flow: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> luma: array<f32>;

const NEIGHBOURS: u32 = 8u;

// Whether the pixel and its four neighbours all have luma `l` (a neighbour outside the image
// clamps to the pixel itself).
fn interior_of(x: u32, y: u32, l: f32) -> bool {
    let w = params.width;
    let h = params.height;
    let xi = i32(x);
    let yi = i32(y);
    return luma[y * w + x] == l
        && luma[clamp_xy(xi - 1, yi, w, h)] == l
        && luma[clamp_xy(xi + 1, yi, w, h)] == l
        && luma[clamp_xy(xi, yi - 1, w, h)] == l
        && luma[clamp_xy(xi, yi + 1, w, h)] == l;
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.cells_w || id.y >= params.cells_h {
        return;
    }
    let c = id.y * params.cells_w + id.x;
    let rect = cell_rect(params, id.x, id.y);
    if cells[c].x != 0.0 {
        let s = state[c];
        if s.z == 0.0 {
            return;
        }
        for (var y = rect.y; y < rect.w; y++) {
            for (var x = rect.x; x < rect.z; x++) {
                flow[y * params.width + x] = s.xy;
            }
        }
        return;
    }
    // The reached flat cells one and two cells away along -x, +x, -y, +y: luma and flow.
    let offsets = array<vec2<i32>, NEIGHBOURS>(
        vec2<i32>(-1, 0), vec2<i32>(1, 0), vec2<i32>(0, -1), vec2<i32>(0, 1),
        vec2<i32>(-2, 0), vec2<i32>(2, 0), vec2<i32>(0, -2), vec2<i32>(0, 2),
    );
    var area_luma: array<f32, NEIGHBOURS>;
    var area_flow: array<vec2<f32>, NEIGHBOURS>;
    var count = 0u;
    for (var k = 0u; k < NEIGHBOURS; k++) {
        let n = vec2<i32>(id.xy) + offsets[k];
        if n.x < 0 || n.y < 0 || n.x >= i32(params.cells_w) || n.y >= i32(params.cells_h) {
            continue;
        }
        let nc = u32(n.y) * params.cells_w + u32(n.x);
        let s = state[nc];
        if cells[nc].x == 0.0 || s.z == 0.0 {
            continue;
        }
        let first = cell_rect(params, u32(n.x), u32(n.y));
        area_luma[count] = luma[first.y * params.width + first.x];
        area_flow[count] = s.xy;
        count++;
    }
    if count == 0u {
        return;
    }
    for (var y = rect.y; y < rect.w; y++) {
        for (var x = rect.x; x < rect.z; x++) {
            let i = y * params.width + x;
            var found = false;
            var best = vec2<f32>(0.0);
            for (var k = 0u; k < count; k++) {
                let v = area_flow[k];
                // Strictly smaller only: ties keep the earlier neighbour, the same every run.
                if (!found || dot(v, v) < dot(best, best)) && interior_of(x, y, area_luma[k]) {
                    best = v;
                    found = true;
                }
            }
            if found {
                flow[i] = best;
            }
        }
    }
}

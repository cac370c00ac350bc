// Flat-area prior, step 1 of 3: per cell, whether the image is exactly constant over the cell
// and a margin around it (no texture: the flow there carries no evidence of its own), and what
// a textured cell offers its flat neighbours: whether its image measures its motion, and the
// flow its pixels measured.
#import common
#import flat_params

@group(0) @binding(0) var<uniform> params: FlatParams;
@group(0) @binding(1) var<storage, read> luma: array<f32>;
@group(0) @binding(2) var<storage, read> flow: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> cells: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> state: array<vec4<f32>>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.cells_w || id.y >= params.cells_h {
        return;
    }
    let rect = cell_rect(params, id.x, id.y);
    let x0 = rect.x;
    let y0 = rect.y;
    let x1 = rect.z;
    let y1 = rect.w;
    // Exact equality: the luma is normalised by an affine map, which keeps equal values equal,
    // and any variation at all is texture the LK and the refinement can use.
    let first = luma[y0 * params.width + x0];
    var flat = true;
    let ey0 = select(0u, y0 - params.margin, y0 >= params.margin);
    let ex0 = select(0u, x0 - params.margin, x0 >= params.margin);
    let ey1 = min(y1 + params.margin, params.height);
    let ex1 = min(x1 + params.margin, params.width);
    for (var y = ey0; y < ey1 && flat; y++) {
        for (var x = ex0; x < ex1; x++) {
            if luma[y * params.width + x] != first {
                flat = false;
                break;
            }
        }
    }
    var sum = vec2<f32>(0.0);
    for (var y = y0; y < y1; y++) {
        var row = vec2<f32>(0.0);
        for (var x = x0; x < x1; x++) {
            row += flow[y * params.width + x];
        }
        sum += row;
    }
    let mean = sum / f32((x1 - x0) * (y1 - y0));
    // A textured cell informs its flat neighbours only where its image varies along its own
    // motion: an edge parallel to the motion (a panel's top edge under a sideways baseline)
    // measures nothing of the motion's length, which the smoothing carried in from elsewhere,
    // and as the smallest offer it would win. Without motion any gradient counts. What it
    // offers is its pixels' flow weighted by the same measure: that of the pixels that saw the
    // motion (an edge's own), not the blends of the flat pixels beside them, which had pulled
    // a near panel's offer towards the far side's motion.
    let speed = length(mean);
    let along = select(vec2<f32>(0.0), mean / speed, speed > FLAT_STILL);
    var energy = 0.0;
    var weighted = vec2<f32>(0.0);
    if !flat {
        let w = params.width;
        let h = params.height;
        for (var y = i32(y0); y < i32(y1); y++) {
            for (var x = i32(x0); x < i32(x1); x++) {
                let g = 0.5 * vec2<f32>(
                    luma[clamp_xy(x + 1, y, w, h)] - luma[clamp_xy(x - 1, y, w, h)],
                    luma[clamp_xy(x, y + 1, w, h)] - luma[clamp_xy(x, y - 1, w, h)],
                );
                let e = select(dot(g, g), dot(g, along) * dot(g, along), speed > FLAT_STILL);
                energy += e;
                weighted += e * flow[u32(y) * w + u32(x)];
            }
        }
    }
    let informs = !flat && energy >= params.seed_energy;
    let c = id.y * params.cells_w + id.x;
    let offer = select(mean, weighted / max(energy, 1e-30), informs);
    cells[c] = vec4<f32>(select(0.0, 1.0, flat), offer, select(0.0, 1.0, informs));
    state[c] = vec4<f32>(0.0);
}

// Flat-area prior, step 2 of 3: every flat cell takes the smallest flow offered along the flat
// cells it is connected to, by the textured cells around them. A flat region has no motion of
// its own to measure, and the edges around it move with whichever side is nearer (an occluding
// edge moves with the occluder), so the one motion it can be given without contradiction is
// that of its farthest surround: after registration (or from a still camera) the smallest
// displacement. One invocation sweeps a whole row (or column) forwards and back; alternating
// row and column dispatches a fixed number of times reaches every cell joined to a seed by a
// path with that many turns.
#import flat_params

@group(0) @binding(0) var<uniform> params: FlatParams;
@group(0) @binding(1) var<storage, read> cells: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> state: array<vec4<f32>>;

// The candidate a sweep carries: its flow and whether there is one.
struct Carry {
    flow: vec2<f32>,
    some: bool,
}

fn visit(c: u32, carry: Carry) -> Carry {
    let cell = cells[c];
    if cell.x == 0.0 {
        // A textured cell that measures nothing of its motion neither offers nor passes one on.
        return Carry(cell.yz, cell.w != 0.0);
    }
    var s = state[c];
    // Strictly smaller only: ties keep what the cell has, so the order of the sweeps decides
    // them the same way every run.
    if carry.some && (s.z == 0.0 || dot(carry.flow, carry.flow) < dot(s.xy, s.xy)) {
        s = vec4<f32>(carry.flow, 1.0, 0.0);
        state[c] = s;
    }
    return Carry(s.xy, s.z != 0.0);
}

@compute @workgroup_size(64)
fn rows(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.cells_h {
        return;
    }
    let base = id.x * params.cells_w;
    var carry = Carry(vec2<f32>(0.0), false);
    for (var x = 0u; x < params.cells_w; x++) {
        carry = visit(base + x, carry);
    }
    carry = Carry(vec2<f32>(0.0), false);
    for (var x = params.cells_w; x > 0u; x--) {
        carry = visit(base + x - 1u, carry);
    }
}

@compute @workgroup_size(64)
fn columns(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.cells_w {
        return;
    }
    let w = params.cells_w;
    var carry = Carry(vec2<f32>(0.0), false);
    for (var y = 0u; y < params.cells_h; y++) {
        carry = visit(y * w + id.x, carry);
    }
    carry = Carry(vec2<f32>(0.0), false);
    for (var y = params.cells_h; y > 0u; y--) {
        carry = visit((y - 1u) * w + id.x, carry);
    }
}

// Radial fill of a close-up's holes, before the push-pull. A dolly towards c moves every surface
// away from c, a nearer one further, so a hole it opens lies between the occluder (on the side
// away from c) and the surface that was hidden behind it, whose visible part continues on the
// side towards c (the other way round when zooming out). The push-pull alone takes the farthest
// surface anywhere around the hole, often one that only touches it far away (the wall below a
// panel that a nearer panel uncovered). Here each hole pixel searches the line through c both
// ways for the first pixel that shows a known surface and takes the farther of the two (of one
// alone, only on the side the zoom reveals from: the other is the occluder's), with the mean
// colour of that surface's first `run_length` pixels along the line. The guess grows less
// certain with the distance searched d, so it is written as coverage exp(−d / fade) of a pixel
// of unknown surface: the push-pull of the known surfaces, which such a pixel does not enter,
// gives the rest. Pixels with nothing found are left to the push-pull alone.
#import hole_params

@group(0) @binding(0) var<uniform> params: RadialFillParams;
// The fused close-up (colour, and (coverage, parallax)) as the search reads it: a copy, so that
// the pixels this pass fills do not change what other invocations find.
@group(0) @binding(1) var<storage, read> colour_in: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> aux_in: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> colour_out: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> aux_out: array<vec2<f32>>;
// Per BLOCK × BLOCK block of pixels (row-major, ceil(width / BLOCK) a row): 1 where one of its
// pixels shows a known surface, else 0, written by `mark_blocks`. A search jumps across a block
// without one: the first surface it finds is the same, and on a zoom out, whose holes are a wide
// ring that nothing reaches, most of its steps were such.
@group(0) @binding(5) var<storage, read_write> blocks: array<u32>;

// Side of a block of `blocks` (keep in sync with `RADIAL_FILL_BLOCK` in src/views/mod.rs).
const BLOCK: u32 = 8u;

struct Side {
    found: bool,
    parallax: f32,
    colour: vec4<f32>,
    distance: f32,
}

fn pixel_at(p: vec2<f32>) -> i32 {
    if p.x < 0.0 || p.y < 0.0 || p.x >= f32(params.width) || p.y >= f32(params.height) {
        return -1;
    }
    return i32(u32(p.y) * params.width + u32(p.x));
}

fn shows_surface(a: vec2<f32>) -> bool {
    return a.x >= params.min_coverage && a.y < UNKNOWN_PARALLAX;
}

// The block of an in-image position.
fn block_of(p: vec2<f32>) -> u32 {
    let blocks_per_row = (params.width + BLOCK - 1u) / BLOCK;
    return (u32(p.y) / BLOCK) * blocks_per_row + u32(p.x) / BLOCK;
}

// The last step from `start` along `dir`, from step `k` (at `p`, in block `b`) to at most
// `steps`, that is certain to lie in block `b`: a step whose position is in the image and in
// `b`, as each coordinate of start + k · dir is monotonic in k and the block is a box, has every
// step between in `b` too. The estimate is where the line leaves the block; near its edge it may
// fall outside (rounding), then the one before it, else `k` itself, is taken.
fn last_step_in_block(
    start: vec2<f32>,
    dir: vec2<f32>,
    k: u32,
    steps: u32,
    p: vec2<f32>,
    b: u32,
) -> u32 {
    let lo = vec2<f32>(f32(u32(p.x) / BLOCK * BLOCK), f32(u32(p.y) / BLOCK * BLOCK));
    let hi = lo + vec2<f32>(f32(BLOCK));
    var leave = f32(steps);
    if dir.x > 0.0 {
        leave = min(leave, (hi.x - start.x) / dir.x);
    } else if dir.x < 0.0 {
        leave = min(leave, (lo.x - start.x) / dir.x);
    }
    if dir.y > 0.0 {
        leave = min(leave, (hi.y - start.y) / dir.y);
    } else if dir.y < 0.0 {
        leave = min(leave, (lo.y - start.y) / dir.y);
    }
    var guess = u32(max(floor(leave), f32(k)));
    for (var tries = 0u; tries < 2u && guess > k; tries++) {
        let q = start + f32(guess) * dir;
        if pixel_at(q) >= 0 && block_of(q) == b {
            return guess;
        }
        guess -= 1u;
    }
    return k;
}

// The first known surface from `start` along `dir`, within `steps` pixels.
fn search(start: vec2<f32>, dir: vec2<f32>, steps: u32) -> Side {
    var k = 1u;
    for (; k <= steps; k++) {
        let p = start + f32(k) * dir;
        let j = pixel_at(p);
        if j < 0 {
            break;
        }
        let b = block_of(p);
        if blocks[b] == 0u {
            k = last_step_in_block(start, dir, k, steps, p, b);
            continue;
        }
        let a = aux_in[j];
        if !shows_surface(a) {
            continue;
        }
        let tol = max(params.tol_abs, params.tol_rel * a.y);
        var sum = colour_in[j];
        var count = 1.0;
        for (var r = 1u; r <= params.run_length; r++) {
            let jr = pixel_at(p + f32(r) * dir);
            if jr < 0 {
                break;
            }
            let next = aux_in[jr];
            if !shows_surface(next) || abs(next.y - a.y) > tol {
                break;
            }
            sum += colour_in[jr];
            count += 1.0;
        }
        return Side(true, a.y, sum / count, f32(k));
    }
    return Side(false, 0.0, vec4<f32>(0.0), 0.0);
}

// Both entry points take every binding, so that the host binds the same buffers by position to
// each.
fn bind_all() {
    _ = &colour_in;
    _ = &aux_in;
    _ = &colour_out;
    _ = &aux_out;
    _ = &blocks;
}

// One invocation per block: whether any of its pixels shows a known surface.
@compute @workgroup_size(8, 8, 1)
fn mark_blocks(@builtin(global_invocation_id) id: vec3<u32>) {
    bind_all();
    let blocks_per_row = (params.width + BLOCK - 1u) / BLOCK;
    if id.x >= blocks_per_row || id.y * BLOCK >= params.height {
        return;
    }
    var shows = 0u;
    for (var y = id.y * BLOCK; y < min(id.y * BLOCK + BLOCK, params.height); y++) {
        for (var x = id.x * BLOCK; x < min(id.x * BLOCK + BLOCK, params.width); x++) {
            if shows_surface(aux_in[y * params.width + x]) {
                shows = 1u;
            }
        }
    }
    blocks[id.y * blocks_per_row + id.x] = shows;
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    bind_all();
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    let i = id.y * params.width + id.x;
    if aux_in[i].x > 0.0 {
        return;
    }
    let h = vec2<f32>(f32(id.x) + 0.5, f32(id.y) + 0.5);
    let v = vec2<f32>(params.cx, params.cy) - h;
    let len = length(v);
    if len < 1.0 {
        return;
    }
    let dir = v / len;
    // Towards c the line stops at c: past it lies the opposite ray, another part of the image.
    let toward = search(h, dir, min(params.max_steps, u32(len)));
    let away = search(h, -dir, params.max_steps);
    var side: Side;
    if toward.found && away.found {
        if toward.parallax <= away.parallax {
            side = toward;
        } else {
            side = away;
        }
    } else if toward.found && params.zoom > 1.0 {
        side = toward;
    } else if away.found && params.zoom < 1.0 {
        side = away;
    } else {
        return;
    }
    colour_out[i] = side.colour;
    aux_out[i] = vec2<f32>(exp(-side.distance / params.fade), UNKNOWN_PARALLAX);
}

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

// The first known surface from `start` along `dir`, within `steps` pixels.
fn search(start: vec2<f32>, dir: vec2<f32>, steps: u32) -> Side {
    for (var k = 1u; k <= steps; k++) {
        let p = start + f32(k) * dir;
        let j = pixel_at(p);
        if j < 0 {
            break;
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
            let b = aux_in[jr];
            if !shows_surface(b) || abs(b.y - a.y) > tol {
                break;
            }
            sum += colour_in[jr];
            count += 1.0;
        }
        return Side(true, a.y, sum / count, f32(k));
    }
    return Side(false, 0.0, vec4<f32>(0.0), 0.0);
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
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

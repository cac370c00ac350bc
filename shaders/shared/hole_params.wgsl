// Parameters of the hole-filling pyramid (pulled in with `#import hole_params`).
// Keep in sync with `HoleLevelParams` in src/gpu_data.rs.
struct HoleLevelParams {
    fine_width: u32,
    fine_height: u32,
    coarse_width: u32,
    coarse_height: u32,
    // Parallax (px) over which a nearer sample's weight falls by 1/e.
    background_sigma: f32,
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
}

// Parallax of a pixel reached only by the tails of splats too light to enter the depth test, so
// the surface it shows is unknown (keep in sync with `UNKNOWN_PARALLAX` in
// src/views/reference.rs). Such a pixel keeps its own colour as far as its coverage goes, but
// does not enter the coarser levels: as "near" it would wall off the background beside a hole
// (a cell holding it and nothing else would win every bias), and as "far" it would spread a
// foreground's fringe into the hole.
const UNKNOWN_PARALLAX: f32 = 1.0e6;

fn known_surface(aux: vec2<f32>) -> bool {
    return aux.x > 0.0 && aux.y < UNKNOWN_PARALLAX;
}

// Parameters of the close-up's radial fill (shaders/holes_radial.wgsl).
// Keep in sync with `RadialFillParams` in src/gpu_data.rs.
struct RadialFillParams {
    width: u32,
    height: u32,
    // Farthest a search goes from the hole pixel, in pixels (one step a pixel).
    max_steps: u32,
    // Pixels past the first one found that join its colour's mean while on its surface.
    run_length: u32,
    // Zoom centre (pixel coordinates).
    cx: f32,
    cy: f32,
    // Least coverage of a pixel the search may stop at.
    min_coverage: f32,
    // Two parallaxes are one surface within max(tol_abs, tol_rel · parallax).
    tol_abs: f32,
    tol_rel: f32,
    // The zoom s: above 1 a hole's revealed surface lies towards c, below 1 away from it.
    zoom: f32,
    // Distance searched (px) over which the share of the found colour falls by 1/e.
    fade: f32,
    _pad0: f32,
}

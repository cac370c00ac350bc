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

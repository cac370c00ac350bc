// Parameters of the variational refinement (pulled in with `#import variational_params`).
// Keep in sync with `VariationalParams` in src/gpu_data.rs.
struct VariationalParams {
    // Which checkerboard colour a relax dispatch updates: pixels with (x + y) % 2 == parity.
    parity: u32,
    // Added to the squared gradient norms that normalise the data terms (flat areas).
    zeta: f32,
    // Weight of the smoothness term against the data term.
    alpha: f32,
    // Over-relaxation factor of the red–black Gauss–Seidel update (1 = plain Gauss–Seidel).
    omega: f32,
    // Charbonnier epsilons of the data residual (normalised luma) and of the flow gradient
    // (pixels per pixel).
    eps_data: f32,
    eps_smooth: f32,
    // 1 / (2 sigma²) of the luma difference that damps a smoothness link (0 = no damping).
    inv_edge: f32,
    // Weight, times confidence, that holds each vector near its value before the refinement.
    proximity: f32,
    // Weight of the gradient-constancy term against the brightness term.
    gamma: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

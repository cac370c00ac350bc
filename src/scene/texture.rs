//! Procedural, deterministic, band-limited surface textures.
//!
//! A texture is a function of a layer's local plane coordinates `(u, v)` (world units), so it moves
//! with its layer and looks the same from every camera. Its value is
//!
//! ```text
//! rgb(u, v) = base + sum_o w_o a_o n_o(R_o (u, v) / cell_o) c_o + w_p pattern(u, v) pattern_colour
//! ```
//!
//! where `n_o` is seeded value noise with a quintic fade (octave `o` has lattice spacing
//! `cell / 2^o`, a seed-dependent rotation `R_o` and offset, amplitude `a_o` proportional to
//! `gain^o` and normalised so that the `a_o` sum to 1, and colour `c_o`, a seed-dependent mix of
//! `noise_colour_a` and `noise_colour_b`), and `pattern` is a sum of sinusoids (a smooth checker or
//! stripes) in [-1, 1]. Every term is in [-1, 1], so the value stays within
//! `base ± (|a| + |b| + |pattern_colour|)` per channel, which the scene definitions keep inside
//! [0.08, 0.92] (checked by a unit test; a final clamp is only a safety net).
//!
//! Band limit: the weights `w` fade each term out by its size in pixels, measured at the surface
//! point with the reference (t = 0.5) camera and the layer's rest position, taking the smaller of
//! the two axis stretches (px per world unit) of the plane there. A noise octave has full weight
//! when its lattice spacing is at least [`NOISE_FULL_PX`] pixels and none below
//! [`NOISE_ZERO_PX`]; a pattern when its (diagonal) period is at least [`PATTERN_FULL_PX`] pixels
//! and none below [`PATTERN_ZERO_PX`]. The weights depend only on the surface point, not on the
//! viewing camera, so the texture is a fixed property of the surface; they simply remove the
//! detail that would alias at the scene's own image scale (distant parts of a floor fade to their
//! mean colour, smaller renders have less fine detail).

use serde::{Deserialize, Serialize};

/// A noise octave has full weight at this lattice spacing in pixels and above.
pub const NOISE_FULL_PX: f32 = 6.0;
/// A noise octave has zero weight at this lattice spacing in pixels and below.
pub const NOISE_ZERO_PX: f32 = 3.0;
/// A pattern has full weight at this (diagonal) period in pixels and above.
pub const PATTERN_FULL_PX: f32 = 8.0;
/// A pattern has zero weight at this period in pixels and below.
pub const PATTERN_ZERO_PX: f32 = 5.0;

/// The band-limit rule, as recorded in `scene.json`.
pub fn band_limit_description() -> String {
    format!(
        "each texture term is faded by its size in pixels at the surface point (reference camera \
         t = 0.5, smaller axis stretch of the plane): noise octaves fully present at a lattice \
         spacing >= {NOISE_FULL_PX} px and absent <= {NOISE_ZERO_PX} px, patterns fully present \
         at a diagonal period >= {PATTERN_FULL_PX} px and absent <= {PATTERN_ZERO_PX} px \
         (smoothstep between)"
    )
}

/// A regular, band-limited pattern added to the noise.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Pattern {
    None,
    /// `sin(2 pi u / period) sin(2 pi v / period)`: a smooth checker.
    Checker {
        period: f64,
    },
    /// `sin(2 pi (u cos a + v sin a) / period)` with `a = angle_deg`.
    Stripes {
        period: f64,
        angle_deg: f64,
    },
}

/// Parameters of one texture (all of them are written to `scene.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TextureSpec {
    pub seed: u32,
    /// Mean RGB value.
    pub base: [f64; 3],
    /// Lattice spacing of the coarsest noise octave, world units.
    pub noise_cell: f64,
    pub noise_octaves: u32,
    /// Amplitude ratio between successive octaves.
    pub noise_gain: f64,
    /// RGB amplitudes of the two colour directions the octaves mix.
    pub noise_colour_a: [f64; 3],
    pub noise_colour_b: [f64; 3],
    pub pattern: Pattern,
    pub pattern_colour: [f64; 3],
}

impl TextureSpec {
    /// Per channel: the lowest and highest value the texture can take.
    pub fn value_bounds(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [0.0; 3];
        let mut hi = [0.0; 3];
        for c in 0..3 {
            let pattern = if matches!(self.pattern, Pattern::None) {
                0.0
            } else {
                self.pattern_colour[c].abs()
            };
            let r = self.noise_colour_a[c].abs() + self.noise_colour_b[c].abs() + pattern;
            lo[c] = self.base[c] - r;
            hi[c] = self.base[c] + r;
        }
        (lo, hi)
    }
}

/// One noise octave, compiled for evaluation.
#[derive(Clone, Debug)]
struct Octave {
    seed: u32,
    cos: f32,
    sin: f32,
    offset: [f32; 2],
    inv_cell: f32,
    cell: f32,
    colour: [f32; 3],
}

#[derive(Clone, Debug)]
enum CompiledPattern {
    None,
    Checker {
        k: f32,
        period_px_factor: f32,
    },
    Stripes {
        kx: f32,
        ky: f32,
        period_px_factor: f32,
    },
}

/// A texture ready to be evaluated.
#[derive(Clone, Debug)]
pub(crate) struct Texture {
    base: [f32; 3],
    octaves: Vec<Octave>,
    pattern: CompiledPattern,
    pattern_colour: [f32; 3],
}

/// A 32-bit integer hash (lowbias32 by Chris Wellons).
#[inline]
pub(crate) fn hash32(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^= x >> 16;
    x
}

/// A deterministic value in [0, 1) from a seed and an index.
fn unit(seed: u32, index: u32) -> f32 {
    (hash32(seed ^ hash32(index.wrapping_add(0x9e37_79b9))) >> 8) as f32 / 16_777_216.0
}

#[inline]
fn lattice(ix: i32, iy: i32, seed: u32) -> f32 {
    let h = hash32(
        (ix as u32).wrapping_mul(0x8da6_b343)
            ^ (iy as u32).wrapping_mul(0xd816_3841)
            ^ seed.wrapping_mul(0xcb1a_b31f),
    );
    (h >> 8) as f32 * (2.0 / 16_777_216.0) - 1.0
}

/// `floor` as an integer without a libm call (the baseline x86-64 target has no SSE4.1 `roundss`).
/// Exact for |x| < 2^31.
#[inline]
fn floor_i32(x: f32) -> i32 {
    let i = x as i32;
    if (i as f32) > x {
        i - 1
    } else {
        i
    }
}

#[inline]
fn quintic(t: f32) -> f32 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

/// Value noise in [-1, 1] with a quintic fade.
#[inline]
fn value_noise(x: f32, y: f32, seed: u32) -> f32 {
    let ix = floor_i32(x);
    let iy = floor_i32(y);
    let sx = quintic(x - ix as f32);
    let sy = quintic(y - iy as f32);
    let a = lattice(ix, iy, seed);
    let b = lattice(ix.wrapping_add(1), iy, seed);
    let c = lattice(ix, iy.wrapping_add(1), seed);
    let d = lattice(ix.wrapping_add(1), iy.wrapping_add(1), seed);
    let top = a + (b - a) * sx;
    let bottom = c + (d - c) * sx;
    top + (bottom - top) * sy
}

#[inline]
fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) * (1.0 / (e1 - e0))).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

impl Texture {
    pub(crate) fn compile(spec: &TextureSpec) -> Texture {
        let n = spec.noise_octaves as usize;
        let mut amps: Vec<f64> = (0..n).map(|o| spec.noise_gain.powi(o as i32)).collect();
        let total: f64 = amps.iter().sum();
        if total > 0.0 {
            for a in &mut amps {
                *a /= total;
            }
        }
        let octaves = (0..n)
            .map(|o| {
                let s = hash32(spec.seed.wrapping_mul(0x2c1b_3c6d) ^ (o as u32 + 1));
                let angle = unit(s, 1) as f64 * std::f64::consts::TAU;
                let mix = unit(s, 2) as f64 * std::f64::consts::TAU;
                let cell = spec.noise_cell / (1u64 << o) as f64;
                let colour = std::array::from_fn(|c| {
                    (amps[o]
                        * (spec.noise_colour_a[c] * mix.cos() + spec.noise_colour_b[c] * mix.sin()))
                        as f32
                });
                Octave {
                    seed: s,
                    cos: angle.cos() as f32,
                    sin: angle.sin() as f32,
                    offset: [unit(s, 3) * 1000.0, unit(s, 4) * 1000.0],
                    inv_cell: (1.0 / cell) as f32,
                    cell: cell as f32,
                    colour,
                }
            })
            .collect();
        let tau = std::f64::consts::TAU;
        let pattern = match spec.pattern {
            Pattern::None => CompiledPattern::None,
            Pattern::Checker { period } => CompiledPattern::Checker {
                k: (tau / period) as f32,
                period_px_factor: (period / std::f64::consts::SQRT_2) as f32,
            },
            Pattern::Stripes { period, angle_deg } => {
                let a = angle_deg.to_radians();
                CompiledPattern::Stripes {
                    kx: (tau * a.cos() / period) as f32,
                    ky: (tau * a.sin() / period) as f32,
                    period_px_factor: period as f32,
                }
            }
        };
        Texture {
            base: spec.base.map(|v| v as f32),
            octaves,
            pattern,
            pattern_colour: spec.pattern_colour.map(|v| v as f32),
        }
    }

    /// The colour at local plane coordinates `(u, v)`, where the plane shows `stretch` pixels per
    /// world unit (the band-limit reference).
    #[inline]
    pub(crate) fn eval(&self, u: f32, v: f32, stretch: f32) -> [f32; 3] {
        let mut rgb = self.base;
        for o in &self.octaves {
            let w = smoothstep(NOISE_ZERO_PX, NOISE_FULL_PX, o.cell * stretch);
            if w <= 0.0 {
                break; // octaves get finer; the rest are faded out too
            }
            let x = (o.cos * u - o.sin * v) * o.inv_cell + o.offset[0];
            let y = (o.sin * u + o.cos * v) * o.inv_cell + o.offset[1];
            let n = w * value_noise(x, y, o.seed);
            for (v, c) in rgb.iter_mut().zip(o.colour) {
                *v += n * c;
            }
        }
        let p = match self.pattern {
            CompiledPattern::None => 0.0,
            CompiledPattern::Checker {
                k,
                period_px_factor,
            } => {
                let w = smoothstep(PATTERN_ZERO_PX, PATTERN_FULL_PX, period_px_factor * stretch);
                if w > 0.0 {
                    w * (k * u).sin() * (k * v).sin()
                } else {
                    0.0
                }
            }
            CompiledPattern::Stripes {
                kx,
                ky,
                period_px_factor,
            } => {
                let w = smoothstep(PATTERN_ZERO_PX, PATTERN_FULL_PX, period_px_factor * stretch);
                if w > 0.0 {
                    w * (kx * u + ky * v).sin()
                } else {
                    0.0
                }
            }
        };
        if p != 0.0 {
            for (v, c) in rgb.iter_mut().zip(self.pattern_colour) {
                *v += p * c;
            }
        }
        rgb.map(|x| x.clamp(0.0, 1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_floor_matches_floor() {
        for i in -5000..5000 {
            let x = i as f32 * 0.01 + 0.003;
            assert_eq!(floor_i32(x), x.floor() as i32, "{x}");
        }
        for x in [-2.0f32, -1.0, 0.0, 1.0, 3.0, -0.0, 1e6 + 0.5, -1e6 - 0.5] {
            assert_eq!(floor_i32(x), x.floor() as i32, "{x}");
        }
    }

    #[test]
    fn value_noise_is_in_range_and_continuous() {
        let mut prev = value_noise(-3.0, 0.3, 7);
        for i in 1..10_000 {
            let x = i as f32 * 0.001 - 3.0;
            let n = value_noise(x, 0.3, 7);
            assert!((-1.0..=1.0).contains(&n));
            assert!((n - prev).abs() < 0.01, "jump at {x}");
            prev = n;
        }
    }

    #[test]
    fn texture_stays_within_declared_bounds() {
        let spec = TextureSpec {
            seed: 3,
            base: [0.5, 0.4, 0.6],
            noise_cell: 1.0,
            noise_octaves: 5,
            noise_gain: 0.6,
            noise_colour_a: [0.2, 0.1, 0.05],
            noise_colour_b: [0.05, 0.15, 0.1],
            pattern: Pattern::Checker { period: 0.7 },
            pattern_colour: [0.1, 0.05, 0.1],
        };
        let (lo, hi) = spec.value_bounds();
        let t = Texture::compile(&spec);
        for i in 0..200 {
            for j in 0..200 {
                let rgb = t.eval(i as f32 * 0.037, j as f32 * 0.041, 100.0);
                for c in 0..3 {
                    assert!(rgb[c] as f64 >= lo[c] - 1e-5 && rgb[c] as f64 <= hi[c] + 1e-5);
                }
            }
        }
    }
}

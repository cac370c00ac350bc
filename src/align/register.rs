//! Geometric registration (paper §2.1, DESIGN §2.2): corners in A (smaller eigenvalue of the
//! structure tensor, best per grid cell, on the GPU), tracked into B by the sparse pyramid LK
//! (forward–backward checked), a robust fit on the host, and the warp of B into A's frame on the
//! GPU.
//!
//! Which model: the close-up reads depth from parallax, so registration must not cancel the
//! parallax of some mid-depth plane (a full homography fitted to a 3-D scene does exactly that:
//! it zeroes the dominant plane and makes everything behind it move backwards). The default
//! [`RegisterModel::Auto`] therefore fits a full homography first (normalised 4-point DLT in
//! RANSAC with a fixed seed, then least squares on the inliers) and keeps it only when nearly
//! every match agrees with it — a planar scene or a camera that only rotated, where there is no
//! parallax to keep. Otherwise it removes only the camera rotation, `H = K R K⁻¹` (the infinite
//! homography), with K assumed (principal point at the centre, [`RegisterParams::focal_px`]) and
//! R the rotation of the relative pose: essential matrix by the normalised 8-point algorithm in
//! RANSAC, decomposed by cheirality and refined (see [`super::essential`]). Points at infinity
//! then do not move and nearer points move more, as for a camera that only translated.

use std::path::PathBuf;
use std::str::FromStr;

use glam::{DMat3, DVec2, DVec3};

use crate::error::{Error, Result};
use crate::flow::{FlowParams, TrackStatus};
use crate::gpu::{groups, Gpu, GpuError};
use crate::gpu_data::{CornerParams, WarpParams};
use crate::render::{PassSet, Renderer};
use crate::types::Image;

use super::essential::{drop_weak_rotation, ransac_pose, ransac_pose_focal};
use super::homography::{apply, corner_displacement, intrinsics, ransac_homography, Match};

/// The pipeline option `--register off|auto|FILE`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum RegisterMode {
    Off,
    #[default]
    Auto,
    /// A homography file (x_A ~ H·x_B, row-major 3×3).
    File(PathBuf),
}

impl FromStr for RegisterMode {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "" => Err("--register needs off, auto or a homography file".into()),
            "off" => Ok(Self::Off),
            "auto" => Ok(Self::Auto),
            path => Ok(Self::File(PathBuf::from(path))),
        }
    }
}

/// The motion model registration removes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RegisterModel {
    /// Full homography where it explains nearly all matches, else the rotation model.
    #[default]
    Auto,
    /// Full 8-degree-of-freedom homography (zeroes the dominant plane's parallax).
    Homography,
    /// Camera rotation only, `K R K⁻¹`, keeping all parallax.
    Rotation,
}

/// Which model a registration ended up with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FittedModel {
    Identity,
    Homography,
    Rotation,
    File,
}

#[derive(Clone, Debug, PartialEq)]
pub struct RegisterParams {
    pub model: RegisterModel,
    /// About this many grid cells (one corner each at most).
    pub target_corners: u32,
    /// A corner must score at least this fraction of the image's best.
    pub corner_quality: f32,
    /// Inlier threshold of the fits, in pixels.
    pub threshold_px: f64,
    pub ransac_iterations: u32,
    /// `Auto` keeps the full homography when at least this fraction of matches are its inliers.
    pub planar_ratio: f64,
    /// Below this inlier ratio the fit counts as poor and registration is skipped.
    pub min_inlier_ratio: f64,
    /// A homography moving no image corner further than this (px) counts as the identity. The
    /// warp resamples B bilinearly, which itself costs the flow accuracy (measured on the layers,
    /// floor and thin scenes at 320×240: a 0.1 px round trip raises LK's AEPE by 4–13 %, a
    /// 0.25 px one by 9–33 %), so a correction smaller than this is not worth it.
    pub identity_px: f64,
    /// Focal length in pixels for the rotation model. `None`: searched from half to twice
    /// [`default_focal`], keeping the default unless another value explains the matches clearly
    /// better (see [`Self::focal_min_chi2`] and
    /// [`ransac_pose_focal`]).
    pub focal_px: Option<f64>,
    /// The focal search leaves the default unless its cost (px²) falls by at least this many
    /// times the noise variance of the matches (a χ²₁ quantile; 10.8 is its 99.9 % point).
    pub focal_min_chi2: f64,
    /// The rotation the matches determine worst (a pan across a sideways step) is kept only
    /// when it is this significant (χ²₁ of its cost increase; 10.8 is the 99.9 % point), else
    /// it is left as parallax (see [`drop_weak_rotation`]).
    pub weak_rotation_chi2: f64,
    /// At most this many times, track the corners again against B warped by the current
    /// estimate and refit on those tracks (removes the tracker's bias on large displacements);
    /// stops early once the estimate moves the corners by less than 0.01 px.
    pub retrack_passes: u32,
    /// Parameters of the sparse tracker.
    pub flow: FlowParams,
}

impl Default for RegisterParams {
    fn default() -> Self {
        Self {
            model: RegisterModel::Auto,
            target_corners: 600,
            corner_quality: 0.01,
            threshold_px: 1.5,
            ransac_iterations: 2000,
            planar_ratio: 0.9,
            min_inlier_ratio: 0.3,
            identity_px: 0.5,
            focal_px: None,
            focal_min_chi2: 10.8,
            retrack_passes: 3,
            weak_rotation_chi2: 10.8,
            // Twelve tracker iterations a level instead of four: the homography is fitted to a
            // few hundred tracks, so their convergence is cheap and it is what bounds the
            // registered flow (`layers` rolled 2° at 320×240: AEPE 0.130 → 0.109 px against
            // 0.099 unrotated, 0.101 with the exact homography).
            flow: FlowParams {
                iterations: 6,
                ..FlowParams::default()
            },
        }
    }
}

/// The focal length (px) assumed when none is given: the image's longer side, a 53° field of
/// view across it (a "4:3 frame sees 53° across its width" camera, as the synthetic scenes use
/// for 4:3 and wider-than-tall frames up to 4:3). Two photographs alone do not fix the focal
/// length well (a roll about the principal point and a sideways step fit every focal length
/// equally), but the registration is not very sensitive to it either: a roll is the same
/// homography for any focal length, and only the pan and tilt parts scale with it.
pub fn default_focal(width: u32, height: u32) -> f64 {
    width.max(height) as f64
}

/// What registration found. `h` maps B's pixel coordinates to A's (x_A ~ H·x_B); it is the
/// identity when registration was skipped (`warning` says why, if it was not simply near
/// identity already).
#[derive(Clone, Debug, PartialEq)]
pub struct Registration {
    pub h: DMat3,
    pub model: FittedModel,
    pub corners: usize,
    /// Corners tracked both ways consistently.
    pub tracked: usize,
    pub inliers: usize,
    /// Inliers over tracked corners, of the model that was kept (or tried last).
    pub inlier_ratio: f64,
    /// RMS residual of the inliers (px): reprojection for a homography, point-to-epipolar-line
    /// distance for the rotation model.
    pub rms_px: f64,
    /// The rotation model's relative pose, when it was fitted: R (B's rays into A's camera) and
    /// the unit translation direction t (`Z_A x_A = Z_B R x_B + t`, rays `K⁻¹ p`), with the focal
    /// length (px) it assumed.
    pub pose: Option<(DMat3, DVec3, f64)>,
    pub warning: Option<String>,
}

impl Registration {
    pub fn identity(warning: Option<String>) -> Self {
        Self {
            h: DMat3::IDENTITY,
            model: FittedModel::Identity,
            corners: 0,
            tracked: 0,
            inliers: 0,
            inlier_ratio: 0.0,
            rms_px: 0.0,
            pose: None,
            warning,
        }
    }

    pub fn is_identity(&self) -> bool {
        self.h == DMat3::IDENTITY
    }
}

/// Pipelines of the registration passes.
pub struct RegisterPasses {
    min_eigen: wgpu::ComputePipeline,
    cell_best: wgpu::ComputePipeline,
    warp: wgpu::ComputePipeline,
}

impl PassSet for RegisterPasses {
    fn create(gpu: &Gpu) -> std::result::Result<Self, GpuError> {
        Ok(Self {
            min_eigen: gpu.compute_pipeline("register_corners", "min_eigen")?,
            cell_best: gpu.compute_pipeline("register_cell_best", "main")?,
            warp: gpu.compute_pipeline("register_warp", "main")?,
        })
    }
}

/// Plain-Rust reference of shaders/register_warp.wgsl: `out(p) = src(M·p)` bicubic (Keys), clamped,
/// alpha 0 where M·p falls outside `src`.
/// Keys cubic weights (a = −0.5) of the taps at offsets −1, 0, 1, 2 for a fraction `a` in [0, 1).
/// Keep in sync with `keys_weights` in shaders/register_warp.wgsl.
fn keys_weights(a: f32) -> [f32; 4] {
    [
        ((-0.5 * a + 1.0) * a - 0.5) * a,
        (1.5 * a - 2.5) * a * a + 1.0,
        ((-1.5 * a + 2.0) * a + 0.5) * a,
        (0.5 * a - 0.5) * a * a,
    ]
}

/// Bicubic sample at continuous pixel coordinates, clamped to the border and to [0, 1].
fn sample_bicubic(src: &Image, x: f32, y: f32) -> [f32; 4] {
    let (fx, fy) = (x - 0.5, y - 0.5);
    let (x0, y0) = (fx.floor(), fy.floor());
    let (wx, wy) = (keys_weights(fx - x0), keys_weights(fy - y0));
    let (ix, iy) = (x0 as i64, y0 as i64);
    let texel = |x: i64, y: i64| {
        src.get(
            x.clamp(0, src.width as i64 - 1) as u32,
            y.clamp(0, src.height as i64 - 1) as u32,
        )
    };
    let mut out = [0.0f32; 4];
    for (j, wyj) in wy.iter().enumerate() {
        let mut row = [0.0f32; 4];
        for (i, wxi) in wx.iter().enumerate() {
            let t = texel(ix + i as i64 - 1, iy + j as i64 - 1);
            for c in 0..4 {
                row[c] += wxi * t[c];
            }
        }
        for c in 0..4 {
            out[c] += wyj * row[c];
        }
    }
    out.map(|v| v.clamp(0.0, 1.0))
}

pub fn warp_homography_cpu(src: &Image, m: &DMat3, width: u32, height: u32) -> Image {
    let mf = super::homography::to_rows(m).map(|r| r.map(|v| v as f32));
    let (sw, sh) = (src.width as f32, src.height as f32);
    let mut out = Image::filled(width, height, [0.0; 4]);
    for y in 0..height {
        for x in 0..width {
            let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
            let qw = mf[2][0] * px + mf[2][1] * py + mf[2][2];
            let qx = (mf[0][0] * px + mf[0][1] * py + mf[0][2]) / qw;
            let qy = (mf[1][0] * px + mf[1][1] * py + mf[1][2]) / qw;
            let inside = qw > 0.0 && qx >= 0.0 && qy >= 0.0 && qx <= sw && qy <= sh;
            let fx = if qw > 0.0 { qx } else { 0.5 }.clamp(-1.0, sw + 1.0);
            let fy = if qw > 0.0 { qy } else { 0.5 }.clamp(-1.0, sh + 1.0);
            let mut c = sample_bicubic(src, fx, fy);
            if !inside {
                c[3] = 0.0;
            }
            out.set(x, y, c);
        }
    }
    out
}

fn check_image(image: &Image, what: &str) -> Result<()> {
    if image.width == 0
        || image.height == 0
        || image.pixels.len() != image.width as usize * image.height as usize
    {
        return Err(Error::Invalid(format!(
            "{what}: {} pixels do not match {}x{}",
            image.pixels.len(),
            image.width,
            image.height
        )));
    }
    Ok(())
}

impl Renderer {
    /// Resamples `src` on the GPU into a `width`×`height` image: `out(p) = src(M·p)` for pixel
    /// centres p (bicubic, clamped; alpha 0 where M·p is outside `src`).
    pub fn warp_homography(
        &self,
        src: &Image,
        m: &DMat3,
        width: u32,
        height: u32,
    ) -> Result<Image> {
        check_image(src, "warp source")?;
        let gpu = self.gpu();
        gpu.check_size(width, height, 16)?;
        gpu.check_size(src.width, src.height, 16)?;
        let passes = self.pass_set::<RegisterPasses>()?;
        let rows = super::homography::to_rows(m);
        if rows.iter().flatten().any(|v| !v.is_finite()) {
            return Err(Error::Invalid("warp: the homography is not finite".into()));
        }
        let mut h = [0.0f32; 9];
        for (i, v) in rows.iter().flatten().enumerate() {
            h[i] = *v as f32;
        }
        let params = gpu.uniform_buffer(
            "register_warp params",
            &WarpParams {
                width,
                height,
                src_width: src.width,
                src_height: src.height,
                h,
                _pad: [0.0; 3],
            },
        );
        let src_buf = gpu.storage_buffer_init("register_warp src", &src.pixels);
        let dst = gpu.storage_buffer("register_warp dst", width as u64 * height as u64 * 16);
        let bind = gpu.bind_buffers("register_warp", &passes.warp, &[&params, &src_buf, &dst]);
        gpu.submit_pass(
            "register_warp",
            &passes.warp,
            &bind,
            [groups(width, 8), groups(height, 8), 1],
            &[],
        );
        let mut pixels: Vec<[f32; 4]> = gpu.read_buffer(&dst)?;
        pixels.truncate(width as usize * height as usize);
        Ok(Image {
            width,
            height,
            pixels,
        })
    }

    /// B resampled into A's frame by `h` (x_A ~ H·x_B), same size as B.
    pub fn apply_registration(&self, b: &Image, h: &DMat3) -> Result<Image> {
        if *h == DMat3::IDENTITY {
            return Ok(b.clone());
        }
        let inv = h.inverse();
        self.warp_homography(b, &inv, b.width, b.height)
    }

    /// Corners of `image` (pixel-centre coordinates), at most one per grid cell, strongest
    /// first. `margin` keeps them that far from the border.
    pub fn detect_corners(
        &self,
        image: &Image,
        target: u32,
        quality: f32,
        margin: u32,
    ) -> Result<Vec<([f32; 2], f32)>> {
        check_image(image, "corners")?;
        let gpu = self.gpu();
        let (w, h) = (image.width, image.height);
        gpu.check_size(w, h, 16)?;
        let passes = self.pass_set::<RegisterPasses>()?;
        let cell = ((w as f64 * h as f64 / target.max(1) as f64).sqrt().round() as u32).max(8);
        let (cells_x, cells_y) = (w.div_ceil(cell), h.div_ceil(cell));
        let params = gpu.uniform_buffer(
            "register_corners params",
            &CornerParams {
                width: w,
                height: h,
                radius: 2,
                margin,
                cell,
                cells_x,
                cells_y,
                _pad: 0,
            },
        );
        let luma = gpu.storage_buffer_init("register_corners luma", &image.luma());
        let score = gpu.storage_buffer("register_corners score", w as u64 * h as u64 * 4);
        let best = gpu.storage_buffer("register_corners best", cells_x as u64 * cells_y as u64 * 8);
        let bind_e = gpu.bind_buffers(
            "register_corners",
            &passes.min_eigen,
            &[&params, &luma, &score],
        );
        let bind_c = gpu.bind_buffers(
            "register_cell_best",
            &passes.cell_best,
            &[&params, &score, &best],
        );
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("register_corners"),
            });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("register_corners"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&passes.min_eigen);
            pass.set_bind_group(0, &bind_e, &[]);
            pass.dispatch_workgroups(groups(w, 8), groups(h, 8), 1);
            pass.set_pipeline(&passes.cell_best);
            pass.set_bind_group(0, &bind_c, &[]);
            pass.dispatch_workgroups(groups(cells_x * cells_y, 64), 1, 1);
        }
        gpu.queue.submit([encoder.finish()]);
        let cells: Vec<[u32; 2]> = gpu.read_buffer(&best)?;
        let mut found: Vec<([f32; 2], f32)> = cells
            .iter()
            .take((cells_x * cells_y) as usize)
            .filter(|c| c[0] != u32::MAX)
            .map(|c| {
                let (x, y) = (c[0] % w, c[0] / w);
                ([x as f32 + 0.5, y as f32 + 0.5], f32::from_bits(c[1]))
            })
            .collect();
        let top = found.iter().map(|c| c.1).fold(0.0f32, f32::max);
        // An absolute floor too: on a flat image the "best" corner is numerical noise.
        let floor = (quality * top).max(1e-7);
        found.retain(|c| c.1 >= floor && c.1.is_finite());
        found.sort_by(|a, b| b.1.total_cmp(&a.1));
        Ok(found)
    }

    /// Estimates the registration of B onto A (see the module doc for the model).
    pub fn register(&self, a: &Image, b: &Image, params: &RegisterParams) -> Result<Registration> {
        check_image(a, "register A")?;
        check_image(b, "register B")?;
        if (a.width, a.height) != (b.width, b.height) {
            return Err(Error::Invalid(format!(
                "register: A is {}x{} but B is {}x{}",
                a.width, a.height, b.width, b.height
            )));
        }
        let margin = params.flow.window_radius * 2 + 2;
        let corners =
            self.detect_corners(a, params.target_corners, params.corner_quality, margin)?;
        if corners.len() < 8 {
            let mut r = Registration::identity(Some(format!(
                "registration skipped: only {} corners found in A (a flat or blank image?)",
                corners.len()
            )));
            r.corners = corners.len();
            return Ok(r);
        }
        let points: Vec<[f32; 2]> = corners.iter().map(|c| c.0).collect();
        // LK assumes brightness constancy: track against B with its colours matched to A's.
        let b_matched = self
            .colour_correct(a, b, super::colour::ColourTarget::A)?
            .corrected_b;
        let tracks = self.track_points(a, &b_matched, &points, &params.flow)?;
        let matches: Vec<Match> = points
            .iter()
            .zip(&tracks)
            .filter(|(_, t)| t.status == TrackStatus::Tracked)
            .map(|(p, t)| Match {
                from: DVec2::new(t.position[0] as f64, t.position[1] as f64),
                to: DVec2::new(p[0] as f64, p[1] as f64),
            })
            .collect();
        let mut out = Registration::identity(None);
        out.corners = corners.len();
        out.tracked = matches.len();
        if matches.len() < 8 {
            out.warning = Some(format!(
                "registration skipped: only {} of {} corners tracked consistently",
                matches.len(),
                corners.len()
            ));
            return Ok(out);
        }
        let (w, h) = (a.width, a.height);
        let full = if params.model == RegisterModel::Rotation {
            None
        } else {
            ransac_homography(&matches, params.threshold_px, params.ransac_iterations)
        };
        let use_full = match (params.model, &full) {
            (RegisterModel::Homography, Some(_)) => true,
            (RegisterModel::Auto, Some(f)) => f.inlier_ratio() >= params.planar_ratio,
            _ => false,
        };
        let (hm, model, inliers, rms) = if use_full {
            let f = full.expect("use_full implies a fit");
            (f.h, FittedModel::Homography, f.inlier_count(), f.rms)
        } else if params.model == RegisterModel::Homography {
            out.warning = Some("registration skipped: no homography fits the matches".into());
            return Ok(out);
        } else {
            let fitted = match params.focal_px {
                Some(focal) => {
                    let k = intrinsics(w, h, focal);
                    ransac_pose(&matches, &k, params.threshold_px, params.ransac_iterations)
                        .map(|fit| (focal, fit))
                }
                None => ransac_pose_focal(
                    &matches,
                    w,
                    h,
                    default_focal(w, h),
                    params.threshold_px,
                    params.ransac_iterations,
                    params.focal_min_chi2,
                ),
            };
            let Some((focal, mut fit)) = fitted else {
                out.warning = Some("registration skipped: the rotation fit failed".into());
                return Ok(out);
            };
            let k = intrinsics(w, h, focal);
            drop_weak_rotation(
                &mut fit,
                &matches,
                &k,
                params.threshold_px,
                params.weak_rotation_chi2,
            );
            out.pose = Some((fit.r, fit.t, focal));
            // x_A ~ K R K⁻¹ x_B: R rotates B's rays into A's camera.
            (
                k * fit.r * k.inverse(),
                FittedModel::Rotation,
                fit.inlier_count(),
                fit.rms_px,
            )
        };
        out.inliers = inliers;
        out.inlier_ratio = inliers as f64 / matches.len() as f64;
        out.rms_px = rms;
        if out.inlier_ratio < params.min_inlier_ratio {
            out.warning = Some(format!(
                "registration skipped: poor fit ({:.0}% inliers)",
                100.0 * out.inlier_ratio
            ));
            return Ok(out);
        }
        if corner_displacement(&hm, w, h) < params.identity_px {
            return Ok(out);
        }
        if apply(&hm, DVec2::new(w as f64 / 2.0, h as f64 / 2.0)).is_none() {
            out.warning = Some("registration skipped: degenerate homography".into());
            return Ok(out);
        }
        let mut hm = hm;
        let first_ratio = out.inlier_ratio;
        for _ in 0..params.retrack_passes {
            // The sparse LK slightly under-measures large displacements (about 1 % of a 2° roll,
            // where exact matches give the roll exactly), so track again against B warped by the
            // estimate, where only the small remaining motion is left to measure, map those
            // tracks back into B and refit the same model on them; repeat until the estimate
            // settles (corners move < 0.01 px).
            let warped = self.apply_registration(&b_matched, &hm)?;
            let tracks = self.track_points(a, &warped, &points, &params.flow)?;
            let hinv = hm.inverse();
            let retracked: Vec<Match> = points
                .iter()
                .zip(&tracks)
                .filter(|(_, t)| t.status == TrackStatus::Tracked)
                .filter(|(_, t)| {
                    // Only where the warped B has data (alpha 1 all around the track).
                    warped.sample_bilinear(t.position[0], t.position[1])[3] >= 1.0
                })
                .filter_map(|(p, t)| {
                    let q = DVec2::new(t.position[0] as f64, t.position[1] as f64);
                    apply(&hinv, q).map(|from| Match {
                        from,
                        to: DVec2::new(p[0] as f64, p[1] as f64),
                    })
                })
                .collect();
            let refit = match (model, out.pose) {
                _ if retracked.len() < 8 => None,
                (FittedModel::Homography, _) => {
                    ransac_homography(&retracked, params.threshold_px, params.ransac_iterations)
                        .map(|f| (f.h, f.inlier_count(), f.rms, None))
                }
                (FittedModel::Rotation, Some((_, _, focal))) => {
                    let k = intrinsics(w, h, focal);
                    ransac_pose(
                        &retracked,
                        &k,
                        params.threshold_px,
                        params.ransac_iterations,
                    )
                    .map(|mut f| {
                        drop_weak_rotation(
                            &mut f,
                            &retracked,
                            &k,
                            params.threshold_px,
                            params.weak_rotation_chi2,
                        );
                        let pose = Some((f.r, f.t, focal));
                        (k * f.r * k.inverse(), f.inlier_count(), f.rms_px, pose)
                    })
                }
                _ => None,
            };
            // Keep the refit unless it explains clearly fewer of its matches.
            let Some((h2, n2, rms2, pose2)) = refit else {
                break;
            };
            let ratio = n2 as f64 / retracked.len() as f64;
            if ratio < 0.95 * first_ratio {
                break;
            }
            let change = corner_displacement(&(h2 * hm.inverse()), w, h);
            hm = h2;
            (out.tracked, out.inliers, out.inlier_ratio, out.rms_px) =
                (retracked.len(), n2, ratio, rms2);
            if pose2.is_some() {
                out.pose = pose2;
            }
            if change < 0.01 {
                break;
            }
        }
        if corner_displacement(&hm, w, h) < params.identity_px {
            return Ok(out);
        }
        out.h = hm;
        out.model = model;
        Ok(out)
    }
}

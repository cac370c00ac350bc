//! Plain-Rust reference of the view passes: the same keys, footprint, depth test, fixed-point
//! accumulation, fusion and background-biased push-pull as the WGSL, in the same f32 arithmetic,
//! for tests to compare the GPU against.

use super::{hole_level_sizes, ViewParams, ACCUM_SCALE};
use crate::flow::reference::inside_image;
use crate::gpu_data::{RadialFillParams, ViewPassParams};
use crate::types::{FlowField, Image};

/// u32s per target pixel in the reference's accumulator: per image r, g, b, a, confidence,
/// weight. The GPU keeps the same sums in three buffers (shaders/splat_accumulate.wgsl).
const ACCUM_STRIDE: usize = 12;
const KEY_VISIBLE: u32 = 0x8000_0000;
const PARALLAX_STEPS: f32 = 64.0;
const PARALLAX_MAX_Q: u32 = 0x7f_ffff;
const CONF_FLOOR: f32 = 0.001;
/// Keep in sync with `UNKNOWN_PARALLAX` in shaders/shared/hole_params.wgsl.
const UNKNOWN_PARALLAX: f32 = 1.0e6;

/// Whether a pixel of the hole pyramid shows a surface the depth test knows (see
/// `known_surface` in shaders/shared/hole_params.wgsl): only those enter the coarser levels.
fn known_surface(aux: [f32; 2]) -> bool {
    aux[0] > 0.0 && aux[1] < UNKNOWN_PARALLAX
}

fn encode_key(visible: bool, parallax: f32, confidence: f32) -> u32 {
    let q = (parallax.max(0.0) * PARALLAX_STEPS)
        .round_ties_even()
        .min(PARALLAX_MAX_Q as f32) as u32;
    let c = (confidence.clamp(0.0, 1.0) * 254.0).round_ties_even() as u32 + 1;
    (if visible { KEY_VISIBLE } else { 0 }) | (q << 8) | c
}

fn key_parallax_q(key: u32) -> u32 {
    (key >> 8) & PARALLAX_MAX_Q
}

fn key_confidence(key: u32) -> f32 {
    ((key & 255) - 1) as f32 / 254.0
}

fn key_passes(key: u32, winner: u32, tol_abs: f32, tol_rel: f32) -> bool {
    if winner == 0 {
        return true;
    }
    let (tier, wtier) = (key >> 31, winner >> 31);
    if tier != wtier {
        return tier > wtier;
    }
    let wq = key_parallax_q(winner);
    let tol = tol_abs.max(tol_rel * wq as f32 / PARALLAX_STEPS) * PARALLAX_STEPS;
    key_parallax_q(key) as f32 + tol >= wq as f32
}

/// Bilinear sample of a flow field with the border clamped, as the shaders do.
fn sample_flow(f: &FlowField, qx: f32, qy: f32) -> [f32; 2] {
    let (w, h) = (f.width as i32, f.height as i32);
    let (sx, sy) = (qx - 0.5, qy - 0.5);
    let (bx, by) = (sx.floor(), sy.floor());
    let (ax, ay) = (sx - bx, sy - by);
    let (x0, y0) = (bx as i32, by as i32);
    let at = |x: i32, y: i32| {
        let (x, y) = (x.clamp(0, w - 1), y.clamp(0, h - 1));
        f.vectors[(y * w + x) as usize]
    };
    let (g00, g10, g01, g11) = (
        at(x0, y0),
        at(x0 + 1, y0),
        at(x0, y0 + 1),
        at(x0 + 1, y0 + 1),
    );
    let mut out = [0.0; 2];
    for c in 0..2 {
        let top = g00[c] + (g10[c] - g00[c]) * ax;
        let bottom = g01[c] + (g11[c] - g01[c]) * ax;
        out[c] = top + (bottom - top) * ay;
    }
    out
}

fn len2(v: [f32; 2]) -> f32 {
    (v[0] * v[0] + v[1] * v[1]).sqrt()
}

/// Depth keys of every pixel of A then of B (shaders/splat_keys.wgsl).
pub fn cpu_keys(flows: [&FlowField; 2], confs: [&[f32]; 2], p: &ViewPassParams) -> Vec<u32> {
    let (w, h) = (p.width, p.height);
    let mut keys = Vec::with_capacity(2 * (w * h) as usize);
    for img in 0..2 {
        let (own, other) = (flows[img], flows[1 - img]);
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) as usize;
                let f = own.vectors[i];
                let qx = x as f32 + 0.5 + f[0];
                let qy = y as f32 + 0.5 + f[1];
                let mut visible = true;
                if inside_image(qx, qy, w, h) {
                    let g = sample_flow(other, qx, qy);
                    let e = len2([f[0] + g[0], f[1] + g[1]]);
                    visible = e <= p.vis_abs + p.vis_rel * len2(f);
                }
                keys.push(encode_key(visible, len2(f), confs[img][i]));
            }
        }
    }
    keys
}

struct Footprint {
    x0: i32,
    y0: i32,
    ax: f32,
    ay: f32,
}

fn footprint(px: f32, py: f32) -> Footprint {
    let (fx, fy) = (px - 0.5, py - 0.5);
    let (bx, by) = (fx.floor(), fy.floor());
    Footprint {
        x0: bx as i32,
        y0: by as i32,
        ax: fx - bx,
        ay: fy - by,
    }
}

fn footprint_weight(fp: &Footprint, k: u32) -> f32 {
    let wx = if k & 1 == 1 { fp.ax } else { 1.0 - fp.ax };
    let wy = if k & 2 == 2 { fp.ay } else { 1.0 - fp.ay };
    wx * wy
}

fn footprint_index(fp: &Footprint, k: u32, w: u32, h: u32) -> Option<usize> {
    let x = fp.x0 + (k & 1) as i32;
    let y = fp.y0 + ((k >> 1) & 1) as i32;
    if x < 0 || y < 0 || x >= w as i32 || y >= h as i32 {
        return None;
    }
    Some((y * w as i32 + x) as usize)
}

fn on_canvas(px: f32, py: f32, w: u32, h: u32) -> bool {
    px > -1.0 && py > -1.0 && px < w as f32 + 1.0 && py < h as f32 + 1.0
}

/// Target positions of every source pixel of image `img` at this t, or `None` when it is not
/// splatted.
fn splat_positions(
    flows: [&FlowField; 2],
    p: &ViewPassParams,
    img: usize,
) -> Option<Vec<Option<(f32, f32)>>> {
    let (used, scale) = if img == 0 {
        (p.use_a, p.scale_a)
    } else {
        (p.use_b, p.scale_b)
    };
    if used == 0 {
        return None;
    }
    let (w, h) = (p.width, p.height);
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let f = flows[img].vectors[(y * w + x) as usize];
            let px = x as f32 + 0.5 + scale * f[0];
            let py = y as f32 + 0.5 + scale * f[1];
            out.push(on_canvas(px, py, w, h).then_some((px, py)));
        }
    }
    Some(out)
}

/// Resample mode's fixed point (shaders/shared/view_params.wgsl).
const DISP_STEPS: f32 = 32.0;
const DISP_WEIGHT_SCALE: f32 = 64.0;

fn displacement_range(w: u32, h: u32) -> f32 {
    w.max(h) as f32 + 16.0
}

fn displacement_overflow(w: u32, h: u32) -> f32 {
    4_294_967_295.0 / (2.0 * displacement_range(w, h) * DISP_STEPS + 1.0)
}

/// `displacement_q` of shaders/splat_accumulate.wgsl for a view's splat (magnification 1).
fn displacement_q(src: [f32; 2], pos: [f32; 2], jc: [f32; 2], w: u32, h: u32) -> [u32; 2] {
    let range = displacement_range(w, h);
    [0, 1].map(|c| {
        let d = (src[c] + (jc[c] - pos[c]) - jc[c]).clamp(-range, range);
        ((d + range) * DISP_STEPS).round_ties_even() as u32
    })
}

/// A source texel as the resampling reads it: 16-bit unorm (shaders/views_pack_images.wgsl).
fn texel(image: &Image, x: i32, y: i32) -> [f32; 4] {
    let x = x.clamp(0, image.width as i32 - 1) as usize;
    let y = y.clamp(0, image.height as i32 - 1) as usize;
    image.pixels[y * image.width as usize + x]
        .map(|v| (v.clamp(0.0, 1.0) * 65535.0).round_ties_even() / 65535.0)
}

fn cubic_weights(a: f32) -> [f32; 4] {
    let (a2, a3) = (a * a, a * a * a);
    [
        0.5 * (-a3 + 2.0 * a2 - a),
        0.5 * (3.0 * a3 - 5.0 * a2 + 2.0),
        0.5 * (-3.0 * a3 + 4.0 * a2 + a),
        0.5 * (a3 - a2),
    ]
}

/// Per source pixel of one image, the packed parallax range of its 4 × 4 block
/// (shaders/splat_key_range.wgsl: rows, then columns).
fn key_ranges(keys: &[u32], w: u32, h: u32) -> Vec<u32> {
    let (wi, hi) = (w as i32, h as i32);
    let at = |v: &[u32], x: i32, y: i32| v[(y.clamp(0, hi - 1) * wi + x.clamp(0, wi - 1)) as usize];
    let pack = |lo: u32, hi: u32| (lo.min(0xffff) << 16) | hi.min(0xffff);
    let mut rows = vec![0u32; keys.len()];
    for y in 0..hi {
        for x in 0..wi {
            let q = (-1..3).map(|c| key_parallax_q(at(keys, x + c, y)));
            let (lo, hi) = q.fold((u32::MAX, 0), |(l, h), q| (l.min(q), h.max(q)));
            rows[(y * wi + x) as usize] = pack(lo >> 2, (hi + 3) >> 2);
        }
    }
    let mut out = vec![0u32; keys.len()];
    for y in 0..hi {
        for x in 0..wi {
            let (mut lo, mut hi) = (0xffff, 0);
            for r in -1..3 {
                let packed = at(&rows, x, y + r);
                lo = lo.min(packed >> 16);
                hi = hi.max(packed & 0xffff);
            }
            out[(y * wi + x) as usize] = pack(lo, hi);
        }
    }
    out
}

/// `sample_source` of shaders/fuse_views.wgsl: bicubic where the 4 × 4 texels lie on the
/// winning surface (by the block's parallax range), else bilinear over those of its 2 × 2 that
/// do (plain bilinear if none).
fn sample_source(
    image: &Image,
    keys: &[u32],
    ranges: &[u32],
    pos: [f32; 2],
    winner: u32,
    p: &ViewPassParams,
) -> [f32; 4] {
    let (fx, fy) = (pos[0] - 0.5, pos[1] - 0.5);
    let (bx, by) = (fx.floor(), fy.floor());
    let (ax, ay) = (fx - bx, fy - by);
    let (x, y) = (bx as i32, by as i32);
    let wq = key_parallax_q(winner) as f32;
    let tol = p.tol_abs.max(p.tol_rel * wq / PARALLAX_STEPS) * PARALLAX_STEPS;
    let on_surface = |x: i32, y: i32| {
        let cx = x.clamp(0, image.width as i32 - 1) as usize;
        let cy = y.clamp(0, image.height as i32 - 1) as usize;
        let key = keys[cy * image.width as usize + cx];
        (key_parallax_q(key) as f32 - wq).abs() <= tol
    };
    let uniform_block = winner == 0 || {
        let (cx, cy) = (
            x.clamp(0, image.width as i32 - 1) as usize,
            y.clamp(0, image.height as i32 - 1) as usize,
        );
        let range = ranges[cy * image.width as usize + cx];
        let (lo, hi_q) = ((range >> 16) as f32 * 4.0, range & 0xffff);
        let hi = hi_q as f32 * 4.0;
        hi_q < 0xffff && hi - wq <= tol && wq - lo <= tol
    };
    if uniform_block {
        let (wx, wy) = (cubic_weights(ax), cubic_weights(ay));
        let mut sum = [0.0f32; 4];
        for (r, wyr) in wy.iter().enumerate() {
            let yr = y - 1 + r as i32;
            let t = [0, 1, 2, 3].map(|c| texel(image, x - 1 + c, yr));
            for ch in 0..4 {
                let row = wx[0] * t[0][ch] + wx[1] * t[1][ch] + wx[2] * t[2][ch] + wx[3] * t[3][ch];
                sum[ch] += wyr * row;
            }
        }
        return sum.map(|v| v.clamp(0.0, 1.0));
    }
    let mut sum = [0.0f32; 4];
    let mut total = 0.0f32;
    let mut plain = [0.0f32; 4];
    for k in 0..4 {
        let (tx, ty) = (x + (k & 1), y + (k >> 1));
        let wt =
            (if k & 1 == 1 { ax } else { 1.0 - ax }) * (if k >> 1 == 1 { ay } else { 1.0 - ay });
        let c = texel(image, tx, ty);
        let keep = on_surface(tx, ty);
        for ch in 0..4 {
            plain[ch] += wt * c[ch];
            if keep {
                sum[ch] += wt * c[ch];
            }
        }
        if keep {
            total += wt;
        }
    }
    if total > 0.0 {
        sum.map(|v| v / total)
    } else {
        plain
    }
}

/// The depth buffer and fixed-point accumulators after both splat passes.
pub fn cpu_splat(
    images: [&Image; 2],
    flows: [&FlowField; 2],
    keys: &[u32],
    p: &ViewPassParams,
) -> (Vec<u32>, Vec<u32>) {
    let (w, h) = (p.width, p.height);
    let n = (w * h) as usize;
    let mut depth = vec![0u32; n];
    let positions = [splat_positions(flows, p, 0), splat_positions(flows, p, 1)];
    for (img, pos) in positions.iter().enumerate() {
        let Some(pos) = pos else { continue };
        for (i, q) in pos.iter().enumerate() {
            let Some((px, py)) = *q else { continue };
            let fp = footprint(px, py);
            let key = keys[img * n + i];
            for k in 0..4 {
                let wt = footprint_weight(&fp, k);
                if let Some(j) = footprint_index(&fp, k, w, h) {
                    if wt > 0.0 && wt >= p.depth_min_weight {
                        depth[j] = depth[j].max(key);
                    }
                }
            }
        }
    }
    let mut accum = vec![0u32; n * ACCUM_STRIDE];
    for (img, pos) in positions.iter().enumerate() {
        let Some(pos) = pos else { continue };
        for (i, q) in pos.iter().enumerate() {
            let Some((px, py)) = *q else { continue };
            let colour = images[img].pixels[i].map(|c| c.clamp(0.0, 1.0));
            let key = keys[img * n + i];
            let conf = key_confidence(key);
            let fp = footprint(px, py);
            for k in 0..4 {
                let wt = footprint_weight(&fp, k);
                let Some(j) = footprint_index(&fp, k, w, h) else {
                    continue;
                };
                if wt <= 0.0 || !key_passes(key, depth[j], p.tol_abs, p.tol_rel) {
                    continue;
                }
                let base = j * ACCUM_STRIDE + img * 6;
                let s = wt * ACCUM_SCALE;
                let conf_sum = if p.fusion_confidence > 0.0 { conf } else { 0.0 };
                let values = [colour[0], colour[1], colour[2], colour[3], conf_sum, 1.0];
                for (c, v) in values.iter().enumerate() {
                    if p.resample != 0 && c < 4 {
                        continue;
                    }
                    accum[base + c] =
                        accum[base + c].wrapping_add((v * s).round_ties_even() as u32);
                }
                if p.resample != 0 {
                    // A view's splat maps target centre jc back to its source pixel centre
                    // plus (jc − landing point), i.e. by −scale·F: the displacement is the
                    // splat's own, whatever the tap.
                    let (sx, sy) = (i as u32 % w, i as u32 / w);
                    let jc = [(j as u32 % w) as f32 + 0.5, (j as u32 / w) as f32 + 0.5];
                    let src = [sx as f32 + 0.5, sy as f32 + 0.5];
                    let q = displacement_q(src, [px, py], jc, w, h);
                    let sd = ((wt * DISP_WEIGHT_SCALE).round_ties_even() as u32).max(1);
                    accum[base] = accum[base].wrapping_add(sd * q[0]);
                    accum[base + 1] = accum[base + 1].wrapping_add(sd * q[1]);
                    accum[base + 2] = accum[base + 2].wrapping_add(sd);
                }
            }
        }
    }
    (depth, accum)
}

/// What the fusion pass writes (shaders/fuse_views.wgsl).
pub struct Fused {
    pub colour: Vec<[f32; 4]>,
    /// (coverage, parallax of the winner).
    pub aux: Vec<[f32; 2]>,
    /// B − A where both cover, and (smaller coverage, parallax).
    pub diff: Vec<[f32; 4]>,
    pub diff_aux: Vec<[f32; 2]>,
    /// t minus the fused share of B at one-sided pixels, else 0.
    pub transfer: Vec<f32>,
}

/// Fused colour and (coverage, parallax) per pixel, and the colour-transfer inputs.
pub fn cpu_fuse(
    images: [&Image; 2],
    keys: &[u32],
    depth: &[u32],
    accum: &[u32],
    p: &ViewPassParams,
) -> Fused {
    let n = depth.len();
    let ranges: Vec<u32> = if p.resample != 0 {
        (0..2)
            .flat_map(|k| key_ranges(&keys[k * n..(k + 1) * n], p.width, p.height))
            .collect()
    } else {
        Vec::new()
    };
    let mut colour = vec![[0.0f32; 4]; n];
    let mut aux = vec![[0.0f32; 2]; n];
    let mut diff = vec![[0.0f32; 4]; n];
    let mut diff_aux = vec![[0.0f32; 2]; n];
    let mut transfer = vec![0.0f32; n];
    for i in 0..n {
        let mut sum = [0.0f32; 4];
        let mut total = 0.0f32;
        let mut coverage = 0.0f32;
        let mut colours = [[0.0f32; 4]; 2];
        let mut covs = [0.0f32; 2];
        let mut fws = [0.0f32; 2];
        for k in 0..2 {
            let base = i * ACCUM_STRIDE + k * 6;
            let wsum = accum[base + 5];
            if wsum == 0 {
                continue;
            }
            let inv = 1.0 / wsum as f32;
            let conf = accum[base + 4] as f32 * inv;
            let cov = (wsum as f32 / ACCUM_SCALE).min(1.0);
            let weight = if k == 0 { p.weight_a } else { p.weight_b };
            let conf_factor =
                (1.0 - p.fusion_confidence) + p.fusion_confidence * conf.max(CONF_FLOOR);
            let fw = weight * cov * cov * conf_factor;
            if p.resample != 0 {
                let count = accum[base + 2] as f32;
                if count >= displacement_overflow(p.width, p.height) {
                    continue;
                }
                let range = displacement_range(p.width, p.height);
                let d = [0, 1].map(|c| accum[base + c] as f32 / (count * DISP_STEPS) - range);
                let (w, h) = (p.width as usize, p.height as usize);
                let centre = [(i % w) as f32 + 0.5, (i / w) as f32 + 0.5];
                let n = w * h;
                colours[k] = sample_source(
                    images[k],
                    &keys[k * n..(k + 1) * n],
                    &ranges[k * n..(k + 1) * n],
                    [centre[0] + d[0], centre[1] + d[1]],
                    depth[i],
                    p,
                );
                if p.opaque != 0 {
                    colours[k][3] = 1.0;
                }
            } else {
                for c in 0..4 {
                    colours[k][c] = accum[base + c] as f32 * inv;
                }
            }
            for c in 0..4 {
                sum[c] += fw * colours[k][c];
            }
            total += fw;
            coverage = coverage.max(cov);
            covs[k] = cov;
            fws[k] = fw;
        }
        let parallax = if depth[i] != 0 {
            key_parallax_q(depth[i]) as f32 / PARALLAX_STEPS
        } else {
            UNKNOWN_PARALLAX
        };
        let both = covs[0].min(covs[1]);
        if both > 0.0 {
            diff[i] = std::array::from_fn(|c| colours[1][c] - colours[0][c]);
            diff_aux[i] = [both, parallax];
        }
        if total > 0.0 {
            colour[i] = sum.map(|s| s / total);
            aux[i] = [coverage, parallax];
            transfer[i] = p.weight_b - fws[1] / total;
        }
    }
    Fused {
        colour,
        aux,
        diff,
        diff_aux,
        transfer,
    }
}

/// Background-biased push-pull filling (shaders/holes_down.wgsl, holes_up.wgsl).
pub fn cpu_push_pull(
    colour: Vec<[f32; 4]>,
    aux: Vec<[f32; 2]>,
    width: u32,
    height: u32,
    sigma: f32,
) -> Vec<[f32; 4]> {
    let sizes = hole_level_sizes(width, height);
    let mut colours = vec![colour];
    let mut auxes = vec![aux];
    for l in 1..sizes.len() {
        let (fw, fh) = sizes[l - 1];
        let (cw, ch) = sizes[l];
        let (fc, fa) = (&colours[l - 1], &auxes[l - 1]);
        let mut cc = vec![[0.0f32; 4]; (cw * ch) as usize];
        let mut ca = vec![[0.0f32; 2]; (cw * ch) as usize];
        for y in 0..ch {
            for x in 0..cw {
                let child = |k: u32| {
                    let fx = (x * 2 + (k & 1)).min(fw - 1);
                    let fy = (y * 2 + (k >> 1)).min(fh - 1);
                    (fy * fw + fx) as usize
                };
                let mut far = 3.4e38f32;
                let mut cov = 0.0f32;
                for k in 0..4 {
                    let a = fa[child(k)];
                    if known_surface(a) {
                        far = far.min(a[1]);
                        cov += a[0];
                    }
                }
                let mut c = [0.0f32; 4];
                let mut d = 0.0f32;
                let mut total = 0.0f32;
                if cov > 0.0 {
                    for k in 0..4 {
                        let j = child(k);
                        let a = fa[j];
                        if known_surface(a) {
                            let wt = a[0] * (-(a[1] - far) / sigma).exp();
                            for ch in 0..4 {
                                c[ch] += wt * fc[j][ch];
                            }
                            d += wt * a[1];
                            total += wt;
                        }
                    }
                }
                let o = (y * cw + x) as usize;
                if total > 0.0 {
                    cc[o] = c.map(|v| v / total);
                    ca[o] = [cov.min(1.0), d / total];
                }
            }
        }
        colours.push(cc);
        auxes.push(ca);
    }
    for l in (1..sizes.len()).rev() {
        let (fw, fh) = sizes[l - 1];
        let (cw, ch) = sizes[l];
        let (fine, coarse) = colours.split_at_mut(l);
        let (fine_a, coarse_a) = auxes.split_at_mut(l);
        let (cc, ca) = (&coarse[0], &coarse_a[0]);
        let (fc, fa) = (&mut fine[l - 1], &mut fine_a[l - 1]);
        for y in 0..fh {
            for x in 0..fw {
                let o = (y * fw + x) as usize;
                let own = fa[o];
                if own[0] >= 1.0 {
                    continue;
                }
                let px = (x as f32 + 0.5) * 0.5 - 0.5;
                let py = (y as f32 + 0.5) * 0.5 - 0.5;
                let (bx, by) = (px.floor(), py.floor());
                let (fx, fy) = (px - bx, py - by);
                let cell = |k: u32| {
                    let cx = (bx as i32 + (k & 1) as i32).clamp(0, cw as i32 - 1);
                    let cy = (by as i32 + (k >> 1) as i32).clamp(0, ch as i32 - 1);
                    let wx = if k & 1 == 1 { fx } else { 1.0 - fx };
                    let wy = if k & 2 == 2 { fy } else { 1.0 - fy };
                    ((cy * cw as i32 + cx) as usize, wx * wy)
                };
                let mut far = 3.4e38f32;
                for k in 0..4 {
                    let (j, bw) = cell(k);
                    if ca[j][0] > 0.0 && bw > 0.0 {
                        far = far.min(ca[j][1]);
                    }
                }
                let mut c = [0.0f32; 4];
                let mut d = 0.0f32;
                let mut total = 0.0f32;
                for k in 0..4 {
                    let (j, bw) = cell(k);
                    let a = ca[j];
                    if a[0] > 0.0 && bw > 0.0 {
                        let wt = bw * a[0] * (-(a[1] - far) / sigma).exp();
                        for ch in 0..4 {
                            c[ch] += wt * cc[j][ch];
                        }
                        d += wt * a[1];
                        total += wt;
                    }
                }
                if total <= 0.0 {
                    continue;
                }
                let keep = own[0].max(0.0);
                for ch in 0..4 {
                    fc[o][ch] = keep * fc[o][ch] + (1.0 - keep) * (c[ch] / total);
                }
                fa[o] = [1.0, if keep > 0.0 { own[1] } else { d / total }];
            }
        }
    }
    colours.swap_remove(0)
}

/// A fused image before the hole filling: colour and (coverage, parallax) per pixel.
pub type FusedPixels = (Vec<[f32; 4]>, Vec<[f32; 2]>);

/// The close-up's radial fill (shaders/holes_radial.wgsl): the fused colour and
/// (coverage, parallax) after the pass, which writes only the hole pixels.
pub fn cpu_radial_fill(colour: &[[f32; 4]], aux: &[[f32; 2]], p: &RadialFillParams) -> FusedPixels {
    struct Side {
        parallax: f32,
        colour: [f32; 4],
        distance: f32,
    }
    let (w, h) = (p.width, p.height);
    let pixel_at = |x: f32, y: f32| -> Option<usize> {
        if x < 0.0 || y < 0.0 || x >= w as f32 || y >= h as f32 {
            return None;
        }
        Some((y as u32 * w + x as u32) as usize)
    };
    let shows_surface = |a: [f32; 2]| a[0] >= p.min_coverage && a[1] < UNKNOWN_PARALLAX;
    let search = |start: [f32; 2], dir: [f32; 2], steps: u32| -> Option<Side> {
        for k in 1..=steps {
            // The same sums as the shader's: the run's steps start from the found point.
            let q = [start[0] + k as f32 * dir[0], start[1] + k as f32 * dir[1]];
            let j = pixel_at(q[0], q[1])?;
            let a = aux[j];
            if !shows_surface(a) {
                continue;
            }
            let tol = p.tol_abs.max(p.tol_rel * a[1]);
            let mut sum = colour[j];
            let mut count = 1.0f32;
            for r in 1..=p.run_length {
                let Some(jr) = pixel_at(q[0] + r as f32 * dir[0], q[1] + r as f32 * dir[1]) else {
                    break;
                };
                let b = aux[jr];
                if !shows_surface(b) || (b[1] - a[1]).abs() > tol {
                    break;
                }
                for c in 0..4 {
                    sum[c] += colour[jr][c];
                }
                count += 1.0;
            }
            return Some(Side {
                parallax: a[1],
                colour: sum.map(|v| v / count),
                distance: k as f32,
            });
        }
        None
    };
    let mut out_colour = colour.to_vec();
    let mut out_aux = aux.to_vec();
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            if aux[i][0] > 0.0 {
                continue;
            }
            let hp = [x as f32 + 0.5, y as f32 + 0.5];
            let v = [p.cx - hp[0], p.cy - hp[1]];
            let len = len2(v);
            if len < 1.0 {
                continue;
            }
            let dir = [v[0] / len, v[1] / len];
            let toward = search(hp, dir, p.max_steps.min(len as u32));
            let away = search(hp, [-dir[0], -dir[1]], p.max_steps);
            let side = match (toward, away) {
                (Some(t), Some(a)) => {
                    if t.parallax <= a.parallax {
                        t
                    } else {
                        a
                    }
                }
                (Some(t), None) if p.zoom > 1.0 => t,
                (None, Some(a)) if p.zoom < 1.0 => a,
                _ => continue,
            };
            out_colour[i] = side.colour;
            out_aux[i] = [(-side.distance / p.fade).exp(), UNKNOWN_PARALLAX];
        }
    }
    (out_colour, out_aux)
}

/// The whole view at t on the CPU: keys, splats, fusion, hole filling.
#[allow(clippy::too_many_arguments)]
pub fn cpu_view(
    a: &Image,
    b: &Image,
    flow_ab: &FlowField,
    flow_ba: &FlowField,
    conf_ab: &[f32],
    conf_ba: &[f32],
    t: f32,
    params: &ViewParams,
) -> Image {
    let (w, h) = (a.width, a.height);
    let p = params.gpu_params(w, h, t);
    let flows = [flow_ab, flow_ba];
    let keys = cpu_keys(flows, [conf_ab, conf_ba], &p);
    let (depth, accum) = cpu_splat([a, b], flows, &keys, &p);
    let fused = cpu_fuse([a, b], &keys, &depth, &accum, &p);
    let sigma = params.background_sigma;
    let diff = cpu_push_pull(fused.diff, fused.diff_aux, w, h, sigma);
    let mut colour = fused.colour;
    for ((c, d), &k) in colour.iter_mut().zip(&diff).zip(&fused.transfer) {
        if k != 0.0 {
            for ch in 0..4 {
                c[ch] = (c[ch] + k * d[ch]).clamp(0.0, 1.0);
            }
        }
    }
    Image {
        width: w,
        height: h,
        pixels: cpu_push_pull(colour, fused.aux, w, h, sigma),
    }
}

//! CPU ray casting of textured planar layers: views, exact flow and occlusion.
//!
//! Everything here is a pure function of the scene definition and the pixel position; rows are
//! shared among threads with `std::thread::scope`, each thread writing whole chunks of rows of the
//! output, so the result does not depend on the number of threads or their timing.

use std::sync::Mutex;

use glam::{DVec3, Vec2, Vec3};

use super::meta::{Bounds, LayerKind, LayerMeta};
use super::texture::Texture;
use crate::types::{FlowField, Image, Mask};

/// Supersamples per pixel side.
pub(crate) const SUPERSAMPLING: u32 = 4;

/// Layer index meaning "no surface".
pub(crate) const NO_LAYER: u16 = u16::MAX;

/// Colour of rays that hit nothing (the scenes are built so that none do).
const NO_HIT_RGB: [f32; 3] = [0.08, 0.08, 0.08];

/// A pinhole camera looking down +z.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Camera {
    pub centre: Vec3,
    pub focal: f32,
    pub principal: Vec2,
}

impl Camera {
    #[inline]
    pub fn ray(&self, x: f32, y: f32) -> Vec3 {
        Vec3::new(
            (x - self.principal.x) / self.focal,
            (y - self.principal.y) / self.focal,
            1.0,
        )
    }

    /// Image position of a world point, or `None` if it is not in front of the camera.
    #[inline]
    pub fn project(&self, p: Vec3) -> Option<Vec2> {
        let d = p - self.centre;
        if d.z <= 1e-6 {
            return None;
        }
        Some(self.principal + Vec2::new(d.x, d.y) * (self.focal / d.z))
    }
}

#[derive(Clone, Debug)]
enum RBounds {
    Infinite,
    Rect {
        u0: f32,
        u1: f32,
        v0: f32,
        v1: f32,
    },
    Strip {
        start: Vec2,
        dir: Vec2,
        len: f32,
        half_width: f32,
    },
}

impl RBounds {
    fn from_meta(b: &Bounds) -> RBounds {
        match *b {
            Bounds::Infinite => RBounds::Infinite,
            Bounds::Rect {
                u_min,
                u_max,
                v_min,
                v_max,
            } => RBounds::Rect {
                u0: u_min as f32,
                u1: u_max as f32,
                v0: v_min as f32,
                v1: v_max as f32,
            },
            Bounds::Strip {
                start,
                end,
                half_width,
            } => {
                let s = Vec2::new(start[0] as f32, start[1] as f32);
                let e = Vec2::new(end[0] as f32, end[1] as f32);
                let len = (e - s).length();
                RBounds::Strip {
                    start: s,
                    dir: (e - s) / len.max(1e-12),
                    len,
                    half_width: half_width as f32,
                }
            }
        }
    }

    #[inline]
    fn contains(&self, u: f32, v: f32) -> bool {
        match *self {
            RBounds::Infinite => true,
            RBounds::Rect { u0, u1, v0, v1 } => u >= u0 && u <= u1 && v >= v0 && v <= v1,
            RBounds::Strip {
                start,
                dir,
                len,
                half_width,
            } => {
                let d = Vec2::new(u, v) - start;
                let along = d.dot(dir);
                let across = d.perp_dot(dir);
                along >= 0.0 && along <= len && across.abs() <= half_width
            }
        }
    }
}

#[derive(Clone, Debug)]
struct RLayer {
    origin0: Vec3,
    u: Vec3,
    v: Vec3,
    n: Vec3,
    motion: Vec3,
    bounds: RBounds,
    texture: Texture,
    /// Pixels per world unit for fronto-parallel layers (constant over the plane).
    stretch_const: Option<f32>,
}

impl RLayer {
    /// Bounding box (x0, y0, x1, y1) of the layer's image in `cam` with the plane origin at `o`
    /// (exactly the image of a fronto-parallel rectangle); `None` when it cannot be bounded
    /// (infinite, or partly behind the camera).
    fn image_box(&self, o: Vec3, cam: &Camera) -> Option<[f32; 4]> {
        let corners: Vec<Vec2> = match self.bounds {
            RBounds::Infinite => return None,
            RBounds::Rect { u0, u1, v0, v1 } => {
                vec![
                    Vec2::new(u0, v0),
                    Vec2::new(u1, v0),
                    Vec2::new(u0, v1),
                    Vec2::new(u1, v1),
                ]
            }
            RBounds::Strip {
                start,
                dir,
                len,
                half_width,
            } => {
                let across = Vec2::new(-dir.y, dir.x) * half_width;
                let end = start + dir * len;
                vec![start + across, start - across, end + across, end - across]
            }
        };
        let mut b = [
            f32::INFINITY,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NEG_INFINITY,
        ];
        for c in corners {
            let p = cam.project(o + self.u * c.x + self.v * c.y)?;
            b = [b[0].min(p.x), b[1].min(p.y), b[2].max(p.x), b[3].max(p.y)];
        }
        Some(b)
    }
}

/// A ray's nearest surface.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Hit {
    pub layer: u16,
    /// Ray parameter; the depth in front of the camera since rays have unit z.
    pub depth: f32,
    pub point: Vec3,
    pub local: Vec2,
}

/// The compiled scene.
#[derive(Clone, Debug)]
pub(crate) struct World {
    layers: Vec<RLayer>,
    /// Reference camera for the texture band limit (t = 0.5, layers at their t = 0.5 position).
    ref_camera: Camera,
}

fn v3(a: [f64; 3]) -> Vec3 {
    Vec3::new(a[0] as f32, a[1] as f32, a[2] as f32)
}

impl World {
    pub fn new(layers: &[LayerMeta], ref_camera: Camera) -> World {
        let layers = layers
            .iter()
            .map(|l| {
                let stretch_const = match l.kind {
                    LayerKind::FrontoParallel => {
                        let z = (l.origin[2] - ref_camera.centre.z as f64) as f32;
                        Some(ref_camera.focal / z)
                    }
                    LayerKind::Slanted => None,
                };
                RLayer {
                    origin0: v3(l.origin),
                    u: v3(l.axis_u),
                    v: v3(l.axis_v),
                    n: v3(l.normal),
                    motion: v3(l.motion),
                    bounds: RBounds::from_meta(&l.bounds),
                    texture: Texture::compile(&l.texture),
                    stretch_const,
                }
            })
            .collect();
        World { layers, ref_camera }
    }

    pub fn layer_motion(&self, layer: u16) -> Vec3 {
        self.layers[layer as usize].motion
    }

    /// The layers posed at `time` as seen from camera centre `origin`. With `frame`, layers whose
    /// image lies outside a pixel rectangle are culled per ray by their projected bounding box.
    pub fn view(&self, origin: Vec3, time: f32, frame: Option<&Camera>) -> PosedView<'_> {
        let layers = self
            .layers
            .iter()
            .map(|l| {
                let o = l.origin0 + l.motion * time;
                let fronto = l.n.x == 0.0 && l.n.y == 0.0 && l.n.z != 0.0;
                let depth = o.z - origin.z;
                let cover = match (frame, fronto, &l.bounds) {
                    (Some(_), true, RBounds::Infinite) => Some([
                        f32::NEG_INFINITY,
                        f32::NEG_INFINITY,
                        f32::INFINITY,
                        f32::INFINITY,
                    ]),
                    (Some(cam), true, RBounds::Rect { .. }) if depth > 0.0 => l.image_box(o, cam),
                    _ => None,
                };
                // A fronto-parallel strip's image is a strip: keep its centre line and half width
                // in pixels to cull rays that pass clear of it.
                let strip = match (frame, fronto, &l.bounds) {
                    (
                        Some(cam),
                        true,
                        RBounds::Strip {
                            start,
                            dir,
                            half_width,
                            ..
                        },
                    ) if depth > 0.0 => {
                        let a = cam.project(o + l.u * start.x + l.v * start.y);
                        let d =
                            Vec2::new(l.u.x * dir.x + l.v.x * dir.y, l.u.y * dir.x + l.v.y * dir.y);
                        a.map(|a| (a, d.normalize_or_zero(), half_width * cam.focal / depth))
                    }
                    _ => None,
                };
                PosedLayer {
                    strip,
                    n: l.n,
                    u: l.u,
                    v: l.v,
                    o,
                    k: l.n.dot(o - origin),
                    bbox: frame
                        .and_then(|cam| l.image_box(o, cam))
                        .map(|b| [b[0] - 1.0, b[1] - 1.0, b[2] + 1.0, b[3] + 1.0]),
                    fronto_depth: fronto.then_some(depth),
                    cover,
                }
            })
            .collect();
        PosedView {
            origin,
            camera: frame.copied(),
            layers,
            world: self,
        }
    }

    /// Texture colour at a hit.
    #[inline]
    pub fn shade(&self, hit: &Hit) -> [f32; 3] {
        let l = &self.layers[hit.layer as usize];
        let stretch = match l.stretch_const {
            Some(s) => s,
            None => {
                // Pixels per world unit along each plane axis at the rest (t = 0.5) position,
                // seen from the reference camera.
                let cam = &self.ref_camera;
                let x = l.origin0 + l.motion * 0.5 + l.u * hit.local.x + l.v * hit.local.y;
                let d = x - cam.centre;
                if d.z <= 1e-4 {
                    0.0
                } else {
                    let j = |a: Vec3| {
                        (Vec2::new(a.x, a.y) - Vec2::new(d.x, d.y) * (a.z / d.z)).length()
                            * (cam.focal / d.z)
                    };
                    j(l.u).min(j(l.v))
                }
            }
        };
        l.texture.eval(hit.local.x, hit.local.y, stretch)
    }
}

/// One layer posed for one camera and time.
#[derive(Clone, Debug)]
pub(crate) struct PosedLayer {
    n: Vec3,
    u: Vec3,
    v: Vec3,
    o: Vec3,
    /// `n . (o - camera centre)`: the ray parameter is `k / (n . dir)`.
    k: f32,
    /// Image-space box (x0, y0, x1, y1) outside which rays cannot hit the layer.
    bbox: Option<[f32; 4]>,
    /// For fronto-parallel strips: a point on the image of the centre line, its direction and
    /// the half width in pixels.
    strip: Option<(Vec2, Vec2, f32)>,
    /// Depth of a fronto-parallel layer in front of (or behind, if negative) the camera.
    fronto_depth: Option<f32>,
    /// For fronto-parallel rectangles and planes: the exact image box every ray inside of which
    /// meets the layer.
    cover: Option<[f32; 4]>,
}

/// The scene posed for rays from one camera centre at one time.
pub(crate) struct PosedView<'a> {
    origin: Vec3,
    /// The camera whose image positions `cast_at` and `covering_layer` take, if any.
    camera: Option<Camera>,
    layers: Vec<PosedLayer>,
    world: &'a World,
}

impl PosedView<'_> {
    /// Nearest hit of the ray `origin + s dir`, `s > 0`, through image position `(x, y)`
    /// (used only to skip layers whose image box does not contain it; NaN never culls). Ties go
    /// to the earlier layer.
    #[inline]
    pub fn cast_at(&self, dir: Vec3, x: f32, y: f32) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut best_s = f32::INFINITY;
        for (i, l) in self.layers.iter().enumerate() {
            if let Some(b) = l.bbox {
                if x < b[0] || x > b[2] || y < b[1] || y > b[3] {
                    continue;
                }
            }
            if let Some((a, d, hw)) = l.strip {
                if (Vec2::new(x, y) - a).perp_dot(d).abs() > hw + 0.05 {
                    continue;
                }
            }
            let denom = l.n.dot(dir);
            if denom.abs() < 1e-9 {
                continue;
            }
            let s = l.k / denom;
            if !(s > 1e-5 && s < best_s) {
                continue;
            }
            let p = self.origin + dir * s;
            let rel = p - l.o;
            let (lu, lv) = (rel.dot(l.u), rel.dot(l.v));
            if !self.world.layers[i].bounds.contains(lu, lv) {
                continue;
            }
            best_s = s;
            best = Some(Hit {
                layer: i as u16,
                depth: s,
                point: p,
                local: Vec2::new(lu, lv),
            });
        }
        best
    }

    /// The layer every ray through the pixel square `[x, x + 1] x [y, y + 1]` hits first, if
    /// that can be decided cheaply; `None` means "cast every sample". Two exact cases:
    /// - every layer that may appear there is fronto-parallel and the nearest of them covers the
    ///   square (with a small margin);
    /// - every layer that may appear there is an unbounded plane, and the rays through the four
    ///   corners hit the same one: the image region where one plane of a set of unbounded planes
    ///   is nearest is an intersection of half-planes, hence convex, so it holds the whole square.
    #[inline]
    pub fn covering_layer(&self, x: f32, y: f32) -> Option<u16> {
        const MARGIN: f32 = 0.01;
        let (x1, y1) = (x + 1.0, y + 1.0);
        let mut best: Option<(f32, usize)> = None;
        let mut tie = false;
        let mut all_fronto = true;
        let mut all_unbounded = true;
        for (i, l) in self.layers.iter().enumerate() {
            if let Some(b) = l.bbox {
                if b[2] < x || b[0] > x1 || b[3] < y || b[1] > y1 {
                    continue;
                }
            }
            if let Some((a, d, hw)) = l.strip {
                // Distance of the square's centre from the line, against half the diagonal.
                let centre = Vec2::new(x + 0.5, y + 0.5);
                if (centre - a).perp_dot(d).abs() > hw + 0.75 {
                    continue;
                }
            }
            all_unbounded &= matches!(self.world.layers[i].bounds, RBounds::Infinite);
            let Some(depth) = l.fronto_depth else {
                all_fronto = false;
                continue;
            };
            if depth <= 1e-5 {
                continue; // behind the camera: never hit
            }
            match best {
                Some((d, _)) if depth > d + 1e-5 => {}
                Some((d, _)) if depth >= d - 1e-5 => tie = true,
                _ => best = Some((depth, i)),
            }
        }
        if all_fronto {
            if tie {
                return None; // let the casts decide
            }
            let (_, i) = best?;
            let c = self.layers[i].cover?;
            return (c[0] <= x - MARGIN
                && c[1] <= y - MARGIN
                && c[2] >= x1 + MARGIN
                && c[3] >= y1 + MARGIN)
                .then_some(i as u16);
        }
        if all_unbounded {
            let cam = self.camera.as_ref()?;
            let mut layer = None;
            for (cx, cy) in [(x, y), (x1, y), (x, y1), (x1, y1)] {
                let id = self.cast_at(cam.ray(cx, cy), cx, cy)?.layer;
                if layer.is_some_and(|l| l != id) {
                    return None;
                }
                layer = Some(id);
            }
            return layer;
        }
        None
    }

    /// Where the ray `dir` meets layer `layer`'s (unbounded) plane, in plane coordinates.
    #[inline]
    pub fn plane_hit(&self, layer: u16, dir: Vec3) -> Option<Hit> {
        let l = &self.layers[layer as usize];
        let denom = l.n.dot(dir);
        if denom.abs() < 1e-9 {
            return None;
        }
        let s = l.k / denom;
        if s.is_nan() || s <= 1e-5 {
            return None;
        }
        let p = self.origin + dir * s;
        let rel = p - l.o;
        Some(Hit {
            layer,
            depth: s,
            point: p,
            local: Vec2::new(rel.dot(l.u), rel.dot(l.v)),
        })
    }
}

/// Exposure of a view: `value' = gain * value^gamma`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Exposure {
    pub gain: f32,
    pub gamma: f32,
}

impl Exposure {
    #[inline]
    fn apply(&self, v: f32) -> f32 {
        if self.gain == 1.0 && self.gamma == 1.0 {
            v
        } else {
            (self.gain * v.powf(self.gamma)).clamp(0.0, 1.0)
        }
    }
}

/// What the renderer knows about one pixel besides its colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct PixelInfo {
    /// The layer all supersamples hit, or [`NO_LAYER`] when they hit different surfaces.
    pub layer: u16,
}

impl PixelInfo {
    pub fn clean_layer(&self) -> Option<u16> {
        (self.layer != NO_LAYER).then_some(self.layer)
    }
}

impl Default for PixelInfo {
    fn default() -> Self {
        PixelInfo { layer: NO_LAYER }
    }
}

/// Maps every pixel `(x, y)` of a `width x height` grid through `f`, in row order, on all cores.
pub(crate) fn par_pixels<T, F>(width: u32, height: u32, f: F) -> Vec<T>
where
    T: Send + Clone + Default,
    F: Fn(u32, u32) -> T + Sync,
{
    let (w, h) = (width as usize, height as usize);
    let mut out = vec![T::default(); w * h];
    if out.is_empty() {
        return out;
    }
    const ROWS_PER_CHUNK: usize = 4;
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .clamp(1, h.div_ceil(ROWS_PER_CHUNK));
    let chunks = Mutex::new(out.chunks_mut(w * ROWS_PER_CHUNK).enumerate());
    let work = || loop {
        let next = chunks.lock().unwrap_or_else(|e| e.into_inner()).next();
        let Some((ci, chunk)) = next else { break };
        let y0 = ci * ROWS_PER_CHUNK;
        for (k, px) in chunk.iter_mut().enumerate() {
            *px = f((k % w) as u32, (y0 + k / w) as u32);
        }
    };
    if threads == 1 {
        work();
    } else {
        std::thread::scope(|s| {
            for _ in 0..threads {
                s.spawn(work);
            }
        });
    }
    out
}

/// Shading sub-samples of a pixel covered by one surface: a 2 x 2 stratified grid.
const CLEAN_SHADE_OFFSETS: [f32; 2] = [0.25, 0.75];

/// Renders one view with `SUPERSAMPLING^2` stratified samples per pixel.
///
/// Every sample is ray cast. Where all of them see the same layer the pixel is "clean" and its
/// colour is the mean of the (band-limited) texture at the 2 x 2 sub-grid (a quarter of the
/// shading work; the difference to the 4 x 4 mean is far below 8-bit for these textures); mixed
/// pixels average the texture over all `SUPERSAMPLING^2` samples.
pub(crate) fn render_view(
    world: &World,
    camera: &Camera,
    time: f32,
    exposure: Exposure,
    width: u32,
    height: u32,
) -> (Image, Vec<PixelInfo>) {
    render_view_with(world, camera, time, exposure, (width, height), true)
}

/// [`render_view`], optionally without the covering-layer shortcut (which must not change the
/// result; a test checks that).
pub(crate) fn render_view_with(
    world: &World,
    camera: &Camera,
    time: f32,
    exposure: Exposure,
    (width, height): (u32, u32),
    shortcut: bool,
) -> (Image, Vec<PixelInfo>) {
    const N: usize = SUPERSAMPLING as usize;
    let offsets: [f32; N] = std::array::from_fn(|i| (i as f32 + 0.5) / N as f32);
    let view = world.view(camera.centre, time, Some(camera));
    let px = par_pixels(width, height, |x, y| {
        let (fx, fy) = (x as f32, y as f32);
        let mut hits: [Option<Hit>; N * N] = [None; N * N];
        let mut first = NO_LAYER;
        let mut clean = true;
        let covering = if shortcut {
            view.covering_layer(fx, fy)
        } else {
            None
        };
        if let Some(l) = covering {
            first = l;
        }
        for (j, &oy) in offsets.iter().enumerate() {
            if covering.is_some() {
                break;
            }
            for (i, &ox) in offsets.iter().enumerate() {
                let (sx, sy) = (fx + ox, fy + oy);
                let hit = view.cast_at(camera.ray(sx, sy), sx, sy);
                let id = hit.map_or(NO_LAYER, |h| h.layer);
                if i == 0 && j == 0 {
                    first = id;
                } else {
                    clean &= id == first;
                }
                hits[j * N + i] = hit;
            }
        }
        let mut sum = [0.0f32; 3];
        let mut shaded = false;
        if clean && first != NO_LAYER {
            let mut acc = [0.0f32; 3];
            let mut ok = true;
            for &oy in &CLEAN_SHADE_OFFSETS {
                for &ox in &CLEAN_SHADE_OFFSETS {
                    match view.plane_hit(first, camera.ray(fx + ox, fy + oy)) {
                        Some(h) => {
                            let rgb = world.shade(&h);
                            for c in 0..3 {
                                acc[c] += rgb[c];
                            }
                        }
                        None => ok = false,
                    }
                }
            }
            if ok {
                sum = acc.map(|v| v * 0.25);
                shaded = true;
            }
        }
        if !shaded {
            for hit in &hits {
                let rgb = hit.as_ref().map_or(NO_HIT_RGB, |h| world.shade(h));
                for c in 0..3 {
                    sum[c] += rgb[c];
                }
            }
            sum = sum.map(|v| v / (N * N) as f32);
        }
        let rgba = [
            exposure.apply(sum[0]),
            exposure.apply(sum[1]),
            exposure.apply(sum[2]),
            1.0,
        ];
        let layer = if clean { first } else { NO_LAYER };
        (rgba, PixelInfo { layer })
    });
    let mut pixels = Vec::with_capacity(px.len());
    let mut info = Vec::with_capacity(px.len());
    for (p, i) in px {
        pixels.push(p);
        info.push(i);
    }
    (
        Image {
            width,
            height,
            pixels,
        },
        info,
    )
}

/// Depth and layer at every pixel centre (one ray each).
pub(crate) fn centre_hits(
    world: &World,
    camera: &Camera,
    time: f32,
    width: u32,
    height: u32,
) -> Vec<(f32, u16)> {
    let view = world.view(camera.centre, time, Some(camera));
    par_pixels(width, height, |x, y| {
        let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
        match view.cast_at(camera.ray(px, py), px, py) {
            Some(h) => (h.depth, h.layer),
            None => (f32::INFINITY, NO_LAYER),
        }
    })
}

/// Ground-truth flow from a source view to a target view.
pub(crate) struct FlowResult {
    pub flow: FlowField,
    /// Geometric occlusion: hidden in the target view, or outside its frame.
    pub occluded: Mask,
    /// The file mask: occluded, or not reproducible by bilinear warping (see `OCCLUSION_MASK`).
    pub invalid: Mask,
    /// Depth at each source pixel centre.
    pub depth: Vec<f32>,
}

#[derive(Clone, Copy, Default)]
struct FlowPx {
    flow: [f32; 2],
    occluded: bool,
    invalid: bool,
    depth: f32,
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn compute_flow(
    world: &World,
    src: (&Camera, f32, &[PixelInfo]),
    dst: (&Camera, f32, &[PixelInfo]),
    width: u32,
    height: u32,
) -> FlowResult {
    let (src_cam, src_time, src_info) = src;
    let (dst_cam, dst_time, dst_info) = dst;
    let (wf, hf) = (width as f32, height as f32);
    let src_view = world.view(src_cam.centre, src_time, Some(src_cam));
    let dst_view = world.view(dst_cam.centre, dst_time, Some(dst_cam));
    let px = par_pixels(width, height, |x, y| {
        let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
        let Some(hit) = src_view.cast_at(src_cam.ray(p.x, p.y), p.x, p.y) else {
            return FlowPx {
                flow: [0.0, 0.0],
                occluded: true,
                invalid: true,
                depth: f32::INFINITY,
            };
        };
        let moved = hit.point + world.layer_motion(hit.layer) * (dst_time - src_time);
        let Some(q) = dst_cam.project(moved) else {
            return FlowPx {
                flow: [0.0, 0.0],
                occluded: true,
                invalid: true,
                depth: hit.depth,
            };
        };
        let flow = [q.x - p.x, q.y - p.y];
        let inside = q.x >= 0.0 && q.x < wf && q.y >= 0.0 && q.y < hf;
        let visible = inside
            && dst_view
                .cast_at(dst_cam.ray(q.x, q.y), q.x, q.y)
                .is_some_and(|h| h.layer == hit.layer);
        let src_clean = src_info[(y * width + x) as usize].clean_layer() == Some(hit.layer);
        let reproducible = visible && src_clean && {
            let fx = q.x - 0.5;
            let fy = q.y - 0.5;
            let (x0, y0) = (fx.floor(), fy.floor());
            if x0 < 0.0 || y0 < 0.0 || x0 + 1.0 > wf - 1.0 || y0 + 1.0 > hf - 1.0 {
                false
            } else {
                let (x0, y0) = (x0 as u32, y0 as u32);
                [(x0, y0), (x0 + 1, y0), (x0, y0 + 1), (x0 + 1, y0 + 1)]
                    .iter()
                    .all(|&(nx, ny)| {
                        dst_info[(ny * width + nx) as usize].clean_layer() == Some(hit.layer)
                    })
            }
        };
        FlowPx {
            flow,
            occluded: !visible,
            invalid: !reproducible,
            depth: hit.depth,
        }
    });
    FlowResult {
        flow: FlowField {
            width,
            height,
            vectors: px.iter().map(|p| p.flow).collect(),
        },
        occluded: Mask {
            width,
            height,
            values: px.iter().map(|p| p.occluded).collect(),
        },
        invalid: Mask {
            width,
            height,
            values: px.iter().map(|p| p.invalid).collect(),
        },
        depth: px.iter().map(|p| p.depth).collect(),
    }
}

/// Double-precision ray cast over the scene definition, for the few exact quantities written to
/// `scene.json` (the close-up targets). Returns (layer index, depth, point).
pub(crate) fn cast_meta(
    layers: &[LayerMeta],
    origin: DVec3,
    dir: DVec3,
    time: f64,
) -> Option<(usize, f64, DVec3)> {
    let mut best: Option<(usize, f64, DVec3)> = None;
    for (i, l) in layers.iter().enumerate() {
        let n = DVec3::from(l.normal);
        let denom = n.dot(dir);
        if denom.abs() < 1e-12 {
            continue;
        }
        let o = DVec3::from(l.origin) + DVec3::from(l.motion) * time;
        let s = n.dot(o - origin) / denom;
        if s.is_nan() || s <= 1e-9 || best.is_some_and(|b| s >= b.1) {
            continue;
        }
        let p = origin + dir * s;
        let rel = p - o;
        let (lu, lv) = (
            rel.dot(DVec3::from(l.axis_u)),
            rel.dot(DVec3::from(l.axis_v)),
        );
        let inside = match l.bounds {
            Bounds::Infinite => true,
            Bounds::Rect {
                u_min,
                u_max,
                v_min,
                v_max,
            } => lu >= u_min && lu <= u_max && lv >= v_min && lv <= v_max,
            Bounds::Strip {
                start,
                end,
                half_width,
            } => {
                let (sx, sy) = (start[0], start[1]);
                let (dx, dy) = (end[0] - sx, end[1] - sy);
                let len = (dx * dx + dy * dy).sqrt().max(1e-12);
                let (ux, uy) = (dx / len, dy / len);
                let (px, py) = (lu - sx, lv - sy);
                let along = px * ux + py * uy;
                let across = px * uy - py * ux;
                (0.0..=len).contains(&along) && across.abs() <= half_width
            }
        };
        if inside {
            best = Some((i, s, p));
        }
    }
    best
}

//! GPU-visible parameter structs. Each is `#[repr(C)]`, Pod, padded explicitly to 16 bytes and
//! size-asserted; each names the WGSL struct it mirrors ("keep in sync" on both sides).

use bytemuck::{Pod, Zeroable};

/// Size of a row-major image in a storage buffer (host side; uniforms carry it as two u32s).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Extent {
    pub width: u32,
    pub height: u32,
}
const _: () = assert!(std::mem::size_of::<Extent>() == 8);

/// Keep in sync with `PyramidParams` in shaders/pyramid_down.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct PyramidParams {
    pub src_width: u32,
    pub src_height: u32,
    pub dst_width: u32,
    pub dst_height: u32,
}
const _: () = assert!(std::mem::size_of::<PyramidParams>() == 16);

/// Keep in sync with `FlowLevelParams` in shaders/shared/flow_params.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct FlowLevelParams {
    pub width: u32,
    pub height: u32,
    pub coarse_width: u32,
    pub coarse_height: u32,
    pub radius: u32,
    pub fill_radius: u32,
    /// Number of items (points) for the sparse tracker.
    pub count: u32,
    pub iterations: u32,
    pub sigma: f32,
    pub lambda: f32,
    pub max_step: f32,
    pub fb_threshold: f32,
    pub colour_sigma: f32,
    pub fill_sigma: f32,
    /// Sparse tracker: smallest eigenvalue of the window's gradient matrix that still tracks.
    pub min_eigen: f32,
    pub _pad1: f32,
}
const _: () = assert!(std::mem::size_of::<FlowLevelParams>() == 64);

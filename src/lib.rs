//! closeup: virtual viewpoints and close-ups from two photographs, by interpolating optical flow
//! on the GPU (WGSL compute passes driven by wgpu).
//!
//! The [`Renderer`] is the product; the `closeup` binary is a thin layer over it.
pub mod align;
pub mod error;
pub mod eval;
pub mod flow;
pub mod gpu;
pub mod gpu_data;
pub mod io;
pub mod passes;
pub mod pipeline;
pub mod render;
pub mod scene;
pub mod sequence;
pub mod types;
pub mod views;
pub mod zoom;

pub use error::{Error, Result};
pub use gpu::{Gpu, GpuError, GpuOptions};
pub use render::Renderer;
pub use types::{FlowField, Image, Mask};

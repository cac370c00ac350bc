//! The library's error type: every variant prints as one line that names the input at fault.

use crate::gpu::GpuError;
use crate::io::IoError;
use crate::scene::SceneError;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Gpu(#[from] GpuError),
    #[error(transparent)]
    Io(#[from] IoError),
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// Inputs that are readable but unusable together (sizes differ, too small, …).
    #[error("{0}")]
    Invalid(String),
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

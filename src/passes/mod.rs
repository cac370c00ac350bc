//! One module per compute pass: its pipeline (created once), how to bind it, how to record it,
//! and a plain-Rust reference that the tests compare the GPU against.

pub mod pyramid;

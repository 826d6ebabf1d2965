//! The GPU paths (feature `gpu`, wgpu): the one module that names wgpu types. Shaders live
//! in `shaders/` and are loaded only by [`shaders`]; every WGSL function has a Rust twin
//! that is its reference (shaders/README.md).

pub mod per_light;
pub mod preview;
pub mod relight;
pub mod shaders;

pub use per_light::{bench_per_light_frame, PerLightRelighter, PreviewFrameTimer};
pub use relight::{GpuContext, GpuError, GpuRelighter};

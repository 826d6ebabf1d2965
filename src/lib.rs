//! Vitrine: gallery lighting design for Reflectance Transformation Images.
//!
//! The library holds the whole pipeline; the `vitrine` binary only parses arguments and
//! calls it. Stages, in the order data flows (see ARCHITECTURE.md):
//!
//! - [`rti`]: RTI files (PTM, HSH), captures (.lp), fitting, point-light evaluation,
//!   synthetic captures.
//! - [`scene`]: scene files, fixtures and their photometry (IES, beam models), rooms,
//!   skylights, presets, glTF import, and the direct illuminance at the artwork.
//! - [`envmap`]: environment maps at the artwork: lat-long and cube maps, .hdr/.exr,
//!   rasterisation of scenes, spherical harmonics.
//! - [`sampling`]: directional lights from a map: median cut, structured importance
//!   sampling, the minimum-angle merge.
//! - [`relight`]: the RTI lit by its environment: Eq. 3's sums by exact moments or
//!   sampled lights, per-light evaluation, the HSH pipelines, light across the artwork.
//! - `gpu` (feature `gpu`): the wgpu compute relighter and the app's preview; WGSL in
//!   `shaders/`.
//! - `app` (feature `app`): the eframe/egui design app.
//! - [`report`] and [`board`]: read from the stages: the methods' error against run time,
//!   and the presets of a scene side by side on one sheet.
//! - [`choice`]: the named choices (methods, samplers, models, encodings) of files and flags.
//! - [`color`]: transfer functions and Rec. 709 luminance, shared by every stage.
//! - [`fsutil`]: atomic writes and size-bounded reads.
//! - [`info`]: what `vitrine info` says about any file Vitrine reads.
//! - [`output`]: outputs refused over inputs, and multi-file outputs written all or nothing.
//! - [`limits`]: what the work a command asks for may cost, checked before allocating.
//! - [`bench`](mod@bench): the deterministic workloads behind `vitrine bench` and `benches/`.
//! - [`imageio`]: writing 8-bit and linear float images.
//! - [`quadrature`]: Gauss–Legendre rules.
//! - [`stats`]: medians, quantiles and repeated timing for every figure quoted.
#![warn(missing_docs)]

/// The bundled default scene: the sample artwork in a small gallery lit by two spots.
pub const DEFAULT_SCENE: &str =
    concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/a-small-gallery.scene.json");
/// The bundled sample artwork: a PTM fitted from the gilded-icon dome capture.
pub const SAMPLE_ARTWORK: &str =
    concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/artworks/gilded-icon.ptm");

#[cfg(feature = "app")]
pub mod app;
pub mod bench;
pub mod board;
pub mod choice;
pub mod color;
pub mod envmap;
pub mod fsutil;
#[cfg(feature = "gpu")]
pub mod gpu;
pub mod imageio;
pub mod info;
pub mod limits;
pub mod output;
pub mod quadrature;
pub mod relight;
pub mod report;
pub mod rti;
pub mod sampling;
pub mod scene;
pub mod stats;
pub mod units;

//! The old home of per-pixel evaluation, split into [`super::weights`] (the pixel dot
//! product), [`super::grid`] (the grid blend), [`super::per_light`] (per-light evaluation)
//! and [`super::display`] (display images). Its paths stay valid through these
//! re-exports; new code names the modules themselves.

pub use super::display::{display_from_linear, display_image, display_image_into};
pub use super::grid::{linear_image, SumGrid};
pub use super::per_light::per_light_image;
pub use super::weights::Weights;

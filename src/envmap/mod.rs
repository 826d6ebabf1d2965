//! Environment maps at the artwork: the lat-long and cube-map forms with exact texel solid
//! angles, Radiance `.hdr` / OpenEXR I/O, rasterisation of a scene, and spherical
//! harmonics.
//!
//! Method: Ludwig & Meyer, *Environment Map Based Lighting for Reflectance Transformation
//! Images* (§III): the environment seen from the artwork is what the RTI is relit by.

pub mod cube;
pub mod io;
pub mod latlong;
pub mod raster;
pub mod sh;
pub mod shares;

pub use cube::CubeMap;
pub use io::{read_map, write_map, MapIoError};
pub use latlong::{luminance, LatLong, MapMeta};
pub use raster::{rasterise, rasterise_nodes, rasterise_with, RasterOptions, RasterStats};
pub use shares::RasterCache;

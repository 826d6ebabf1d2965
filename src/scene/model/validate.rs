//! Validation: a [`SceneFile`] as read from disk checked field by field and converted
//! into the typed [`Scene`] (glam `DVec3`, unit vectors, radians, resolved photometry,
//! luminance-normalised colours). Every error names the file, the JSON path, the value and
//! the allowed range; nothing is clamped or guessed.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::DVec3;

use super::library::{library_path, load_library, Library, LibraryLight};
use super::{
    parse_json, Artwork, CalcSurface, Fixture, Light, LightQuality, Photometry, Scene, SceneError,
    Site, Skylight, Surface, DEFAULT_CRI_FLOOR_RA, DEFAULT_UV_LIMIT_UW_PER_LM,
};
use crate::color::luminance;
use crate::fsutil;
use crate::scene::document::*;
use crate::scene::ies::Ies;
use crate::scene::photometry::{cct_to_rgb, BeamModel, SkyShape};

/// Largest coordinate or length accepted, metres (1 000 km: a gallery is tens of metres;
/// beyond this, squared distances lose the precision the photometry needs and, near
/// 1e154, overflow).
pub const MAX_COORD_M: f64 = 1e6;

/// Largest photometric or other magnitude accepted (candela, cd/m², lux, lumens, watts):
/// the sun's disc is 1.6e9 cd/m², so 1e15 leaves room for any real source while products
/// of such values stay finite.
pub const MAX_MAGNITUDE: f64 = 1e15;

/// Largest component of a direction or colour vector (they are normalised after).
const MAX_COMPONENT: f64 = 1e6;

/// Polygons whose area is at most this fraction of their extent squared are degenerate.
const MIN_AREA_RATIO: f64 = 1e-12;

/// Validation context: the file and a JSON path being built.
struct Check<'a> {
    file: &'a Path,
}

impl Check<'_> {
    fn err(&self, path: &str, value: impl std::fmt::Display, problem: &str) -> SceneError {
        SceneError::Invalid {
            file: self.file.to_path_buf(),
            path: path.to_string(),
            value: value.to_string(),
            problem: problem.to_string(),
        }
    }

    fn finite(&self, path: &str, v: f64) -> Result<f64, SceneError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(path, v, "must be a finite number"))
        }
    }

    /// `lo < v < hi` (open) or with closed ends.
    fn range(&self, path: &str, v: f64, lo: f64, hi: f64, closed: bool) -> Result<f64, SceneError> {
        let v = self.finite(path, v)?;
        let ok = if closed { v >= lo && v <= hi } else { v > lo && v < hi };
        if ok {
            Ok(v)
        } else if closed {
            Err(self.err(path, v, &format!("must be in [{lo}, {hi}]")))
        } else {
            Err(self.err(path, v, &format!("must be in ({lo}, {hi})")))
        }
    }

    /// At most [`MAX_MAGNITUDE`].
    fn bounded(&self, path: &str, v: f64) -> Result<f64, SceneError> {
        if v <= MAX_MAGNITUDE {
            Ok(v)
        } else {
            Err(self.err(path, v, &format!("must be at most {MAX_MAGNITUDE:e}")))
        }
    }

    fn positive(&self, path: &str, v: f64) -> Result<f64, SceneError> {
        let v = self.finite(path, v)?;
        if v > 0.0 {
            self.bounded(path, v)
        } else {
            Err(self.err(path, v, "must be positive"))
        }
    }

    fn non_negative(&self, path: &str, v: f64) -> Result<f64, SceneError> {
        let v = self.finite(path, v)?;
        if v >= 0.0 {
            self.bounded(path, v)
        } else {
            Err(self.err(path, v, "must not be negative"))
        }
    }

    /// A length in metres: positive and at most [`MAX_COORD_M`].
    fn length(&self, path: &str, v: f64) -> Result<f64, SceneError> {
        let v = self.positive(path, v)?;
        if v <= MAX_COORD_M {
            Ok(v)
        } else {
            Err(self.err(path, v, &format!("must be at most {MAX_COORD_M:e} m")))
        }
    }

    /// Each component finite and within ±`limit`; `unit` is said in the message.
    fn vector(&self, path: &str, v: Vec3File, limit: f64, unit: &str) -> Result<DVec3, SceneError> {
        for (i, c) in v.iter().enumerate() {
            let at = format!("{path}[{i}]");
            let c = self.finite(&at, *c)?;
            if c.abs() > limit {
                return Err(self.err(&at, c, &format!("must be within ±{limit:e}{unit}")));
            }
        }
        Ok(DVec3::from(v))
    }

    /// A position (or edge) in metres, within ±[`MAX_COORD_M`] on every axis.
    fn point(&self, path: &str, v: Vec3File) -> Result<DVec3, SceneError> {
        self.vector(path, v, MAX_COORD_M, " m (a scene spans at most 1 000 km)")
    }

    fn unit(&self, path: &str, v: Vec3File) -> Result<DVec3, SceneError> {
        let p = self.vector(path, v, MAX_COMPONENT, "")?;
        p.try_normalize()
            .ok_or_else(|| self.err(path, format!("{v:?}"), "must be a non-zero direction"))
    }

    /// `{path}.normal` and `{path}.up` as an orthonormal pair (up made orthogonal).
    fn frame(
        &self,
        path: &str,
        normal: Vec3File,
        up: Vec3File,
    ) -> Result<(DVec3, DVec3), SceneError> {
        let n = self.unit(&format!("{path}.normal"), normal)?;
        let u = orthogonal_up(n, self.unit(&format!("{path}.up"), up)?).ok_or_else(|| {
            self.err(&format!("{path}.up"), format!("{up:?}"), "must not be parallel to the normal")
        })?;
        Ok((n, u))
    }

    /// An RTI beside the scene: a file, or a folder in Relight's web format.
    fn rti_beside(&self, path: &str, rel: &str) -> Result<PathBuf, SceneError> {
        let p = self.file.parent().unwrap_or(Path::new("")).join(rel);
        if p.is_dir() {
            if crate::rti::web::is_web(&p) {
                return Ok(p);
            }
            let problem = format!(
                "is a folder ({}) without an info.json: name the .ptm or .rti file, or a folder \
                 in Relight's web format",
                p.display()
            );
            return Err(self.err(path, format!("\"{rel}\""), &problem));
        }
        self.file_beside(path, rel)
    }

    fn file_beside(&self, path: &str, rel: &str) -> Result<PathBuf, SceneError> {
        let p = self.file.parent().unwrap_or(Path::new("")).join(rel);
        let problem = if p.is_file() {
            return Ok(p);
        } else if p.is_dir() {
            format!("is a folder ({}), not a file: name the file in it", p.display())
        } else {
            format!("file not found ({}); paths are relative to the scene file", p.display())
        };
        Err(self.err(path, format!("\"{rel}\""), &problem))
    }
}

/// Rectangle corners, counter-clockwise seen from the side `normal` points to.
fn rectangle(center: DVec3, normal: DVec3, up: DVec3, width: f64, height: f64) -> Vec<DVec3> {
    let right = up.cross(normal);
    let (r, u) = (right * (width / 2.0), up * (height / 2.0));
    vec![center - r - u, center + r - u, center + r + u, center - r + u]
}

/// Up made orthogonal to `normal`; `None` when they are parallel.
fn orthogonal_up(normal: DVec3, up: DVec3) -> Option<DVec3> {
    (up - normal * up.dot(normal)).try_normalize()
}

impl Scene {
    /// Read and validate a scene file.
    pub fn load(path: &Path) -> Result<Self, SceneError> {
        let bytes = fsutil::read(path)?;
        let document: SceneFile = parse_json(path, &bytes)?;
        Self::from_document(path, document)
    }

    /// Validate `document`, read from `path` (which relative paths in it are resolved
    /// against, and errors name), into a scene. The fixture library beside the scene is
    /// read where a fixture names a library type.
    pub fn from_document(path: &Path, document: SceneFile) -> Result<Self, SceneError> {
        let c = Check { file: path };
        let library = if document.fixtures.iter().any(|f| matches!(&f.light, LightFile::Track(t) if matches!(t.photometry, PhotometryFile::Library(_)))) {
            let lp = library_path(path);
            if !lp.is_file() {
                return Err(c.err("fixtures", "library", &format!("a fixture names a library type but {} is missing", lp.display())));
            }
            Some((lp.clone(), load_library(&lp)?))
        } else {
            None
        };
        let artworks = validate_artworks(&c, &document)?;
        let surfaces_doc = document.calculation_surfaces.clone();
        let room = match &document.room {
            None => Vec::new(),
            Some(RoomFile::Box {
                min,
                max,
                wall_reflectance,
                floor_reflectance,
                ceiling_reflectance,
            }) => {
                let (lo, hi) = (c.point("room.box.min", *min)?, c.point("room.box.max", *max)?);
                if !(hi.cmpgt(lo).all()) {
                    return Err(c.err(
                        "room.box.max",
                        format!("{max:?}"),
                        "must exceed room.box.min on every axis",
                    ));
                }
                let w = c.range("room.box.wall_reflectance", *wall_reflectance, 0.0, 1.0, true)?;
                let f =
                    c.range("room.box.floor_reflectance", *floor_reflectance, 0.0, 1.0, true)?;
                let ce =
                    c.range("room.box.ceiling_reflectance", *ceiling_reflectance, 0.0, 1.0, true)?;
                let d = hi - lo;
                let (x, y, z) = (DVec3::X * d.x, DVec3::Y * d.y, DVec3::Z * d.z);
                // Fronts face into the room.
                vec![
                    Surface {
                        name: "floor".into(),
                        corner: lo,
                        edge_u: z,
                        edge_v: x,
                        reflectance: f,
                    },
                    Surface {
                        name: "ceiling".into(),
                        corner: lo + y,
                        edge_u: x,
                        edge_v: z,
                        reflectance: ce,
                    },
                    Surface {
                        name: "wall -x".into(),
                        corner: lo,
                        edge_u: y,
                        edge_v: z,
                        reflectance: w,
                    },
                    Surface {
                        name: "wall +x".into(),
                        corner: lo + x,
                        edge_u: z,
                        edge_v: y,
                        reflectance: w,
                    },
                    Surface {
                        name: "wall -z".into(),
                        corner: lo,
                        edge_u: x,
                        edge_v: y,
                        reflectance: w,
                    },
                    Surface {
                        name: "wall +z".into(),
                        corner: lo + z,
                        edge_u: y,
                        edge_v: x,
                        reflectance: w,
                    },
                ]
            }
            Some(RoomFile::Surfaces(list)) => list
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    let p = format!("room.surfaces[{i}]");
                    let (u, v) = (
                        c.point(&format!("{p}.edge_u"), s.edge_u)?,
                        c.point(&format!("{p}.edge_v"), s.edge_v)?,
                    );
                    if u.cross(v).length() <= 0.0 {
                        return Err(c.err(
                            &format!("{p}.edge_v"),
                            format!("{:?}", s.edge_v),
                            "the edges must span a rectangle",
                        ));
                    }
                    Ok(Surface {
                        name: s.name.clone(),
                        corner: c.point(&format!("{p}.corner"), s.corner)?,
                        edge_u: u,
                        edge_v: v,
                        reflectance: c.range(
                            &format!("{p}.reflectance"),
                            s.reflectance,
                            0.0,
                            1.0,
                            true,
                        )?,
                    })
                })
                .collect::<Result<_, _>>()?,
        };
        let mut ids = BTreeMap::new();
        let mut fixtures = Vec::with_capacity(document.fixtures.len());
        for (i, f) in document.fixtures.iter().enumerate() {
            let p = format!("fixtures[{i}]");
            if let Some(prev) = ids.insert(f.id.clone(), i) {
                return Err(c.err(
                    &format!("{p}.id"),
                    format!("\"{}\"", f.id),
                    &format!("duplicates fixtures[{prev}].id; ids must be unique"),
                ));
            }
            let dimming = c.range(&format!("{p}.dimming"), f.dimming, 0.0, 1.0, true)?;
            let color = match &f.color {
                None => DVec3::ONE,
                Some(ColorFile::CctK(k)) => {
                    cct_to_rgb(c.range(&format!("{p}.color.cct_k"), *k, 1000.0, 25000.0, true)?)
                }
                Some(ColorFile::Rgb(rgb)) => {
                    let v = c.vector(&format!("{p}.color.rgb"), *rgb, MAX_COMPONENT, "")?;
                    let y = luminance(v);
                    if v.min_element() < 0.0 || y <= 0.0 {
                        return Err(c.err(
                            &format!("{p}.color.rgb"),
                            format!("{rgb:?}"),
                            "must be non-negative with positive luminance",
                        ));
                    }
                    v / y
                }
            };
            let power_w =
                f.power_w.map(|w| c.non_negative(&format!("{p}.power_w"), w)).transpose()?;
            let light = validate_light(&c, &p, &f.light, library.as_ref())?;
            let quality = light_quality(&c, &p, f, library.as_ref(), &light)?;
            fixtures.push(Fixture {
                id: f.id.clone(),
                name: f.name.clone(),
                on: f.on,
                dimming,
                color,
                power_w,
                quality,
                light,
            });
        }
        for (i, preset) in document.presets.iter().enumerate() {
            for (id, o) in &preset.fixtures {
                let p = format!("presets[{i}].fixtures.{id}");
                let Some(&fi) = ids.get(id) else {
                    return Err(c.err(&p, format!("\"{id}\""), "names no fixture of this scene"));
                };
                if let Some(d) = o.dimming {
                    c.range(&format!("{p}.dimming"), d, 0.0, 1.0, true)?;
                }
                if let Some(aim) = &o.aim {
                    let Light::Track { position, .. } = fixtures[fi].light else {
                        return Err(c.err(
                            &format!("{p}.aim"),
                            "…",
                            "only track lights can be re-aimed",
                        ));
                    };
                    aim_direction(&c, &format!("{p}.aim"), aim, position)?;
                }
            }
        }
        if let Some(i) = document.presets.iter().position(|p| p.name.trim().is_empty()) {
            return Err(c.err(
                &format!("presets[{i}].name"),
                format!("\"{}\"", document.presets[i].name),
                "must not be empty: name the preset",
            ));
        }
        if document.presets.iter().map(|p| &p.name).collect::<std::collections::BTreeSet<_>>().len()
            != document.presets.len()
        {
            return Err(c.err("presets", "…", "preset names must be unique"));
        }
        let site = site_of(&c, &document)?;
        let mut scene = Self {
            path: path.to_path_buf(),
            name: document.name.clone(),
            artwork: artworks[0].clone(),
            artworks,
            selected: 0,
            surfaces: Vec::new(),
            room,
            site,
            fixtures,
            warnings: Vec::new(),
            document,
        };
        scene.surfaces = surfaces_doc
            .iter()
            .enumerate()
            .map(|(i, f)| calc_surface(&c, i, f, &scene))
            .collect::<Result<_, _>>()?;
        if let Some((i, f)) = surfaces_doc.iter().enumerate().find(|(i, f)| {
            surfaces_doc[..*i].iter().any(|g| g.name == f.name) || f.name.trim().is_empty()
        }) {
            return Err(c.err(
                &format!("calculation_surfaces[{i}].name"),
                format!("\"{}\"", f.name),
                if f.name.trim().is_empty() {
                    "must not be empty: name the surface (\"floor\")"
                } else {
                    "must be a name no other calculation surface has"
                },
            ));
        }
        scene.warnings = super::checks::scene_warnings(&scene);
        Ok(scene)
    }

    /// The scene with work `id` of its `artworks` selected: the one every command and the
    /// pipeline light. An unknown id is an error listing the scene's.
    pub fn with_artwork(&self, id: &str) -> Result<Self, SceneError> {
        let Some(i) = self.artworks.iter().position(|a| a.id == id) else {
            let ids: Vec<&str> = self.artworks.iter().map(|a| a.id.as_str()).collect();
            return Err(SceneError::Invalid {
                file: self.path.clone(),
                path: "artworks".into(),
                value: format!("\"{id}\""),
                problem: format!("no such artwork (the scene has: {})", ids.join(", ")),
            });
        };
        Ok(self.with_artwork_index(i))
    }

    /// The scene with work `i` (clamped to the last) selected.
    pub fn with_artwork_index(&self, i: usize) -> Self {
        let mut s = self.clone();
        s.selected = i.min(s.artworks.len() - 1);
        s.artwork = s.artworks[s.selected].clone();
        s
    }
}

/// The most grid points along a calculation surface's side.
pub const MAX_SURFACE_POINTS: usize = 200;

/// A calculation surface's spacing unless the file gives one, metres.
pub const DEFAULT_SURFACE_SPACING_M: f64 = 0.25;

/// How far in front of its wall a `wall` calculation surface lies, metres: the light on
/// the wall's face, off the plane where an area light or the wall's own patches sit.
const WALL_SURFACE_OFFSET_M: f64 = 0.005;

/// How far a work's centre may lie from the box wall it faces out of for a `wall`
/// surface to be that wall, metres (a frame's depth and more).
const WALL_SURFACE_SLACK_M: f64 = 0.25;

fn calc_surface(
    c: &Check,
    i: usize,
    f: &CalcSurfaceFile,
    scene: &Scene,
) -> Result<CalcSurface, SceneError> {
    let at = format!("calculation_surfaces[{i}]");
    let room_box = match &scene.document.room {
        Some(RoomFile::Box { min, max, .. }) => Some((DVec3::from(*min), DVec3::from(*max))),
        _ => None,
    };
    let need_box = |what: &str| {
        c.err(
            &format!("{at}.plane"),
            what,
            "needs the room as a box (room.box) to span; give a rectangle instead",
        )
    };
    let (corner, edge_u, edge_v) = match &f.plane {
        CalcPlaneFile::Floor => {
            let (lo, hi) = room_box.ok_or_else(|| need_box("\"floor\""))?;
            let d = hi - lo;
            // Facing up: +X across, from the +Z side toward −Z (X × −Z = +Y).
            (lo + DVec3::Z * d.z, DVec3::X * d.x, DVec3::NEG_Z * d.z)
        }
        CalcPlaneFile::WorkPlane { height_m } => {
            let (lo, hi) = room_box.ok_or_else(|| need_box("\"work_plane\""))?;
            let d = hi - lo;
            let h =
                c.range(&format!("{at}.plane.work_plane.height_m"), *height_m, 0.0, d.y, false)?;
            (lo + DVec3::new(0.0, h, d.z), DVec3::X * d.x, DVec3::NEG_Z * d.z)
        }
        CalcPlaneFile::Wall { artwork } => {
            let (lo, hi) = room_box.ok_or_else(|| need_box("\"wall\""))?;
            let a = match artwork {
                None => &scene.artworks[0],
                Some(id) => scene.artworks.iter().find(|a| &a.id == id).ok_or_else(|| {
                    c.err(
                        &format!("{at}.plane.wall.artwork"),
                        format!("\"{id}\""),
                        "names no artwork of this scene",
                    )
                })?,
            };
            // The box's wall the work faces out of: the axis of its normal.
            let n = a.normal;
            let axis = if n.x.abs() >= n.y.abs() && n.x.abs() >= n.z.abs() {
                0
            } else if n.z.abs() >= n.y.abs() {
                2
            } else {
                return Err(c.err(
                    &format!("{at}.plane"),
                    "\"wall\"",
                    "the artwork faces up or down, not out of a wall: give a rectangle",
                ));
            };
            let sign = n[axis].signum();
            let wall = if sign > 0.0 { lo[axis] } else { hi[axis] };
            // A work on a partition or a free-standing panel is not on the box's wall.
            let off = (a.center[axis] - wall).abs();
            if off > WALL_SURFACE_SLACK_M {
                return Err(c.err(
                    &format!("{at}.plane"),
                    "\"wall\"",
                    &format!(
                        "the artwork '{}' hangs {off:.2} m from the room box's wall it faces \
                         out of: give a rectangle over its wall instead",
                        a.id
                    ),
                ));
            }
            let d = hi - lo;
            let mut corner = lo;
            corner[axis] = wall + sign * WALL_SURFACE_OFFSET_M;
            let across = if axis == 0 { DVec3::Z * d.z } else { DVec3::X * d.x };
            let up = DVec3::Y * d.y;
            // Facing the way the work faces: edge_u × edge_v along `n`.
            if across.cross(up).dot(n) > 0.0 {
                (corner, across, up)
            } else {
                (corner, up, across)
            }
        }
        CalcPlaneFile::Rectangle { corner, edge_u, edge_v } => (
            c.point(&format!("{at}.plane.rectangle.corner"), *corner)?,
            c.point(&format!("{at}.plane.rectangle.edge_u"), *edge_u)?,
            c.point(&format!("{at}.plane.rectangle.edge_v"), *edge_v)?,
        ),
    };
    let normal = edge_u
        .cross(edge_v)
        .try_normalize()
        .ok_or_else(|| c.err(&format!("{at}.plane"), "…", "the edges must span a rectangle"))?;
    let skew = edge_u.normalize().dot(edge_v.normalize());
    if skew.abs() > 1e-3 {
        return Err(c.err(
            &format!("{at}.plane.rectangle.edge_v"),
            format!("{:.1}° from edge_u", skew.clamp(-1.0, 1.0).acos().to_degrees()),
            "must be at right angles to edge_u (a rectangle, not a parallelogram)",
        ));
    }
    let spacing = match f.spacing_m {
        Some(v) => c.positive(&format!("{at}.spacing_m"), v)?,
        None => DEFAULT_SURFACE_SPACING_M,
    };
    let count = |edge: DVec3| (edge.length() / spacing).ceil().max(1.0) as usize;
    let (cols, rows) = (count(edge_u), count(edge_v));
    if cols.max(rows) > MAX_SURFACE_POINTS {
        return Err(c.err(
            &format!("{at}.spacing_m"),
            format!("{spacing}"),
            &format!(
                "gives {cols} × {rows} points: at most {MAX_SURFACE_POINTS} a side; give a \
                 larger spacing"
            ),
        ));
    }
    Ok(CalcSurface { name: f.name.clone(), corner, edge_u, edge_v, normal, cols, rows })
}

/// Every work of `document` validated, in file order: exactly one of `artwork` and
/// `artworks`, ids unique.
fn validate_artworks(c: &Check, document: &SceneFile) -> Result<Vec<Artwork>, SceneError> {
    match (&document.artwork, document.artworks.is_empty()) {
        (Some(_), false) => {
            return Err(c.err(
                "artworks",
                "[…]",
                "the scene gives both artwork and artworks: move the single artwork into the \
                 artworks list",
            ))
        }
        (None, true) => {
            return Err(c.err(
                "artworks",
                "[]",
                "the scene has no artwork: give artwork, or artworks with at least one work",
            ))
        }
        _ => {}
    }
    let many = document.artwork.is_none();
    let mut out: Vec<Artwork> = Vec::new();
    for (i, a) in document.artwork_files().enumerate() {
        let at = document.artwork_path(i);
        let id = match (&a.id, many) {
            (Some(id), _) if id.trim().is_empty() => {
                return Err(c.err(&format!("{at}.id"), "\"\"", "must not be empty: name the work"))
            }
            (Some(id), _) => id.clone(),
            (None, false) => "artwork".to_string(),
            (None, true) => {
                return Err(c.err(
                    &format!("{at}.id"),
                    "(missing)",
                    "each of artworks needs an id (\"id\": \"left-panel\")",
                ))
            }
        };
        if let Some(prev) = out.iter().position(|o| o.id == id) {
            return Err(c.err(
                &format!("{at}.id"),
                format!("\"{id}\""),
                &format!("duplicates artworks[{prev}].id; ids must be unique"),
            ));
        }
        out.push(validate_artwork(c, &at, id, a)?);
    }
    Ok(out)
}

fn validate_artwork(
    c: &Check,
    at: &str,
    id: String,
    a: &ArtworkFile,
) -> Result<Artwork, SceneError> {
    let path = |field: &str| format!("{at}.{field}");
    let normal = c.unit(&path("normal"), a.normal)?;
    let up_raw = c.unit(&path("up"), a.up)?;
    let up = orthogonal_up(normal, up_raw).ok_or_else(|| {
        c.err(&path("up"), format!("{:?}", a.up), &format!("must not be parallel to {at}.normal"))
    })?;
    let photo = a.rti.as_deref().is_some_and(|r| crate::rti::photo::is_photo(Path::new(r)));
    if photo && a.capture.encoding.is_some() {
        return Err(c.err(
            &path("capture.encoding"),
            "…",
            "does not apply to a photograph (its sRGB is decoded to linear light as it is read): \
             remove it",
        ));
    }
    Ok(Artwork {
        id,
        center: c.point(&path("center"), a.center)?,
        normal,
        up,
        right: if a.mirrored { normal.cross(up) } else { up.cross(normal) },
        width_m: c.length(&path("width_m"), a.width_m)?,
        height_m: c.length(&path("height_m"), a.height_m)?,
        rti: a.rti.as_deref().map(|r| c.rti_beside(&path("rti"), r)).transpose()?,
        capture_angular_width_rad: a
            .capture
            .light_angular_width_deg
            .map(|d| {
                c.range(&path("capture.light_angular_width_deg"), d, 0.0, 90.0, false)
                    .map(f64::to_radians)
            })
            .transpose()?,
        capture_illuminance_lux: a
            .capture
            .illuminance_lux
            .map(|v| c.positive(&path("capture.illuminance_lux"), v))
            .transpose()?,
        encoding: a.capture.encoding,
        conservation: a.conservation,
        display_hours_per_year: c.range(
            &path("display_hours_per_year"),
            a.display_hours_per_year,
            0.0,
            8784.0,
            true,
        )?,
        uv_limit_uw_per_lm: a.uv_limit_uw_per_lm.map_or(Ok(DEFAULT_UV_LIMIT_UW_PER_LM), |v| {
            c.non_negative(&path("uv_limit_uw_per_lm"), v)
        })?,
        cri_floor_ra: a.cri_floor_ra.map_or(Ok(DEFAULT_CRI_FLOOR_RA), |v| {
            c.range(&path("cri_floor_ra"), v, 0.0, 100.0, true)
        })?,
    })
}

fn aim_direction(
    c: &Check,
    path: &str,
    aim: &AimFile,
    position: DVec3,
) -> Result<DVec3, SceneError> {
    match aim {
        AimFile::Direction(d) => c.unit(&format!("{path}.direction"), *d),
        AimFile::Point(p) => {
            let target = c.point(&format!("{path}.point"), *p)?;
            (target - position).try_normalize().ok_or_else(|| {
                c.err(
                    &format!("{path}.point"),
                    format!("{p:?}"),
                    "must differ from the light's position",
                )
            })
        }
    }
}

/// A fixture's UV and colour rendering: its own figures, else its library type's, else
/// its IES file's `[_UV]`, `[_CRI]` and `[_R9]` keywords (user keywords of LM-63; a value
/// that is not a number there counts as not stated).
fn light_quality(
    c: &Check,
    p: &str,
    f: &FixtureFile,
    library: Option<&(PathBuf, Library)>,
    light: &Light,
) -> Result<LightQuality, SceneError> {
    let entry = match (&f.light, library) {
        (LightFile::Track(t), Some((_, lib))) => match &t.photometry {
            PhotometryFile::Library(id) => lib.fixtures.iter().find(|e| &e.id == id),
            _ => None,
        },
        _ => None,
    };
    let ies = match light {
        Light::Track { photometry: Photometry::Ies(ies), .. } => Some(ies.as_ref()),
        _ => None,
    };
    let keyword = |names: &[&str]| {
        ies.and_then(|ies| {
            ies.keywords.iter().find_map(|(k, v)| {
                names
                    .iter()
                    .any(|n| k.eq_ignore_ascii_case(n))
                    .then(|| v.split_whitespace().next()?.parse::<f64>().ok())
                    .flatten()
                    .filter(|v| v.is_finite())
            })
        })
    };
    // An IES keyword's value out of its range counts as not stated (the file is the
    // maker's, not the user's, to fix).
    let within = |lo: f64, hi: f64| move |v: &f64| (lo..=hi).contains(v);
    let uv = f
        .uv_uw_per_lm
        .or(entry.and_then(|e| e.uv_uw_per_lm))
        .or(keyword(&["_UV"]).filter(within(0.0, 1e6)));
    let ra = f
        .cri_ra
        .or(entry.and_then(|e| e.cri_ra))
        .or(keyword(&["_CRI", "_RA"]).filter(within(0.0, 100.0)));
    let r9 = f
        .cri_r9
        .or(entry.and_then(|e| e.cri_r9))
        .or(keyword(&["_R9"]).filter(within(-500.0, 100.0)));
    Ok(LightQuality {
        uv_uw_per_lm: uv.map(|v| c.non_negative(&format!("{p}.uv_uw_per_lm"), v)).transpose()?,
        cri_ra: ra.map(|v| c.range(&format!("{p}.cri_ra"), v, 0.0, 100.0, true)).transpose()?,
        cri_r9: r9.map(|v| c.range(&format!("{p}.cri_r9"), v, -500.0, 100.0, true)).transpose()?,
    })
}

fn validate_photometry(
    c: &Check,
    path: &str,
    ph: &PhotometryFile,
    library: Option<&(PathBuf, Library)>,
) -> Result<Photometry, SceneError> {
    match ph {
        PhotometryFile::Beam(b) => {
            let peak = c.non_negative(&format!("{path}.beam.peak_cd"), b.peak_cd)?;
            let beam = c.range(
                &format!("{path}.beam.beam_angle_deg"),
                b.beam_angle_deg,
                0.0,
                180.0,
                false,
            )?;
            let field = c.range(
                &format!("{path}.beam.field_angle_deg"),
                b.field_angle_deg,
                0.0,
                180.0,
                false,
            )?;
            if field <= beam {
                return Err(c.err(
                    &format!("{path}.beam.field_angle_deg"),
                    field,
                    &format!("must exceed beam_angle_deg ({beam})"),
                ));
            }
            Ok(Photometry::Beam(BeamModel::new(peak, beam.to_radians(), field.to_radians())))
        }
        PhotometryFile::Ies(rel) | PhotometryFile::Ldt(rel) => {
            let (key, parse): (_, fn(&str) -> Result<Ies, _>) = match ph {
                PhotometryFile::Ldt(_) => ("ldt", crate::scene::ldt::parse),
                _ => ("ies", Ies::parse),
            };
            let file = c.file_beside(&format!("{path}.{key}"), rel)?;
            let bytes = fsutil::read(&file)?;
            let ies = parse(&String::from_utf8_lossy(&bytes)).map_err(|e| {
                // The other format named by the wrong key says which key to use.
                let hint = match (key, crate::scene::ies::is_ldt(&file)) {
                    ("ies", true) => "; it is a EULUMDAT file: write {\"ldt\": …}",
                    ("ldt", false) if Ies::parse(&String::from_utf8_lossy(&bytes)).is_ok() => {
                        "; it is an IES file: write {\"ies\": …}"
                    }
                    _ => "",
                };
                c.err(
                    &format!("{path}.{key}"),
                    format!("\"{rel}\""),
                    &format!("{}: {e}{hint}", file.display()),
                )
            })?;
            Ok(Photometry::Ies(Arc::new(ies)))
        }
        PhotometryFile::IsotropicCd(cd) => {
            Ok(Photometry::Isotropic(c.non_negative(&format!("{path}.isotropic_cd"), *cd)?))
        }
        PhotometryFile::Library(id) => {
            let Some((lib_path, lib)) = library else {
                return Err(c.err(
                    &format!("{path}.library"),
                    format!("\"{id}\""),
                    "no fixture library beside the scene",
                ));
            };
            let Some(entry) = lib.fixtures.iter().find(|e| &e.id == id) else {
                let ids: Vec<&str> = lib.fixtures.iter().map(|e| e.id.as_str()).collect();
                return Err(c.err(
                    &format!("{path}.library"),
                    format!("\"{id}\""),
                    &format!("not in {} (has: {})", lib_path.display(), ids.join(", ")),
                ));
            };
            let LibraryLight::Track { photometry, .. } = &entry.light else {
                return Err(c.err(
                    &format!("{path}.library"),
                    format!("\"{id}\""),
                    "is not a track luminaire type",
                ));
            };
            if matches!(photometry, PhotometryFile::Library(_)) {
                return Err(c.err(
                    &format!("{path}.library"),
                    format!("\"{id}\""),
                    "a library entry cannot refer to another",
                ));
            }
            let lib_check = Check { file: lib_path };
            let at = format!("fixtures[id={id}].light.track.photometry");
            validate_photometry(&lib_check, &at, photometry, None)
        }
    }
}

fn validate_light(
    c: &Check,
    p: &str,
    light: &LightFile,
    library: Option<&(PathBuf, Library)>,
) -> Result<Light, SceneError> {
    Ok(match light {
        LightFile::Track(t) => {
            let position = c.point(&format!("{p}.light.track.position"), t.position)?;
            Light::Track {
                position,
                aim: aim_direction(c, &format!("{p}.light.track.aim"), &t.aim, position)?,
                aperture_diameter_m: c.length(
                    &format!("{p}.light.track.aperture_diameter_m"),
                    t.aperture_diameter_m,
                )?,
                photometry: validate_photometry(
                    c,
                    &format!("{p}.light.track.photometry"),
                    &t.photometry,
                    library,
                )?,
                intensity_scale: c
                    .non_negative(&format!("{p}.light.track.intensity_scale"), t.intensity_scale)?,
            }
        }
        LightFile::Area(a) => {
            let q = format!("{p}.light.area");
            let center = c.point(&format!("{q}.center"), a.center)?;
            let (normal, up) = c.frame(&q, a.normal, a.up)?;
            let (polygon, area) = match &a.shape {
                &AreaShape::Rectangle { width_m, height_m } => {
                    let w = c.length(&format!("{q}.shape.rectangle.width_m"), width_m)?;
                    let h = c.length(&format!("{q}.shape.rectangle.height_m"), height_m)?;
                    (rectangle(center, normal, up, w, h), w * h)
                }
                &AreaShape::Disc { diameter_m } => {
                    let d = c.length(&format!("{q}.shape.disc.diameter_m"), diameter_m)?;
                    (disc_polygon(center, normal, up, d / 2.0), std::f64::consts::PI * d * d / 4.0)
                }
                AreaShape::Polygon { vertices } => {
                    let at = format!("{q}.shape.polygon.vertices");
                    let vs: Vec<DVec3> = vertices
                        .iter()
                        .enumerate()
                        .map(|(i, v)| c.point(&format!("{at}[{i}]"), *v))
                        .collect::<Result<_, _>>()?;
                    if vs.len() < 3 {
                        return Err(c.err(&at, vs.len(), "a polygon needs at least 3 vertices"));
                    }
                    // Newell's normal: its length is twice the area.
                    let mut newell = DVec3::ZERO;
                    for i in 0..vs.len() {
                        newell += vs[i].cross(vs[(i + 1) % vs.len()]);
                    }
                    let area = newell.length() / 2.0;
                    let extent = vs.iter().map(|v| (*v - vs[0]).length()).fold(0.0, f64::max);
                    if area <= MIN_AREA_RATIO * extent * extent {
                        return Err(c.err(
                            &at,
                            format!("{vertices:?}"),
                            "the vertices are collinear (or coincide): the polygon has no area",
                        ));
                    }
                    if newell.normalize().dot(normal) < 0.999 {
                        return Err(c.err(
                            &format!("{q}.normal"),
                            format!("{:?}", a.normal),
                            "must be the polygon's counter-clockwise normal",
                        ));
                    }
                    if vs.iter().any(|v| (v - vs[0]).dot(normal).abs() > 1e-6 * (1.0 + area.sqrt()))
                    {
                        return Err(c.err(&at, "…", "the vertices must lie in one plane"));
                    }
                    (vs, area)
                }
            };
            let sides = if a.two_sided { 2.0 } else { 1.0 };
            let luminance_nits = match a.emission {
                EmissionFile::LuminanceNits(l) => {
                    c.non_negative(&format!("{q}.emission.luminance_nits"), l)?
                }
                // Lambertian: Φ = π L A per side.
                EmissionFile::FluxLm(f) => {
                    c.non_negative(&format!("{q}.emission.flux_lm"), f)?
                        / (std::f64::consts::PI * area * sides)
                }
            };
            Light::Area { polygon, normal, luminance_nits, two_sided: a.two_sided }
        }
        LightFile::Distant(d) => Light::Distant {
            direction: c.unit(&format!("{p}.light.distant.direction"), d.direction)?,
            illuminance_lux: c
                .non_negative(&format!("{p}.light.distant.illuminance_lux"), d.illuminance_lux)?,
        },
        LightFile::Skylight(s) => {
            let q = format!("{p}.light.skylight");
            let center = c.point(&format!("{q}.center"), s.center)?;
            let (normal, up) = c.frame(&q, s.normal, s.up)?;
            let w = c.length(&format!("{q}.width_m"), s.width_m)?;
            let h = c.length(&format!("{q}.height_m"), s.height_m)?;
            let sun = match (&s.sky.sun, s.sky.model) {
                (Some(sun), _) => Some((
                    sun_direction(c, &format!("{q}.sky.sun"), sun)?,
                    c.non_negative(&format!("{q}.sky.sun.normal_illuminance_lux"), sun.normal_illuminance_lux)?,
                )),
                (None, SkyModel::CieClear) => {
                    return Err(c.err(&format!("{q}.sky.sun"), "null", "the CIE clear sky needs the sun (direction or position, and normal_illuminance_lux)"))
                }
                (None, _) => None,
            };
            let shape = match s.sky.model {
                SkyModel::Uniform => SkyShape::Uniform,
                SkyModel::CieOvercast => SkyShape::Overcast,
                SkyModel::CieClear => SkyShape::Clear { sun: sun.map_or(DVec3::Y, |s| s.0) },
            };
            let zenith_nits = match s.sky.level {
                SkyLevel::ZenithNits(l) => {
                    c.non_negative(&format!("{q}.sky.level.zenith_nits"), l)?
                }
                SkyLevel::HorizontalLux(e) => {
                    c.non_negative(&format!("{q}.sky.level.horizontal_lux"), e)?
                        / shape.horizontal_illuminance_per_zenith_nit()
                }
            };
            Light::Skylight(Skylight {
                polygon: rectangle(center, normal, up, w, h),
                normal,
                sky: shape,
                zenith_nits,
                sun,
                transmittance: c.range(
                    &format!("{q}.transmittance"),
                    s.transmittance,
                    0.0,
                    1.0,
                    true,
                )?,
                diffusing: s.diffusing,
            })
        }
    })
}

/// Direction toward the sun: given, or from latitude, longitude and UTC time by suncalc's
/// algorithm (the `sun` crate: azimuth clockwise from north, altitude above the horizon),
/// placed in the world with +Y up and the scene's north (default −Z, so east is +X).
fn sun_direction(c: &Check, path: &str, sun: &SunFile) -> Result<DVec3, SceneError> {
    match (&sun.direction, &sun.position) {
        (Some(d), None) => c.unit(&format!("{path}.direction"), *d),
        (None, Some(p)) => {
            let (lat, lon, north) =
                place(c, &format!("{path}.position"), p.latitude_deg, p.longitude_deg, p.north)?;
            let when = humantime::parse_rfc3339(&p.datetime_utc).map_err(|e| {
                c.err(
                    &format!("{path}.position.datetime_utc"),
                    format!("\"{}\"", p.datetime_utc),
                    &format!("not an RFC 3339 UTC time such as 2026-06-21T12:00:00Z ({e})"),
                )
            })?;
            let ms = match when.duration_since(std::time::UNIX_EPOCH) {
                Ok(d) => d.as_millis() as i64,
                Err(e) => -(e.duration().as_millis() as i64),
            };
            Ok(sun_world_direction(ms, lat, lon, north))
        }
        _ => Err(c.err(path, "…", "give exactly one of direction and position")),
    }
}

/// Latitude, longitude (degrees) and the horizontal unit north of a place at `path`.
fn place(
    c: &Check,
    path: &str,
    latitude_deg: f64,
    longitude_deg: f64,
    north: Option<Vec3File>,
) -> Result<(f64, f64, DVec3), SceneError> {
    let lat = c.range(&format!("{path}.latitude_deg"), latitude_deg, -90.0, 90.0, true)?;
    let lon = c.range(&format!("{path}.longitude_deg"), longitude_deg, -180.0, 180.0, true)?;
    let north = match north {
        Some(n) => {
            let v = c.unit(&format!("{path}.north"), n)?;
            (v - DVec3::Y * v.y).try_normalize().ok_or_else(|| {
                c.err(&format!("{path}.north"), format!("{n:?}"), "must be horizontal")
            })?
        }
        None => DVec3::NEG_Z,
    };
    Ok((lat, lon, north))
}

/// The scene's site: its `site`, else the place of the first sun given by position.
fn site_of(c: &Check, doc: &SceneFile) -> Result<Option<Site>, SceneError> {
    let site = |(latitude_deg, longitude_deg, north)| Site { latitude_deg, longitude_deg, north };
    if let Some(s) = &doc.site {
        return place(c, "site", s.latitude_deg, s.longitude_deg, s.north).map(|p| Some(site(p)));
    }
    for (i, f) in doc.fixtures.iter().enumerate() {
        if let LightFile::Skylight(sk) = &f.light {
            if let Some(p) = sk.sky.sun.as_ref().and_then(|s| s.position.as_ref()) {
                let at = format!("fixtures[{i}].light.skylight.sky.sun.position");
                return place(c, &at, p.latitude_deg, p.longitude_deg, p.north)
                    .map(|p| Some(site(p)));
            }
        }
    }
    Ok(None)
}

/// The unit vector toward the sun at `unix_ms` seen from (`lat`, `lon`) degrees, in a
/// world with +Y up and the given horizontal `north`.
pub fn sun_world_direction(unix_ms: i64, lat: f64, lon: f64, north: DVec3) -> DVec3 {
    let pos = sun::pos(unix_ms, lat, lon);
    let east = north.cross(DVec3::Y);
    let (az, alt) = (pos.azimuth, pos.altitude);
    (north * az.cos() + east * az.sin()) * alt.cos() + DVec3::Y * alt.sin()
}

/// Vertices of a disc as a regular 256-gon whose area equals the disc's (radius scaled by
/// √(2π / (N sin(2π/N)))), counter-clockwise seen from the front. Lambert's formula on it
/// differs from the disc by O(1/N²) of the rim's share: under 1e-5 relative.
pub fn disc_polygon(center: DVec3, normal: DVec3, up: DVec3, radius: f64) -> Vec<DVec3> {
    const N: usize = 256;
    let right = up.cross(normal);
    let tau = std::f64::consts::TAU;
    let r = radius * (tau / (N as f64 * (tau / N as f64).sin())).sqrt();
    (0..N)
        .map(|i| {
            let a = tau * i as f64 / N as f64;
            center + (right * a.cos() + up * a.sin()) * r
        })
        .collect()
}

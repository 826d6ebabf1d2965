//! glTF 2.0 rooms to scene documents (`vitrine import`).
//!
//! - KHR_lights_punctual: point lights become isotropic track lights, spot lights track
//!   lights whose beam (50 %) and field (10 %) angles are where the extension's recommended
//!   falloff `I₀ t²`, `t = clamp((cos θ − cos θ_o)/(cos θ_i − cos θ_o))`, reaches those
//!   fractions; directional lights distant lights. Intensities are candela (point, spot)
//!   and lux (directional) as the extension defines; full node transforms apply and lights
//!   shine down their local −Z. `range` is ignored for photometry and reported.
//! - EXT_lights_ies: a node's IES profile (a file beside the glTF) replaces the spot or point
//!   photometry, times its `multiplier`.
//! - Emissive triangles (emissiveFactor × KHR_materials_emissive_strength, cd/m²) become
//!   one-sided polygon area lights whose front is the counter-clockwise side.
//! - The artwork: the node named `artwork`, or with extras
//!   `{"vitrine": {"role": "artwork", "width_m": W, "height_m": H}}`: its translation is the
//!   centre, local +Z the normal, local +Y the up; a node whose local +X runs against
//!   up × normal (a negative scale) holds a mirrored capture. Several artwork nodes become
//!   the scene's `artworks`, each by its node's name (made unique). Nodes with role `skylight` become
//!   skylight openings (local +Z into the room; `width_m`, `height_m`; an overcast sky of
//!   10 000 lx and τ = 0.7 unless the extras say `horizontal_lux`, `transmittance`).
//!
//! Everything dropped is listed in [`Imported::notes`].

use std::path::Path;

use glam::{DMat4, DVec3};

use super::document::*;
use super::model::SceneError;
use crate::color::luminance;

/// Where to put the artwork when the file has no artwork node.
#[derive(Debug, Clone, Copy)]
pub struct ArtworkPlacement {
    /// Centre of the placed 1 × 1 m artwork, world metres.
    pub center: DVec3,
    /// Its normal, world, pointing into the room (need not be unit length).
    pub normal: DVec3,
}

/// The result of an import: a scene document to review and save, and what to tell the
/// user about it.
pub struct Imported {
    /// The scene: the glTF's lights and artwork, no room, one preset "all on"; validated
    /// as a scene beside the glTF (validate it again where it is saved, which relative
    /// paths are resolved against).
    pub document: SceneFile,
    /// What was dropped, defaulted or approximated, one line each.
    pub notes: Vec<String>,
    /// The file has no artwork node: the artwork is at the caller's placement.
    pub artwork_placed: bool,
}

/// glTF holds f32: write world values rounded to a micrometre (and directions to 1e-9) so
/// that 0.3 in the file reads 0.3 in the scene, not 0.30000001192092896.
trait Tidy {
    fn tidy(self) -> [f64; 3];
}

impl Tidy for DVec3 {
    fn tidy(self) -> [f64; 3] {
        let step = if (self.length() - 1.0).abs() < 1e-5 { 1e9 } else { 1e6 };
        self.to_array().map(|v| (v * step).round() / step + 0.0)
    }
}

fn err(path: &Path, message: impl Into<String>) -> SceneError {
    SceneError::Syntax { file: path.to_path_buf(), message: message.into() }
}

/// Colour of a glTF light as a scene colour (linear RGB; the scene normalises luminance).
fn color_of(rgb: [f32; 3]) -> Option<ColorFile> {
    let c = rgb.map(f64::from);
    if c == [1.0, 1.0, 1.0] || luminance(DVec3::from(c)) <= 0.0 {
        None
    } else {
        Some(ColorFile::Rgb(c))
    }
}

/// Full angle (degrees) where the KHR spot falloff reaches `fraction` of the peak.
fn khr_spread_deg(inner: f64, outer: f64, fraction: f64) -> f64 {
    let t = fraction.sqrt();
    let cos = outer.cos() + t * (inner.cos() - outer.cos());
    2.0 * cos.clamp(-1.0, 1.0).acos().to_degrees()
}

#[derive(serde::Deserialize, Default)]
struct VitrineExtras {
    role: Option<String>,
    width_m: Option<f64>,
    height_m: Option<f64>,
    horizontal_lux: Option<f64>,
    transmittance: Option<f64>,
}

fn vitrine_extras(extras: &gltf::json::Extras) -> Option<VitrineExtras> {
    let raw = extras.as_ref()?;
    let v: serde_json::Value = serde_json::from_str(raw.get()).ok()?;
    serde_json::from_value(v.get("vitrine")?.clone()).ok()
}

/// Most nodes a glTF may hold (a furnished gallery has hundreds).
pub const MAX_NODES: usize = 100_000;

/// Deepest node hierarchy accepted (real files nest a few tens of levels).
pub const MAX_DEPTH: usize = 1_000;

/// Most emissive triangles imported; each becomes an area light, so a finely tessellated
/// lamp beyond this is dropped (with a note) rather than making every calculation crawl.
pub const MAX_EMISSIVE_TRIANGLES: usize = 10_000;

/// Largest emissive luminance imported, cd/m² (the scene's own bound on magnitudes).
const MAX_NITS: f64 = 1e15;

/// Largest world coordinate imported, metres (the scene's own bound).
const MAX_COORD_M: f64 = 1e6;

/// How far a rotation's length may stray from 1 (exporters write f32 unit quaternions).
const QUATERNION_TOLERANCE: f64 = 1e-3;

/// Triangles whose area is at most this fraction of their longest edge squared are
/// degenerate (the scene's validation uses the same bound).
const MIN_AREA_RATIO: f64 = 1e-12;

/// How messages name a node: `node 'SpotRed' (index 3)`, or `node 3` when it has no name.
fn node_place(node: &gltf::Node) -> String {
    match node.name() {
        Some(n) if !n.is_empty() => format!("node '{n}' (index {})", node.index()),
        _ => format!("node {}", node.index()),
    }
}

/// The file's bytes as a glTF 2.0 document, refusing what is no glTF 2.0 (no `asset`, a
/// 1.x version) with the fix, before the glTF reader sees it.
fn open(path: &Path, bytes: &[u8]) -> Result<gltf::Gltf, SceneError> {
    let reexport = "Vitrine reads glTF 2.0: re-export as glTF 2.0";
    if bytes.starts_with(b"glTF") {
        if let Some(v) = bytes.get(4..8) {
            let version = u32::from_le_bytes([v[0], v[1], v[2], v[3]]);
            if version != 2 {
                return Err(err(path, format!("a GLB container of version {version}: {reexport}")));
            }
        }
        // The gltf crate subtracts the 12-byte header from the declared length unchecked
        // (found by fuzzing).
        if let Some(l) = bytes.get(8..12) {
            let declared = u32::from_le_bytes([l[0], l[1], l[2], l[3]]);
            if declared < 12 {
                return Err(err(
                    path,
                    format!(
                        "the GLB header says the file is {declared} bytes, less than the header \
                         itself (12): the file is damaged; export it again"
                    ),
                ));
            }
        }
    } else {
        let value: serde_json::Value = serde_json::from_slice(bytes).map_err(|e| {
            err(
                path,
                format!(
                    "not a glTF 2.0 file: not JSON (line {} column {}: {e}); give a .gltf or .glb",
                    e.line(),
                    e.column()
                ),
            )
        })?;
        let Some(asset) = value.get("asset") else {
            return Err(err(
                path,
                "not a glTF 2.0 file: no asset (a glTF holds \"asset\": {\"version\": \"2.0\"}); \
                 give a .gltf or .glb exported as glTF 2.0",
            ));
        };
        match asset.get("version").and_then(|v| v.as_str()) {
            Some(v) if v.starts_with("2.") => {}
            Some(v) => return Err(err(path, format!("asset.version is \"{v}\": {reexport}"))),
            None => return Err(err(path, format!("asset.version is missing: {reexport}"))),
        }
    }
    let readable = |e: gltf::Error| err(path, format!("not a readable glTF 2.0 file: {e}"));
    let gltf = gltf::Gltf::from_slice_without_validation(bytes).map_err(readable)?;
    // The gltf crate's validation looks up each primitive's POSITION accessor before it
    // checks that the index exists, and panics on one that does not (found by fuzzing):
    // refuse that here, then validate.
    let json = gltf.document.as_json();
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            for (semantic, index) in &prim.attributes {
                if index.value() >= json.accessors.len() {
                    let name = match semantic {
                        gltf::json::validation::Checked::Valid(s) => s.to_string(),
                        gltf::json::validation::Checked::Invalid => "an attribute".into(),
                    };
                    return Err(err(
                        path,
                        format!(
                            "meshes[{m}].primitives[{p}].attributes.{name} is accessor {}, \
                             but the file has {} accessors; correct the index",
                            index.value(),
                            json.accessors.len()
                        ),
                    ));
                }
            }
        }
    }
    let gltf = gltf::Gltf {
        document: gltf::Document::from_json(gltf.document.into_json()).map_err(readable)?,
        blob: gltf.blob,
    };
    let version = &gltf.document.as_json().asset.version;
    if !version.starts_with("2.") {
        return Err(err(path, format!("asset.version is \"{version}\": {reexport}")));
    }
    Ok(gltf)
}

/// The most bytes one buffer file may hold (a room's geometry is far smaller).
pub const MAX_BUFFER_BYTES: u64 = 1 << 30;

/// Why the gltf crate must not be asked to read the document's buffers, if it must not:
/// it panics on a relative URI whose percent-escapes do not decode to UTF-8, and reads
/// whatever a URI names to its end (`/dev/zero` never ends). Buffer files must be regular
/// files of at most [`MAX_BUFFER_BYTES`]; embedded (`data:`) buffers are bounded by the
/// glTF file itself.
fn unreadable_buffer(doc: &gltf::Document, base: &Path) -> Option<gltf::Error> {
    let fail = |message: String| Some(gltf::Error::Io(std::io::Error::other(message)));
    for buffer in doc.buffers() {
        let gltf::buffer::Source::Uri(uri) = buffer.source() else { continue };
        let file = match uri_file(base, uri) {
            Some(file) => file,
            // Embedded data, or a scheme the crate refuses itself.
            None if uri.contains(':') => continue,
            None => {
                return fail(format!(
                    "buffers[{}].uri '{uri}' has percent-escapes that are not UTF-8",
                    buffer.index()
                ))
            }
        };
        match std::fs::metadata(&file) {
            Ok(m) if !m.is_file() => {
                return fail(format!(
                    "buffers[{}].uri names {}, which is not a regular file",
                    buffer.index(),
                    file.display()
                ))
            }
            Ok(m) if m.len() > MAX_BUFFER_BYTES => {
                return fail(format!(
                    "buffers[{}]: {} holds {} bytes, more than the {MAX_BUFFER_BYTES} a buffer \
                     may",
                    buffer.index(),
                    file.display(),
                    m.len()
                ))
            }
            _ => {}
        }
    }
    None
}

/// The file a glTF URI names, as the gltf crate reads it: `data:` URIs and other schemes
/// name none, `file:` URIs the path after it, anything else a path relative to the glTF's
/// folder `base`, percent-decoded (malformed escapes kept as written); `None` also where
/// the decoded name is not UTF-8.
pub fn uri_file(base: &Path, uri: &str) -> Option<std::path::PathBuf> {
    if let Some(rest) = uri.strip_prefix("file://").or_else(|| uri.strip_prefix("file:")) {
        return Some(rest.into());
    }
    if uri.contains(':') {
        return None;
    }
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        match (
            bytes[i],
            bytes.get(i + 1).copied().and_then(hex),
            bytes.get(i + 2).copied().and_then(hex),
        ) {
            (b'%', Some(h), Some(l)) => {
                out.push((h * 16 + l) as u8);
                i += 3;
            }
            (b, _, _) => {
                out.push(b);
                i += 1;
            }
        }
    }
    String::from_utf8(out).ok().map(|s| base.join(s))
}

/// Read the glTF (`.gltf` or `.glb`) at `path` as a document, checked as [`import`] checks
/// it, without its buffers: for callers that only list what it names.
pub fn read_document(path: &Path) -> Result<gltf::Gltf, SceneError> {
    open(path, &crate::fsutil::read(path)?)
}

/// The nodes to walk, each once: refuses more than [`MAX_NODES`] nodes, a node that is
/// its own child, a node with two parents, cycles and hierarchies deeper than
/// [`MAX_DEPTH`] (glTF nodes form disjoint trees). Returns the roots of the scene shown
/// (the default scene, else the first, else every node without a parent).
fn roots<'a>(path: &Path, doc: &'a gltf::Document) -> Result<Vec<gltf::Node<'a>>, SceneError> {
    let nodes: Vec<gltf::Node> = doc.nodes().collect();
    if nodes.len() > MAX_NODES {
        return Err(err(
            path,
            format!("{} nodes: Vitrine imports at most {MAX_NODES}; split the room", nodes.len()),
        ));
    }
    let place = |i: usize| nodes.get(i).map_or_else(|| format!("node {i}"), node_place);
    let mut parent: Vec<Option<usize>> = vec![None; nodes.len()];
    for n in &nodes {
        for c in n.children() {
            let ci = c.index();
            if ci == n.index() {
                return Err(err(
                    path,
                    format!(
                        "{} lists itself among its children: a cycle (glTF nodes form trees); \
                         remove it from its children",
                        place(ci)
                    ),
                ));
            }
            if let Some(p) = parent[ci] {
                return Err(err(
                    path,
                    format!(
                        "{} has two parents ({} and {}); glTF nodes form trees: keep it in one \
                         children list",
                        place(ci),
                        place(p),
                        place(n.index())
                    ),
                ));
            }
            parent[ci] = Some(n.index());
        }
    }
    // Depths by walking up to a node of known depth; a walk that meets itself is a cycle.
    const UNKNOWN: usize = usize::MAX;
    const WALKING: usize = usize::MAX - 1;
    let mut depth = vec![UNKNOWN; nodes.len()];
    for start in 0..nodes.len() {
        let mut chain = Vec::new();
        let mut at = start;
        let base = loop {
            match depth[at] {
                WALKING => {
                    return Err(err(
                        path,
                        format!(
                            "{} is its own ancestor: the nodes' children lists form a cycle \
                             (glTF nodes form trees); break the cycle",
                            place(at)
                        ),
                    ))
                }
                UNKNOWN => {
                    depth[at] = WALKING;
                    chain.push(at);
                    match parent[at] {
                        Some(p) => at = p,
                        None => break 0,
                    }
                }
                d => break d + 1,
            }
        };
        for (k, &n) in chain.iter().rev().enumerate() {
            depth[n] = base + k;
            if depth[n] > MAX_DEPTH {
                return Err(err(
                    path,
                    format!(
                        "{} is deeper than {MAX_DEPTH} levels of the node hierarchy; flatten it",
                        place(n)
                    ),
                ));
            }
        }
    }
    let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => nodes.iter().filter(|n| parent[n.index()].is_none()).cloned().collect(),
    };
    let mut seen = vec![false; nodes.len()];
    for r in &roots {
        if let Some(p) = parent[r.index()] {
            return Err(err(
                path,
                format!(
                    "{} is a root of the scene and a child of {}; glTF nodes form trees",
                    node_place(r),
                    place(p)
                ),
            ));
        }
        if std::mem::replace(&mut seen[r.index()], true) {
            return Err(err(path, format!("{} is listed twice in the scene", node_place(r))));
        }
    }
    Ok(roots)
}

/// The node's local transform, refusing non-finite values and rotations that are not unit
/// quaternions (a zero quaternion is no rotation at all).
fn local_transform(path: &Path, node: &gltf::Node) -> Result<DMat4, SceneError> {
    let bad = |what: String| {
        err(path, format!("{}: {what}; fix or re-export the file", node_place(node)))
    };
    let finite = |v: &[f32]| v.iter().all(|x| x.is_finite());
    match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => {
            if !matrix.iter().all(|c| finite(c)) {
                return Err(bad(format!("matrix {matrix:?} is not finite")));
            }
            Ok(DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from))))
        }
        gltf::scene::Transform::Decomposed { translation, rotation, scale } => {
            if !finite(&translation) {
                return Err(bad(format!("translation {translation:?} is not finite")));
            }
            if !finite(&scale) {
                return Err(bad(format!("scale {scale:?} is not finite")));
            }
            let q = glam::DQuat::from_array(rotation.map(f64::from));
            if !finite(&rotation) || (q.length() - 1.0).abs() > QUATERNION_TOLERANCE {
                return Err(bad(format!(
                    "rotation {rotation:?} is not a unit quaternion (x, y, z, w; its length is {})",
                    q.length()
                )));
            }
            Ok(DMat4::from_scale_rotation_translation(
                DVec3::from(scale.map(f64::from)),
                q.normalize(),
                DVec3::from(translation.map(f64::from)),
            ))
        }
    }
}

/// A `byte_len`-byte element of `accessor` at each of its `count` places, bounds-checked
/// (the glTF reader's own iterator panics on a zero count or a view too short); `Err` says
/// why the data cannot be read.
fn accessor_elements<'b>(
    accessor: &gltf::Accessor,
    buffers: &'b [gltf::buffer::Data],
    byte_len: usize,
) -> Result<Vec<&'b [u8]>, String> {
    if accessor.sparse().is_some() {
        return Err("its accessor is sparse, which Vitrine does not read".into());
    }
    let Some(view) = accessor.view() else {
        return Err("its accessor has no buffer view".into());
    };
    let Some(buffer) = buffers.get(view.buffer().index()) else {
        return Err("its buffer is not loaded".into());
    };
    let count = accessor.count();
    let stride = view.stride().unwrap_or(byte_len).max(byte_len);
    let view_bytes = view
        .offset()
        .checked_add(view.length())
        .and_then(|end| buffer.0.get(view.offset()..end))
        .ok_or_else(|| {
            format!(
                "its buffer view (offset {}, length {}) is out of range of its {}-byte buffer",
                view.offset(),
                view.length(),
                buffer.0.len()
            )
        })?;
    if count == 0 {
        return Err("its accessor has count 0".into());
    }
    let needed = stride
        .checked_mul(count - 1)
        .and_then(|n| n.checked_add(byte_len))
        .and_then(|n| n.checked_add(accessor.offset()));
    match needed {
        Some(n) if n <= view_bytes.len() => {}
        _ => {
            return Err(format!(
                "its accessor's count {count} (offset {}, stride {stride}) does not fit its \
                 {}-byte buffer view (out of range)",
                accessor.offset(),
                view_bytes.len()
            ))
        }
    }
    Ok((0..count)
        .map(|k| {
            let at = accessor.offset() + k * stride;
            &view_bytes[at..at + byte_len]
        })
        .collect())
}

/// A primitive's geometry as read: positions (local), triangles (vertex indices) and how
/// many indices were left after the last whole triangle.
struct Triangles {
    positions: Vec<DVec3>,
    triangles: Vec<[usize; 3]>,
    leftover: usize,
}

/// A primitive's positions (local, f64) and triangle indices, or why they cannot be read.
fn triangles(prim: &gltf::Primitive, buffers: &[gltf::buffer::Data]) -> Result<Triangles, String> {
    use gltf::accessor::{DataType, Dimensions};
    let Some(acc) = prim.get(&gltf::Semantic::Positions) else {
        return Err("no POSITION attribute".into());
    };
    if acc.dimensions() != Dimensions::Vec3 || acc.data_type() != DataType::F32 {
        return Err("POSITION is not float VEC3".into());
    }
    let f =
        |b: &[u8], k: usize| f64::from(f32::from_le_bytes([b[k], b[k + 1], b[k + 2], b[k + 3]]));
    let pos: Vec<DVec3> = accessor_elements(&acc, buffers, 12)
        .map_err(|e| format!("POSITION: {e}"))?
        .into_iter()
        .map(|b| DVec3::new(f(b, 0), f(b, 4), f(b, 8)))
        .collect();
    let idx: Vec<usize> = match prim.indices() {
        None => (0..pos.len()).collect(),
        Some(acc) => {
            let size = match (acc.dimensions(), acc.data_type()) {
                (Dimensions::Scalar, DataType::U8) => 1,
                (Dimensions::Scalar, DataType::U16) => 2,
                (Dimensions::Scalar, DataType::U32) => 4,
                _ => return Err("indices are not unsigned integer scalars".into()),
            };
            accessor_elements(&acc, buffers, size)
                .map_err(|e| format!("indices: {e}"))?
                .into_iter()
                .map(|b| match size {
                    1 => usize::from(b[0]),
                    2 => usize::from(u16::from_le_bytes([b[0], b[1]])),
                    _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize,
                })
                .collect()
        }
    };
    let triangles = idx.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
    Ok(Triangles { positions: pos, triangles, leftover: idx.len() % 3 })
}

/// One value of a node's vitrine extras, checked: finite, and positive (or in [0, 1]).
fn extra(
    path: &Path,
    node: &gltf::Node,
    field: &str,
    value: Option<f64>,
    default: f64,
    ok: fn(f64) -> bool,
    allowed: &str,
) -> Result<f64, SceneError> {
    match value {
        None => Ok(default),
        Some(v) if v.is_finite() && ok(v) => Ok(v),
        Some(v) => Err(err(
            path,
            format!("{}: extras.vitrine.{field} = {v}: must be {allowed}", node_place(node)),
        )),
    }
}

fn length_ok(v: f64) -> bool {
    v > 0.0 && v <= MAX_COORD_M
}

/// Read the glTF (`.gltf` or `.glb`) at `path` into a scene document, as the module docs
/// describe; `placement` is used only when the file has no artwork node. Fails when the
/// file is no glTF 2.0, when its nodes do not form trees (cycles, two parents, deeper than
/// [`MAX_DEPTH`]) or when a node's transform, light or extras hold values the scene cannot
/// (each error names the node by name and index); what cannot be imported is noted instead.
/// The document is validated as a scene beside the glTF before it is returned.
pub fn import(path: &Path, placement: ArtworkPlacement) -> Result<Imported, SceneError> {
    import_bytes(path, &crate::fsutil::read(path)?, placement)
}

/// [`import`] of a glTF's bytes already read from `path` (buffers and IES files named by
/// URI still resolve beside `path`).
pub fn import_bytes(
    path: &Path,
    bytes: &[u8],
    placement: ArtworkPlacement,
) -> Result<Imported, SceneError> {
    let gltf = open(path, bytes)?;
    let base = path.parent().unwrap_or(Path::new(""));
    let mut notes = Vec::new();
    // Lights need no buffers; only emissive geometry does. An unreadable buffer drops the
    // geometry, not the import.
    let buffers = unreadable_buffer(&gltf.document, base)
        .map_or_else(|| gltf::import_buffers(&gltf.document, Some(base), gltf.blob.clone()), Err)
        .unwrap_or_else(|e| {
            notes.push(format!(
                "buffers unreadable ({e}): mesh geometry, and so emissive surfaces, not imported"
            ));
            Vec::new()
        });
    let doc = &gltf.document;
    let mut fixtures = Vec::new();
    // The node each fixture came from, for errors of the scene's validation.
    let mut origins: Vec<String> = Vec::new();
    // Every artwork node: its index, the work, its node's name and where it came from.
    let mut works: Vec<(usize, ArtworkFile, String, String)> = Vec::new();
    let mut emissive_triangles = 0usize;
    let ies_profiles: Vec<String> = doc
        .extension_value("EXT_lights_ies")
        .and_then(|v| v.get("lights"))
        .and_then(|v| v.as_array())
        .map(|a| {
            a.iter()
                .map(|l| l.get("uri").and_then(|u| u.as_str()).unwrap_or("").to_string())
                .collect()
        })
        .unwrap_or_default();

    // Walk the scene's node trees (each node once: `roots` refused cycles and shared
    // nodes) with accumulated transforms.
    let mut stack: Vec<(gltf::Node, DMat4)> =
        roots(path, doc)?.into_iter().map(|n| (n, DMat4::IDENTITY)).collect();
    while let Some((node, parent)) = stack.pop() {
        let world = parent * local_transform(path, &node)?;
        for child in node.children() {
            stack.push((child, world));
        }
        let place = node_place(&node);
        let position = world.transform_point3(DVec3::ZERO);
        let placed = |what: &str| -> Result<(), SceneError> {
            if position.is_finite() && position.abs().max_element() <= MAX_COORD_M {
                Ok(())
            } else {
                Err(err(
                    path,
                    format!(
                        "{place}: its world position {:?} is beyond ±{MAX_COORD_M:e} m, so its \
                         {what} cannot be imported; check the units of the file",
                        position.to_array()
                    ),
                ))
            }
        };
        let axis = |v: DVec3| world.transform_vector3(v).try_normalize();
        let name = node.name().unwrap_or("").to_string();
        let label = if name.is_empty() { format!("node {}", node.index()) } else { name.clone() };
        let extras = vitrine_extras(node.extras()).unwrap_or_default();
        let role =
            extras.role.as_deref().or(if name == "artwork" { Some("artwork") } else { None });
        match role {
            Some(r @ ("artwork" | "skylight")) => {
                placed(r)?;
                let w =
                    extra(path, &node, "width_m", extras.width_m, 1.0, length_ok, "in (0, 1e6] m")?;
                let h = extra(
                    path,
                    &node,
                    "height_m",
                    extras.height_m,
                    1.0,
                    length_ok,
                    "in (0, 1e6] m",
                )?;
                let (Some(normal), Some(up)) = (axis(DVec3::Z), axis(DVec3::Y)) else {
                    notes.push(format!("{place}: degenerate transform, {r} ignored"));
                    continue;
                };
                if r == "artwork" {
                    if extras.width_m.is_none() || extras.height_m.is_none() {
                        notes.push(format!(
                            "{place}: no width_m/height_m in its extras; using {w} x {h} m"
                        ));
                    }
                    let mut a = artwork_file(position, normal, up, w, h);
                    // A node whose x axis runs against up × normal (a negative scale) holds
                    // a mirrored capture.
                    a.mirrored = axis(DVec3::X).is_some_and(|x| x.dot(up.cross(normal)) < 0.0);
                    works.push((node.index(), a, name.clone(), place.clone()));
                } else {
                    let lux = extra(
                        path,
                        &node,
                        "horizontal_lux",
                        extras.horizontal_lux,
                        10_000.0,
                        |v| (0.0..=MAX_NITS).contains(&v),
                        "in [0, 1e15] lx",
                    )?;
                    let tau = extra(
                        path,
                        &node,
                        "transmittance",
                        extras.transmittance,
                        0.7,
                        |v| (0.0..=1.0).contains(&v),
                        "in [0, 1]",
                    )?;
                    origins.push(place.clone());
                    fixtures.push(FixtureFile {
                        id: format!("skylight-{}", node.index()),
                        name: label.clone(),
                        on: true,
                        dimming: 1.0,
                        color: Some(ColorFile::CctK(6500.0)),
                        power_w: None,
                        uv_uw_per_lm: None,
                        cri_ra: None,
                        cri_r9: None,
                        light: LightFile::Skylight(SkylightFile {
                            center: position.tidy(),
                            normal: normal.tidy(),
                            up: up.tidy(),
                            width_m: w,
                            height_m: h,
                            sky: SkyFile {
                                model: SkyModel::CieOvercast,
                                level: SkyLevel::HorizontalLux(lux),
                                sun: None,
                            },
                            transmittance: tau,
                            diffusing: false,
                        }),
                    });
                }
            }
            Some(other) => notes.push(format!("{place}: unknown vitrine role '{other}' ignored")),
            None => {}
        }
        if let Some(light) = node.light() {
            placed("light")?;
            let Some(forward) = axis(DVec3::NEG_Z) else {
                notes.push(format!("{place}: degenerate transform, light dropped"));
                continue;
            };
            if let Some(r) = light.range() {
                notes.push(format!(
                    "{place}: range {r} m ignored (photometry follows the inverse-square law)"
                ));
            }
            let intensity = f64::from(light.intensity());
            if !(intensity.is_finite() && (0.0..=MAX_NITS).contains(&intensity)) {
                return Err(err(
                    path,
                    format!("{place}: its light's intensity {intensity} must be in [0, 1e15]"),
                ));
            }
            let rgb = light.color();
            if !rgb.iter().all(|c| c.is_finite() && *c >= 0.0) {
                return Err(err(
                    path,
                    format!("{place}: its light's color {rgb:?} must be finite and non-negative"),
                ));
            }
            let ies = match node.extension_value("EXT_lights_ies") {
                None => None,
                Some(v) => {
                    let profile = v
                        .get("light")
                        .and_then(|i| i.as_u64())
                        .and_then(|i| ies_profiles.get(usize::try_from(i).ok()?));
                    let m = v.get("multiplier").and_then(|m| m.as_f64()).unwrap_or(1.0);
                    if !(m.is_finite() && (0.0..=MAX_NITS).contains(&m)) {
                        return Err(err(
                            path,
                            format!("{place}: EXT_lights_ies multiplier {m} must be in [0, 1e15]"),
                        ));
                    }
                    match profile {
                        Some(uri) => Some((uri.clone(), m)),
                        None => {
                            notes.push(format!(
                                "{place}: EXT_lights_ies names no profile of the file; its \
                                 glTF photometry is used"
                            ));
                            None
                        }
                    }
                }
            };
            let id = format!("light-{}", node.index());
            let light_file = match light.kind() {
                gltf::khr_lights_punctual::Kind::Directional => LightFile::Distant(DistantFile {
                    direction: forward.tidy(),
                    illuminance_lux: intensity,
                }),
                kind => {
                    let photometry = match (&ies, kind) {
                        (Some((uri, _)), _) => {
                            // Relative to the glTF; written absolute so the scene file can
                            // live anywhere.
                            match base.join(uri).canonicalize() {
                                Ok(abs) => PhotometryFile::of_file(&abs.display().to_string()),
                                Err(_) => {
                                    return Err(err(
                                        path,
                                        format!(
                                            "{place}: IES profile '{uri}' not found beside the \
                                             glTF; put it there"
                                        ),
                                    ))
                                }
                            }
                        }
                        (
                            None,
                            gltf::khr_lights_punctual::Kind::Spot {
                                inner_cone_angle,
                                outer_cone_angle,
                            },
                        ) => {
                            let (i, o) = (f64::from(inner_cone_angle), f64::from(outer_cone_angle));
                            if !(i >= 0.0 && i < o && o <= std::f64::consts::FRAC_PI_2) {
                                return Err(err(
                                    path,
                                    format!(
                                        "{place}: spot cone angles inner {i} and outer {o} rad: \
                                         KHR_lights_punctual needs 0 <= innerConeAngle < \
                                         outerConeAngle <= π/2"
                                    ),
                                ));
                            }
                            let (beam, field) =
                                (khr_spread_deg(i, o, 0.5), khr_spread_deg(i, o, 0.1));
                            notes.push(format!(
                                "{place}: spot cones {:.1}°/{:.1}° (inner/outer half-angles) approximated by a beam of {beam:.1}° (50 %) and {field:.1}° (10 %)",
                                i.to_degrees(),
                                o.to_degrees()
                            ));
                            PhotometryFile::Beam(BeamFile {
                                peak_cd: intensity,
                                beam_angle_deg: beam,
                                field_angle_deg: field,
                            })
                        }
                        _ => PhotometryFile::IsotropicCd(intensity),
                    };
                    LightFile::Track(TrackFile {
                        position: position.tidy(),
                        aim: AimFile::Direction(forward.tidy()),
                        aperture_diameter_m: 0.05,
                        photometry,
                        intensity_scale: ies.as_ref().map_or(1.0, |(_, m)| *m),
                    })
                }
            };
            origins.push(place.clone());
            fixtures.push(FixtureFile {
                id,
                name: light.name().map(str::to_string).unwrap_or(label.clone()),
                on: true,
                dimming: 1.0,
                color: color_of(rgb),
                power_w: None,
                uv_uw_per_lm: None,
                cri_ra: None,
                cri_r9: None,
                light: light_file,
            });
        }
        if let Some(mesh) = node.mesh() {
            let mesh_name = match mesh.name() {
                Some(n) if !n.is_empty() => format!("mesh '{n}'"),
                _ => format!("mesh {}", mesh.index()),
            };
            for (pi, prim) in mesh.primitives().enumerate() {
                let at = format!("{place}, {mesh_name} primitive {pi}");
                let mat = prim.material();
                let e = mat.emissive_factor().map(f64::from);
                let strength = mat.emissive_strength().map_or(1.0, f64::from);
                let nits = luminance(DVec3::from(e)) * strength;
                if nits.is_nan() || nits > MAX_NITS {
                    notes.push(format!(
                        "{at}: emissive luminance {nits} cd/m² is not finite or above 1e15, dropped"
                    ));
                    continue;
                }
                if nits <= 0.0 {
                    continue;
                }
                if mat.emissive_texture().is_some() {
                    notes.push(format!(
                        "{at}: emissive texture ignored; the factor alone sets the luminance"
                    ));
                }
                if prim.mode() != gltf::mesh::Mode::Triangles {
                    notes.push(format!("{at}: emissive primitive is not triangles, dropped"));
                    continue;
                }
                let Triangles { positions: pos, triangles: tris, leftover } =
                    match triangles(&prim, &buffers) {
                        Ok(t) => t,
                        Err(why) => {
                            notes.push(format!("{at}: emissive geometry dropped: {why}"));
                            continue;
                        }
                    };
                if leftover != 0 {
                    notes.push(format!(
                        "{at}: {leftover} indices after the last whole triangle ignored"
                    ));
                }
                if emissive_triangles + tris.len() > MAX_EMISSIVE_TRIANGLES {
                    notes.push(format!(
                        "{at}: {} emissive triangles would pass the import's limit of \
                         {MAX_EMISSIVE_TRIANGLES} (each is an area light); dropped — simplify \
                         the lamp's mesh",
                        tris.len()
                    ));
                    continue;
                }
                let pos: Vec<DVec3> = pos.iter().map(|p| world.transform_point3(*p)).collect();
                let mirrored = world.determinant() < 0.0;
                let (mut past, mut non_finite, mut far, mut degenerate) = (0, 0, 0, 0);
                for (ti, tri) in tris.iter().enumerate() {
                    let (Some(a), Some(b), Some(c)) =
                        (pos.get(tri[0]), pos.get(tri[1]), pos.get(tri[2]))
                    else {
                        past += 1;
                        continue;
                    };
                    if ![a, b, c].iter().all(|v| v.is_finite()) {
                        non_finite += 1;
                        continue;
                    }
                    if [a, b, c].iter().any(|v| v.abs().max_element() > MAX_COORD_M) {
                        far += 1;
                        continue;
                    }
                    let (a, b, c) = if mirrored { (*a, *c, *b) } else { (*a, *b, *c) };
                    // Judged as written (rounded to a micrometre), as the scene will read it.
                    let [a, b, c] = [a, b, c].map(|v| DVec3::from(v.tidy()));
                    let cross = (b - a).cross(c - a);
                    let extent = (b - a).length().max((c - a).length());
                    let (Some(normal), Some(up)) = (cross.try_normalize(), (b - a).try_normalize())
                    else {
                        degenerate += 1;
                        continue;
                    };
                    if cross.length() / 2.0 <= MIN_AREA_RATIO * extent * extent {
                        degenerate += 1;
                        continue;
                    }
                    emissive_triangles += 1;
                    origins.push(place.clone());
                    fixtures.push(FixtureFile {
                        id: format!("emissive-{}-{pi}-{ti}", node.index()),
                        name: format!("{label} emissive triangle {ti}"),
                        on: true,
                        dimming: 1.0,
                        color: color_of(e.map(|v| v as f32)),
                        power_w: None,
                        uv_uw_per_lm: None,
                        cri_ra: None,
                        cri_r9: None,
                        light: LightFile::Area(AreaFile {
                            shape: AreaShape::Polygon {
                                vertices: vec![a.tidy(), b.tidy(), c.tidy()],
                            },
                            center: ((a + b + c) / 3.0).tidy(),
                            normal: normal.tidy(),
                            up: up.tidy(),
                            emission: EmissionFile::LuminanceNits(nits),
                            two_sided: false,
                        }),
                    });
                }
                for (n, why) in [
                    (past, "index past its vertices (out of range)"),
                    (non_finite, "non-finite (NaN or infinite) vertices"),
                    (far, "vertices beyond ±1e6 m"),
                    (degenerate, "no area (degenerate: collinear or coincident vertices)"),
                ] {
                    if n > 0 {
                        let s = if n == 1 { "" } else { "s" };
                        notes.push(format!("{at}: {n} emissive triangle{s} with {why} dropped"));
                    }
                }
            }
        }
        if node.camera().is_some() {
            notes.push(format!("{place}: camera dropped"));
        }
    }
    let artwork_placed = works.is_empty();
    if artwork_placed {
        notes.push(format!(
            "no artwork node: placed a 1 x 1 m artwork at {:?} facing {:?} (name a node 'artwork', or give its placement)",
            placement.center.tidy(),
            placement.normal.tidy()
        ));
        let up =
            if placement.normal.cross(DVec3::Y).length() > 1e-6 { DVec3::Y } else { DVec3::NEG_Z };
        works.push((
            0,
            artwork_file(placement.center, placement.normal, up, 1.0, 1.0),
            String::new(),
            "the artwork's placement".to_string(),
        ));
    }
    // In the file's order of nodes, whatever order the tree was walked in.
    works.sort_by_key(|w| w.0);
    // One work is the scene's `artwork`, as before; several are its `artworks`, each by
    // its node's name (or "artwork-N"), made unique.
    let work_origins: Vec<String> = works.iter().map(|w| w.3.clone()).collect();
    let (artwork, artworks) = if works.len() == 1 {
        (works.pop().map(|w| w.1), Vec::new())
    } else {
        let mut taken = std::collections::BTreeSet::new();
        let list = works
            .into_iter()
            .enumerate()
            .map(|(i, (_, mut a, name, _))| {
                let name = name.trim();
                let base =
                    if name.is_empty() { format!("artwork-{}", i + 1) } else { name.to_string() };
                let mut id = base.clone();
                let mut k = 2;
                while !taken.insert(id.clone()) {
                    id = format!("{base}-{k}");
                    k += 1;
                }
                a.id = Some(id);
                a
            })
            .collect();
        (None, list)
    };
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let mut ids = std::collections::BTreeSet::new();
    let mut kept_origins = Vec::with_capacity(origins.len());
    let mut kept = Vec::with_capacity(fixtures.len());
    for (f, o) in fixtures.into_iter().zip(origins) {
        if ids.insert(f.id.clone()) {
            kept.push(f);
            kept_origins.push(o);
        }
    }
    let document = SceneFile {
        name: name.clone(),
        description: Some(format!("Imported from {}", path.display())),
        site: None,
        room: None,
        artwork,
        artworks,
        calculation_surfaces: Vec::new(),
        fixtures: kept,
        presets: vec![PresetFile { name: "all on".into(), fixtures: Default::default() }],
    };
    // What the checks above let through is validated as the scene will be, and any error
    // is told against the node it came from rather than a field of the unwritten scene.
    if let Err(e) = super::Scene::from_document(path, document.clone()) {
        return Err(match e {
            SceneError::Invalid { path: field, value, problem, .. } => {
                // The node a field of the unwritten scene came from: a fixture's, a work's.
                let indexed = |prefix: &str, origins: &[String]| {
                    field.strip_prefix(prefix).map(|r| {
                        let (i, rest) = r.split_once(']').unwrap_or((r, ""));
                        let origin = i.parse::<usize>().ok().and_then(|i| origins.get(i));
                        (origin.cloned().unwrap_or_default(), rest.trim_start_matches('.'))
                    })
                };
                let (origin, rest) = indexed("fixtures[", &kept_origins)
                    .or_else(|| indexed("artworks[", &work_origins))
                    .unwrap_or_else(|| {
                        (work_origins.first().cloned().unwrap_or_default(), field.as_str())
                    });
                err(path, format!("{origin}: as imported, {rest} = {value}: {problem}"))
            }
            other => other,
        });
    }
    Ok(Imported { document, notes, artwork_placed })
}

fn artwork_file(center: DVec3, normal: DVec3, up: DVec3, w: f64, h: f64) -> ArtworkFile {
    ArtworkFile {
        id: None,
        center: center.tidy(),
        normal: normal.tidy(),
        up: up.tidy(),
        width_m: w,
        height_m: h,
        mirrored: false,
        rti: None,
        capture: CaptureFile::default(),
        // A glTF file says nothing of the work's materials: medium (50 lx) until the user
        // files it (oil and tempera are low, silk and fugitive dyes high).
        conservation: Conservation::Medium,
        display_hours_per_year: 2500.0,
        uv_limit_uw_per_lm: None,
        cri_floor_ra: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn khr_spread_hits_the_falloff_fractions() {
        let (i, o) = (18f64.to_radians(), 30f64.to_radians());
        for f in [0.5, 0.1] {
            let theta = (khr_spread_deg(i, o, f) / 2.0).to_radians();
            let t = ((theta.cos() - o.cos()) / (i.cos() - o.cos())).clamp(0.0, 1.0);
            assert!((t * t - f).abs() < 1e-12);
        }
    }
}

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
//!   centre, local +Z the normal, local +Y the up. Nodes with role `skylight` become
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
    /// The scene: the glTF's lights and artwork, no room, one preset "all on"; not yet
    /// validated (pass it through [`super::Scene::from_document`]).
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

/// Read the glTF (`.gltf` or `.glb`) at `path` into a scene document, as the module docs
/// describe; `placement` is used only when the file has no artwork node. Fails only when
/// the file cannot be read as glTF; what cannot be imported is noted instead.
pub fn import(path: &Path, placement: ArtworkPlacement) -> Result<Imported, SceneError> {
    let gltf =
        gltf::Gltf::open(path).map_err(|e| err(path, format!("not a readable glTF: {e}")))?;
    let base = path.parent().unwrap_or(Path::new(""));
    let mut notes = Vec::new();
    // Lights need no buffers; only emissive geometry does. An unreadable buffer drops the
    // geometry, not the import.
    let buffers = gltf::import_buffers(&gltf.document, Some(base), gltf.blob.clone())
        .unwrap_or_else(|e| {
            notes.push(format!(
                "buffers unreadable ({e}): mesh geometry, and so emissive surfaces, not imported"
            ));
            Vec::new()
        });
    let doc = &gltf.document;
    let mut fixtures = Vec::new();
    let mut artwork: Option<ArtworkFile> = None;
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

    // Walk every scene's node tree with accumulated transforms.
    let mut stack: Vec<(gltf::Node, DMat4)> = Vec::new();
    let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => doc.nodes().collect(),
    };
    for n in roots {
        stack.push((n, DMat4::IDENTITY));
    }
    while let Some((node, parent)) = stack.pop() {
        let local = DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
        let world = parent * local;
        for child in node.children() {
            stack.push((child, world));
        }
        let position = world.transform_point3(DVec3::ZERO);
        let axis = |v: DVec3| world.transform_vector3(v).try_normalize();
        let name = node.name().unwrap_or("").to_string();
        let label = if name.is_empty() { format!("node {}", node.index()) } else { name.clone() };
        let extras = vitrine_extras(node.extras()).unwrap_or_default();
        let role =
            extras.role.as_deref().or(if name == "artwork" { Some("artwork") } else { None });
        match role {
            Some("artwork") => {
                let (Some(normal), Some(up)) = (axis(DVec3::Z), axis(DVec3::Y)) else {
                    notes.push(format!("{label}: degenerate transform, artwork ignored"));
                    continue;
                };
                let (w, h) = (extras.width_m.unwrap_or(1.0), extras.height_m.unwrap_or(1.0));
                if extras.width_m.is_none() || extras.height_m.is_none() {
                    notes.push(format!(
                        "{label}: no width_m/height_m in its extras; using {w} x {h} m"
                    ));
                }
                artwork = Some(artwork_file(position, normal, up, w, h));
            }
            Some("skylight") => {
                let (Some(normal), Some(up)) = (axis(DVec3::Z), axis(DVec3::Y)) else { continue };
                fixtures.push(FixtureFile {
                    id: format!("skylight-{}", node.index()),
                    name: label.clone(),
                    on: true,
                    dimming: 1.0,
                    color: Some(ColorFile::CctK(6500.0)),
                    power_w: None,
                    light: LightFile::Skylight(SkylightFile {
                        center: position.tidy(),
                        normal: normal.tidy(),
                        up: up.tidy(),
                        width_m: extras.width_m.unwrap_or(1.0),
                        height_m: extras.height_m.unwrap_or(1.0),
                        sky: SkyFile {
                            model: SkyModel::CieOvercast,
                            level: SkyLevel::HorizontalLux(
                                extras.horizontal_lux.unwrap_or(10_000.0),
                            ),
                            sun: None,
                        },
                        transmittance: extras.transmittance.unwrap_or(0.7),
                        diffusing: false,
                    }),
                });
            }
            Some(other) => notes.push(format!("{label}: unknown vitrine role '{other}' ignored")),
            None => {}
        }
        if let Some(light) = node.light() {
            let Some(forward) = axis(DVec3::NEG_Z) else {
                notes.push(format!("{label}: degenerate transform, light dropped"));
                continue;
            };
            if let Some(r) = light.range() {
                notes.push(format!(
                    "{label}: range {r} m ignored (photometry follows the inverse-square law)"
                ));
            }
            let intensity = f64::from(light.intensity());
            let ies = node.extension_value("EXT_lights_ies").and_then(|v| {
                let i = v.get("light")?.as_u64()? as usize;
                let m = v.get("multiplier").and_then(|m| m.as_f64()).unwrap_or(1.0);
                Some((ies_profiles.get(i)?.clone(), m))
            });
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
                                Ok(abs) => PhotometryFile::Ies(abs.display().to_string()),
                                Err(_) => {
                                    notes.push(format!(
                                        "{label}: IES profile '{uri}' not found beside the glTF"
                                    ));
                                    PhotometryFile::Ies(uri.clone())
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
                            let (beam, field) =
                                (khr_spread_deg(i, o, 0.5), khr_spread_deg(i, o, 0.1));
                            notes.push(format!(
                                "{label}: spot cones {:.1}°/{:.1}° (inner/outer half-angles) approximated by a beam of {beam:.1}° (50 %) and {field:.1}° (10 %)",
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
            fixtures.push(FixtureFile {
                id,
                name: light.name().map(str::to_string).unwrap_or(label.clone()),
                on: true,
                dimming: 1.0,
                color: color_of(light.color()),
                power_w: None,
                light: light_file,
            });
        }
        if let Some(mesh) = node.mesh() {
            for (pi, prim) in mesh.primitives().enumerate() {
                let mat = prim.material();
                let e = mat.emissive_factor().map(f64::from);
                let strength = mat.emissive_strength().map_or(1.0, f64::from);
                let nits = luminance(DVec3::from(e)) * strength;
                if nits <= 0.0 {
                    continue;
                }
                if mat.emissive_texture().is_some() {
                    notes.push(format!(
                        "{label}: emissive texture ignored; the factor alone sets the luminance"
                    ));
                }
                if prim.mode() != gltf::mesh::Mode::Triangles {
                    notes.push(format!(
                        "{label}: emissive primitive {pi} is not triangles, dropped"
                    ));
                    continue;
                }
                let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
                let Some(pos) = reader.read_positions() else { continue };
                let pos: Vec<DVec3> =
                    pos.map(|p| world.transform_point3(DVec3::from(p.map(f64::from)))).collect();
                let idx: Vec<usize> = match reader.read_indices() {
                    Some(i) => i.into_u32().map(|i| i as usize).collect(),
                    None => (0..pos.len()).collect(),
                };
                let mirrored = world.determinant() < 0.0;
                for (ti, tri) in idx.chunks_exact(3).enumerate() {
                    let (Some(a), Some(b), Some(c)) =
                        (pos.get(tri[0]), pos.get(tri[1]), pos.get(tri[2]))
                    else {
                        notes.push(format!(
                            "{label}: triangle {ti} indexes past its vertices, dropped"
                        ));
                        continue;
                    };
                    let (a, b, c) = if mirrored { (*a, *c, *b) } else { (*a, *b, *c) };
                    let Some(normal) = (b - a).cross(c - a).try_normalize() else { continue };
                    let center = (a + b + c) / 3.0;
                    let up = (b - a).normalize();
                    fixtures.push(FixtureFile {
                        id: format!("emissive-{}-{pi}-{ti}", node.index()),
                        name: format!("{label} emissive triangle {ti}"),
                        on: true,
                        dimming: 1.0,
                        color: color_of(e.map(|v| v as f32)),
                        power_w: None,
                        light: LightFile::Area(AreaFile {
                            shape: AreaShape::Polygon {
                                vertices: vec![a.tidy(), b.tidy(), c.tidy()],
                            },
                            center: center.tidy(),
                            normal: normal.tidy(),
                            up: up.tidy(),
                            emission: EmissionFile::LuminanceNits(nits),
                            two_sided: false,
                        }),
                    });
                }
            }
        }
        if node.camera().is_some() {
            notes.push(format!("{label}: camera dropped"));
        }
    }
    let artwork_placed = artwork.is_none();
    let artwork = artwork.unwrap_or_else(|| {
        notes.push(format!(
            "no artwork node: placed a 1 x 1 m artwork at {:?} facing {:?} (name a node 'artwork', or give its placement)",
            placement.center.tidy(),
            placement.normal.tidy()
        ));
        let up = if placement.normal.cross(DVec3::Y).length() > 1e-6 { DVec3::Y } else { DVec3::NEG_Z };
        artwork_file(placement.center, placement.normal, up, 1.0, 1.0)
    });
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let mut ids = std::collections::BTreeSet::new();
    fixtures.retain(|f| ids.insert(f.id.clone()));
    Ok(Imported {
        document: SceneFile {
            name: name.clone(),
            description: Some(format!("Imported from {}", path.display())),
            room: None,
            artwork,
            fixtures,
            presets: vec![PresetFile { name: "all on".into(), fixtures: Default::default() }],
        },
        notes,
        artwork_placed,
    })
}

fn artwork_file(center: DVec3, normal: DVec3, up: DVec3, w: f64, h: f64) -> ArtworkFile {
    ArtworkFile {
        center: center.tidy(),
        normal: normal.tidy(),
        up: up.tidy(),
        width_m: w,
        height_m: h,
        rti: None,
        capture: CaptureFile::default(),
        conservation: Conservation::Medium,
        display_hours_per_year: 2500.0,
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

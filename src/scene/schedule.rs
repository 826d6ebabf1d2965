//! The luminaire schedule: per fixture what a lighting meeting reads — its type,
//! photometry and beam, colour and UV, power, where it hangs and how it is aimed, and its
//! dimming in each preset. Boards draw it and give it in `BOARD.json`.

use glam::DVec3;
use serde::Serialize;

use crate::scene::document::{ColorFile, LightFile, PhotometryFile, RoomFile};
use crate::scene::model::{Light, Photometry};
use crate::scene::Scene;

/// One fixture of the schedule.
#[derive(Debug, Clone, Serialize)]
pub struct ScheduleRow {
    /// The fixture's id.
    pub id: String,
    /// Its name.
    pub name: String,
    /// "track light", "area light", "skylight", "distant light".
    #[serde(rename = "type")]
    pub kind: &'static str,
    /// Where its photometry comes from: "library track-spot-24", "IES d.ies",
    /// "EULUMDAT d.ldt", "beam model", "isotropic"; empty for daylight and areas.
    pub photometry: String,
    /// Full angle at 50 % of the on-axis intensity, degrees (track lights).
    pub beam_angle_deg: Option<f64>,
    /// Full angle at 10 %, degrees.
    pub field_angle_deg: Option<f64>,
    /// Whether the photometry's beam and field close within 90° of the axis ([`crate::scene::ies::IesSummary::beam_cut_off`]):
    /// false for a file lighting sideways and back, whose angles are then `null` and the
    /// sheet says "no cut-off".
    pub cut_off: bool,
    /// Correlated colour temperature, kelvin, where the scene gives one (`color.cct_k`; a
    /// fixture without a colour is lit white and has none here).
    pub cct_k: Option<f64>,
    /// Colour rendering index Ra, where known.
    pub cri_ra: Option<f64>,
    /// Ultraviolet content, µW/lm, where known.
    pub uv_uw_per_lm: Option<f64>,
    /// Electrical power at full output, watts, where known.
    pub power_w: Option<f64>,
    /// Height of the fixture above the floor (the room's floor, else y = 0), metres: an
    /// area or roof light's centre.
    pub mounting_height_m: Option<f64>,
    /// The aim's angle from straight down, degrees (0: a downlight; 90: level); an area
    /// or roof light's normal's.
    pub tilt_deg: Option<f64>,
    /// The sightline to the artwork's centre, degrees from straight down: the angle the
    /// museum 30° rule speaks of.
    pub angle_to_artwork_deg: Option<f64>,
    /// How far the aim is off the artwork's centre, degrees (0: aimed at it).
    pub off_centre_deg: Option<f64>,
    /// Its state in each preset of the board, in order.
    pub dimming: Vec<PresetState>,
}

/// A fixture's state in one preset.
#[derive(Debug, Clone, Serialize)]
pub struct PresetState {
    /// The preset's name; `None`: the scene as saved.
    pub preset: Option<String>,
    /// Switched on.
    pub on: bool,
    /// Fraction of full output, 0..1.
    pub dimming: f64,
}

impl PresetState {
    /// "off", "100 %", "2 %", "0.5 %".
    pub fn label(&self) -> String {
        if !self.on {
            return "off".into();
        }
        let p = 100.0 * self.dimming;
        if p >= 10.0 || p == 0.0 {
            format!("{p:.0} %")
        } else {
            format!("{p:.1} %").replace(".0 %", " %")
        }
    }
}

/// The schedule of `scene`, with each fixture's state in `presets` (each the scene in
/// that preset's state, [`Scene::with_preset`], labelled by its name).
pub fn schedule(scene: &Scene, presets: &[(Option<String>, &Scene)]) -> Vec<ScheduleRow> {
    let floor = match &scene.document.room {
        Some(RoomFile::Box { min, .. }) => min[1],
        _ => 0.0,
    };
    let centre = scene.artwork.center;
    let angle = |a: DVec3, b: DVec3| a.angle_between(b).to_degrees();
    scene
        .fixtures
        .iter()
        .zip(&scene.document.fixtures)
        .map(|(f, doc)| {
            let (kind, photometry, place) = match (&f.light, &doc.light) {
                (Light::Track { position, aim, photometry, .. }, LightFile::Track(t)) => {
                    let source = match &t.photometry {
                        PhotometryFile::Library(id) => format!("library {id}"),
                        PhotometryFile::Ies(p) => format!("IES {}", file_name(p)),
                        PhotometryFile::Ldt(p) => format!("EULUMDAT {}", file_name(p)),
                        PhotometryFile::Beam(_) => "beam model".into(),
                        PhotometryFile::IsotropicCd(_) => "isotropic".into(),
                    };
                    ("track light", source, Some((*position, *aim, photometry)))
                }
                (Light::Track { .. }, _) => ("track light", String::new(), None),
                (Light::Area { .. }, _) => ("area light", String::new(), None),
                (Light::Skylight(_), _) => ("skylight", String::new(), None),
                (Light::Distant { .. }, _) => ("distant light", String::new(), None),
            };
            let (beam, field, cut_off) = match place.map(|p| p.2) {
                Some(Photometry::Beam(b)) => (
                    Some(2.0 * b.beam_half_rad.to_degrees()),
                    Some(2.0 * b.field_half_rad.to_degrees()),
                    true,
                ),
                Some(Photometry::Ies(t)) => {
                    let s = t.summary();
                    let lit = s.on_axis_cd > 0.0;
                    (
                        s.beam_angle_deg,
                        s.field_angle_deg,
                        !lit || (s.beam_cut_off && s.field_cut_off),
                    )
                }
                _ => (None, None, true),
            };
            let to_centre = place.map(|(p, _, _)| (centre - p).normalize_or_zero());
            let surface = match &f.light {
                Light::Area { polygon, normal, .. } => Some((polygon, *normal)),
                Light::Skylight(s) => Some((&s.polygon, s.normal)),
                _ => None,
            }
            .filter(|(p, _)| !p.is_empty())
            .map(|(p, n)| (p.iter().map(|v| v.y).sum::<f64>() / p.len() as f64, n));
            // The colour the scene lights it with (a fixture without one is lit white,
            // whatever its photometric file's lamp says).
            let cct_k = match &doc.color {
                Some(ColorFile::CctK(k)) => Some(*k),
                _ => None,
            };
            ScheduleRow {
                id: f.id.clone(),
                name: f.name.clone(),
                kind,
                photometry,
                beam_angle_deg: beam,
                field_angle_deg: field,
                cut_off,
                cct_k,
                cri_ra: f.quality.cri_ra,
                uv_uw_per_lm: f.quality.uv_uw_per_lm,
                power_w: f.power_w,
                // An area light or roof light: its centre's height, its normal's tilt.
                mounting_height_m: place
                    .map(|(p, _, _)| p.y)
                    .or(surface.map(|s| s.0))
                    .map(|y| y - floor),
                tilt_deg: place
                    .map(|(_, aim, _)| aim)
                    .or(surface.map(|s| s.1))
                    .map(|d| angle(d, DVec3::NEG_Y)),
                angle_to_artwork_deg: to_centre.map(|d| angle(d, DVec3::NEG_Y)),
                off_centre_deg: place.zip(to_centre).map(|((_, aim, _), d)| angle(aim, d)),
                dimming: presets
                    .iter()
                    .map(|(name, s)| {
                        let g = s.fixtures.iter().find(|g| g.id == f.id);
                        PresetState {
                            preset: name.clone(),
                            on: g.is_some_and(|g| g.on),
                            dimming: g.map_or(0.0, |g| g.dimming),
                        }
                    })
                    .collect(),
            }
        })
        .collect()
}

fn file_name(p: &str) -> String {
    std::path::Path::new(p)
        .file_name()
        .map_or_else(|| p.to_string(), |n| n.to_string_lossy().into_owned())
}

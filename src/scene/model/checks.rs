//! Mistakes a valid scene may still hold: a fixture outside the room or behind the
//! artwork's wall, a spot aimed away from the artwork, an artwork off every wall, a capture
//! stretched onto a size of another shape. Each is a warning of one line naming the fixture
//! and what is wrong (errors stay errors, in [`super::validate`]); `vitrine lux`, boards
//! and the app show them.

use glam::DVec3;

use super::{Artwork, Fixture, Light, Photometry, Scene, Surface};
use crate::scene::document::RoomFile;
use crate::scene::lux::ray_parallelogram;

/// How far outside the room's box a fixture may sit before it is "outside", metres (a
/// track or a recessed downlight sits on the ceiling's plane).
const ROOM_SLACK_M: f64 = 0.05;

/// How far behind the artwork's plane a fixture may sit (a picture light on the frame).
const BEHIND_SLACK_M: f64 = 0.01;

/// How far from a wall's plane the artwork's face may be: a deep frame or a shadow gap.
const OFF_WALL_M: f64 = 0.15;

/// A spot whose axis meets a surface this close is aimed into it (the wall or ceiling it
/// hangs on), metres.
const INTO_SURFACE_M: f64 = 0.5;

/// How much the capture's pixel aspect may differ from width / height (5 %).
const ASPECT_TOLERANCE: f64 = 0.05;

/// Every warning of `scene`, one line each, in the order: room, artwork, fixtures.
pub(super) fn scene_warnings(scene: &Scene) -> Vec<String> {
    let mut out = Vec::new();
    let room_box = match &scene.document.room {
        Some(RoomFile::Box { min, max, .. }) => Some((DVec3::from(*min), DVec3::from(*max))),
        _ => None,
    };
    let many = scene.artworks.len() > 1;
    for a in &scene.artworks {
        // One work speaks of "the artwork", as ever; several name theirs.
        let name = |w: String| if many { format!("artwork '{}': {w}", a.id) } else { w };
        if let Some(w) = artwork_off_wall(a, &scene.room) {
            out.push(name(w));
        }
        if let Some(w) = a.rti.as_deref().and_then(|p| aspect_warning(a, p)) {
            out.push(name(w));
        }
    }
    // Without a room (a glTF import of a building, a bare scene) there is no wall to be
    // behind and nothing else an aim could be meant for: those checks need one.
    let has_room = !scene.room.is_empty();
    for f in &scene.fixtures {
        let Some(at) = fixture_place(f) else { continue };
        let who = format!("fixture '{}'", f.id);
        if let (Some((lo, hi)), false) = (room_box, matches!(f.light, Light::Skylight(_))) {
            // (A skylight is an opening in the envelope: its glazing may sit in a light
            // well above the ceiling.)
            if let Some(why) = outside_box(at, lo, hi) {
                out.push(format!("{who} at {} is outside the room: {why}", metres(at)));
            }
        }
        if !has_room {
            continue;
        }
        // Behind every work's wall, it lights none; a spot whose field meets any work is
        // aimed at that one.
        let behind = scene
            .artworks
            .iter()
            .map(|a| -(at - a.center).dot(a.normal))
            .fold(f64::INFINITY, f64::min);
        if behind > BEHIND_SLACK_M {
            let wall = if many {
                "every artwork's wall (the planes the works hang on)"
            } else {
                "the artwork's wall (the plane the work hangs on)"
            };
            out.push(format!(
                "{who} is {behind:.2} m behind {wall}: it cannot light the work's face; move it \
                 in front"
            ));
        } else if let Some(w) = scene
            .artworks
            .iter()
            .map(|a| aimed_away(f, a, &scene.room))
            .collect::<Option<Vec<String>>>()
            .and_then(|ws| ws.into_iter().next())
        {
            out.push(format!("{who} {w}"));
        }
    }
    out
}

/// Where a fixture is: a track light's lamp, an area light's or skylight's centre; none
/// for a distant light.
fn fixture_place(f: &Fixture) -> Option<DVec3> {
    let centre = |p: &[DVec3]| p.iter().copied().sum::<DVec3>() / p.len().max(1) as f64;
    match &f.light {
        Light::Track { position, .. } => Some(*position),
        Light::Area { polygon, .. } => Some(centre(polygon)),
        Light::Skylight(s) => Some(centre(&s.polygon)),
        Light::Distant { .. } => None,
    }
}

fn metres(p: DVec3) -> String {
    format!("({:.2}, {:.2}, {:.2}) m", p.x, p.y, p.z)
}

/// Which side of the box `[lo, hi]` point `p` is beyond, in words; `None` inside.
fn outside_box(p: DVec3, lo: DVec3, hi: DVec3) -> Option<String> {
    let s = ROOM_SLACK_M;
    let mut why = Vec::new();
    if p.y > hi.y + s {
        why.push(format!("{:.2} m above the ceiling (y = {:.2} m)", p.y - hi.y, hi.y));
    }
    if p.y < lo.y - s {
        why.push(format!("{:.2} m below the floor (y = {:.2} m)", lo.y - p.y, lo.y));
    }
    for (axis, v, l, h) in [("x", p.x, lo.x, hi.x), ("z", p.z, lo.z, hi.z)] {
        if v > h + s {
            why.push(format!("{:.2} m beyond the wall at {axis} = {h:.2} m", v - h));
        }
        if v < l - s {
            why.push(format!("{:.2} m beyond the wall at {axis} = {l:.2} m", l - v));
        }
    }
    (!why.is_empty()).then(|| why.join(", "))
}

/// The artwork's face against the room's surfaces: `None` where it lies on one facing the
/// same way (within [`OFF_WALL_M`]) or the scene has no room.
fn artwork_off_wall(a: &Artwork, room: &[Surface]) -> Option<String> {
    // Works on a table, in a case, on a lectern or on a freestanding panel face up or
    // tilt: only a work facing across the room (within about 17° of level) is meant to
    // hang on a wall.
    if room.is_empty() || a.normal.y.abs() > 0.3 {
        return None;
    }
    let mut nearest: Option<(f64, &str)> = None;
    for s in room {
        let n = s.edge_u.cross(s.edge_v).normalize_or_zero();
        if n.dot(a.normal) < 0.95 {
            continue;
        }
        let d = (a.center - s.corner).dot(n);
        let q = a.center - n * d - s.corner;
        let (u, v) = (
            q.dot(s.edge_u) / s.edge_u.length_squared(),
            q.dot(s.edge_v) / s.edge_v.length_squared(),
        );
        if !(-0.01..=1.01).contains(&u) || !(-0.01..=1.01).contains(&v) {
            continue;
        }
        if nearest.is_none_or(|(best, _)| d.abs() < best.abs()) {
            nearest = Some((d, &s.name));
        }
    }
    match nearest {
        Some((d, _)) if d.abs() <= OFF_WALL_M => None,
        Some((d, name)) => Some(format!(
            "the artwork's face is {:.2} m {} its wall '{name}': it hangs in mid-air; put \
             artwork.center on the wall (a frame stands off it by a few centimetres)",
            d.abs(),
            if d > 0.0 { "in front of" } else { "behind" }
        )),
        None => Some(
            "the artwork is on no wall of the room (no surface facing the way it faces lies \
             behind it): move artwork.center onto a wall and face artwork.normal into the room"
                .to_string(),
        ),
    }
}

/// The capture's pixel aspect against the artwork's width / height; `None` within
/// [`ASPECT_TOLERANCE`] or where the header cannot be read (loading the RTI says why).
fn aspect_warning(a: &Artwork, rti: &std::path::Path) -> Option<String> {
    use crate::relight::frame::{ArtworkFrame, Hang};
    let (w, h) = crate::rti::dimensions(rti).ok()?;
    // Compared as the work hangs (a capture turned a quarter shows h × w): the stretch is
    // the same either way, the figures are the ones the user sees.
    let hang = Hang::of(&ArtworkFrame::of(a));
    let quarter = hang.turns % 2 == 1;
    let ((w, h), (mw, mh)) =
        if quarter { ((h, w), (a.height_m, a.width_m)) } else { ((w, h), (a.width_m, a.height_m)) };
    let pixels = w as f64 / h as f64;
    let size = mw / mh;
    let stretch = size / pixels - 1.0;
    (stretch.abs() > ASPECT_TOLERANCE).then(|| {
        format!(
            "the capture {} {w} × {h} px (aspect {pixels:.3}) but the artwork is {mw:.2} × \
             {mh:.2} m (aspect {size:.3}): it is shown stretched {:.0} % {}; set \
             artwork.width_m and height_m to the work's size{}",
            if hang.is_upright() {
                "is".to_string()
            } else {
                format!("hangs {}:", hang.describe())
            },
            100.0 * stretch.abs(),
            if stretch > 0.0 { "wider" } else { "narrower" },
            if quarter {
                " (width_m runs along the capture's x, up or down the wall as it hangs)"
            } else {
                ""
            }
        )
    })
}

/// A track light whose field (its 10 % cone) misses the artwork: what its axis meets
/// instead. `None` for a light that reaches the work, or has no cone (isotropic).
fn aimed_away(f: &Fixture, a: &Artwork, room: &[Surface]) -> Option<String> {
    let Light::Track { position, aim, photometry, .. } = &f.light else { return None };
    let field_half = match photometry {
        Photometry::Beam(b) => b.field_half_rad,
        Photometry::Ies(ies) => ies.summary().field_angle_deg?.to_radians() / 2.0,
        Photometry::Isotropic(_) => return None,
    };
    // The least angle between the aim and the artwork: zero where the axis hits it, else
    // on its outline.
    let along = aim.dot(a.normal);
    if along < 0.0 {
        let t = (a.center - *position).dot(a.normal) / along;
        let d = *position + *aim * t - a.center;
        if (d.dot(a.right) / a.width_m).abs() <= 0.5 && (d.dot(a.up) / a.height_m).abs() <= 0.5 {
            return None;
        }
    }
    let mut least = f64::INFINITY;
    for k in 0..256 {
        let u = (k % 64) as f64 / 64.0;
        let (s, t) = match k / 64 {
            0 => (u - 0.5, -0.5),
            1 => (0.5, u - 0.5),
            2 => (0.5 - u, 0.5),
            _ => (-0.5, 0.5 - u),
        };
        let to = (a.point(s, t) - *position).normalize_or_zero();
        least = least.min(aim.dot(to).clamp(-1.0, 1.0).acos());
    }
    if least <= field_half {
        return None;
    }
    let hit = room
        .iter()
        .filter_map(|s| ray_rectangle(*position, *aim, s).map(|d| (d, s)))
        .min_by(|x, y| x.0.total_cmp(&y.0));
    let meets = match hit {
        // A downlight for the visitors' way: the floor (a surface facing up) is a surface
        // of interest.
        Some((d, s))
            if d > INTO_SURFACE_M && s.edge_u.cross(s.edge_v).normalize_or_zero().y > 0.9 =>
        {
            return None
        }
        Some((d, s)) if d <= INTO_SURFACE_M => {
            let name = &s.name;
            format!("its axis runs into '{name}' {d:.2} m from the lamp")
        }
        Some((d, s)) => format!("its axis meets '{}' {d:.2} m away", s.name),
        None => "its axis leaves the room".to_string(),
    };
    Some(format!(
        "is aimed away from the artwork: its field ({:.0}°) misses the work by {:.0}° and {meets}; \
         aim it at the work",
        2.0 * field_half.to_degrees(),
        (least - field_half).to_degrees()
    ))
}

/// Distance along the ray `p + t·dir` to surface `s`, where it meets its front (the side
/// facing the room: a lamp recessed just behind the ceiling shines through its back).
fn ray_rectangle(p: DVec3, dir: DVec3, s: &Surface) -> Option<f64> {
    if s.edge_u.cross(s.edge_v).dot(dir) > -1e-12 {
        return None;
    }
    ray_parallelogram(p, dir, s.corner, s.edge_u, s.edge_v).filter(|&t| t > 1e-6)
}

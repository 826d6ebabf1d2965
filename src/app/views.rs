//! The plan (top-down, world x and z) and the elevation of the artwork wall (along the
//! artwork's right and world up), drawn to scale with a metre grid (2 ft in US units); fixtures are symbols to
//! select and drag, track lights have an aim handle, and the 30° aiming guide is drawn from
//! the artwork's centre.

use eframe::egui::{self, Color32, Pos2, Rect, Sense, Shape, Stroke, Vec2};
use glam::DVec3;

use crate::scene::document::{AreaShape, LightFile, RoomFile};
use crate::scene::edit::{on_wall_of, Editor};
use crate::units::Units;

/// A view's mapping from its two world axes (metres) to the screen.
#[derive(Debug, Clone, Copy)]
struct Xform {
    /// World (a, b) at the screen's `origin`; b grows downward on screen.
    min: (f64, f64),
    origin: Pos2,
    px_per_m: f32,
}

impl Xform {
    /// Fit the world box `(min, max)` into `rect` with a margin.
    fn fit(rect: Rect, min: (f64, f64), max: (f64, f64)) -> Self {
        let (w, h) = ((max.0 - min.0).max(0.1) as f32, (max.1 - min.1).max(0.1) as f32);
        let inner = rect.shrink(18.0);
        let px = (inner.width() / w).min(inner.height() / h).max(1.0);
        let used = Vec2::new(w * px, h * px);
        let origin = inner.center() - used / 2.0;
        Self { min, origin, px_per_m: px }
    }

    fn to_screen(self, a: f64, b: f64) -> Pos2 {
        self.origin
            + Vec2::new(
                ((a - self.min.0) as f32) * self.px_per_m,
                ((b - self.min.1) as f32) * self.px_per_m,
            )
    }

    fn delta_world(self, d: Vec2) -> (f64, f64) {
        ((d.x / self.px_per_m) as f64, (d.y / self.px_per_m) as f64)
    }
}

/// Screen positions of the fixtures drawn last frame (for tests and hit lists).
#[derive(Debug, Clone, Default)]
pub struct Drawn {
    /// Each fixture's id and the centre of its symbol in the plan (screen points).
    pub fixtures: Vec<(String, Pos2)>,
    /// Each track light's id and its aim handle in the plan (screen points).
    pub aim_handles: Vec<(String, Pos2)>,
}

const GRID: Color32 = Color32::from_gray(55);
const WALL: Color32 = Color32::from_gray(170);
const ART: Color32 = Color32::from_rgb(214, 170, 70);
const GUIDE: Color32 = Color32::from_rgb(90, 170, 255);

fn fixture_colour(on: bool, selected: bool) -> Color32 {
    match (selected, on) {
        (true, _) => Color32::from_rgb(255, 120, 60),
        (false, true) => Color32::from_rgb(255, 220, 120),
        (false, false) => Color32::from_gray(110),
    }
}

fn room_bounds(ed: &Editor) -> (DVec3, DVec3) {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    let mut add = |p: DVec3| {
        lo = lo.min(p);
        hi = hi.max(p);
    };
    match &ed.doc.room {
        Some(RoomFile::Box { min, max, .. }) => {
            add(DVec3::from_array(*min));
            add(DVec3::from_array(*max));
        }
        Some(RoomFile::Surfaces(s)) => {
            for f in s {
                let c = DVec3::from_array(f.corner);
                let (u, v) = (DVec3::from_array(f.edge_u), DVec3::from_array(f.edge_v));
                for p in [c, c + u, c + v, c + u + v] {
                    add(p);
                }
            }
        }
        None => {}
    }
    add(DVec3::from_array(ed.art().center));
    for i in 0..ed.doc.fixtures.len() {
        if let Some(p) = ed.position(i) {
            add(p);
        }
    }
    if !lo.is_finite() {
        return (DVec3::splat(-1.0), DVec3::splat(1.0));
    }
    (lo - 0.2, hi + 0.2)
}

/// The view's grid: a line every metre, or every 2 ft in US units.
fn grid(painter: &egui::Painter, x: &Xform, min: (f64, f64), max: (f64, f64), u: Units) {
    let stroke = Stroke::new(1.0, GRID);
    for a in u.grid_lines(min.0, max.0) {
        painter.line_segment([x.to_screen(a, min.1), x.to_screen(a, max.1)], stroke);
    }
    for b in u.grid_lines(min.1, max.1) {
        painter.line_segment([x.to_screen(min.0, b), x.to_screen(max.0, b)], stroke);
    }
}

/// What a view asks the app to do.
#[derive(Debug, Default)]
pub struct Events {
    /// The fixture clicked or grabbed this frame, if any: the app selects it.
    pub selected: Option<usize>,
    /// The document was edited this frame (a fixture or aim handle dragged).
    pub changed: bool,
}

/// One symbol's pointer gesture on fixture `i`: a click or the start of a drag selects
/// it; while dragging, one undo step for the whole drag (`key`) and the movement this frame,
/// which the caller applies.
fn gesture(
    r: &egui::Response,
    ed: &mut Editor,
    key: &str,
    i: usize,
    ev: &mut Events,
) -> Option<Vec2> {
    if r.clicked() || r.drag_started() {
        ev.selected = Some(i);
    }
    let moved = (r.dragged() && r.drag_delta() != Vec2::ZERO).then(|| r.drag_delta());
    if moved.is_some() {
        ed.checkpoint(key);
        ev.changed = true;
    }
    if r.drag_stopped() {
        ed.end_gesture();
    }
    moved
}

/// The plan: world x to the right, world z down the screen.
pub fn plan(
    ui: &mut egui::Ui,
    ed: &mut Editor,
    selected: Option<usize>,
    drawn: &mut Drawn,
    u: Units,
) -> Events {
    let mut ev = Events::default();
    let (response, painter) = ui.allocate_painter(ui.available_size(), Sense::click());
    let rect = response.rect;
    painter.rect_filled(rect, 4.0, Color32::from_gray(28));
    let (lo, hi) = room_bounds(ed);
    let (min, max) = ((lo.x, lo.z), (hi.x, hi.z));
    let x = Xform::fit(rect, min, max);
    grid(&painter, &x, min, max, u);
    if let Some(RoomFile::Box { min: a, max: b, .. }) = &ed.doc.room {
        let r = Rect::from_two_pos(x.to_screen(a[0], a[2]), x.to_screen(b[0], b[2]));
        painter.rect_stroke(r, 0.0, Stroke::new(2.0, WALL), egui::StrokeKind::Middle);
    }
    let art = ed.art().clone();
    let (c, n) = (DVec3::from_array(art.center), DVec3::from_array(art.normal));
    // The footprint along the wall, as the work hangs.
    let (right, hung_w, _) = on_wall_of(&art);
    let half = right * hung_w / 2.0;
    let (p0, p1) = (c - half, c + half);
    // The other works of the scene, fainter, each named.
    let many = ed.doc.artwork_files().count() > 1;
    for (i, other) in ed.doc.artwork_files().enumerate() {
        let oc = DVec3::from_array(other.center);
        let on = DVec3::from_array(other.normal);
        let (oa, ow, _) = on_wall_of(other);
        let oh = oa * ow / 2.0;
        let (q0, q1) = (oc - oh, oc + oh);
        if i != ed.artwork {
            painter.line_segment(
                [x.to_screen(q0.x, q0.z), x.to_screen(q1.x, q1.z)],
                Stroke::new(4.0, ART.gamma_multiply(0.45)),
            );
        }
        if many {
            painter.text(
                x.to_screen(oc.x + on.x * 0.25, oc.z + on.z * 0.25),
                egui::Align2::CENTER_CENTER,
                other.id.as_deref().unwrap_or("work"),
                egui::FontId::proportional(11.0),
                if i == ed.artwork { ART } else { ART.gamma_multiply(0.6) },
            );
        }
    }
    painter.line_segment([x.to_screen(p0.x, p0.z), x.to_screen(p1.x, p1.z)], Stroke::new(5.0, ART));
    // The 30° guide: where a ceiling-height light sees the artwork centre at 30° from
    // vertical, a line parallel to the wall.
    let d = ed.thirty_degree_offset();
    let g = c + n * d;
    let (g0, g1) = (g - right * 2.5, g + right * 2.5);
    painter.extend(Shape::dashed_line(
        &[x.to_screen(g0.x, g0.z), x.to_screen(g1.x, g1.z)],
        Stroke::new(1.0, GUIDE),
        6.0,
        4.0,
    ));
    painter.line_segment([x.to_screen(c.x, c.z), x.to_screen(g.x, g.z)], Stroke::new(1.0, GUIDE));
    painter.text(
        x.to_screen(g1.x, g1.z),
        egui::Align2::LEFT_CENTER,
        format!(" 30° at {}", u.metres(d)),
        egui::FontId::proportional(11.0),
        GUIDE,
    );
    painter.text(
        rect.left_top() + Vec2::new(6.0, 4.0),
        egui::Align2::LEFT_TOP,
        format!("Plan ({} grid)", u.grid_words()),
        egui::FontId::proportional(12.0),
        Color32::from_gray(200),
    );
    drawn.fixtures.clear();
    drawn.aim_handles.clear();
    for i in 0..ed.doc.fixtures.len() {
        let Some(p) = ed.position(i) else { continue };
        let sp = x.to_screen(p.x, p.z);
        let fid = ed.doc.fixtures[i].id.clone();
        let on = ed.on(i) && ed.dimming(i) > 0.0;
        let col = fixture_colour(on, selected == Some(i));
        match &ed.doc.fixtures[i].light {
            LightFile::Track(_) => {
                if let Some(aim) = ed.aim_point(i) {
                    let sa = x.to_screen(aim.x, aim.z);
                    painter.line_segment([sp, sa], Stroke::new(1.0, col.gamma_multiply(0.7)));
                    let handle = Rect::from_center_size(sa, Vec2::splat(9.0));
                    painter.rect_filled(handle, 1.0, col.gamma_multiply(0.8));
                    let r = ui.interact(
                        handle.expand(3.0),
                        ui.scope_id().with(("aim", &fid)),
                        Sense::drag(),
                    );
                    if let Some(d) = gesture(&r, ed, &format!("aim:{fid}"), i, &mut ev) {
                        let (dx, dz) = x.delta_world(d);
                        ed.set_aim_point(i, aim + DVec3::new(dx, 0.0, dz));
                    }
                    drawn.aim_handles.push((fid.clone(), sa));
                }
                painter.circle_filled(sp, 7.0, col);
                painter.circle_stroke(sp, 7.0, Stroke::new(1.0, Color32::BLACK));
            }
            LightFile::Area(a) => {
                let (w, h) = match &a.shape {
                    AreaShape::Rectangle { width_m, height_m } => (*width_m, *height_m),
                    AreaShape::Disc { diameter_m } => (*diameter_m, *diameter_m),
                    AreaShape::Polygon { .. } => (0.4, 0.4),
                };
                let r = Rect::from_center_size(sp, Vec2::new(w as f32, h as f32) * x.px_per_m);
                painter.rect_filled(r, 0.0, col.gamma_multiply(0.5));
                painter.rect_stroke(r, 0.0, Stroke::new(1.5, col), egui::StrokeKind::Middle);
            }
            LightFile::Skylight(s) => {
                let r = Rect::from_center_size(
                    sp,
                    Vec2::new(s.width_m as f32, s.height_m as f32) * x.px_per_m,
                );
                painter.rect_filled(r, 0.0, Color32::from_rgba_unmultiplied(120, 190, 255, 50));
                painter.rect_stroke(r, 0.0, Stroke::new(1.5, col), egui::StrokeKind::Middle);
            }
            LightFile::Distant(_) => {}
        }
        let hit = Rect::from_center_size(sp, Vec2::splat(18.0));
        let r = ui.interact(hit, ui.scope_id().with(("fixture", &fid)), Sense::click_and_drag());
        if let Some(d) = gesture(&r, ed, &format!("move:{fid}"), i, &mut ev) {
            let (dx, dz) = x.delta_world(d);
            ed.set_position(i, p + DVec3::new(dx, 0.0, dz));
        }
        r.on_hover_text(format!(
            "{} — x {}, z {}, {} high",
            ed.doc.fixtures[i].name,
            u.metres(p.x),
            u.metres(p.z),
            u.metres(p.y)
        ));
        drawn.fixtures.push((fid, sp));
    }
    if response.clicked() && ev.selected.is_none() {
        ev.selected = None;
    }
    ev
}

/// The elevation of the artwork wall: the artwork's right to the right, world up up.
pub fn elevation(ui: &mut egui::Ui, ed: &mut Editor, selected: Option<usize>, u: Units) -> Events {
    let mut ev = Events::default();
    let (response, painter) = ui.allocate_painter(ui.available_size(), Sense::hover());
    let rect = response.rect;
    painter.rect_filled(rect, 4.0, Color32::from_gray(28));
    let art = ed.art().clone();
    let (c, n) = (DVec3::from_array(art.center), DVec3::from_array(art.normal));
    let right = on_wall_of(&art).0;
    let (lo, hi) = room_bounds(ed);
    // Horizontal: along the wall; vertical: height (b = −y so up is up on screen).
    let corners = [lo, hi, DVec3::new(lo.x, lo.y, hi.z), DVec3::new(hi.x, hi.y, lo.z)];
    let along: Vec<f64> = corners.iter().map(|p| (*p - c).dot(right)).collect();
    let a_min = along.iter().cloned().fold(f64::INFINITY, f64::min);
    let a_max = along.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let (min, max) = ((a_min, -hi.y), (a_max, -lo.y.min(0.0)));
    let x = Xform::fit(rect, min, max);
    grid(&painter, &x, min, max, u);
    painter.rect_stroke(
        Rect::from_two_pos(x.to_screen(a_min, -hi.y), x.to_screen(a_max, -lo.y.min(0.0))),
        0.0,
        Stroke::new(2.0, WALL),
        egui::StrokeKind::Middle,
    );
    // The works on this wall (facing the same way, their faces within 10 cm of its
    // plane): the selected one brighter.
    for (i, w) in ed.doc.artwork_files().enumerate() {
        let (wc, wn) = (DVec3::from_array(w.center), DVec3::from_array(w.normal));
        if i != ed.artwork && (wn.normalize_or_zero().dot(n) < 0.99 || (wc - c).dot(n).abs() > 0.1)
        {
            continue;
        }
        let (_, ww, wh) = on_wall_of(w);
        let (w2, h2) = (ww / 2.0, wh / 2.0);
        let a = (wc - c).dot(right);
        let ar = Rect::from_two_pos(
            x.to_screen(a - w2, -(wc.y + h2)),
            x.to_screen(a + w2, -(wc.y - h2)),
        );
        let shade = if i == ed.artwork { 0.6 } else { 0.3 };
        painter.rect_filled(ar, 0.0, ART.gamma_multiply(shade));
    }
    painter.text(
        rect.left_top() + Vec2::new(6.0, 4.0),
        egui::Align2::LEFT_TOP,
        "Elevation of the artwork wall",
        egui::FontId::proportional(12.0),
        Color32::from_gray(200),
    );
    for i in 0..ed.doc.fixtures.len() {
        let Some(p) = ed.position(i) else { continue };
        let fid = ed.doc.fixtures[i].id.clone();
        let a = (p - c).dot(right);
        let sp = x.to_screen(a, -p.y);
        let col = fixture_colour(ed.on(i) && ed.dimming(i) > 0.0, selected == Some(i));
        painter.circle_filled(sp, 6.0, col);
        if selected == Some(i) {
            if let LightFile::Track(_) = ed.doc.fixtures[i].light {
                // Where this light would sit, at its distance from the wall, to meet the
                // artwork's centre at 30° from vertical.
                let d = (p - c).dot(n).max(0.0);
                let y30 = c.y + d / 30f64.to_radians().tan();
                let s30 = x.to_screen(a, -y30);
                painter.line_segment(
                    [s30 - Vec2::new(10.0, 0.0), s30 + Vec2::new(10.0, 0.0)],
                    Stroke::new(2.0, GUIDE),
                );
                painter.text(
                    s30 + Vec2::new(12.0, 0.0),
                    egui::Align2::LEFT_CENTER,
                    format!("30° at {}", u.metres(y30)),
                    egui::FontId::proportional(11.0),
                    GUIDE,
                );
            }
        }
        let r = ui.interact(
            Rect::from_center_size(sp, Vec2::splat(16.0)),
            ui.scope_id().with(("elev", &fid)),
            Sense::click_and_drag(),
        );
        if let Some(d) = gesture(&r, ed, &format!("raise:{fid}"), i, &mut ev) {
            let (da, db) = x.delta_world(d);
            ed.set_position(i, p + right * da - DVec3::Y * db);
        }
    }
    ev
}

//! The inspector: the selected fixture's name, switching, dimming, position, aim, colour,
//! power and photometry as editable rows, each edit one undo step per gesture.

use eframe::egui;

use super::VitrineApp;
use crate::scene::document::{
    AreaShape, ColorFile, EmissionFile, LightFile, PhotometryFile, SkyLevel,
};

impl VitrineApp {
    /// The selected fixture's rows; a drag or a typed value is one undo step per field
    /// until the gesture ends.
    pub(super) fn inspector(&mut self, ui: &mut egui::Ui) {
        ui.heading("Inspector");
        let Some(i) = self.selected.filter(|i| *i < self.editor.doc.fixtures.len()) else {
            ui.label("Select a fixture in the plan or elevation.");
            return;
        };
        let ed = &mut self.editor;
        let fid = ed.doc.fixtures[i].id.clone();
        let mut done = false;
        egui::Grid::new("inspector").num_columns(2).striped(true).show(ui, |ui| {
            ui.label("Id");
            ui.label(&fid);
            ui.end_row();
            let row = ui.label("Name");
            let mut name = ed.doc.fixtures[i].name.clone();
            let r = ui.text_edit_singleline(&mut name).labelled_by(row.id);
            if r.changed() {
                ed.checkpoint(&format!("name:{fid}"));
                ed.doc.fixtures[i].name = name;
            }
            done |= r.lost_focus();
            ui.end_row();
            let row = ui.label("On");
            let mut on = ed.on(i);
            if ui
                .checkbox(&mut on, if ed.preset.is_some() { "on in this preset" } else { "on" })
                .labelled_by(row.id)
                .changed()
            {
                ed.checkpoint(&format!("on:{fid}"));
                ed.set_on(i, on);
                done = true;
            }
            ui.end_row();
            let row = ui.label("Dimming");
            let mut dim = ed.dimming(i) * 100.0;
            let old = dim;
            let r =
                ui.add(egui::Slider::new(&mut dim, 0.0..=100.0).suffix(" %")).labelled_by(row.id);
            if r.changed() && (dim - old).abs() > 1e-9 {
                ed.checkpoint(&format!("dim:{fid}"));
                ed.set_dimming(i, dim / 100.0);
            }
            done |= r.drag_stopped() || r.lost_focus();
            ui.end_row();
            if let Some(p) = ed.position(i) {
                let row = ui.label("Position");
                let mut v = p.to_array();
                let (moved, finished) = metres_row(ui, row.id, &mut v);
                done |= finished;
                if moved && glam::DVec3::from_array(v).distance(p) > 1e-12 {
                    ed.checkpoint(&format!("pos:{fid}"));
                    ed.set_position(i, glam::DVec3::from_array(v));
                }
                ui.end_row();
            }
            if let Some(aim) = ed.aim_point(i) {
                let row = ui.label("Aim at");
                let mut v = aim.to_array();
                let (moved, finished) = metres_row(ui, row.id, &mut v);
                done |= finished;
                if moved && glam::DVec3::from_array(v).distance(aim) > 1e-12 {
                    ed.checkpoint(&format!("aimv:{fid}"));
                    ed.set_aim_point(i, glam::DVec3::from_array(v));
                }
                ui.end_row();
                if ui.button("Aim at artwork centre").clicked() {
                    ed.checkpoint(&format!("aimc:{fid}"));
                    let c = glam::DVec3::from_array(ed.art().center);
                    ed.set_aim_point(i, c);
                    done = true;
                }
                if let Some(p) = ed.position(i) {
                    let c = glam::DVec3::from_array(ed.art().center);
                    let d = c - p;
                    let from_vertical =
                        (-d.y / d.length().max(1e-9)).clamp(-1.0, 1.0).acos().to_degrees();
                    ui.label(format!("centre seen at {from_vertical:.1}° from vertical"));
                }
                ui.end_row();
            }
            // Colour temperature.
            let row = ui.label("Colour");
            let cct = match &ed.doc.fixtures[i].color {
                Some(ColorFile::CctK(k)) => Some(*k),
                None => None,
                Some(ColorFile::Rgb(_)) => None,
            };
            match cct {
                Some(mut k) => {
                    let r = ui
                        .add(
                            egui::DragValue::new(&mut k)
                                .range(1500.0..=12000.0)
                                .speed(10.0)
                                .suffix(" K"),
                        )
                        .labelled_by(row.id);
                    if r.changed() {
                        ed.checkpoint(&format!("cct:{fid}"));
                        ed.doc.fixtures[i].color = Some(ColorFile::CctK(k));
                    }
                    done |= r.drag_stopped() || r.lost_focus();
                }
                None => {
                    if ui.button("white (set a CCT)").clicked() {
                        ed.checkpoint(&format!("cct:{fid}"));
                        ed.doc.fixtures[i].color = Some(ColorFile::CctK(3000.0));
                        done = true;
                    }
                }
            }
            ui.end_row();
            let row = ui.label("Power");
            let mut pw = ed.doc.fixtures[i].power_w.unwrap_or(0.0);
            let r = ui
                .add(egui::DragValue::new(&mut pw).range(0.0..=5000.0).suffix(" W"))
                .labelled_by(row.id);
            if r.changed() {
                ed.checkpoint(&format!("power:{fid}"));
                ed.doc.fixtures[i].power_w = (pw > 0.0).then_some(pw);
            }
            done |= r.drag_stopped() || r.lost_focus();
            ui.end_row();
            let before = ed.doc.fixtures[i].light.clone();
            let mut light = before.clone();
            let mut d = false;
            match &mut light {
                LightFile::Track(t) => {
                    let row = ui.label("Photometry");
                    let _ = row.id;
                    match &mut t.photometry {
                        PhotometryFile::Beam(b) => {
                            ui.vertical(|ui| {
                                for (v, s, r) in [
                                    (&mut b.peak_cd, " cd peak", 1.0..=1e6),
                                    (&mut b.beam_angle_deg, "° beam", 1.0..=170.0),
                                    (&mut b.field_angle_deg, "° field", 1.0..=179.0),
                                ] {
                                    let resp = ui
                                        .add(egui::DragValue::new(v).range(r).suffix(s))
                                        .labelled_by(row.id);
                                    d |= resp.drag_stopped() || resp.lost_focus();
                                }
                            });
                        }
                        PhotometryFile::Ies(p) => {
                            ui.label(format!("IES {p}"));
                        }
                        PhotometryFile::Ldt(p) => {
                            ui.label(format!("EULUMDAT {p}"));
                        }
                        PhotometryFile::Library(id) => {
                            ui.label(format!("library {id}"));
                        }
                        PhotometryFile::IsotropicCd(cd) => {
                            let resp = ui
                                .add(egui::DragValue::new(cd).range(0.0..=1e6).suffix(" cd"))
                                .labelled_by(row.id);
                            d |= resp.drag_stopped() || resp.lost_focus();
                        }
                    }
                    ui.end_row();
                    let row = ui.label("Output");
                    let resp = ui
                        .add(
                            egui::DragValue::new(&mut t.intensity_scale)
                                .range(0.0..=100.0)
                                .speed(0.01)
                                .prefix("× "),
                        )
                        .labelled_by(row.id);
                    d |= resp.drag_stopped() || resp.lost_focus();
                    ui.end_row();
                }
                LightFile::Area(a) => {
                    let row = ui.label("Emission");
                    match &mut a.emission {
                        EmissionFile::LuminanceNits(v) => {
                            let resp = ui
                                .add(egui::DragValue::new(v).range(0.0..=1e7).suffix(" cd/m²"))
                                .labelled_by(row.id);
                            d |= resp.drag_stopped() || resp.lost_focus();
                        }
                        EmissionFile::FluxLm(v) => {
                            let resp = ui
                                .add(egui::DragValue::new(v).range(0.0..=1e7).suffix(" lm"))
                                .labelled_by(row.id);
                            d |= resp.drag_stopped() || resp.lost_focus();
                        }
                    }
                    ui.end_row();
                    if let AreaShape::Rectangle { width_m, height_m } = &mut a.shape {
                        let row = ui.label("Size");
                        ui.horizontal(|ui| {
                            for v in [width_m, height_m] {
                                let resp = ui
                                    .add(
                                        egui::DragValue::new(v)
                                            .range(0.01..=20.0)
                                            .speed(0.01)
                                            .suffix(" m"),
                                    )
                                    .labelled_by(row.id);
                                d |= resp.drag_stopped() || resp.lost_focus();
                            }
                        });
                        ui.end_row();
                    }
                }
                LightFile::Skylight(s) => {
                    let row = ui.label("Opening");
                    ui.horizontal(|ui| {
                        for v in [&mut s.width_m, &mut s.height_m] {
                            let resp = ui
                                .add(
                                    egui::DragValue::new(v)
                                        .range(0.05..=20.0)
                                        .speed(0.01)
                                        .suffix(" m"),
                                )
                                .labelled_by(row.id);
                            d |= resp.drag_stopped() || resp.lost_focus();
                        }
                    });
                    ui.end_row();
                    let row = ui.label("Transmittance");
                    let resp = ui
                        .add(egui::Slider::new(&mut s.transmittance, 0.0..=1.0))
                        .labelled_by(row.id);
                    d |= resp.drag_stopped() || resp.lost_focus();
                    ui.end_row();
                    if let SkyLevel::HorizontalLux(l) = &mut s.sky.level {
                        let row = ui.label("Sky");
                        let resp = ui
                            .add(
                                egui::DragValue::new(l)
                                    .range(0.0..=150_000.0)
                                    .speed(100.0)
                                    .suffix(" lx horizontal"),
                            )
                            .labelled_by(row.id);
                        d |= resp.drag_stopped() || resp.lost_focus();
                        ui.end_row();
                    }
                }
                LightFile::Distant(dl) => {
                    let row = ui.label("Illuminance");
                    let resp = ui
                        .add(
                            egui::DragValue::new(&mut dl.illuminance_lux)
                                .range(0.0..=150_000.0)
                                .suffix(" lx"),
                        )
                        .labelled_by(row.id);
                    d |= resp.drag_stopped() || resp.lost_focus();
                    ui.end_row();
                }
            }
            if light != before {
                ed.checkpoint(&format!("light:{fid}"));
                ed.doc.fixtures[i].light = light;
            }
            done |= d;
        });
        if done {
            ed.end_gesture();
        }
        ui.horizontal(|ui| {
            if ui.button("Duplicate").clicked() {
                self.duplicate();
            }
            if ui.button("Delete").clicked() {
                self.delete();
            }
        });
    }
}

/// x, y, z in metres, each labelled by the row's label: (changed, editing finished).
fn metres_row(ui: &mut egui::Ui, label: egui::Id, v: &mut [f64; 3]) -> (bool, bool) {
    let (mut changed, mut finished) = (false, false);
    ui.horizontal(|ui| {
        for (value, axis) in v.iter_mut().zip(["x", "y", "z"]) {
            let r = ui
                .add(
                    egui::DragValue::new(value)
                        .speed(0.01)
                        .prefix(format!("{axis} "))
                        .suffix(" m")
                        .max_decimals(3),
                )
                .labelled_by(label);
            changed |= r.changed();
            finished |= r.drag_stopped() || r.lost_focus();
        }
    });
    (changed, finished)
}

//! The side and edge panels: the menu bar, the palette, presets and the A/B choice, the
//! environment and method settings, the lux readouts, the status bar, and the plan and
//! elevation side by side.

use eframe::egui::{self, Color32, RichText, Vec2};

use super::dialogs::Ask;
use super::state::LightingThread;
use super::views;
use super::VitrineApp;
use crate::relight::Method;
use crate::scene::edit::PaletteItem;
use crate::scene::lux::{category_words, figure, thousands};

impl VitrineApp {
    /// File and Edit menus, the scene's name and whether it is unsaved.
    pub(super) fn menu(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                let mut items = vec![
                    ("Open scene…", Ask::OpenScene),
                    ("Import glTF room…", Ask::ImportGltf),
                    ("Open RTI…", Ask::OpenRti),
                    ("Save scene as…", Ask::SaveSceneAs),
                    ("Export PNG…", Ask::ExportPng),
                    ("Export board…", Ask::ExportBoard),
                ];
                if self.editor.doc.artworks.len() > 1 {
                    items.push(("Export board of every work…", Ask::ExportBoardEveryWork));
                }
                for (label, ask) in items {
                    if ui.button(label).clicked() {
                        let initial = match &ask {
                            Ask::SaveSceneAs => self.editor.path.display().to_string(),
                            Ask::ExportPng => "preview.png".into(),
                            Ask::ExportBoard => "board.pdf".into(),
                            Ask::ExportBoardEveryWork => "board-every-work.pdf".into(),
                            _ => String::new(),
                        };
                        self.ask = Some((ask, initial));
                    }
                }
                if ui.button("Save scene (Ctrl+S)").clicked() {
                    self.save();
                }
                if ui
                    .button("Merge with the file on disk")
                    .on_hover_text(
                        "take in what another window or program saved, keeping your edits \
                         (yours win where both changed a field); Ctrl+Z undoes the merge",
                    )
                    .clicked()
                {
                    self.merge();
                }
                if ui
                    .button("Reload scene")
                    .on_hover_text(
                        "read the file as it is on disk now; Ctrl+Z brings back the edits",
                    )
                    .clicked()
                {
                    self.reload();
                }
            });
            ui.menu_button("Edit", |ui| {
                if ui
                    .add_enabled(self.editor.can_undo(), egui::Button::new("Undo (Ctrl+Z)"))
                    .clicked()
                {
                    self.undo();
                }
                if ui
                    .add_enabled(self.editor.can_redo(), egui::Button::new("Redo (Ctrl+Shift+Z)"))
                    .clicked()
                {
                    self.redo();
                }
                if ui
                    .add_enabled(self.selected.is_some(), egui::Button::new("Duplicate (Ctrl+D)"))
                    .clicked()
                {
                    self.duplicate();
                }
                if ui
                    .add_enabled(self.selected.is_some(), egui::Button::new("Delete (Del)"))
                    .clicked()
                {
                    self.delete();
                }
            });
            ui.separator();
            ui.label(RichText::new(&self.editor.doc.name).strong());
            if self.editor.unsaved() {
                ui.label(RichText::new("• unsaved").color(Color32::from_rgb(255, 190, 80)));
            }
        });
    }

    /// A button per palette fixture and one for a fixture from an IES file.
    pub(super) fn palette(&mut self, ui: &mut egui::Ui) {
        ui.heading("Palette");
        ui.horizontal_wrapped(|ui| {
            for item in PaletteItem::BUILT_IN {
                if ui
                    .button(item.label())
                    .on_hover_text("add on the 30° line, aimed at the artwork")
                    .clicked()
                {
                    self.add(&item);
                }
            }
            if ui.button("IES / LDT file…").clicked() {
                self.ask = Some((Ask::AddIes, String::new()));
            }
        });
    }

    /// The presets to switch between, save as new, rename and delete, and the A/B split
    /// with its B side.
    pub(super) fn presets(&mut self, ui: &mut egui::Ui) {
        ui.heading("Presets");
        let names = self.editor.preset_names();
        let current = self.editor.preset.clone();
        if ui.selectable_label(current.is_none(), "(as saved)").clicked() {
            self.switch_preset(None);
        }
        for name in &names {
            if ui.selectable_label(current.as_deref() == Some(name.as_str()), name).clicked() {
                self.switch_preset(Some(name.clone()));
            }
        }
        ui.horizontal(|ui| {
            if ui.button("Save as new…").clicked() {
                self.ask = Some((Ask::NewPreset, String::new()));
            }
            if let Some(p) = current.clone() {
                if ui.button("Rename…").clicked() {
                    self.ask = Some((Ask::RenamePreset(p.clone()), p.clone()));
                }
                if ui.button("Delete").clicked() {
                    self.editor.checkpoint("delete preset");
                    self.editor.end_gesture();
                    self.editor.delete_preset(&p);
                }
            }
        });
        let mut ab = self.compare.is_some();
        ui.horizontal(|ui| {
            if ui.checkbox(&mut ab, "A/B split with").changed() {
                self.compare =
                    ab.then(|| names.iter().find(|n| Some(*n) != current.as_ref()).cloned());
            }
            if let Some(b) = &mut self.compare {
                let label = b.clone().unwrap_or_else(|| "(as saved)".into());
                egui::ComboBox::from_id_salt("compare").selected_text(label).show_ui(ui, |ui| {
                    ui.selectable_value(b, None, "(as saved)");
                    for n in &names {
                        ui.selectable_value(b, Some(n.clone()), n);
                    }
                });
            }
        });
    }

    /// Side A's environment map with its sampled lights, and the lighting settings:
    /// method (with its last light-preparation time), light count, merge angle, sampler,
    /// map height, grid and bounce; the last frame's timings.
    pub(super) fn environment(&mut self, ui: &mut egui::Ui) {
        ui.heading("Environment at the artwork");
        if let Some(t) = &self.map_texture {
            let w = ui.available_width();
            let size = t.size_vec2();
            ui.image((t.id(), Vec2::new(w, w * size.y / size.x.max(1.0))));
            if let Some(f) = &self.frame {
                ui.label(format!(
                    "{}×{} map, {} sampled lights, {}×{} grid",
                    f.settings.map_height * 2,
                    f.settings.map_height,
                    f.sides.first().map_or(0, |s| s.lights.len()),
                    f.k,
                    f.k
                ));
            }
        }
        let hsh = self.artwork.as_ref().is_some_and(|a| matches!(a.rti, crate::rti::Rti::Hsh(_)));
        let methods: &[Method] = if hsh {
            &[Method::HshDirect, Method::HshSh, Method::Lights, Method::PerLight]
        } else {
            &[Method::Moments, Method::Lights, Method::PerLight]
        };
        ui.label("Method (light preparation, ms per frame):");
        for m in methods {
            let t =
                self.method_ms.iter().find(|(k, _)| k == m).map(|(_, t)| format!("  {t:.1} ms"));
            ui.radio_value(
                &mut self.settings.method,
                *m,
                format!("{}{}", m.name(), t.unwrap_or_default()),
            );
        }
        // This frame's readout, else (while it is measured, or during a drag) the last one
        // of the same method, marked so.
        let method_now = self.frame.as_ref().map(|f| f.settings.method);
        let readout = match self.frame.as_ref().and_then(|f| f.method_de95) {
            Some(de) => Some((de, "under this lighting")),
            None => self
                .last_method_de95
                .filter(|(m, _)| Some(*m) == method_now)
                .map(|(_, de)| (de, "under the last lighting measured")),
        };
        if let Some((de, when)) = readout {
            let words = format!("ΔE95 {de:.2} against reference {when}");
            if de >= crate::report::INVISIBLE_DE {
                ui.colored_label(egui::Color32::from_rgb(200, 60, 40), format!("{words}: visible"))
                    .on_hover_text("per-light with more lights, or reference, shows it right");
            } else {
                ui.label(format!("{words}: invisible"));
            }
        }
        let samples = matches!(self.settings.method, Method::Lights | Method::PerLight);
        let auto = samples && self.settings.method == Method::PerLight;
        ui.add_enabled_ui(auto, |ui| {
            ui.checkbox(
                &mut self.settings.auto,
                format!(
                    "as few lights as keep ΔE95 ≤ {}",
                    crate::relight::pipeline::DEFAULT_BUDGET_DE95
                ),
            )
        });
        ui.add_enabled(
            samples,
            egui::Slider::new(&mut self.settings.count, 1..=1024)
                .logarithmic(true)
                .text(if auto && self.settings.auto { "lights at most" } else { "lights" }),
        );
        let capture_deg = self.capture_width_deg();
        let mut own_angle = self.settings.min_angle_deg.is_some();
        ui.add_enabled_ui(samples, |ui| {
            let words = match capture_deg {
                Some(d) => format!("merge at the capture light's {d:.1}°"),
                None => "no merge (the capture light's width is not stated)".to_string(),
            };
            if ui.checkbox(&mut own_angle, "own merge angle").on_hover_text(words).changed() {
                self.settings.min_angle_deg = own_angle.then_some(capture_deg.unwrap_or(0.0));
            }
            if let Some(a) = &mut self.settings.min_angle_deg {
                ui.add(egui::Slider::new(a, 0.0..=30.0).suffix("°").text("min angle"));
            }
        });
        if samples {
            egui::ComboBox::from_label("sampler")
                .selected_text(self.settings.sampler.name())
                .show_ui(ui, |ui| {
                    for s in [crate::sampling::Method::MedianCut, crate::sampling::Method::Sis] {
                        ui.selectable_value(&mut self.settings.sampler, s, s.name());
                    }
                });
        }
        egui::ComboBox::from_label("map height")
            .selected_text(format!("{} texels", self.settings.map_height))
            .show_ui(ui, |ui| {
                for h in [32, 64, 128, 256, 512] {
                    ui.selectable_value(&mut self.settings.map_height, h, format!("{h} texels"));
                }
            });
        egui::ComboBox::from_label("grid")
            .selected_text(match self.settings.grid {
                None => "as the scene needs".to_string(),
                Some(k) => format!("{k}×{k}"),
            })
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut self.settings.grid, None, "as the scene needs");
                for k in crate::relight::pipeline::ENV_GRIDS {
                    ui.selectable_value(&mut self.settings.grid, Some(k), format!("{k}×{k}"));
                }
            });
        ui.checkbox(&mut self.settings.bounce, "one bounce off the room");
        if let Some(f) = &self.frame {
            let t = &f.timings;
            ui.label(format!(
                "last frame {:.1} ms: raster {:.1}, relight {:.1}, lux {:.1}",
                t.total_ms, t.lighting.raster_ms, t.lighting.relight_ms, t.lighting.lux_ms
            ));
        }
    }

    /// Per side: the artwork's illuminance (centre, min, max, in lux), uniformity, annual
    /// exposure (lx·h per year), the CIE 157 verdict, the fixtures on and their power (W).
    pub(super) fn readouts(&mut self, ui: &mut egui::Ui) {
        use crate::choice::Choice;
        ui.heading("Readouts");
        ui.horizontal(|ui| {
            ui.label("units");
            for u in crate::units::Units::ALL {
                ui.radio_value(&mut self.units, *u, u.label()).on_hover_text(u.about());
            }
        });
        let u = self.units;
        if self.surface_units != u {
            // The fields' isolux lines step in the units shown.
            if let Some(f) = &self.frame {
                self.surface_textures = super::state::surface_textures(ui.ctx(), f, u);
            }
            self.surface_units = u;
        }
        let lx = u.lux_unit();
        let xh = u.exposure_unit();
        // An illuminance in the units shown, one more decimal for foot-candles: `e` as the
        // work's rows always were ({:.1}), `g` as `figure` rounds.
        let us = u == crate::units::Units::Us;
        let e = |v: f64| if us { format!("{:.2}", u.illuminance(v)) } else { format!("{v:.1}") };
        let g = |v: f64| u.number(v);
        self.artwork_choice(ui);
        let Some(f) = &self.frame else {
            ui.label("lighting…");
            return;
        };
        for (n, s) in f.sides.iter().enumerate() {
            let r = &s.lux;
            let title = s.preset.clone().unwrap_or_else(|| "(as saved)".into());
            ui.label(
                RichText::new(if f.sides.len() > 1 {
                    format!("{} {title}", ["A", "B"][n.min(1)])
                } else {
                    title
                })
                .strong(),
            );
            egui::Grid::new(("readouts", n)).num_columns(2).show(ui, |ui| {
                ui.label("centre");
                ui.label(format!("{} {lx}", e(r.center_lux)));
                ui.end_row();
                ui.label("min / max");
                ui.label(format!("{} / {} {lx}", e(r.min_lux), e(r.max_lux))).on_hover_text(
                    format!(
                        "anywhere on the work; max at {} {m} right, {} {m} up of the centre",
                        crate::scene::lux::signed(u.length(r.max_at.right_m), 2),
                        crate::scene::lux::signed(u.length(r.max_at.up_m), 2),
                        m = u.length_unit()
                    ),
                );
                ui.end_row();
                ui.label("uniformity");
                ui.label(format!(
                    "{:.2} min/mean, {:.2} min/max ({}×{} grid)",
                    r.uniformity_min_mean,
                    r.uniformity_min_max,
                    r.uniformity_grid[0],
                    r.uniformity_grid[1]
                ));
                ui.end_row();
                ui.label("annual");
                ui.label(format!("{} {xh}/yr", thousands(u.illuminance(r.annual_lux_hours))))
                    .on_hover_text(&r.annual.method);
                ui.end_row();
                ui.label("UV, colour");
                let ok = r.uv_passes && r.cri_passes;
                ui.label(
                    RichText::new(format!(
                        "UV {} {} µW/lm, Ra {} {}",
                        if r.uv_passes { "within" } else { "above" },
                        figure(r.uv_limit_uw_per_lm),
                        if r.cri_passes { "at least" } else { "below" },
                        figure(r.cri_floor_ra)
                    ))
                    .color(if ok {
                        ui.visuals().text_color()
                    } else {
                        egui::Color32::from_rgb(220, 60, 50)
                    }),
                )
                .on_hover_text(if r.flags.is_empty() {
                    "no findings".to_string()
                } else {
                    r.flags.join("\n")
                });
                ui.end_row();
                let (colour, verdict) = verdict(r);
                ui.label("verdict");
                let limit = r.annual_limit_lux_hours.map_or("no limit".to_string(), |l| {
                    format!("limit {} {xh}", thousands(u.illuminance(l)))
                });
                ui.label(RichText::new(format!("{verdict} ({limit})")).color(colour));
                ui.end_row();
                if let Some(l) = r.limit_lux {
                    ui.label("limit");
                    ui.label(format!(
                        "{} (CIE 157 {} responsivity)",
                        u.limit(l),
                        category_words(r.conservation)
                    ));
                    ui.end_row();
                }
                ui.label("fixtures");
                let power = match (s.power_known, s.power_w > 0.0) {
                    (true, _) => format!("{} W", figure(s.power_w)),
                    (false, true) => format!("{} W where stated", figure(s.power_w)),
                    (false, false) => "power not stated".to_string(),
                };
                ui.label(format!("{} on, {power}", s.fixtures_on));
                ui.end_row();
            });
            if !s.artworks_lux.is_empty() {
                ui.label(RichText::new("every work").strong());
                egui::Grid::new(("works", n)).num_columns(2).show(ui, |ui| {
                    for a in &s.artworks_lux {
                        let (colour, words) = verdict(&a.lux);
                        ui.label(&a.id);
                        ui.label(
                            RichText::new(format!(
                                "{} {lx} centre, {} max: {words}",
                                g(a.lux.center_lux),
                                g(a.lux.max_lux)
                            ))
                            .color(colour),
                        );
                        ui.end_row();
                    }
                });
            }
            if !s.surfaces.is_empty() {
                ui.label(RichText::new("calculation surfaces").strong());
                egui::Grid::new(("surfaces", n)).num_columns(2).show(ui, |ui| {
                    for (i, c) in s.surfaces.iter().enumerate() {
                        ui.label(&c.name);
                        ui.label(format!(
                            "{} / {} / {} {lx} min / mean / max, U0 {:.2}",
                            g(c.min_lux),
                            g(c.mean_lux),
                            g(c.max_lux),
                            c.uniformity_min_mean
                        ))
                        .on_hover_text(format!(
                            "{} × {} points{}",
                            c.cols,
                            c.rows,
                            if c.bounce { ", direct and one bounce" } else { ", direct" }
                        ));
                        ui.end_row();
                        if let Some(t) = self.surface_textures.get(n).and_then(|v| v.get(i)) {
                            let step = crate::board::isolux::step_in(u, c.max_lux);
                            ui.label("");
                            ui.image((t.id(), t.size_vec2() * 0.5)).on_hover_text(format!(
                                "false colour 0 … {} {lx}, isolux lines every {} {lx}; {}",
                                u.number(c.max_lux),
                                crate::board::isolux::level_words(u.illuminance(step)),
                                crate::board::isolux::view_words(c)
                            ));
                            ui.end_row();
                        }
                    }
                });
            }
            for w in r.warnings.iter().chain(&r.flags) {
                ui.label(
                    RichText::new(format!("warning: {w}"))
                        .color(egui::Color32::from_rgb(220, 140, 40))
                        .small(),
                );
            }
        }
    }

    /// Which of the scene's works is lit and previewed, where it has several: choosing one
    /// loads its RTI and lights it.
    fn artwork_choice(&mut self, ui: &mut egui::Ui) {
        let ids: Vec<String> = self
            .editor
            .doc
            .artwork_files()
            .enumerate()
            .map(|(i, a)| a.id.clone().unwrap_or_else(|| format!("work {}", i + 1)))
            .collect();
        if ids.len() < 2 {
            return;
        }
        let mut chosen = self.editor.artwork.min(ids.len() - 1);
        egui::ComboBox::from_label("artwork").selected_text(ids[chosen].as_str()).show_ui(
            ui,
            |ui| {
                for (i, id) in ids.iter().enumerate() {
                    ui.selectable_value(&mut chosen, i, id.as_str());
                }
            },
        );
        if chosen != self.editor.artwork {
            self.select_artwork(chosen);
        }
    }

    /// Frame interval, UI pass and lighting times, the preview's adapter, the board's
    /// progress, a stopped lighting thread, and the status line.
    pub(super) fn status_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            match self.frame_interval() {
                Some(ms) => ui.label(format!("{:.1} ms/frame ({:.0} fps)", ms, 1000.0 / ms)),
                None => ui.label("idle"),
            }
            .on_hover_text(
                "frame interval while frames come back to back; idle when nothing moves",
            );
            ui.label(format!("UI pass {:.1} ms", self.pass_ms));
            if let Some(f) = &self.frame {
                ui.separator();
                ui.label(format!("lighting {:.0} ms", f.timings.total_ms));
            }
            ui.separator();
            let adapter = self.render_state.as_ref().map_or("no GPU".to_string(), |rs| {
                let i = rs.adapter.get_info();
                format!("{} ({:?})", i.name, i.backend)
            });
            ui.label(format!(
                "{} preview · {adapter}",
                if self.gpu_preview { "GPU" } else { "CPU" }
            ));
            ui.separator();
            if let Some(b) = &self.board {
                if let Ok(p) = b.progress.lock() {
                    ui.add(
                        egui::ProgressBar::new(p.0 as f32 / p.1.max(1) as f32)
                            .desired_width(220.0)
                            .text(format!("board: {}", p.2)),
                    );
                }
            }
            if let LightingThread::Stopped(why) = &self.lighting {
                if *why != self.status {
                    ui.label(RichText::new(why).color(Color32::from_rgb(235, 80, 70)));
                    ui.separator();
                }
            }
            ui.label(&self.status);
        });
    }

    /// The plan and the elevation side by side in the rest of `ui`; a fixture selected in
    /// either becomes the selection.
    pub(super) fn views(&mut self, ui: &mut egui::Ui) {
        let rest = ui.available_rect_before_wrap();
        let half = (rest.width() - 8.0) / 2.0;
        let left = egui::Rect::from_min_size(rest.min, Vec2::new(half, rest.height()));
        let right = egui::Rect::from_min_size(
            rest.min + Vec2::new(half + 8.0, 0.0),
            Vec2::new(half, rest.height()),
        );
        let mut events = Vec::new();
        let mut plan_ui = ui.new_child(egui::UiBuilder::new().max_rect(left).id_salt("plan"));
        events.push(views::plan(
            &mut plan_ui,
            &mut self.editor,
            self.selected,
            &mut self.drawn,
            self.units,
        ));
        let mut elev_ui = ui.new_child(egui::UiBuilder::new().max_rect(right).id_salt("elevation"));
        events.push(views::elevation(&mut elev_ui, &mut self.editor, self.selected, self.units));
        ui.allocate_rect(rest, egui::Sense::hover());
        for e in events {
            if e.selected.is_some() {
                self.selected = e.selected;
            }
        }
    }
}

/// The CIE 157 verdict of a report, in words and its colour (red over, amber near,
/// green within).
fn verdict(r: &crate::scene::lux::LuxReport) -> (Color32, &'static str) {
    use crate::scene::lux::Verdict;
    let v = r.verdict();
    let colour = match v {
        Verdict::Over => Color32::from_rgb(235, 80, 70),
        Verdict::Near => Color32::from_rgb(240, 180, 60),
        Verdict::Within => Color32::from_rgb(110, 200, 110),
    };
    (colour, v.words())
}

//! The preview panel: exposure, overlay and zoom controls, zoom about the pointer, pan and
//! the A/B split by dragging, and the relit artwork drawn by the GPU preview in an
//! egui-wgpu paint callback, from sums or (`per-light`) light by light (or, without it,
//! the lighting thread's CPU image as a texture).

use eframe::egui::{self, Color32, Vec2};
use eframe::egui_wgpu;

use super::VitrineApp;
use crate::gpu::preview::{PreviewRenderer, ViewGpu};
use crate::relight::frame::Hang;
use crate::rti::pyramid::{self, Window};

/// The paint callback: the renderer lives in egui-wgpu's callback resources; each frame
/// only the view uniform is written.
struct PreviewCallback {
    view: ViewGpu,
    /// The callback's rectangle in pixels.
    size: [u32; 2],
}

impl egui_wgpu::CallbackTrait for PreviewCallback {
    fn prepare(
        &self,
        device: &eframe::wgpu::Device,
        queue: &eframe::wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        encoder: &mut eframe::wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<eframe::wgpu::CommandBuffer> {
        if let Some(r) = resources.get_mut::<PreviewRenderer>() {
            r.prepare_cached(device, queue, encoder, &self.view, self.size);
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut eframe::wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(r) = resources.get::<PreviewRenderer>() {
            r.paint_cached(pass);
        }
    }
}

impl VitrineApp {
    /// How the selected work's capture hangs, and buttons to turn it by quarters and
    /// mirror it (one undo step each): its `up` and `mirrored` in the scene.
    fn hang_controls(&mut self, ui: &mut egui::Ui) {
        let hang = crate::relight::frame::Hang::of_file(self.editor.art());
        // A work facing up or down (a table) has no wall vertical to turn to: shown as
        // captured, so turning is left out.
        let n = glam::DVec3::from_array(self.editor.art().normal).normalize_or_zero();
        let flat = n.y.abs() > 5f64.to_radians().cos();
        ui.label(if hang.is_upright() { "upright".to_string() } else { hang.describe() })
            .on_hover_text(
                "how the capture hangs on the wall (the scene's artwork up and mirrored); exported PNGs \
                 and boards show it so",
            );
        let mut turn = 0;
        if ui
            .add_enabled(!flat, egui::Button::new("Turn left"))
            .on_hover_text("turn the capture a quarter anticlockwise")
            .clicked()
        {
            turn = -1;
        }
        if ui
            .add_enabled(!flat, egui::Button::new("Turn right"))
            .on_hover_text("turn the capture a quarter clockwise")
            .clicked()
        {
            turn = 1;
        }
        if turn != 0 {
            self.editor.checkpoint("turn the capture");
            self.editor.turn_artwork(turn);
            self.editor.end_gesture();
        }
        if ui
            .button("Mirror")
            .on_hover_text("mirror the capture along its own x (left to right as captured)")
            .clicked()
        {
            self.editor.checkpoint("mirror the capture");
            self.editor.mirror_artwork();
            self.editor.end_gesture();
        }
    }

    /// The colour choice above the preview (none, as a visitor sees it, fully adapted) and
    /// what side A is adapted to ("adapted to 2990 K, D 0.84").
    fn colour_choice(&mut self, ui: &mut egui::Ui) {
        use crate::choice::Choice;
        use crate::color::adapt::Adaptation;
        egui::ComboBox::from_label("Colour")
            .selected_text(self.adaptation.words())
            .show_ui(ui, |ui| {
                for a in Adaptation::ALL {
                    ui.selectable_value(&mut self.adaptation, *a, a.words())
                        .on_hover_text(a.about());
                }
            })
            .response
            .on_hover_text(self.adaptation.about());
        if let Some(f) = &self.frame {
            if let Some(s) = f.sides.first() {
                ui.label(format!("({})", s.cat(self.adaptation, f.capture_lux).brief()));
            }
        }
    }

    /// The exposure, overlay and zoom bar, then the artwork: through the GPU preview's paint
    /// callback where it can draw the method, else the lighting thread's CPU images.
    pub(super) fn preview(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            ui.label("Exposure");
            let lux_now = self.exposure_lux();
            let u = self.units;
            let lx = u.lux_unit();
            if self.exposure.locked {
                // Kept in lux; shown and typed in the units chosen.
                ui.add(
                    egui::DragValue::new(&mut self.exposure.lux)
                        .range(0.01..=1e6)
                        .speed(1.0)
                        .custom_formatter(move |v, _| u.number(v))
                        .custom_parser(move |t| t.trim().parse::<f64>().ok().map(|v| u.to_lux(v)))
                        .suffix(format!(" {lx}")),
                )
                .on_hover_text("this illuminance shows at the capture's level for every preset");
            } else {
                ui.add(
                    egui::Slider::new(&mut self.exposure.ev, -6.0..=6.0).step_by(0.1).text("EV"),
                );
                if let Some(l) = lux_now {
                    ui.label(format!("({} {lx} shows as captured)", u.number(l)));
                }
            }
            let mut locked = self.exposure.locked;
            if ui.checkbox(&mut locked, "lock exposure").changed() {
                if locked {
                    self.exposure.lux = lux_now.unwrap_or(self.exposure.lux);
                }
                self.exposure.locked = locked;
            }
            ui.separator();
            self.colour_choice(ui);
            ui.separator();
            ui.checkbox(&mut self.overlay, "lux false colour");
            if self.overlay {
                if let Some(s) = self.frame.as_ref().and_then(|f| f.sides.first()) {
                    let top = overlay_scale(&s.lux);
                    ui.label(format!(
                        "scale 0–{} {}, limit at yellow",
                        u.number(top),
                        u.lux_unit()
                    ));
                }
            }
            ui.separator();
            self.hang_controls(ui);
            ui.separator();
            if ui.button("Fit").clicked() {
                self.zoom = 1.0;
                self.pan = Vec2::ZERO;
            }
            ui.label(format!("{:.0}%", self.zoom * 100.0));
        });
        let (rect, response) =
            ui.allocate_exact_size(ui.available_size(), egui::Sense::click_and_drag());
        self.preview_rect = Some(rect);
        let Some(art) = self.artwork.clone() else {
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                if self.lighting_running() {
                    "loading the artwork…"
                } else {
                    "no artwork: the lighting thread is not running (see the status bar)"
                },
                egui::FontId::proportional(16.0),
                Color32::GRAY,
            );
            return;
        };
        // Zoom about the pointer, pan by dragging.
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.zoom = (self.zoom * (scroll / 200.0).exp()).clamp(0.1, 64.0);
            }
        }
        if response.dragged_by(egui::PointerButton::Primary)
            && self.compare.is_some()
            && ui.input(|i| i.modifiers.shift)
        {
            self.split = ((response.interact_pointer_pos().map_or(rect.center().x, |p| p.x)
                - rect.left())
                / rect.width())
            .clamp(0.0, 1.0);
        } else if response.dragged() {
            self.pan += response.drag_delta();
        }
        // The artwork as it hangs (turned, mirrored: `art_rect` is the hung picture's),
        // fitted to the panel at zoom 1, centred, then zoomed and panned.
        let hang = crate::relight::frame::Hang::of_file(self.editor.art());
        let (hw, hh) = hang.size(art.rti.width(), art.rti.height());
        let (aw, ah) = (hw as f32, hh as f32);
        let fit = (rect.width() / aw).min(rect.height() / ah);
        let size = Vec2::new(aw, ah) * fit * self.zoom;
        let art_rect = egui::Rect::from_center_size(rect.center() + self.pan, size);
        self.artwork_rect = Some(art_rect);
        if self.gpu_preview {
            self.gpu_window(&art.rti, hang, rect, art_rect, ui.ctx().pixels_per_point());
        }
        let frame = self.frame.as_ref();
        let factor = |n: usize| -> f32 {
            let Some(f) = frame else { return 1.0 };
            match self.exposure_lux() {
                Some(l) if l > 0.0 => (f.capture_lux / l) as f32,
                _ => f.sides.get(n).map_or(1.0, |s| {
                    if s.centre_ratio() > 0.0 {
                        (1.0 / s.centre_ratio()) as f32
                    } else {
                        1.0
                    }
                }),
            }
        };
        let e = factor(0);
        let split_on = self.compare.is_some() && frame.is_some_and(|f| f.sides.len() > 1);
        if self.gpu_preview && frame.is_some_and(|f| f.lighting.is_some()) {
            let view = ViewGpu {
                offset: [
                    (rect.left() - art_rect.left()) / size.x,
                    (rect.top() - art_rect.top()) / size.y,
                ],
                scale: [rect.width() / size.x, rect.height() / size.y],
                exposure: [e, e],
                // Each side adapted to the light on its work, as the CPU images are.
                adapt: std::array::from_fn(|n| {
                    let side = frame.and_then(|f| f.sides.get(n).or(f.sides.first()));
                    side.zip(frame)
                        .map_or(crate::color::adapt::Cat::IDENTITY.columns(), |(s, f)| {
                            s.cat(self.adaptation, f.capture_lux).columns()
                        })
                }),
                split: if split_on { self.split } else { 2.0 },
                overlay: if self.overlay {
                    frame.and_then(|f| f.sides.first()).map(|s| overlay_scale(&s.lux) as f32)
                } else {
                    None
                },
                hang: hang.code(),
            };
            // On a software adapter, while the lighting is still changing, draw the cached
            // view at half resolution (a quarter of the fragments); full once it settles.
            let ppp = ui.ctx().pixels_per_point();
            let settling = self.last_lighting.is_some_and(|t| t.elapsed().as_secs_f64() < 0.4);
            let draft = self.software_adapter && (settling || !self.idle());
            let ppp = if draft { ppp / 2.0 } else { ppp };
            if draft {
                ui.ctx().request_repaint_after(std::time::Duration::from_millis(450));
            }
            let size = [(rect.width() * ppp).round() as u32, (rect.height() * ppp).round() as u32];
            ui.painter()
                .add(egui_wgpu::Callback::new_paint_callback(rect, PreviewCallback { view, size }));
        } else {
            // The lighting thread relights the view's window of the level nearest the
            // screen's resolution (and the base level whole beneath it): ask for a new
            // window when the view leaves the one asked for, or wants another level.
            let ppp = ui.ctx().pixels_per_point();
            let (need, ask) = cpu_view_window(&art.rti, hang, rect, art_rect, ppp);
            if !self.view_window.is_some_and(|w| w.contains(&need)) {
                self.view_window = Some(ask);
            }
            let painter = ui.painter_at(rect);
            painter.rect_filled(rect, 0.0, Color32::from_gray(20));
            let draw = |p: &egui::Painter, n: usize| {
                if let Some(t) = self.textures.get(n) {
                    hung_image(p, t.id(), art_rect, [0.0, 0.0, 1.0, 1.0], hang);
                }
                if let Some((w, t)) = self.detail_textures.get(n) {
                    hung_image(p, t.id(), art_rect, w.uv(), hang);
                }
            };
            draw(&painter, 0);
            if split_on && self.textures.len() > 1 {
                let x = rect.left() + rect.width() * self.split;
                let clip = egui::Rect::from_min_max(egui::pos2(x, rect.top()), rect.max);
                draw(&ui.painter_at(clip), 1);
                painter.vline(x, rect.y_range(), egui::Stroke::new(1.0, Color32::WHITE));
            }
            if self.overlay {
                // The lux grid's cells in the shader's false colour, over each side's half.
                if let Some(f) = frame {
                    let scale = f.sides.first().map_or(1.0, |s| overlay_scale(&s.lux));
                    for (i, side) in f.sides.iter().enumerate().take(if split_on { 2 } else { 1 }) {
                        let clip = if i == 0 && split_on {
                            let x = rect.left() + rect.width() * self.split;
                            egui::Rect::from_min_max(rect.min, egui::pos2(x, rect.bottom()))
                        } else if i == 1 {
                            let x = rect.left() + rect.width() * self.split;
                            egui::Rect::from_min_max(egui::pos2(x, rect.top()), rect.max)
                        } else {
                            rect
                        };
                        draw_lux_cells(&ui.painter_at(clip), art_rect, &side.lux, scale, hang);
                    }
                }
            }
        }
        if split_on {
            let f = frame
                .map(|f| {
                    f.sides
                        .iter()
                        .map(|s| s.preset.clone().unwrap_or_else(|| "(as saved)".into()))
                        .collect::<Vec<_>>()
                })
                .unwrap_or_default();
            let p = ui.painter_at(rect);
            let x = rect.left() + rect.width() * self.split;
            p.text(
                egui::pos2(x - 8.0, rect.top() + 8.0),
                egui::Align2::RIGHT_TOP,
                format!("A {}", f.first().cloned().unwrap_or_default()),
                egui::FontId::proportional(14.0),
                Color32::WHITE,
            );
            p.text(
                egui::pos2(x + 8.0, rect.top() + 8.0),
                egui::Align2::LEFT_TOP,
                format!("B {}", f.get(1).cloned().unwrap_or_default()),
                egui::FontId::proportional(14.0),
                Color32::WHITE,
            );
        }
        if !self.idle() {
            let (words, colour) = if self.lighting_running() {
                ("relighting…", Color32::from_rgb(255, 200, 90))
            } else {
                ("not relit: the lighting thread stopped", Color32::from_rgb(235, 80, 70))
            };
            ui.painter().text(
                rect.right_top() + Vec2::new(-8.0, 8.0),
                egui::Align2::RIGHT_TOP,
                words,
                egui::FontId::proportional(12.0),
                colour,
            );
        }
        response.on_hover_text("scroll to zoom, drag to pan; shift-drag moves the A/B split");
    }
}

/// The pyramid window the preview needs for the artwork `rti` drawn at `art` (hung as
/// `hang`) within the panel `panel` (points; `ppp` pixels a point), where the level nearest the screen's
/// resolution ([`pyramid::level_for`]) is finer than `base`, the level held whole: the
/// visible part at that level, and that grown by a quarter on every side to pan in.
pub fn view_window(
    rti: &crate::rti::Rti,
    hang: Hang,
    base: usize,
    panel: egui::Rect,
    art: egui::Rect,
    ppp: f32,
) -> Option<(Window, Window)> {
    let sizes = pyramid::level_sizes(rti.width(), rti.height());
    let seen = panel.intersect(art);
    if !seen.is_positive() {
        return None;
    }
    // The part seen of the hung picture, then of the capture beneath it.
    let uv = hang.source_rect_uv([
        ((seen.left() - art.left()) / art.width()) as f64,
        ((seen.top() - art.top()) / art.height()) as f64,
        ((seen.right() - art.left()) / art.width()) as f64,
        ((seen.bottom() - art.top()) / art.height()) as f64,
    ]);
    let hung_width = hang.size(rti.width(), rti.height()).0;
    let texels_per_pixel = hung_width as f64 / (art.width() * ppp).max(1e-3) as f64;
    let level = pyramid::level_for(texels_per_pixel, sizes.len());
    (level < base).then(|| {
        (
            Window::covering(sizes[level], level, uv, 0.0),
            Window::covering(sizes[level], level, uv, 0.25),
        )
    })
}

/// The window the CPU preview asks the lighting thread for ([`Job::view`]): the view's
/// ([`view_window`]) where it is finer than the level relit whole
/// ([`super::worker::BASE_PIXELS`]), else that level whole.
///
/// [`Job::view`]: super::worker::Job::view
pub fn cpu_view_window(
    rti: &crate::rti::Rti,
    hang: Hang,
    panel: egui::Rect,
    art: egui::Rect,
    ppp: f32,
) -> (Window, Window) {
    let sizes = pyramid::level_sizes(rti.width(), rti.height());
    let base = pyramid::base_level(&sizes, super::worker::BASE_PIXELS);
    view_window(rti, hang, base, panel, art, ppp).unwrap_or_else(|| {
        let whole = Window::covering(sizes[base], base, [0.0, 0.0, 1.0, 1.0], 0.0);
        (whole, whole)
    })
}

impl VitrineApp {
    /// For an artwork larger than the GPU holds whole: the view's window of the finer level
    /// uploaded to the preview when the view leaves the one uploaded (cut from the pyramid
    /// here, a copy of rows: no relighting), the margin dropped, then a coarser level taken,
    /// where the room is short.
    fn gpu_window(
        &mut self,
        rti: &crate::rti::Rti,
        hang: Hang,
        panel: egui::Rect,
        art: egui::Rect,
        ppp: f32,
    ) {
        let (Some(rs), Some(levels)) = (&self.render_state, &self.levels) else { return };
        let mut renderer = rs.renderer.write();
        let Some(r) = renderer.callback_resources.get_mut::<PreviewRenderer>() else { return };
        let base = r.residency().base_level;
        let Some((need, ask)) = view_window(rti, hang, base, panel, art, ppp) else {
            if r.window().is_some() {
                let _ = r.set_window(&rs.queue, rti, None);
            }
            return;
        };
        // The window uploaded serves while it covers the view at the level asked for or,
        // where the room was short, at the coarser level it fell back to.
        if r.window().is_some_and(|w| {
            w.contains(&need) || (w.level > need.level && covers(&w.uv(), &need.uv()))
        }) {
            return;
        }
        let mut tries = vec![ask, need];
        // Coarser levels of the same view, where even the view is more than the room.
        for l in need.level + 1..base {
            let size = pyramid::level_sizes(rti.width(), rti.height())[l];
            tries.push(Window::covering(size, l, need.uv(), 0.0));
        }
        for w in tries {
            if r.set_window(&rs.queue, levels.level(rti, w.level), Some(&w)).is_ok() {
                return;
            }
        }
    }
}

/// Whether uv rectangle `outer` holds `inner` (to a rounding).
fn covers(outer: &[f64; 4], inner: &[f64; 4]) -> bool {
    const E: f64 = 1e-9;
    outer[0] <= inner[0] + E
        && outer[1] <= inner[1] + E
        && outer[2] >= inner[2] - E
        && outer[3] >= inner[3] - E
}

/// The lux grid's cells over the artwork's rectangle in the GPU overlay's false colour
/// (`false_colour` of `shaders/preview.wgsl`: blue, cyan, green, yellow at half the
/// scale, red), for the preview drawn from CPU images.
fn draw_lux_cells(
    p: &egui::Painter,
    art: egui::Rect,
    lux: &crate::scene::lux::LuxReport,
    scale: f64,
    hang: Hang,
) {
    let (cols, rows) = (lux.grid_cols.max(1), lux.grid_rows.max(1));
    let (cw, rh) = (1.0 / cols as f64, 1.0 / rows as f64);
    for (k, v) in lux.grid_lux.iter().enumerate().take(cols * rows) {
        let (r, c) = (k / cols, k % cols);
        let x = (v / scale.max(f64::MIN_POSITIVE)).clamp(0.0, 1.0) as f32 * 4.0;
        let (red, green, blue) = match x {
            x if x < 1.0 => (0.0, x, 1.0),
            x if x < 2.0 => (0.0, 1.0, 2.0 - x),
            x if x < 3.0 => (x - 2.0, 1.0, 0.0),
            x => (1.0, 4.0 - x, 0.0),
        };
        let colour = Color32::from_rgba_unmultiplied(
            (red * 255.0) as u8,
            (green * 255.0) as u8,
            (blue * 255.0) as u8,
            140,
        );
        // The cell on the capture, then where it shows on the hung picture.
        let (a, b) = (
            hang.hung_uv(c as f64 * cw, r as f64 * rh),
            hang.hung_uv((c + 1) as f64 * cw, (r + 1) as f64 * rh),
        );
        let at = |u: f64, v: f64| art.min + art.size() * Vec2::new(u as f32, v as f32);
        let cell = egui::Rect::from_two_pos(at(a.0, a.1), at(b.0, b.1));
        p.rect_filled(cell, 0.0, colour);
    }
}

/// Texture `tex`, which covers the capture's uv rectangle `uv` (`[u0, v0, u1, v1]`),
/// drawn where that rectangle shows on the hung picture at `art`: turned and mirrored by
/// the texture's corners.
fn hung_image(p: &egui::Painter, tex: egui::TextureId, art: egui::Rect, uv: [f64; 4], hang: Hang) {
    let [u0, v0, u1, v1] = uv;
    let mut mesh = egui::Mesh::with_texture(tex);
    for (x, y, tu, tv) in
        [(u0, v0, 0.0, 0.0), (u1, v0, 1.0, 0.0), (u1, v1, 1.0, 1.0), (u0, v1, 0.0, 1.0)]
    {
        let (hx, hy) = hang.hung_uv(x, y);
        mesh.vertices.push(egui::epaint::Vertex {
            pos: art.min + art.size() * Vec2::new(hx as f32, hy as f32),
            uv: egui::pos2(tu, tv),
            color: Color32::WHITE,
        });
    }
    mesh.indices.extend([0, 1, 2, 0, 2, 3]);
    p.add(egui::Shape::mesh(mesh));
}

/// Full scale of the lux overlay: twice the category's limit (the limit is yellow), else
/// twice the maximum.
fn overlay_scale(r: &crate::scene::lux::LuxReport) -> f64 {
    2.0 * r.limit_lux.unwrap_or(r.max_lux.max(1.0))
}

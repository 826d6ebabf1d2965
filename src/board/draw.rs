//! The sheet: layout and drawing. Raster pieces (the relit artworks, the map thumbnails)
//! are resampled into the page first, then plotters draws frames, the plans and the light
//! dots; every line of text is collected as a [`Span`] and drawn last, over all of it, by
//! [`super::text::Type`] (egui's Ubuntu Light through `ab_glyph`). Sizes are pixels at
//! 300 dpi: body text 40 px (9.6 pt), small text 33 px (8 pt), headings 60 px.

use glam::DVec3;
use image::imageops::{resize, FilterType};
use image::RgbImage;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::isolux;
use super::text::Type;
use super::{
    Board, BoardExposure, LuxReport, Panel, PlanShape, PxRect, ERROR_SIDE, THUMBNAIL_LIGHTS,
};
use crate::color::adapt::Adaptation;
use crate::relight::frame::Hang;
use crate::relight::Method;
use crate::scene::lux::{thousands, Verdict};
use crate::units::Units;

const MARGIN: i32 = 120;
const GAP: i32 = 70;
const PAD: i32 = 32;
const TITLE: f64 = 92.0;
const HEAD: f64 = 60.0;
const BODY: f64 = 40.0;
const SMALL: f64 = 33.0;
/// Line pitch over the font size.
const LEADING: f64 = 1.4;
/// Rows of figures under each panel's pictures (one more for the other works' verdicts,
/// one more for the calculation surfaces, where the scene has them: [`figure_rows`]).
const FIGURE_ROWS: usize = 9;

/// The figure rows of every panel of `b`: [`FIGURE_ROWS`] and the extra rows of
/// [`extra_rows`].
fn figure_rows(b: &Board) -> usize {
    FIGURE_ROWS
        + extra_rows(
            b.panels.iter().any(|p| p.artworks_lux.len() > 1),
            b.panels.iter().any(|p| !p.surfaces.is_empty()),
        )
}

/// The rows added under each panel for a scene of several works and one with
/// calculation surfaces.
pub(super) fn extra_rows(several_works: bool, surfaces: bool) -> usize {
    usize::from(several_works) + usize::from(surfaces)
}
/// The narrowest a panel may get before the page grows (pixels).
const MIN_CELL: (i32, i32) = (900, 1500);

const INK: RGBColor = RGBColor(30, 30, 34);
const GREY: RGBColor = RGBColor(105, 105, 112);
const RULE: RGBColor = RGBColor(200, 200, 205);
const GOLD: RGBColor = RGBColor(190, 140, 30);
const PASS: RGBColor = RGBColor(40, 135, 60);
const NEAR: RGBColor = RGBColor(200, 130, 0);
const FAIL: RGBColor = RGBColor(195, 45, 40);
const LAMP: RGBColor = RGBColor(255, 196, 60);
const SKY: RGBColor = RGBColor(120, 180, 235);

/// One line of text as drawn: its left edge, baseline, size (pixels) and words (for the
/// PDF's text layer).
#[derive(Debug, Clone)]
pub struct Span {
    /// Left edge of the text, pixels from the sheet's left.
    pub x: f64,
    /// Baseline, pixels from the sheet's top.
    pub baseline: f64,
    /// Font size, pixels (40 for body text: 9.6 pt at 300 dpi).
    pub size: f64,
    /// Drawn width (pixels).
    pub width: f64,
    /// The words, as drawn.
    pub text: String,
    /// sRGB colour, 0..255 per channel.
    pub colour: [u8; 3],
    /// The width it had to fit in, pixels, where its place has one (a panel's column, a
    /// table's cell): `width` is never more.
    pub room: Option<f64>,
}

/// Where one panel lies on the sheet.
#[derive(Debug, Clone, Copy)]
pub struct PanelRects {
    /// The panel's frame.
    pub panel: PxRect,
    /// The relit artwork within it.
    pub image: PxRect,
    /// Its lux table (the 5 × 3 grid), where drawn.
    pub lux_table: Option<PxRect>,
}

/// A drawn board: RGB8, rows top-down.
pub struct Sheet {
    /// Width in pixels: the page's, or more where the panels need it.
    pub width: usize,
    /// Height in pixels: the page's, or more where the panels need it.
    pub height: usize,
    /// sRGB pixels, 3 bytes each, `width × height`, rows top-down.
    pub rgb: Vec<u8>,
    /// Every line of text drawn, for the PDF's invisible text layer.
    pub spans: Vec<Span>,
    /// Where each panel lies, in the board's panel order.
    pub panels: Vec<PanelRects>,
}

/// Panels per row: as asked, else one row up to four, then rows of about equal length.
pub fn columns_for(n: usize, asked: Option<usize>) -> usize {
    match asked {
        Some(c) => c.clamp(1, n.max(1)),
        None if n <= 4 => n.max(1),
        None => n.div_ceil(n.div_ceil(4)),
    }
}

#[derive(Debug, Clone, Copy)]
struct R {
    x: i32,
    y: i32,
    w: i32,
    h: i32,
}

impl R {
    fn px(self) -> PxRect {
        [
            self.x.max(0) as usize,
            self.y.max(0) as usize,
            self.w.max(0) as usize,
            self.h.max(0) as usize,
        ]
    }
}

/// Where the parts of one panel go.
struct PanelLayout {
    cell: R,
    header_y: i32,
    artwork: R,
    caption_y: i32,
    env: R,
    plan: R,
    /// Where the figures' column starts, and its width.
    figures_x: i32,
    figures_w: i32,
    figures_y: i32,
    /// The lux grid table, where the cell has room for it.
    lux_grid: Option<R>,
}

/// Least height of a row of the lux grid table.
const GRID_ROW: i32 = 60;

/// The inner width from which a panel sets its figures beside its pictures, not under
/// them (a board of one or two panels on A3).
const SIDE_BY_SIDE: i32 = 1900;

/// The least a line of text is shrunk to fit its room before it is cut (of its size).
const LEAST_SHRINK: f64 = 0.6;
/// The smallest text a board prints, pixels: 7.5 pt at [`super::DPI`].
const LEAST_TEXT: f64 = 7.5 / 72.0 * super::DPI;

fn line(size: f64) -> i32 {
    (size * LEADING).round() as i32
}

/// Lay out a panel in `cell`: the artwork as large as fits, under it the map (square: the
/// hemisphere in front of the artwork) and the plan side by side, then the figures, then
/// the lux grid, whose room is kept whatever the panel count (the pictures give way). A
/// panel wider than [`SIDE_BY_SIDE`] puts the figures and the grid in a column right of the
/// pictures instead, so that the pictures take the panel's height.
fn layout_panel(cell: R, artwork_aspect: f64, rows: usize) -> PanelLayout {
    let header = line(HEAD) + 12;
    let figures = rows as i32 * line(BODY) + 8;
    let caption = line(SMALL);
    let gap = 24;
    let top = cell.y + PAD;
    let grid_room = gap + caption + 3 * GRID_ROW;
    let inner = cell.w - 2 * PAD;
    let side_by_side = inner >= SIDE_BY_SIDE;
    // The pictures' column and the height they may take.
    let (pic_x, pic_w, room) = if side_by_side {
        let w = (inner - GAP) / 2;
        (cell.x + PAD, w, cell.h - 2 * PAD - header)
    } else {
        (cell.x + PAD, inner, cell.h - 2 * PAD - header - figures - grid_room)
    };
    let iw = pic_w as f64;
    let room = room as f64;
    let a = artwork_aspect.clamp(0.2, 5.0);
    let fixed = (caption + 2 * gap) as f64;
    // Artwork at full width over the map and plan at half width each, both scaled down
    // together where the height does not allow it.
    let half_full = ((iw - gap as f64) / 2.0).floor();
    let s = ((room - fixed).max(0.0) / (iw * a + half_full)).min(1.0);
    let (w, half) = (iw * s, (half_full * s).floor());
    let ah = (w * a).round() as i32;
    let art = R { x: pic_x + ((iw - w) / 2.0).round() as i32, y: top + header, w: w as i32, h: ah };
    let caption_y = art.y + ah + gap;
    let row_x = pic_x + ((iw - 2.0 * half - gap as f64) / 2.0).round() as i32;
    let env = R { x: row_x, y: caption_y + caption, w: half as i32, h: half as i32 };
    let plan = R { x: env.x + half as i32 + gap, ..env };
    let (figures_x, figures_w, figures_y) = if side_by_side {
        let x = pic_x + pic_w + GAP;
        (x, cell.x + cell.w - PAD - x, top + header)
    } else {
        (cell.x + PAD, inner, env.y + env.h + gap)
    };
    let grid_y = figures_y + figures + gap;
    let grid_h = cell.y + cell.h - PAD - grid_y;
    let lux_grid = (grid_h >= caption + 3 * GRID_ROW).then_some(R {
        x: figures_x,
        y: grid_y,
        w: figures_w,
        h: grid_h.min(caption + 4 * GRID_ROW),
    });
    PanelLayout {
        cell,
        header_y: top,
        artwork: art,
        caption_y,
        env,
        plan,
        figures_x,
        figures_w,
        figures_y,
        lux_grid,
    }
}

/// The height of the title block: the title, six lines of body text, one per work on a
/// board of several, and one per warning of the scene.
fn title_height(b: &Board) -> i32 {
    let works = if b.works.len() > 1 { b.works.len() } else { 0 };
    line(TITLE) + (6 + works as i32 + warnings(b).len() as i32) * line(BODY) + 40
}

/// The most fixtures the schedule lists below the panels; a longer schedule goes on a
/// sheet of its own ([`render_schedule`]) and the board says where.
pub const SCHEDULE_ROWS_ON_BOARD: usize = 12;

/// Whether `b`'s schedule is long enough for a sheet of its own.
pub fn schedule_on_own_sheet(b: &Board) -> bool {
    b.schedule.len() > SCHEDULE_ROWS_ON_BOARD
}

/// Height of the luminaire schedule below the panels: its heading, a header row and a row
/// a fixture, after a gap (only the heading where it has a sheet of its own); none for a
/// scene without fixtures.
fn schedule_height(b: &Board) -> i32 {
    if b.schedule.is_empty() {
        return 0;
    }
    if schedule_on_own_sheet(b) {
        return GAP + line(HEAD);
    }
    schedule_table_height(b)
}

/// Height of the schedule's table with its heading, after a gap.
fn schedule_table_height(b: &Board) -> i32 {
    GAP + line(HEAD) + (b.schedule.len() as i32 + 1) * line(SMALL)
}

/// The most pixels a calculation surface's field is drawn down the sheet.
const SURFACE_FIELD_H: i32 = 320;

/// The panels of the first work shown, one per preset: what the calculation surfaces and
/// the schedule show (they do not depend on the work a panel shows).
fn preset_panels(b: &Board) -> impl Iterator<Item = &Panel> + Clone {
    b.panels.iter().filter(|p| p.work == 0)
}

/// The width each panel's field of a calculation surface may take on a sheet `width`
/// wide: the panels' share of the row, 60 to 900 px.
fn surface_slot(b: &Board, width: i32) -> i32 {
    let n = preset_panels(b).count().max(1) as i32;
    ((width - 2 * MARGIN - (n - 1) * GAP) / n).clamp(60, 900)
}

/// The pixels (across, down) of each calculation surface's fields on a sheet `width`
/// wide: one field a panel side by side, to scale, the same size in every panel.
fn surface_rows(b: &Board, width: i32) -> Vec<(usize, usize)> {
    let Some(first) = b.panels.first() else { return Vec::new() };
    let slot = surface_slot(b, width);
    first
        .surfaces
        .iter()
        .map(|s| {
            let (w, h) = isolux::field_size(s, 1000);
            let k = (slot as f64 / w as f64).min(SURFACE_FIELD_H as f64 / h as f64);
            let side = |v: usize| ((v as f64 * k).round() as usize).max(8);
            (side(w), side(h))
        })
        .collect()
}

/// The height of one surface's row: its caption, its fields, each field's figures.
fn surface_row_height(h: usize) -> i32 {
    h as i32 + 3 * line(SMALL) + GAP / 2
}

/// The height of the calculation surfaces' section on a sheet `width` wide (0 without
/// surfaces).
fn surfaces_height(b: &Board, width: i32) -> i32 {
    let rows = surface_rows(b, width);
    if rows.is_empty() {
        return 0;
    }
    GAP + line(HEAD) + rows.iter().map(|(_, h)| surface_row_height(*h)).sum::<i32>()
}

/// Where each surface's row starts and each of its fields lies, from `top` on a sheet
/// `width` wide, the row's shared scale (white at its greatest lux) and its isolux step
/// (lux; a round step in the board's units): the same for the fields blitted and the
/// captions drawn.
fn surface_fields(b: &Board, top: i32, width: i32) -> Vec<(i32, f64, f64, Vec<R>)> {
    let n = preset_panels(b).count() as i32;
    let slot = surface_slot(b, width);
    let mut y = top + line(HEAD);
    surface_rows(b, width)
        .into_iter()
        .enumerate()
        .map(|(k, (w, h))| {
            let row_top = y;
            y += surface_row_height(h);
            let scale = preset_panels(b)
                .filter_map(|p| p.surfaces.get(k).map(|s| s.max_lux))
                .fold(0.0, f64::max);
            let u = b.units;
            let step = isolux::step_in(u, scale);
            let fields = (0..n)
                .map(|i| R {
                    x: MARGIN + i * (slot + GAP),
                    y: row_top + line(SMALL),
                    w: w as i32,
                    h: h as i32,
                })
                .collect();
            (row_top, scale, step, fields)
        })
        .collect()
}

/// The captions of the calculation surfaces' section from `top`: the heading, each row's
/// surface, scale and view, each field's preset and figures.
fn surfaces_captions(pen: &mut Pen, b: &Board, top: i32, width: i32) -> Result<(), String> {
    let first = &b.panels[0];
    let u = b.units;
    let lx = u.lux_unit();
    pen.text(
        MARGIN,
        top,
        HEAD,
        &format!(
            "Calculation surfaces, {} ({}; each row on one scale)",
            if u == Units::Us { "foot-candles" } else { "lux" },
            if first.surfaces.iter().any(|s| s.bounce) {
                "direct and one bounce"
            } else {
                "direct"
            }
        ),
        INK,
    )?;
    for (k, (row_top, scale, step, fields)) in surface_fields(b, top, width).into_iter().enumerate()
    {
        let s = &first.surfaces[k];
        pen.text_fit(
            MARGIN,
            row_top,
            SMALL,
            &format!(
                "{}: false colour 0 … {} {lx}, isolux lines every {} {lx} · {} × {} {} · {}",
                s.name,
                lux(u, scale),
                isolux::level_words(u.illuminance(step)),
                crate::scene::lux::figure(u.length(DVec3::from_array(s.edge_u_m).length())),
                crate::scene::lux::figure(u.length(DVec3::from_array(s.edge_v_m).length())),
                u.length_unit(),
                isolux::view_words(s)
            ),
            GREY,
            width - 2 * MARGIN,
        )?;
        // Each field's figures may run to the next field, not into it.
        let pitch = match fields.as_slice() {
            [f0, f1, ..] => f1.x - f0.x - GAP / 2,
            _ => width - 2 * MARGIN,
        };
        for (p, r) in preset_panels(b).zip(&fields) {
            pen.rect(*r, None, Some((RULE, 2)))?;
            if let Some(s) = p.surfaces.get(k) {
                pen.text_fit(
                    r.x,
                    r.y + r.h + 6,
                    SMALL,
                    &format!(
                        "{}: {}–{} {lx}, mean {}, U0 {:.2}",
                        p.label(),
                        lux(u, s.min_lux),
                        lux(u, s.max_lux),
                        lux(u, s.mean_lux),
                        s.uniformity_min_mean
                    ),
                    INK,
                    pitch,
                )?;
            }
        }
    }
    Ok(())
}

/// The luminaire schedule as a table `w` wide from `top`: per fixture its type,
/// photometry, beam and field, CCT, Ra, UV, power, mounting height, tilt, the sightline to
/// the artwork's centre (off-aim in brackets), then its state in each panel's preset.
fn schedule_table(pen: &mut Pen, b: &Board, x: i32, top: i32, w: i32) -> Result<(), String> {
    use crate::scene::schedule::ScheduleRow;
    pen.text(x, top, HEAD, "Luminaire schedule", INK)?;
    let mut y = top + line(HEAD);
    let or_dash = |v: Option<String>| v.unwrap_or_else(|| "—".into());
    type Column = (&'static str, f64, fn(&ScheduleRow, Units) -> Option<String>);
    let columns: [Column; 11] = [
        ("Fixture", 0.13, |r, _| Some(format!("{} ({})", r.id, r.name))),
        ("Type", 0.07, |r, _| Some(r.kind.to_string())),
        ("Photometry", 0.14, |r, _| (!r.photometry.is_empty()).then(|| r.photometry.clone())),
        ("Beam / field", 0.07, |r, _| {
            let spread = if r.cut_off { "—" } else { "no cut-off" };
            Some(format!(
                "{} / {}",
                r.beam_angle_deg.map_or(spread.into(), |d| format!("{d:.0}°")),
                r.field_angle_deg.map_or(spread.into(), |d| format!("{d:.0}°"))
            ))
            .filter(|_| !r.cut_off || r.beam_angle_deg.is_some() || r.field_angle_deg.is_some())
        }),
        ("CCT", 0.05, |r, _| r.cct_k.map(|k| format!("{k:.0} K"))),
        ("Ra", 0.03, |r, _| r.cri_ra.map(|v| format!("{v:.0}"))),
        ("UV µW/lm", 0.05, |r, _| r.uv_uw_per_lm.map(|v| format!("{v:.0}"))),
        ("Power", 0.05, |r, _| r.power_w.map(|v| format!("{v:.0} W"))),
        ("Height", 0.05, |r, u| {
            r.mounting_height_m.map(|v| format!("{:.2} {}", u.length(v), u.length_unit()))
        }),
        ("Tilt", 0.04, |r, _| r.tilt_deg.map(|d| format!("{d:.0}°"))),
        ("To centre (off aim)", 0.08, |r, _| {
            r.angle_to_artwork_deg
                .map(|d| format!("{d:.0}° ({:.0}°)", r.off_centre_deg.unwrap_or(0.0)))
        }),
    ];
    let presets: Vec<String> = preset_panels(b).map(|p| p.label()).collect();
    // Every cell's words first: the header row, then a row a fixture.
    let header: Vec<String> =
        columns.iter().map(|c| c.0.to_string()).chain(presets.iter().cloned()).collect();
    let rows: Vec<Vec<String>> = b
        .schedule
        .iter()
        .map(|row| {
            columns
                .iter()
                .map(|c| or_dash(c.2(row, b.units)))
                .chain(row.dimming.iter().map(|s| s.label()))
                .take(header.len())
                .collect()
        })
        .collect();
    // Each column as wide as its widest words: the room left over spread by the shares
    // above where they all fit; else the widest columns capped alike (a name or a
    // photometry source shrinks, "100 %" keeps its room).
    let gutter = 16;
    let need: Vec<f64> = (0..header.len())
        .map(|i| {
            std::iter::once(&header[i])
                .chain(rows.iter().filter_map(|r| r.get(i)))
                .map(|t| pen.width(t, SMALL) + gutter)
                .max()
                .unwrap_or(gutter) as f64
        })
        .collect();
    let share = |i: usize| columns.get(i).map_or(0.05, |c| c.1);
    let total: f64 = need.iter().sum();
    let widths: Vec<i32> = if total <= w as f64 {
        let spare = w as f64 - total;
        let shares: f64 = (0..need.len()).map(share).sum();
        need.iter().enumerate().map(|(i, n)| (n + spare * share(i) / shares) as i32).collect()
    } else {
        // The cap c with Σ min(need, c) = w.
        let mut sorted = need.clone();
        sorted.sort_by(f64::total_cmp);
        let (mut below, mut cap) = (0.0, w as f64 / need.len().max(1) as f64);
        for (k, n) in sorted.iter().enumerate() {
            let rest = (sorted.len() - k) as f64;
            if below + n * rest >= w as f64 {
                cap = (w as f64 - below) / rest;
                break;
            }
            below += n;
        }
        need.iter().map(|n| n.min(cap) as i32).collect()
    };
    let mut xs = Vec::with_capacity(widths.len());
    let mut at = x;
    for cw in widths {
        xs.push((at, cw));
        at += cw;
    }
    for (&(cx, cw), title) in xs.iter().zip(&header) {
        pen.text_fit(cx, y, SMALL, title, GREY, cw - gutter)?;
    }
    y += line(SMALL);
    pen.rect(R { x, y: y - 6, w, h: 2 }, Some(RULE), None)?;
    for cells in &rows {
        for (&(cx, cw), text) in xs.iter().zip(cells) {
            pen.text_fit(cx, y, SMALL, text, INK, cw - gutter)?;
        }
        y += line(SMALL);
    }
    Ok(())
}

/// The scene's warnings, as every panel's lux report carries them.
fn warnings(b: &Board) -> &[String] {
    b.panels.first().map_or(&[], |p| p.lux.warnings.as_slice())
}

fn blit(dst: &mut [u8], dst_w: usize, dst_h: usize, r: R, src: (usize, usize, &[u8])) {
    let (sw, sh, px) = src;
    if r.w <= 0 || r.h <= 0 || sw == 0 || sh == 0 {
        return;
    }
    let Some(img) = RgbImage::from_raw(sw as u32, sh as u32, px.to_vec()) else { return };
    let up = r.w as usize > sw;
    let filter = if up { FilterType::CatmullRom } else { FilterType::Triangle };
    let scaled = resize(&img, r.w as u32, r.h as u32, filter);
    for y in 0..r.h as usize {
        let dy = r.y as usize + y;
        if dy >= dst_h {
            break;
        }
        let x0 = r.x.max(0) as usize;
        let n = (r.w as usize).min(dst_w.saturating_sub(x0));
        let row = &scaled.as_raw()[y * r.w as usize * 3..(y * r.w as usize + n) * 3];
        let at = (dy * dst_w + x0) * 3;
        dst[at..at + n * 3].copy_from_slice(row);
    }
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Drawing: shapes through plotters, text recorded (drawn once the shapes are done).
struct Pen<'a, 'b> {
    area: &'a Area<'b>,
    /// Where `area`'s origin lies on the sheet.
    offset: (i32, i32),
    font: &'a Type,
    spans: Vec<Span>,
}

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

impl<'a, 'b> Pen<'a, 'b> {
    /// A pen for the sub-area `r` of this one (shapes clipped to it, coordinates relative).
    fn within<'c>(&self, sub: &'c Area<'b>, r: R) -> Pen<'c, 'b>
    where
        'a: 'c,
    {
        Pen {
            area: sub,
            offset: (self.offset.0 + r.x, self.offset.1 + r.y),
            font: self.font,
            spans: Vec::new(),
        }
    }

    fn width(&self, s: &str, size: f64) -> i32 {
        self.font.width(s, size).ceil() as i32
    }

    /// Text whose line box starts at `top`; returns its width.
    fn text(&mut self, x: i32, top: i32, size: f64, s: &str, c: RGBColor) -> Result<i32, String> {
        let width = self.width(s, size);
        self.spans.push(Span {
            x: (self.offset.0 + x) as f64,
            baseline: (self.offset.1 + top) as f64 + self.font.ascent(size),
            size,
            width: width as f64,
            text: s.to_string(),
            colour: [c.0, c.1, c.2],
            room: None,
        });
        Ok(width)
    }

    fn text_right(
        &mut self,
        right: i32,
        top: i32,
        size: f64,
        s: &str,
        c: RGBColor,
    ) -> Result<(), String> {
        let w = self.width(s, size);
        self.text(right - w, top, size, s, c).map(|_| ())
    }

    /// Text in `max` pixels: at `size` where it fits, else smaller (down to
    /// [`LEAST_SHRINK`] of it and never below [`LEAST_TEXT`], on the baseline it had), and
    /// only past that cut with an ellipsis; the span records the room it had.
    fn text_fit(
        &mut self,
        x: i32,
        top: i32,
        size: f64,
        s: &str,
        c: RGBColor,
        max: i32,
    ) -> Result<(), String> {
        let natural = self.width(s, size);
        let (size, top, t) = if natural <= max {
            (size, top, s.to_string())
        } else {
            let least = (size * LEAST_SHRINK).max(LEAST_TEXT).min(size);
            let k = max as f64 / natural as f64;
            let mut small = ((size * k * 4.0).floor() / 4.0).clamp(least, size);
            while small > least && self.width(s, small) > max {
                small = (small - 0.25).max(least);
            }
            // On the line's baseline, as the text beside it.
            let top = top + (self.font.ascent(size) - self.font.ascent(small)).round() as i32;
            if self.width(s, small) <= max {
                (small, top, s.to_string())
            } else {
                let mut t: String = s.to_string();
                while !t.is_empty() && self.width(&format!("{t}…"), small) > max {
                    t.pop();
                }
                (small, top, format!("{}…", t.trim_end()))
            }
        };
        self.text(x, top, size, &t, c)?;
        if let Some(span) = self.spans.last_mut() {
            span.room = Some(max as f64);
        }
        Ok(())
    }

    fn rect(
        &self,
        r: R,
        fill: Option<RGBColor>,
        stroke: Option<(RGBColor, u32)>,
    ) -> Result<(), String> {
        let corners = [(r.x, r.y), (r.x + r.w, r.y + r.h)];
        if let Some(f) = fill {
            self.area.draw(&Rectangle::new(corners, f.filled())).map_err(err)?;
        }
        if let Some((c, w)) = stroke {
            self.area.draw(&Rectangle::new(corners, c.stroke_width(w))).map_err(err)?;
        }
        Ok(())
    }

    fn path(&self, pts: Vec<(i32, i32)>, c: RGBAColor, w: u32) -> Result<(), String> {
        self.area.draw(&PathElement::new(pts, c.stroke_width(w))).map_err(err)
    }

    fn disc(
        &self,
        at: (i32, i32),
        r: i32,
        fill: RGBAColor,
        edge: RGBColor,
        w: u32,
    ) -> Result<(), String> {
        self.area.draw(&Circle::new(at, r, fill.filled())).map_err(err)?;
        self.area.draw(&Circle::new(at, r, edge.stroke_width(w))).map_err(err)
    }
}

/// How work `wi` of `b` was relit, in words.
fn method_words(b: &Board, wi: usize) -> String {
    let w = &b.works[wi];
    match w.method {
        Method::Moments => "moments (Eq. 3's sums over every texel of the map, exactly)".into(),
        Method::Lights => format!("lights (Eq. 3's sums over {} sampled lights)", w.count),
        Method::PerLight => match w.auto_de95 {
            Some(budget) => {
                let n = b.panels.iter().filter(|p| p.work == wi).map(|p| p.relit.lights_per_node);
                let (lo, hi) = (n.clone().min().unwrap_or(0), n.max().unwrap_or(0));
                let span = if lo == hi { format!("{lo}") } else { format!("{lo}–{hi}") };
                format!(
                    "per-light ({span} lights a map, as few as keep ΔE95 ≤ {budget} against \
                     reference; each evaluated per pixel)"
                )
            }
            None => format!("per-light ({} sampled lights, each evaluated per pixel)", w.count),
        },
        Method::HshSh => "hsh-sh (order-3 SH of the map through SH→HSH)".into(),
        Method::HshDirect => "hsh-direct (the map projected onto the HSH basis)".into(),
        Method::Reference => "reference (every texel a light, per pixel)".into(),
    }
}

fn range(v: impl Iterator<Item = f64>, fmt: impl Fn(f64) -> String) -> String {
    let v: Vec<f64> = v.filter(|x| x.is_finite()).collect();
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if v.is_empty() {
        "–".into()
    } else if (hi - lo).abs() <= 1e-9 * hi.abs().max(1.0) || fmt(lo) == fmt(hi) {
        fmt(lo)
    } else {
        format!("{}–{}", fmt(lo), fmt(hi))
    }
}

/// A limit set in lux as the board says it: "50.0 lx", or in US units with the lux it was
/// set in, "4.65 fc (50 lx)".
fn limit(u: Units, l: f64) -> String {
    match u {
        Units::Metric => format!("{} lx", lux(u, l)),
        Units::Us => u.limit(l),
    }
}

/// An illuminance in `u`'s unit, the number alone: whole from 100, else one decimal
/// (two below 10 fc, a tenth of a lux's precision kept).
fn lux(u: Units, v: f64) -> String {
    let v = u.illuminance(v);
    if v >= 100.0 {
        format!("{v:.0}")
    } else if u == Units::Us && v < 10.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.1}")
    }
}

fn verdict_colour(v: Verdict) -> RGBColor {
    match v {
        Verdict::Within => PASS,
        Verdict::Near => NEAR,
        Verdict::Over => FAIL,
    }
}

/// A sheet's title at the top margin from `x`, fitted beside `date`, which is set right at
/// `right`.
fn title_line(pen: &mut Pen, title: &str, date: &str, x: i32, right: i32) -> Result<(), String> {
    let room = right - x - pen.width(date, HEAD) - 60;
    pen.text_fit(x, MARGIN, TITLE, title, INK, room)?;
    pen.text_right(right, MARGIN + (TITLE - HEAD) as i32 / 2, HEAD, date, GREY)
}

/// The title block's line on how the panels' colours are shown.
pub(super) fn colour_words(a: Adaptation) -> String {
    match a {
        Adaptation::Visitor => "Colour: as a visitor sees it, each panel adapted to the light on its work as far as the eye adapts at that level (von Kries in CAT02, CIECAM02's degree of adaptation D)".into(),
        Adaptation::Full => "Colour: each panel fully adapted to the light on its work, its white shown white (von Kries in CAT02)".into(),
        Adaptation::None => "Colour: as a camera balanced for daylight (D65) records it, not adapted to the light (warm light shows warm)".into(),
    }
}

fn title_block(pen: &mut Pen, b: &Board, width: i32) -> Result<(), String> {
    let x = MARGIN;
    let right = width - MARGIN;
    let mut y = MARGIN;
    title_line(pen, &format!("{} — lighting board", b.scene_name), &b.date, x, right)?;
    y += line(TITLE);
    let u = b.units;
    let first = &b.panels[0].lux;
    let conservation = |l: &LuxReport| match (l.limit_lux, l.annual_limit_lux_hours) {
        (Some(lim), Some(h)) => format!(
            "CIE 157:2004 {} responsivity: {}, {}{} a year",
            crate::scene::lux::category_words(l.conservation),
            limit(u, lim),
            match u {
                Units::Metric => thousands(h),
                Units::Us =>
                    format!("{} fc·h ({} lx·h)", thousands(u.illuminance(h)), thousands(h)),
            },
            if u == Units::Us { "" } else { " lx·h" }
        ),
        _ => "no conservation limit".into(),
    };
    // A work as the title names it: its file, kind, size as it hangs, and its limits.
    let work_words = |wi: usize| {
        let w = &b.works[wi];
        let l = b.panels.iter().find(|p| p.work == wi).map_or(first, |p| &p.lux);
        format!(
            "{} ({}, {:.2} × {:.2} {}{}) · {}",
            w.name,
            w.desc,
            u.length(w.size_m.0),
            u.length(w.size_m.1),
            u.length_unit(),
            if w.hang.is_upright() { String::new() } else { format!(", {}", w.hang.describe()) },
            conservation(l)
        )
    };
    let n = b.panels.len();
    let panels = format!("{} {}", n, if n == 1 { "panel" } else { "panels" });
    let head = if b.works.len() > 1 {
        let (k, m) = (b.works.len(), n / b.works.len());
        let of = b.panels[0].artworks_lux.len();
        format!(
            "Scene {} · {panels}, a panel per work and preset: {} × {m} {}",
            b.scene_file,
            if of > k { format!("{k} of the scene's {of} works") } else { format!("{k} works") },
            if m == 1 { "preset" } else { "presets" },
        )
    } else {
        format!(
            "Scene {} · {panels} · artwork {}{}",
            b.scene_file,
            if b.panels[0].artworks_lux.len() > 1 {
                format!("'{}' of {}, ", first.artwork, b.panels[0].artworks_lux.len())
            } else {
                String::new()
            },
            work_words(0)
        )
    };
    pen.text_fit(x, y, BODY, &head, INK, right - x)?;
    y += line(BODY);
    if b.works.len() > 1 {
        for (wi, w) in b.works.iter().enumerate() {
            pen.text_fit(
                x,
                y,
                BODY,
                &format!("Artwork '{}': {}", w.id, work_words(wi)),
                INK,
                right - x,
            )?;
            y += line(BODY);
        }
    }
    let de = range(b.panels.iter().map(|p| p.error.de95), |v| format!("{v:.2}"));
    let rmse = range(b.panels.iter().map(|p| 100.0 * p.error.rel_rmse), |v| format!("{v:.2}"));
    pen.text_fit(
        x,
        y,
        BODY,
        &format!(
            "Relit by {} from {}×{} maps{} · error against reference (every texel a light) at the centre, {}-px grid: ΔE95 {de}, relative RMSE {rmse} %",
            {
                let words: Vec<String> = (0..b.works.len()).map(|wi| method_words(b, wi)).collect();
                if words.iter().all(|w| *w == words[0]) {
                    words[0].clone()
                } else {
                    let each = b.works.iter().zip(&words).map(|(w, m)| format!("'{}' {m}", w.id));
                    each.collect::<Vec<_>>().join("; ")
                }
            },
            b.map_height * 2,
            b.map_height,
            if b.bounce { " with one bounce" } else { ", direct light only" },
            ERROR_SIDE
        ),
        INK,
        right - x,
    )?;
    y += line(BODY);
    let exposure = match b.exposure {
        BoardExposure::Common(Some(l)) => format!(
            "Exposure: {} {} shows as the capture's level on every panel, so brightness differences show",
            lux(u, l),
            u.lux_unit()
        ),
        _ => "Exposure: each panel for its own centre (brightness differences hidden)".into(),
    };
    pen.text_fit(x, y, BODY, &exposure, GREY, right - x)?;
    y += line(BODY);
    pen.text_fit(x, y, BODY, &colour_words(b.adaptation), GREY, right - x)?;
    y += line(BODY);
    pen.text_fit(
        x,
        y,
        BODY,
        &format!(
            "Maps: the hemisphere in front of the artwork seen from its centre (normal in the middle, the rim 90° off), each tone-mapped to its own mean, dots the {} strongest lights{}",
            THUMBNAIL_LIGHTS,
            {
                let widths: Vec<f64> = b.works.iter().filter_map(|w| w.capture_width_deg).collect();
                let r = range(widths.iter().copied(), |w| format!("{w:.0}°"));
                if widths.is_empty() {
                    String::new()
                } else if b.works.len() == 1 {
                    format!(" merged at the capture's {r}")
                } else {
                    format!(" merged at each capture's width ({r})")
                }
            },
        ),
        GREY,
        right - x,
    )?;
    y += line(BODY);
    pen.text_fit(
        x,
        y,
        BODY,
        &format!(
            "{}: direct; table {}×{} at cell centres; min and max searched over the whole work; mean and uniformity on a {}×{} grid · annual: {}",
            if u == Units::Us { "Illuminance in foot-candles (files in lux)" } else { "Lux" },
            super::LUX_GRID.0,
            super::LUX_GRID.1,
            first.uniformity_grid[0],
            first.uniformity_grid[1],
            b.panels
                .iter()
                .map(|p| &p.lux.annual)
                .max_by_key(|a| a.daylight != "none")
                .map_or(String::new(), |a| a.method.clone())
        ),
        GREY,
        right - x,
    )?;
    y += line(BODY);
    for w in warnings(b) {
        pen.text_fit(x, y, BODY, &format!("Warning: {w}"), FAIL, right - x)?;
        y += line(BODY);
    }
    y += 12;
    pen.path(vec![(x, y), (right, y)], RULE.to_rgba(), 3)
}

fn plan(pen: &mut Pen, p: &Panel, u: Units, r: R) -> Result<(), String> {
    pen.rect(r, Some(RGBColor(248, 248, 250)), Some((RULE, 2)))?;
    let ((x0, z0), (x1, z1)) = p.plan.bounds;
    let m = 16.0;
    let s = ((r.w as f64 - 2.0 * m) / (x1 - x0).max(0.1))
        .min((r.h as f64 - 2.0 * m) / (z1 - z0).max(0.1));
    let ox = r.x as f64 + (r.w as f64 - s * (x1 - x0)) / 2.0;
    let oz = r.y as f64 + (r.h as f64 - s * (z1 - z0)) / 2.0;
    let to = |(x, z): (f64, f64)| {
        ((ox + (x - x0) * s).round() as i32, (oz + (z - z0) * s).round() as i32)
    };
    let grid = RGBColor(226, 226, 232).to_rgba();
    for a in u.grid_lines(x0, x1) {
        pen.path(vec![to((a, z0)), to((a, z1))], grid, 1)?;
    }
    for b in u.grid_lines(z0, z1) {
        pen.path(vec![to((x0, b)), to((x1, b))], grid, 1)?;
    }
    for poly in &p.plan.room {
        let mut pts: Vec<(i32, i32)> = poly.iter().map(|q| to(*q)).collect();
        pts.push(pts[0]);
        pen.path(pts, RGBColor(150, 150, 158).to_rgba(), 2)?;
    }
    for (_, (l, r)) in &p.plan.others {
        pen.path(vec![to(*l), to(*r)], GOLD.mix(0.35), 8)?;
    }
    pen.path(vec![to(p.plan.artwork.0), to(p.plan.artwork.1)], GOLD.to_rgba(), 10)?;
    // Labels keep clear of every symbol (the lamps, the works' bars) and of each other.
    let bar = |(a, b): ((f64, f64), (f64, f64))| {
        let (a, b) = (to(a), to(b));
        let (x, y) = (a.0.min(b.0) - 8, a.1.min(b.1) - 8);
        R { x, y, w: (a.0 - b.0).abs() + 16, h: (a.1 - b.1).abs() + 16 }
    };
    let mut placed: Vec<R> = p
        .plan
        .fixtures
        .iter()
        .filter_map(|f| match &f.shape {
            PlanShape::Track { at, .. } => {
                let (x, y) = to(*at);
                Some(R { x: x - 16, y: y - 16, w: 32, h: 32 })
            }
            _ => None,
        })
        .chain(std::iter::once(bar(p.plan.artwork)))
        .chain(p.plan.others.iter().map(|(_, f)| bar(*f)))
        .collect();
    for f in &p.plan.fixtures {
        let on = f.output > 0.0;
        let label = if on {
            format!("{} {:.0} %", f.id, 100.0 * f.output)
        } else {
            format!("{} off", f.id)
        };
        let colour = if on { INK } else { GREY };
        let at = match &f.shape {
            PlanShape::Track { at, aim_to } => {
                let (a, t) = (to(*at), to(*aim_to));
                if on {
                    pen.path(vec![a, t], LAMP.mix(0.9), 3)?;
                }
                let fill = if on {
                    LAMP.mix(0.35 + 0.65 * f.output.clamp(0.0, 1.0))
                } else {
                    WHITE.to_rgba()
                };
                pen.disc(a, 14, fill, if on { INK } else { GREY }, 2)?;
                Some(a)
            }
            PlanShape::Area { outline, sky } => {
                let pts: Vec<(i32, i32)> = outline.iter().map(|q| to(*q)).collect();
                let base = if *sky { SKY } else { LAMP };
                if on {
                    pen.area
                        .draw(&Polygon::new(pts.clone(), base.mix(0.45).filled()))
                        .map_err(err)?;
                }
                let mut ring = pts.clone();
                ring.push(pts[0]);
                pen.path(ring, if on { base.to_rgba() } else { GREY.to_rgba() }, 3)?;
                let n = pts.len().max(1) as i32;
                Some((
                    pts.iter().map(|q| q.0).sum::<i32>() / n,
                    pts.iter().map(|q| q.1).sum::<i32>() / n,
                ))
            }
            PlanShape::Distant => None,
        };
        if let Some(at) = at {
            let w = pen.width(&label, SMALL);
            let h = line(SMALL);
            let (x, y) = place_label(at, (w, h), r, &placed);
            let b = R { x, y, w, h };
            // Away from its lamp (crowded): a leader line from the lamp to the label.
            let near = (at.0.clamp(b.x, b.x + b.w), at.1.clamp(b.y, b.y + b.h));
            if (near.0 - at.0).pow(2) + (near.1 - at.1).pow(2) > 40 * 40 {
                pen.path(vec![at, near], GREY.mix(0.8), 2)?;
            }
            placed.push(b);
            pen.text(x, y, SMALL, &label, colour)?;
        }
    }
    // A scale bar a grid step long (1 m, or 2 ft).
    let (bx, by) = (r.x + 20, r.y + r.h - 24);
    let len = (s * u.grid_m()).round() as i32;
    pen.path(vec![(bx, by), (bx + len, by)], INK.to_rgba(), 4)?;
    pen.text(bx + len + 10, by - (SMALL * 0.55) as i32, SMALL, u.grid_words(), INK)?;
    Ok(())
}

fn overlaps(a: R, b: R) -> bool {
    a.x < b.x + b.w && b.x < a.x + a.w && a.y < b.y + b.h && b.y < a.y + a.h
}

/// Where a fixture's label of `size` goes: beside its symbol at `at`, clear of what is
/// placed (symbols, the labels before it) and inside the plan `r` where it can be (first of
/// right, left, above, below, then further out; [`plan`] draws a leader to a far one).
fn place_label(at: (i32, i32), size: (i32, i32), r: R, placed: &[R]) -> (i32, i32) {
    let (w, h) = size;
    let (x, y) = at;
    // Beside, then above and below, then stepping further out: the nearest free place.
    let mut candidates = vec![
        (x + 22, y - h / 2),
        (x - 22 - w, y - h / 2),
        (x - w / 2, y - 18 - h),
        (x - w / 2, y + 18),
    ];
    for k in 1..8 {
        for dy in [-(k * h), k * h] {
            candidates.push((x + 22, y - h / 2 + dy));
            candidates.push((x - 22 - w, y - h / 2 + dy));
        }
        candidates.push((x - w / 2, y - 18 - (k + 1) * h));
        candidates.push((x - w / 2, y + 18 + k * h));
    }
    let inside =
        |c: &(i32, i32)| c.0 >= r.x && c.0 + w <= r.x + r.w && c.1 >= r.y && c.1 + h <= r.y + r.h;
    candidates
        .iter()
        .find(|c| inside(c) && !placed.iter().any(|p| overlaps(*p, R { x: c.0, y: c.1, w, h })))
        .or_else(|| candidates.iter().find(|c| inside(c)))
        .copied()
        .unwrap_or(candidates[0])
}

fn dots(pen: &mut Pen, p: &Panel, r: R) -> Result<(), String> {
    let lum: Vec<f64> = p.lights.iter().map(|l| crate::envmap::luminance(l.rgb)).collect();
    let top = lum.iter().copied().fold(0.0, f64::max);
    if top <= 0.0 {
        return Ok(());
    }
    for (l, y) in p.lights.iter().zip(&lum) {
        // The thumbnail is the front hemisphere, the normal in the middle.
        let Some((vx, vy)) = p.view.project(l.direction) else { continue };
        let at = (
            r.x + ((vx + 1.0) * 0.5 * r.w as f64) as i32,
            r.y + ((1.0 - vy) * 0.5 * r.h as f64) as i32,
        );
        let rad = 4 + (10.0 * (y / top).sqrt()).round() as i32;
        pen.disc(at, rad, RGBColor(230, 30, 30).to_rgba(), BLACK, 2)?;
    }
    Ok(())
}

fn figures(pen: &mut Pen, b: &Board, p: &Panel, x: i32, mut y: i32, w: i32) -> Result<(), String> {
    let l = &p.lux;
    let u = b.units;
    let (lx, xh) = (u.lux_unit(), u.exposure_unit());
    let verdict = l.verdict();
    let vc = verdict_colour(verdict);
    let value_x = x + (w as f64 * 0.3) as i32;
    let value_w = x + w - value_x;
    let annual = match l.annual_limit_lux_hours {
        Some(h) => format!(
            "{} of {} {xh} a year ({:.0} %)",
            thousands(u.illuminance(l.annual_lux_hours)),
            thousands(u.illuminance(h)),
            100.0 * l.annual_lux_hours / h
        ),
        None => format!("{} {xh} a year (no limit)", thousands(u.illuminance(l.annual_lux_hours))),
    };
    let peak = match l.limit_lux {
        Some(lim) => format!("max {} of {}", lux(u, l.max_lux), limit(u, lim)),
        None => format!("max {} {lx} (no limit)", lux(u, l.max_lux)),
    };
    let lit: Vec<_> = l.per_fixture.iter().filter(|f| f.lit).collect();
    let unstated = |n: usize| match n {
        0 => String::new(),
        n => format!(" ({n} unstated)"),
    };
    let quality = format!(
        "UV {} {} µW/lm{} · Ra {} {}{}",
        if l.uv_passes { "within" } else { "above" },
        crate::scene::lux::figure(l.uv_limit_uw_per_lm),
        unstated(lit.iter().filter(|f| f.uv_uw_per_lm.is_none()).count()),
        if l.cri_passes { "at least" } else { "below" },
        crate::scene::lux::figure(l.cri_floor_ra),
        unstated(lit.iter().filter(|f| !f.daylight && f.cri_ra.is_none()).count()),
    );
    let watts = |w: f64| if w < 10.0 { format!("{w:.1} W") } else { format!("{w:.0} W") };
    let power = if p.power_known {
        watts(p.power_w)
    } else if p.power_w > 0.0 {
        format!("{} where stated", watts(p.power_w))
    } else {
        "power not stated".into()
    };
    let centre = if b.bounce {
        format!(
            "{} {lx} direct · {} {lx} by the map, bounce in",
            lux(u, l.center_lux),
            lux(u, p.centre_map_lux)
        )
    } else {
        format!("{} {lx}", lux(u, l.center_lux))
    };
    let mut rows: Vec<(&str, String, RGBColor)> = vec![
        ("Centre", centre, INK),
        (
            "Min, max",
            format!(
                "{}, {} {lx} anywhere on the work (mean {})",
                lux(u, l.min_lux),
                lux(u, l.max_lux),
                lux(u, l.mean_lux)
            ),
            INK,
        ),
        (
            "Uniformity",
            format!(
                "{:.2} min/mean · {:.2} min/max ({}×{} grid)",
                l.uniformity_min_mean,
                l.uniformity_min_max,
                l.uniformity_grid[0],
                l.uniformity_grid[1]
            ),
            INK,
        ),
        ("Annual", annual, vc),
        (
            "Limit",
            format!(
                "{peak} · {}{}",
                verdict.words(),
                if l.uv_passes { "" } else { " (UV above its limit)" }
            ),
            vc,
        ),
        ("UV, colour", quality, if l.uv_passes && l.cri_passes { INK } else { FAIL }),
        ("Fixtures", format!("{} of {} on · {power}", p.fixtures_on, p.fixtures), INK),
        (
            "Method error",
            format!(
                "ΔE95 {:.2} · RMSE {:.2} % · brightness {:.1} %",
                p.error.de95,
                100.0 * p.error.rel_rmse,
                100.0 * p.error.brightness_ratio
            ),
            INK,
        ),
        (
            "Shown at",
            format!(
                "{} {lx} · {}×{} grid · {}",
                lux(u, p.exposure_lux),
                p.grid,
                p.grid,
                p.cat.brief()
            ),
            GREY,
        ),
    ];
    if b.panels.iter().any(|p| p.artworks_lux.len() > 1) {
        rows.push(other_works(p, u));
    }
    if b.panels.iter().any(|p| !p.surfaces.is_empty()) {
        // The means here; each surface's range and uniformity under its field below.
        let text: Vec<String> =
            p.surfaces.iter().map(|s| format!("{} {} {lx}", s.name, lux(u, s.mean_lux))).collect();
        rows.push(("Surfaces, mean", text.join(" · "), INK));
    }
    for (label, value, colour) in rows {
        pen.text(x, y, BODY, label, GREY)?;
        pen.text_fit(value_x, y, BODY, &value, colour, value_w)?;
        y += line(BODY);
    }
    Ok(())
}

/// The figure row of the works a panel does not show: each one's peak, "near" or "OVER"
/// where it is near or past its limit, the row amber or red by the worst.
fn other_works(p: &Panel, u: Units) -> (&'static str, String, RGBColor) {
    let shown = &p.lux.artwork;
    let others: Vec<&crate::scene::lux::ArtworkLux> =
        p.artworks_lux.iter().filter(|a| &a.id != shown).collect();
    let worst = others.iter().map(|a| a.lux.verdict()).max_by_key(|v| match v {
        Verdict::Within => 0,
        Verdict::Near => 1,
        Verdict::Over => 2,
    });
    // Each work's peak, its verdict said only where it is not within (the row's colour
    // is the worst's).
    let text: Vec<String> = others
        .iter()
        .map(|a| {
            let short = match a.lux.verdict() {
                Verdict::Within => "",
                Verdict::Near => " near",
                Verdict::Over => " OVER",
            };
            format!("{} {} {}{short}", a.id, lux(u, a.lux.max_lux), u.lux_unit())
        })
        .collect();
    let colour = match worst {
        Some(Verdict::Over) => FAIL,
        Some(Verdict::Near) => NEAR,
        _ => INK,
    };
    ("Others, max", text.join(" · "), colour)
}

/// The lux grid over the artwork as a table, rows from the top, each cell coloured from
/// white (dark) through yellow at the category's limit to red at twice it.
/// The panel's lux grid in false colour, turned and mirrored as the picture beside it is
/// (`hang`): its cells where they lie on the work as it hangs.
fn lux_grid(pen: &mut Pen, p: &Panel, hang: Hang, u: Units, r: R) -> Result<(), String> {
    let l = &p.lux;
    let (gc, gr) = (l.grid_cols.max(1), l.grid_rows.max(1));
    let values = if l.grid_lux.len() == gc * gr {
        hang.apply(&l.grid_lux, 1, gc, gr)
    } else {
        l.grid_lux.clone()
    };
    let (gc, gr) = hang.size(gc, gr);
    let (cols, rows) = (gc as i32, gr as i32);
    let caption = line(SMALL);
    pen.text(
        r.x,
        r.y,
        SMALL,
        &format!(
            "{} over the artwork ({cols}×{rows}, direct), rows from the top",
            if u == Units::Us { "Foot-candles" } else { "Lux" }
        ),
        GREY,
    )?;
    let scale = l.limit_lux.unwrap_or(l.max_lux.max(1e-9));
    let (cw, ch) = (r.w / cols, (r.h - caption) / rows);
    for (i, v) in values.iter().enumerate() {
        let (c, k) = (i as i32 % cols, i as i32 / cols);
        let t = (v / scale).clamp(0.0, 2.0);
        let fill = if t <= 1.0 {
            RGBColor(255, 255, (255.0 * (1.0 - 0.75 * t)) as u8)
        } else {
            RGBColor(255, (255.0 * (2.0 - t).max(0.25)) as u8, 64)
        };
        let cell = R { x: r.x + c * cw, y: r.y + caption + k * ch, w: cw, h: ch };
        pen.rect(cell, Some(fill), Some((RULE, 2)))?;
        let s = lux(u, *v);
        let tw = pen.width(&s, BODY);
        pen.text(cell.x + (cw - tw) / 2, cell.y + (ch - line(BODY)) / 2 + 4, BODY, &s, INK)?;
    }
    Ok(())
}

fn header(pen: &mut Pen, p: &Panel, label: &str, x: i32, y: i32, w: i32) -> Result<(), String> {
    let verdict = p.lux.verdict();
    let badge = match verdict {
        Verdict::Within => "PASS",
        Verdict::Near => "PASS · near limit",
        Verdict::Over => "FAIL",
    };
    let bw = pen.width(badge, BODY) + 36;
    let bh = line(BODY) + 4;
    let bx = x + w - bw;
    let by = y + (line(HEAD) - bh) / 2;
    pen.rect(R { x: bx, y: by, w: bw, h: bh }, Some(verdict_colour(verdict)), None)?;
    pen.text(bx + 18, by + 4 + (line(BODY) - BODY as i32) / 2 - 4, BODY, badge, WHITE)?;
    pen.text_fit(x, y, HEAD, label, INK, w - bw - 24)
}

/// The sheet's grid of panel cells.
struct Cells {
    cols: i32,
    width: i32,
    height: i32,
    cell_w: i32,
    cell_h: i32,
}

/// The cells of `n` panels in `columns` (asked, or [`columns_for`]'s) on a `page` whose
/// title block is `title` pixels high: the page, widened or lengthened where the cells'
/// least size asks it.
fn cells(page: (usize, usize), n: usize, columns: Option<usize>, title: i32) -> Cells {
    let cols = columns_for(n, columns) as i32;
    let rows = (n.max(1) as i32 + cols - 1) / cols;
    let width = (page.0 as i32).max(2 * MARGIN + cols * MIN_CELL.0 + (cols - 1) * GAP);
    let avail = page.1 as i32 - 2 * MARGIN - title - (rows - 1) * GAP;
    let cell_h = (avail / rows).max(MIN_CELL.1);
    let height = (2 * MARGIN + title + rows * cell_h + (rows - 1) * GAP).max(page.1 as i32);
    let cell_w = (width - 2 * MARGIN - (cols - 1) * GAP) / cols;
    Cells { cols, width, height, cell_w, cell_h }
}

/// The most pixels (across, down) a panel's artwork of `aspect` (height over width) is
/// drawn into on a board of `n` panels: [`layout_panel`]'s in [`render`]'s cell with no
/// title block (the cells are no taller with one) — what the board's lighting need not
/// exceed.
pub(super) fn artwork_room(
    page: (usize, usize),
    n: usize,
    columns: Option<usize>,
    aspect: f64,
    extra: usize,
) -> (usize, usize) {
    let c = cells(page, n, columns, 0);
    let cell = R { x: 0, y: 0, w: c.cell_w, h: c.cell_h };
    let a = layout_panel(cell, aspect, FIGURE_ROWS + extra).artwork;
    (a.w.max(1) as usize, a.h.max(1) as usize)
}

/// Lay out and draw the board.
pub fn render(b: &Board) -> Result<Sheet, String> {
    let font = Type::new()?;
    let n = b.panels.len();
    if n == 0 {
        return Err("no panels".into());
    }
    let title = title_height(b);
    let figure_rows = figure_rows(b);
    let surfaces_h = surfaces_height(b, cells(b.page, n, b.columns, 0).width);
    let Cells { cols, width, height, cell_w, cell_h } =
        cells(b.page, n, b.columns, title + schedule_height(b) + surfaces_h);
    let panels_bottom = {
        let rows = (n as i32 + cols - 1) / cols;
        MARGIN + title + rows * cell_h + (rows - 1) * GAP
    };
    let surfaces_top = panels_bottom + schedule_height(b) + GAP;
    let (wu, hu) = (width as usize, height as usize);
    let mut rgb = vec![255u8; wu * hu * 3];
    let layouts: Vec<PanelLayout> = b
        .panels
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let (c, r) = (i as i32 % cols, i as i32 / cols);
            let cell = R {
                x: MARGIN + c * (cell_w + GAP),
                y: MARGIN + title + r * (cell_h + GAP),
                w: cell_w,
                h: cell_h,
            };
            layout_panel(cell, p.relit.height as f64 / p.relit.width.max(1) as f64, figure_rows)
        })
        .collect();
    for (p, l) in b.panels.iter().zip(&layouts) {
        let (aw, ah) = (l.artwork.w.max(0) as usize, l.artwork.h.max(0) as usize);
        let img = p.image_rgb_sized(b.work(p).capture_lux, aw, ah);
        blit(&mut rgb, wu, hu, l.artwork, (aw, ah, &img));
        let (mw, mh, map) = &p.map_plot;
        blit(&mut rgb, wu, hu, l.env, (*mw, *mh, map));
    }
    if surfaces_h > 0 {
        for (k, (_, scale, step, fields)) in
            surface_fields(b, surfaces_top, width).into_iter().enumerate()
        {
            for (p, r) in preset_panels(b).zip(&fields) {
                if let Some(s) = p.surfaces.get(k) {
                    let field =
                        isolux::field_rgb_stepped(s, r.w as usize, r.h as usize, scale, step);
                    blit(&mut rgb, wu, hu, *r, (r.w as usize, r.h as usize, &field));
                }
            }
        }
    }
    let spans = {
        let area =
            BitMapBackend::with_buffer(&mut rgb, (width as u32, height as u32)).into_drawing_area();
        let mut pen = Pen { area: &area, offset: (0, 0), font: &font, spans: Vec::new() };
        title_block(&mut pen, b, width)?;
        if schedule_on_own_sheet(b) {
            let words = format!(
                "Luminaire schedule: {} fixtures, on a sheet of its own after this one",
                b.schedule.len()
            );
            pen.text_fit(MARGIN, panels_bottom + GAP, HEAD, &words, INK, width - 2 * MARGIN)?;
        } else if !b.schedule.is_empty() {
            schedule_table(&mut pen, b, MARGIN, panels_bottom + GAP, width - 2 * MARGIN)?;
        }
        if surfaces_h > 0 {
            surfaces_captions(&mut pen, b, surfaces_top, width)?;
        }
        for (p, l) in b.panels.iter().zip(&layouts) {
            let c = l.cell;
            pen.rect(c, None, Some((RULE, 3)))?;
            let (x, w) = (c.x + PAD, c.w - 2 * PAD);
            header(&mut pen, p, &b.panel_label(p), x, l.header_y, w)?;
            pen.rect(l.artwork, None, Some((RULE, 2)))?;
            // One caption for the pair, from the view's left edge to the panel's: the
            // thumbnails may be narrower than their words.
            let caption = format!("Seen from the centre · plan, {} grid", b.units.grid_words());
            let room = c.x + c.w - PAD - l.env.x;
            pen.text_fit(l.env.x, l.caption_y, SMALL, &caption, GREY, room)?;
            dots(&mut pen, p, l.env)?;
            pen.rect(l.env, None, Some((RULE, 2)))?;
            let sub = area.clone().shrink((l.plan.x, l.plan.y), (l.plan.w as u32, l.plan.h as u32));
            let mut within = pen.within(&sub, l.plan);
            plan(&mut within, p, b.units, R { x: 0, y: 0, w: l.plan.w, h: l.plan.h })?;
            let spans = within.spans;
            pen.spans.extend(spans);
            figures(&mut pen, b, p, l.figures_x, l.figures_y, l.figures_w)?;
            if let Some(g) = l.lux_grid {
                lux_grid(&mut pen, p, b.work(p).hang, b.units, g)?;
            }
        }
        area.present().map_err(err)?;
        pen.spans
    };
    let panels = layouts
        .iter()
        .map(|l| PanelRects {
            panel: l.cell.px(),
            image: l.artwork.px(),
            lux_table: l.lux_grid.map(R::px),
        })
        .collect();
    for s in &spans {
        font.draw(&mut rgb, wu, hu, s.x, s.baseline, s.size, &s.text, s.colour);
    }
    Ok(Sheet { width: wu, height: hu, rgb, spans, panels })
}

/// The luminaire schedule on a sheet of its own, where it is too long for the board
/// ([`schedule_on_own_sheet`]; else `None`): a title naming the scene, the date and the
/// presets, then the table, on a page of the board's size (longer where the table needs).
pub fn render_schedule(b: &Board) -> Result<Option<Sheet>, String> {
    if !schedule_on_own_sheet(b) {
        return Ok(None);
    }
    let font = Type::new()?;
    let width = (b.page.0 as i32).max(2 * MARGIN + MIN_CELL.0);
    let table = schedule_table_height(b);
    let height = (b.page.1 as i32).max(2 * MARGIN + line(TITLE) + line(BODY) + table);
    let (wu, hu) = (width as usize, height as usize);
    let mut rgb = vec![255u8; wu * hu * 3];
    let spans = {
        let area =
            BitMapBackend::with_buffer(&mut rgb, (width as u32, height as u32)).into_drawing_area();
        let mut pen = Pen { area: &area, offset: (0, 0), font: &font, spans: Vec::new() };
        let (x, right) = (MARGIN, width - MARGIN);
        let mut y = MARGIN;
        title_line(&mut pen, &format!("{} — luminaire schedule", b.scene_name), &b.date, x, right)?;
        y += line(TITLE);
        let presets: Vec<String> = preset_panels(b).map(|p| p.label()).collect();
        let words = format!(
            "Scene {} · {} fixtures · their state in each preset of the board: {} · sheet 2 of 2",
            b.scene_file,
            b.schedule.len(),
            presets.join(", ")
        );
        pen.text_fit(x, y, BODY, &words, GREY, right - x)?;
        y += line(BODY);
        schedule_table(&mut pen, b, x, y + GAP / 2, right - x)?;
        area.present().map_err(err)?;
        pen.spans
    };
    for s in &spans {
        font.draw(&mut rgb, wu, hu, s.x, s.baseline, s.size, &s.text, s.colour);
    }
    Ok(Some(Sheet { width: wu, height: hu, rgb, spans, panels: Vec::new() }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_label_goes_beside_its_lamp_and_clear_of_every_symbol() {
        let plan = R { x: 0, y: 0, w: 600, h: 400 };
        let (w, h) = (120, 40);
        // Free: just right of the lamp.
        assert_eq!(place_label((100, 200), (w, h), plan, &[]), (122, 180));
        // Against the right edge: to its left.
        assert_eq!(place_label((560, 200), (w, h), plan, &[]), (560 - 22 - w, 180));
        // A work's bar right of the lamp and a label left of it: above, clear of both.
        let bar = R { x: 110, y: 150, w: 300, h: 100 };
        let left = R { x: 0, y: 170, w: 90, h: 60 };
        let (x, y) = place_label((100, 200), (w, h), plan, &[bar, left]);
        let got = R { x, y, w, h };
        assert!(!overlaps(got, bar) && !overlaps(got, left), "{x}, {y}");
        assert!((x + w / 2 - 100).abs() <= 1 && y + h <= 200 - 18, "above the lamp: {x}, {y}");
    }

    #[test]
    fn columns_fill_rows_evenly() {
        assert_eq!(columns_for(1, None), 1);
        assert_eq!(columns_for(4, None), 4);
        assert_eq!(columns_for(5, None), 3);
        assert_eq!(columns_for(8, None), 4);
        assert_eq!(columns_for(9, None), 3);
        assert_eq!(columns_for(3, Some(7)), 3);
        assert_eq!(columns_for(6, Some(2)), 2);
    }

    #[test]
    fn panel_layouts_stay_in_their_cell() {
        let cells = [
            R { x: 0, y: 0, w: 1100, h: 2900 },
            R { x: 50, y: 80, w: 2300, h: 2900 },
            R { x: 0, y: 0, w: 1100, h: 1500 },
            R { x: 0, y: 0, w: 900, h: 1500 },
            R { x: 120, y: 600, w: 4721, h: 2500 }, // one panel on A3: figures beside
        ];
        for cell in cells {
            for a in [0.5, 1.0, 1.6] {
                let l = layout_panel(cell, a, FIGURE_ROWS + 2);
                for r in
                    [Some(l.artwork), Some(l.env), Some(l.plan), l.lux_grid].into_iter().flatten()
                {
                    assert!(r.x >= cell.x && r.x + r.w <= cell.x + cell.w, "{cell:?} {a}: {r:?}");
                    assert!(
                        r.y >= cell.y && r.y + r.h <= cell.y + cell.h && r.w > 0 && r.h > 0,
                        "{cell:?} {a}: {r:?}"
                    );
                }
                assert!(!overlaps(l.env, l.plan) && !overlaps(l.artwork, l.env));
                assert!(l.lux_grid.is_some(), "{cell:?} {a}: the lux table kept");
                let figures = R {
                    x: l.figures_x,
                    y: l.figures_y,
                    w: l.figures_w,
                    h: (FIGURE_ROWS + 2) as i32 * line(BODY),
                };
                for r in [l.artwork, l.env, l.plan] {
                    assert!(!overlaps(r, figures), "{cell:?} {a}: a picture under the figures");
                }
                let bottom = l.figures_y + (FIGURE_ROWS + 2) as i32 * line(BODY);
                assert!(bottom <= cell.y + cell.h, "{cell:?} {a}: figures end at {bottom}");
            }
        }
    }
}

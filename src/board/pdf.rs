//! The board as PDF: a page per sheet (the board, then the schedule where it has a sheet of
//! its own), each the size of the sheet at 300 dpi (A3 landscape by default)
//! holding the drawn sheet as a deflated RGB image, with every line of text again as
//! invisible Helvetica over it, so the figures can be searched and copied.

use miniz_oxide::deflate::{compress_to_vec_zlib, CompressionLevel};
use pdf_writer::types::TextRenderingMode;
use pdf_writer::{Content, Date, Filter, Finish, Name, Pdf, Rect, Ref, Str, TextStr};

use super::draw::Sheet;
use super::DPI;

/// Points per sheet pixel.
const PT: f64 = 72.0 / DPI;
/// Helvetica's mean advance over the em, to stretch the invisible text to the drawn width.
const HELVETICA_ADVANCE: f64 = 0.52;

/// WinAnsi bytes of `s` (what the standard fonts read); characters outside it become a
/// near letter or '?'.
fn win_ansi(s: &str) -> Vec<u8> {
    s.chars()
        .map(|c| match c {
            ' '..='~' => c as u8,
            '\u{a0}'..='\u{ff}' => c as u32 as u8,
            '–' => 0x96,
            '—' => 0x97,
            '…' => 0x85,
            '‘' => 0x91,
            '’' => 0x92,
            '“' => 0x93,
            '”' => 0x94,
            'Δ' => b'D',
            _ => b'?',
        })
        .collect()
}

/// `2026-12-12 20:31 UTC` as a PDF date (UTC), where it parses.
fn pdf_date(date: &str) -> Option<Date> {
    let num = |a: usize, b: usize| date.get(a..b)?.parse::<u16>().ok();
    Some(
        Date::new(num(0, 4)?)
            .month(num(5, 7)? as u8)
            .day(num(8, 10)? as u8)
            .hour(num(11, 13)? as u8)
            .minute(num(14, 16)? as u8)
            .utc_offset_hour(0),
    )
}

/// The sheets as a PDF of a page each, in order.
pub fn pdf_bytes(sheets: &[&Sheet], title: &str, date: &str) -> Vec<u8> {
    let mut pdf = Pdf::new();
    let (catalog, tree, font, info) = (Ref::new(1), Ref::new(2), Ref::new(3), Ref::new(4));
    // Each page: its page, image and content objects.
    let refs: Vec<(Ref, Ref, Ref)> = (0..sheets.len() as i32)
        .map(|i| (Ref::new(5 + 3 * i), Ref::new(6 + 3 * i), Ref::new(7 + 3 * i)))
        .collect();
    pdf.catalog(catalog).pages(tree);
    pdf.pages(tree).kids(refs.iter().map(|r| r.0)).count(sheets.len() as i32);
    pdf.type1_font(font)
        .base_font(Name(b"Helvetica"))
        .encoding_predefined(Name(b"WinAnsiEncoding"));
    for (sheet, &(page, image, content)) in sheets.iter().zip(&refs) {
        let (w, h) = ((sheet.width as f64 * PT) as f32, (sheet.height as f64 * PT) as f32);
        let mut p = pdf.page(page);
        p.media_box(Rect::new(0.0, 0.0, w, h));
        p.parent(tree);
        p.contents(content);
        let mut resources = p.resources();
        resources.x_objects().pair(Name(b"Board"), image);
        resources.fonts().pair(Name(b"F1"), font);
        resources.finish();
        p.finish();

        let deflated = compress_to_vec_zlib(&sheet.rgb, CompressionLevel::DefaultLevel as u8);
        let mut img = pdf.image_xobject(image, &deflated);
        img.filter(Filter::FlateDecode);
        img.width(sheet.width as i32);
        img.height(sheet.height as i32);
        img.color_space().device_rgb();
        img.bits_per_component(8);
        img.finish();

        let mut c = Content::new();
        c.save_state();
        c.transform([w, 0.0, 0.0, h, 0.0, 0.0]);
        c.x_object(Name(b"Board"));
        c.restore_state();
        c.begin_text();
        c.set_text_rendering_mode(TextRenderingMode::Invisible);
        for s in &sheet.spans {
            let size = (s.size * PT) as f32;
            let chars = s.text.chars().count().max(1) as f64;
            let natural = chars * HELVETICA_ADVANCE * s.size;
            let stretch =
                if natural > 0.0 { (100.0 * s.width / natural).clamp(20.0, 500.0) } else { 100.0 };
            c.set_font(Name(b"F1"), size);
            c.set_horizontal_scaling(stretch as f32);
            let (x, y) = ((s.x * PT) as f32, h - (s.baseline * PT) as f32);
            c.set_text_matrix([1.0, 0.0, 0.0, 1.0, x, y]);
            c.show(Str(&win_ansi(&s.text)));
        }
        c.end_text();
        pdf.stream(content, &c.finish());
    }

    let mut meta = pdf.document_info(info);
    meta.title(TextStr(title));
    meta.creator(TextStr("Vitrine"));
    if let Some(d) = pdf_date(date) {
        meta.creation_date(d);
    }
    meta.finish();
    pdf.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn board_text_maps_to_win_ansi() {
        assert_eq!(win_ansi("48.2 lx · 3×3 — ΔE95"), b"48.2 lx \xb7 3\xd73 \x97 DE95".to_vec());
        assert_eq!(win_ansi("→"), b"?".to_vec());
    }

    #[test]
    fn board_dates_become_pdf_dates() {
        assert!(pdf_date("2026-12-12 20:31 UTC").is_some());
        assert!(pdf_date("today").is_none());
    }
}

//! EULUMDAT photometric files (`.ldt`): the 1990 format and EULUMDAT/2 (1998), read into
//! the same type C distribution as an IES file ([`Ies`]), so every caller of one reads
//! the other.
//!
//! Layout, one field a line: 1 company / format identification; 2 type indicator Ityp
//! (0–3); 3 symmetry indicator Isym (0 none, 1 about the vertical axis, 2 about the C0–C180
//! plane, 3 about the C90–C270 plane, 4 about both); 4 Mc, the number of C-planes over 0..360°;
//! 5 Dc, their spacing; 6 Ng, the number of intensities in each C-plane; 7 Dg, their
//! spacing; 8 measurement report; 9 luminaire name; 10 luminaire number; 11 file name;
//! 12 date / user; 13–15 luminaire length (or diameter), width (0: round), height, mm;
//! 16–18 the luminous area's length, width and height at C0; 19–21 its height at C90, C180,
//! C270; 22 downward flux fraction, %; 23 light output ratio, %; 24 conversion factor for
//! the intensities; 25 tilt during measurement; 26 the number n of lamp sets, then for each
//! set six lines: number of lamps (negative in EULUMDAT/2 for absolute photometry, when the
//! flux line holds the luminaire's flux), lamp type, total flux (lm), colour appearance or
//! CCT, colour rendering group or Ra, wattage with ballast (W); then 10 direct ratios, the
//! Mc C-angles, the Ng G-angles (γ from nadir, the luminaire's axis, as IES type C θ), and
//! the intensities in cd per 1000 lm, C-plane by C-plane, of the planes Isym keeps:
//! all Mc (Isym 0), the first (1), C0..C180 (2), C270 through C0 to C90 (3), C0..C90 (4).
//!
//! Intensity in candela is `value · flux of the first lamp set / 1000 · conversion
//! factor` (a conversion factor of 0, which some writers leave, counts as 1). Both decimal
//! separators are read ("0.5" and "0,5"), as are CRLF line ends, a byte-order mark and
//! several numbers on one line in the tables. Isym 3 has no IES counterpart: it is
//! unfolded into a full 0..360° table by its mirror, I(C) = I(180° − C).

use crate::rti::error::ParseError;
use crate::scene::ies::{digest, scaled_table, FileVersion, Ies, Symmetry};

/// The most C-planes (721 at ½° steps) or γ angles (361) EULUMDAT/2 allows; more is a
/// damaged file, not a luminaire.
const MAX_C: usize = 721;
const MAX_G: usize = 361;

/// The lines of the file with their numbers, for errors.
struct Lines<'a> {
    lines: Vec<&'a str>,
    next: usize,
}

impl<'a> Lines<'a> {
    fn text(&mut self, what: &str) -> Result<(usize, &'a str), ParseError> {
        let n = self.next;
        let Some(line) = self.lines.get(n) else {
            return Err(ParseError::new(
                format!("line {} ({what})", n + 1),
                "the file ends early: a EULUMDAT header has 26 lines, then six a lamp set \
                 (truncated, or not a EULUMDAT file)",
            ));
        };
        self.next += 1;
        Ok((n + 1, line.trim()))
    }

    fn number(&mut self, what: &str) -> Result<f64, ParseError> {
        let (n, t) = self.text(what)?;
        // A line may carry a comment or unit after the number ("24 ", "3000 K"): the
        // first word is the value.
        let word = t.split_whitespace().next().unwrap_or("");
        number(word).ok_or_else(|| {
            ParseError::new(
                format!("line {n} ({what})"),
                format!("'{}' is not a number", quoted(t)),
            )
        })
    }

    fn whole(&mut self, what: &str, lo: i64, hi: i64) -> Result<i64, ParseError> {
        let line = self.next + 1;
        let v = self.number(what)?;
        if v.fract() != 0.0 || v < lo as f64 || v > hi as f64 {
            return Err(ParseError::new(
                format!("line {line} ({what})"),
                format!("{v} must be a whole number from {lo} to {hi}"),
            ));
        }
        Ok(v as i64)
    }
}

/// A line or word quoted in an error: at most 40 characters, control characters escaped,
/// so that the error stays one short line whatever the file holds.
fn quoted(t: &str) -> String {
    let mut q: String = t.chars().take(40).collect::<String>().escape_debug().collect();
    if t.chars().count() > 40 {
        q.push('…');
    }
    q
}

/// A finite number with '.' or ',' as its decimal separator.
fn number(word: &str) -> Option<f64> {
    let v: f64 = word.parse().ok().or_else(|| word.replace(',', ".").parse().ok())?;
    v.is_finite().then_some(v)
}

/// The first number of a text ("3000K", "warm white 2700", "3000 K" give 3000), if any.
fn leading_number(text: &str) -> Option<f64> {
    let start = text.find(|c: char| c.is_ascii_digit())?;
    let digits: String =
        text[start..].chars().take_while(|c| c.is_ascii_digit() || *c == '.').collect();
    digits.parse().ok()
}

/// Parse the text of a EULUMDAT file.
pub fn parse(text: &str) -> Result<Ies, ParseError> {
    let body = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut l = Lines { lines: body.lines().collect(), next: 0 };
    let (_, company) = l.text("company identification")?;
    // Ityp (point, linear, other) does not change how the table reads.
    l.whole("type indicator Ityp", 0, 3)?;
    let isym = l.whole("symmetry indicator Isym", 0, 4)?;
    let mc = l.whole("number of C-planes Mc", 1, MAX_C as i64)? as usize;
    let _dc = l.number("distance between C-planes Dc")?;
    let ng = l.whole("number of intensities per C-plane Ng", 1, MAX_G as i64)? as usize;
    let _dg = l.number("distance between intensities Dg")?;
    let mut keywords = vec![("MANUFAC".to_string(), company.to_string())];
    for (key, what) in [
        ("TEST", "measurement report number"),
        ("LUMINAIRE", "luminaire name"),
        ("LUMCAT", "luminaire number"),
        ("_FILENAME", "file name"),
        ("DATE", "date / user"),
    ] {
        let (_, t) = l.text(what)?;
        if !t.is_empty() {
            keywords.push((key.to_string(), t.to_string()));
        }
    }
    let mut dims = [0.0; 9];
    for (d, what) in dims.iter_mut().zip([
        "length of the luminaire",
        "width of the luminaire",
        "height of the luminaire",
        "length of the luminous area",
        "width of the luminous area",
        "height of the luminous area at C0",
        "height of the luminous area at C90",
        "height of the luminous area at C180",
        "height of the luminous area at C270",
    ]) {
        *d = l.number(&format!("{what}, mm"))?;
    }
    let _dff = l.number("downward flux fraction, %")?;
    let _lorl = l.number("light output ratio, %")?;
    let conversion_line = l.next + 1;
    let conversion = l.number("conversion factor for luminous intensities")?;
    let _tilt = l.number("tilt of the luminaire during measurement")?;
    let sets = l.whole("number of lamp sets", 1, 1000)? as usize;
    let mut first = None;
    for s in 0..sets {
        let n_line = l.next + 1;
        let n = l.number(&format!("number of lamps of set {}", s + 1))?;
        let (_, lamp_type) = l.text(&format!("type of lamps of set {}", s + 1))?;
        let flux_line = l.next + 1;
        let flux = l.number(&format!("total luminous flux of set {}, lm", s + 1))?;
        let (_, colour) = l.text(&format!("colour appearance of set {}", s + 1))?;
        let (_, rendering) = l.text(&format!("colour rendering of set {}", s + 1))?;
        let watts = l.number(&format!("wattage of set {}, W", s + 1))?;
        if first.is_none() {
            if n == 0.0 || n.fract() != 0.0 {
                return Err(ParseError::new(
                    format!("line {n_line} (number of lamps of set 1)"),
                    format!(
                        "{n} must be a whole number other than 0 (negative: absolute photometry)"
                    ),
                ));
            }
            if flux <= 0.0 || flux > 1e12 {
                return Err(ParseError::new(
                    format!("line {flux_line} (total luminous flux of set 1, lm)"),
                    format!(
                        "{flux} lm: the intensities are per 1000 lm of this flux, so it must be \
                         above 0 (and at most 1e12); give the lamps' flux"
                    ),
                ));
            }
            first = Some((n, lamp_type, flux, colour, rendering, watts));
        }
    }
    let (lamps, lamp_type, flux, colour, rendering, watts) =
        first.ok_or_else(|| ParseError::new("line 26 (number of lamp sets)", "no lamp set"))?;
    if !lamp_type.is_empty() {
        keywords.push(("LAMP".to_string(), lamp_type.to_string()));
    }
    if !colour.is_empty() {
        keywords.push(("_COLOR".to_string(), colour.to_string()));
        // "3000K", "3000 K", "warm white 2700": a colour temperature (a 3-digit lamp code
        // such as "830" is below 1000 and is kept as text only).
        match leading_number(colour) {
            Some(k) if (1000.0..=25_000.0).contains(&k) => {
                keywords.push(("_CCT".to_string(), format!("{k}")))
            }
            _ => {}
        }
    }
    if !rendering.is_empty() {
        keywords.push(("_CRI_GROUP".to_string(), rendering.to_string()));
        // A number is Ra; a group ("1B") is not a figure and stays text.
        if let Some(ra) = number(rendering.split_whitespace().next().unwrap_or("")) {
            if (0.0..=100.0).contains(&ra) && ra > 9.0 {
                keywords.push(("_CRI".to_string(), format!("{ra}")));
            }
        }
    }

    // The tables: numbers in order, however they are spread over lines.
    let tokens: Vec<(usize, &str)> = l.lines[l.next..]
        .iter()
        .enumerate()
        .flat_map(|(i, line)| {
            let n = l.next + i + 1;
            line.split(|c: char| c.is_whitespace() || c == ';')
                .filter(|t| !t.is_empty())
                .map(move |t| (n, t))
        })
        .collect();
    let stored: Vec<usize> = match isym {
        0 => (0..mc).collect(),
        1 => vec![0],
        2 => (0..=mc / 2).collect(),
        3 => (0..=mc / 2).map(|k| (3 * mc / 4 + k) % mc).collect(),
        _ => (0..=mc / 4).collect(),
    };
    let need_planes = match isym {
        2 if !mc.is_multiple_of(2) => Some(2),
        3 | 4 if !mc.is_multiple_of(4) => Some(4),
        _ => None,
    };
    if let Some(k) = need_planes {
        return Err(ParseError::new(
            "line 4 (number of C-planes Mc)",
            format!("Isym {isym} needs Mc a multiple of {k}; the file says {mc}"),
        ));
    }
    let needed = 10 + mc + ng + stored.len() * ng;
    let said = format!(
        "Isym {isym} with Mc = {mc} and Ng = {ng} takes {needed} numbers after the lamp sets \
         (10 direct ratios, the angles, {} planes of intensities)",
        stored.len()
    );
    let numbers: Vec<(usize, f64)> =
        tokens.iter().map_while(|&(n, t)| number(t).map(|v| (n, v))).collect();
    if numbers.len() < needed {
        let why = match tokens.get(numbers.len()) {
            Some((n, t)) if numbers.len() < tokens.len() => {
                format!("'{}' on line {n} is not a number", quoted(t))
            }
            _ => format!("the file ends after {}", numbers.len()),
        };
        return Err(ParseError::new(
            "lines 4 and 6 (Mc, Ng)",
            format!("{said}, but {why} (truncated, or counts that disagree with the table)"),
        ));
    }
    if numbers.len() > needed {
        return Err(ParseError::new(
            "lines 4 and 6 (Mc, Ng)",
            format!(
                "{said}, but {} more numbers follow the table (from line {}): the counts \
                 disagree with the table; correct them",
                numbers.len() - needed,
                numbers[needed].0
            ),
        ));
    }
    let values: Vec<f64> = numbers.iter().map(|n| n.1).collect();
    let c_angles = &values[10..10 + mc];
    let g_angles = &values[10 + mc..10 + mc + ng];
    let ascending = |a: &[f64]| a.windows(2).all(|w| w[1] > w[0]);
    let c_line = numbers[10].0;
    if !ascending(c_angles) || c_angles[0] < 0.0 || c_angles[mc - 1] >= 360.0 {
        return Err(ParseError::new(
            format!("line {c_line} (C-angles)"),
            "the C-angles must ascend within 0..360° (360 itself is C0 again)",
        ));
    }
    let g_line = numbers[10 + mc].0;
    if !ascending(g_angles) || g_angles[0] < 0.0 || g_angles[ng - 1] > 180.0 {
        return Err(ParseError::new(
            format!("line {g_line} (G-angles)"),
            "the G-angles must ascend within 0..180°",
        ));
    }
    // The planes Isym keeps must be where it says: C0 first, C90 and C180 and C270 at
    // the quarters.
    let at = |i: usize, want: f64| (c_angles[i] - want).abs() < 1e-6;
    let placed = match isym {
        0 | 1 => true,
        2 => at(0, 0.0) && at(mc / 2, 180.0),
        3 => at(0, 0.0) && at(mc / 4, 90.0) && at(3 * mc / 4, 270.0),
        _ => at(0, 0.0) && at(mc / 4, 90.0),
    };
    if !placed {
        return Err(ParseError::new(
            format!("line {c_line} (C-angles)"),
            format!(
                "Isym {isym} keeps the planes from {}, but the C-angles do not put C0, C90, \
                 C180 and C270 at their quarters of the {mc} planes; correct Isym or the angles",
                match isym {
                    2 => "C0 to C180",
                    3 => "C270 through C0 to C90",
                    _ => "C0 to C90",
                }
            ),
        ));
    }
    let table: Vec<Vec<f64>> = (0..stored.len())
        .map(|p| values[10 + mc + ng + p * ng..10 + mc + ng + (p + 1) * ng].to_vec())
        .collect();
    if let Some(i) = values[10 + mc + ng..].iter().position(|v| *v < 0.0) {
        let (line, v) = numbers[10 + mc + ng + i];
        return Err(ParseError::new(
            format!("line {line} (intensities)"),
            format!("negative intensity {v} cd/klm"),
        ));
    }
    let (horizontal, symmetry, table) = match isym {
        1 => (vec![0.0], Symmetry::Rotational, table),
        2 => (c_angles[..=mc / 2].to_vec(), Symmetry::Bilateral, table),
        4 => (c_angles[..=mc / 4].to_vec(), Symmetry::Quadrant, table),
        0 => (c_angles.to_vec(), Symmetry::None, table),
        _ => {
            // Isym 3: every plane from its stored mirror about C90–C270.
            let mut full = Vec::with_capacity(mc);
            for (i, &c) in c_angles.iter().enumerate() {
                let row = match stored.iter().position(|&s| s == i) {
                    Some(p) => p,
                    None => {
                        let mirror = (180.0 - c).rem_euclid(360.0);
                        stored
                            .iter()
                            .position(|&s| (c_angles[s] - mirror).abs() < 1e-6)
                            .ok_or_else(|| {
                                ParseError::new(
                                    format!("line {c_line} (C-angles)"),
                                    format!(
                                        "Isym 3 mirrors C{c} to C{mirror}, which is not among the \
                                         stored planes; the C-angles must be symmetric about C90"
                                    ),
                                )
                            })?
                    }
                };
                full.push(table[row].clone());
            }
            (c_angles.to_vec(), Symmetry::None, full)
        }
    };
    let factor_place = format!("line {conversion_line} (conversion factor)");
    if conversion < 0.0 {
        return Err(ParseError::new(
            factor_place,
            format!("negative conversion factor {conversion}; give 1 (or the factor)"),
        ));
    }
    let conversion = if conversion == 0.0 { 1.0 } else { conversion };
    let multiplier = flux / 1000.0 * conversion;
    let candela = scaled_table(
        table,
        multiplier,
        &format!("the lamp flux {flux} lm and the conversion factor {conversion}"),
    )?;
    let mm = 1e-3;
    // A width of 0 is a round luminous area; LM-63 says round with negative sizes.
    let opening_m = if dims[4] == 0.0 {
        [-dims[3] * mm, -dims[3] * mm, dims[5] * mm]
    } else {
        [dims[3] * mm, dims[4] * mm, dims[5] * mm]
    };
    let count = lamps.abs() as u32;
    Ok(Ies {
        version: FileVersion::Eulumdat,
        keywords,
        lamps: count,
        // EULUMDAT/2: a negative lamp count is absolute photometry (the flux line holds
        // the luminaire's flux, not rated lamps').
        lumens_per_lamp: (lamps > 0.0).then(|| flux / lamps),
        candela_multiplier: multiplier,
        ballast_factor: 1.0,
        second_factor: conversion,
        input_watts: watts,
        opening_m,
        vertical_deg: g_angles.to_vec(),
        horizontal_deg: horizontal,
        symmetry,
        candela,
        tilt: None,
        digest: digest(text),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A file of `isym` with `mc` planes at equal steps, γ at 0, 45, 90, lamps `lamps` of
    /// 2000 lm, intensities given plane by plane.
    fn file(isym: u8, mc: usize, lamps: i32, planes: &[[&str; 3]]) -> String {
        let dc = 360.0 / mc as f64;
        let mut s = format!(
            "Test maker\n1\n{isym}\n{mc}\n{dc}\n3\n45\nreport\nSpot\nNo 1\nspot.ldt\n2026\n\
             100\n0\n50\n80\n0\n10\n10\n10\n10\n100\n85\n1\n0\n1\n{lamps}\nLED 12W\n2000\n3000K\n\
             90\n12,5\n"
        );
        for _ in 0..10 {
            s.push_str("0.5\n");
        }
        for i in 0..mc {
            s.push_str(&format!("{}\n", i as f64 * dc));
        }
        s.push_str("0\n45\n90\n");
        for p in planes {
            for v in p {
                s.push_str(&format!("{v}\n"));
            }
        }
        s
    }

    #[test]
    fn rotational_file_gives_absolute_candela() {
        let ldt = parse(&file(1, 24, 1, &[["500", "250", "0"]])).unwrap();
        assert_eq!(ldt.symmetry, Symmetry::Rotational);
        // 500 cd/klm of 2000 lm.
        assert!((ldt.intensity_cd(0.0, 77.0) - 1000.0).abs() < 1e-9);
        assert!((ldt.intensity_cd(22.5, 0.0) - 750.0).abs() < 1e-9);
        assert_eq!(ldt.lumens_per_lamp, Some(2000.0));
        assert!((ldt.input_watts - 12.5).abs() < 1e-12, "comma decimal");
        assert!((ldt.opening_m[0] + 0.08).abs() < 1e-12, "round: negative");
        let kw = |k: &str| ldt.keywords.iter().find(|(x, _)| x == k).map(|(_, v)| v.clone());
        assert_eq!(kw("_CCT").as_deref(), Some("3000"));
        assert_eq!(kw("_CRI").as_deref(), Some("90"));
        assert_eq!(kw("LUMINAIRE").as_deref(), Some("Spot"));
        // Absolute photometry (EULUMDAT/2): the same intensities, no rated lamp flux.
        let abs = parse(&file(1, 24, -1, &[["500", "250", "0"]])).unwrap();
        assert_eq!(abs.lumens_per_lamp, None);
        assert_eq!(abs.candela, ldt.candela);
        // CRLF and several numbers a line read alike.
        let crlf = file(1, 24, 1, &[["500", "250", "0"]]).replace('\n', "\r\n");
        assert_eq!(parse(&crlf).unwrap().candela, ldt.candela);
        let packed = file(1, 24, 1, &[["500 250", "", "0"]]).replace("\n\n", "\n");
        assert_eq!(parse(&packed).unwrap().candela, ldt.candela);
    }

    #[test]
    fn every_symmetry_unfolds_to_its_planes() {
        // Intensity on the axis 100 cd/klm, at γ 45 the plane's angle (so each plane says
        // which it is), 0 at 90.
        let planes = |cs: &[f64]| -> Vec<[String; 3]> {
            cs.iter().map(|c| ["100".to_string(), format!("{c}"), "0".to_string()]).collect()
        };
        let read = |isym: u8, cs: &[f64]| {
            let p = planes(cs);
            let refs: Vec<[&str; 3]> = p.iter().map(|r| [&*r[0], &*r[1], &*r[2]]).collect();
            parse(&file(isym, 8, 1, &refs)).unwrap()
        };
        // γ 45 at C: what the plane C of each symmetry reads, ×2 (2000 lm / 1000).
        let full: Vec<f64> = (0..8).map(|i| i as f64 * 45.0).collect();
        let none = read(0, &full);
        assert!((none.intensity_cd(45.0, 135.0) - 270.0).abs() < 1e-9);
        assert!((none.intensity_cd(45.0, 337.5) - (315.0 + 0.0) / 2.0 * 2.0).abs() < 1e-9, "wraps");
        let c0_180 = read(2, &[0.0, 45.0, 90.0, 135.0, 180.0]);
        assert!((c0_180.intensity_cd(45.0, 225.0) - 270.0).abs() < 1e-9, "C225 mirrors C135");
        let quad = read(4, &[0.0, 45.0, 90.0]);
        assert!((quad.intensity_cd(45.0, 315.0) - 90.0).abs() < 1e-9, "C315 mirrors C45");
        assert!((quad.intensity_cd(45.0, 135.0) - 90.0).abs() < 1e-9, "C135 mirrors C45");
        // Isym 3 keeps C270, C315, C0, C45, C90; C135 mirrors C45 and C180 mirrors C0.
        let c90 = read(3, &[270.0, 315.0, 0.0, 45.0, 90.0]);
        assert_eq!(c90.symmetry, Symmetry::None);
        assert!((c90.intensity_cd(45.0, 135.0) - 90.0).abs() < 1e-9);
        assert!((c90.intensity_cd(45.0, 180.0) - 0.0).abs() < 1e-9);
        assert!((c90.intensity_cd(45.0, 225.0) - 630.0).abs() < 1e-9, "C225 mirrors C315");
        assert!((c90.intensity_cd(45.0, 315.0) - 630.0).abs() < 1e-9);
    }

    #[test]
    fn bad_files_are_refused_with_their_line() {
        let bad = |s: &str| parse(s).unwrap_err();
        let ok = file(1, 24, 1, &[["500", "250", "0"]]);
        assert!(bad("IESNA:LM-63-2002\nTILT=NONE\n").to_string().contains("line 2"), "IES text");
        let isym = bad(&ok.replacen("\n1\n1\n24\n", "\n1\n7\n24\n", 1));
        assert!(isym.to_string().contains("line 3 (symmetry indicator Isym)"), "{isym}");
        let short = bad(&ok[..ok.len() - 4]);
        assert!(short.problem.contains("ends after"), "{short}");
        let long = bad(&format!("{ok}7\n"));
        assert!(long.problem.contains("1 more numbers follow"), "{long}");
        let flux = bad(&ok.replace("\n2000\n3000K", "\n0\n3000K"));
        assert!(flux.place.contains("total luminous flux"), "{flux}");
        let neg = bad(&ok.replace("\n250\n0\n", "\n-250\n0\n"));
        assert!(neg.problem.contains("negative intensity"), "{neg}");
        let odd = bad(&file(4, 6, 1, &[["1", "1", "1"], ["1", "1", "1"]]));
        assert!(odd.problem.contains("multiple of 4"), "{odd}");
        let word = bad(&ok.replace("\n250\n0\n", "\nabc\n0\n"));
        assert!(word.problem.contains("'abc'"), "{word}");
    }
}

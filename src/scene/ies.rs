//! IES LM-63 photometric files (LM-63-1986, -1991, -1995, -2002, -2019).
//!
//! Layout: an optional version line (`IESNA:LM-63-1995`, `IESNA91`, `IESNA:LM-63-2002`,
//! `IES:LM-63-2019`; none in 1986), `[KEYWORD] text` lines, `TILT=NONE|INCLUDE|<file>`
//! (INCLUDE: lamp-to-luminaire geometry, the number of tilt angles N, N angles, N
//! factors), then whitespace- (or comma-) separated numbers: lamps, lumens per lamp (−1 =
//! absolute photometry), candela multiplier, number of vertical angles, number of horizontal
//! angles, photometric type (1 = C, 2 = B, 3 = A), units (1 = feet, 2 = metres), width,
//! length, height of the luminous opening; ballast factor, a second factor (ballast-lamp
//! photometric factor up to 1995, "future use" in 2002, file generation type in 2019),
//! input watts; the vertical angles, the horizontal angles, and the candela table, one run
//! of vertical values per horizontal angle.
//!
//! Intensity in candela is `table · multiplier · ballast factor` (· ballast-lamp factor
//! for files before 2002) · tilt factor at 0° (the luminaire's nominal orientation, for
//! TILT=INCLUDE). Type C only: θ is the vertical angle from the luminaire's axis (nadir,
//! the aim direction), φ the horizontal angle of the C-plane; the tables' symmetries (last
//! horizontal angle 0: rotational; 90: quadrant; 180: bilateral; 360: none) are unfolded
//! when sampling. Between table nodes the intensity is bilinear in (θ, φ).

use serde::Serialize;

use crate::rti::error::ParseError;

/// Largest table accepted (angles per axis); real files have at most a few hundred.
const MAX_ANGLES: usize = 10_000;

/// Which format and edition a photometric file follows: an edition of LM-63 from its
/// first line, or EULUMDAT ([`crate::scene::ldt`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum FileVersion {
    /// No version line: the original format.
    #[serde(rename = "LM-63-1986")]
    Lm63_1986,
    /// `IESNA91` (or `IESNA:LM-63-1991`).
    #[serde(rename = "LM-63-1991")]
    Lm63_1991,
    /// `IESNA:LM-63-1995`.
    #[serde(rename = "LM-63-1995")]
    Lm63_1995,
    /// `IESNA:LM-63-2002`: the second factor after the ballast factor is no longer applied.
    #[serde(rename = "LM-63-2002")]
    Lm63_2002,
    /// `IES:LM-63-2019`: the second factor is the file generation type.
    #[serde(rename = "LM-63-2019")]
    Lm63_2019,
    /// EULUMDAT (`.ldt`), 1990 or EULUMDAT/2 (1998): intensities in cd/klm of the lamps'
    /// flux.
    #[serde(rename = "EULUMDAT")]
    Eulumdat,
}

impl FileVersion {
    /// The edition's name, "LM-63-1995".
    pub fn name(self) -> &'static str {
        match self {
            Self::Lm63_1986 => "LM-63-1986",
            Self::Lm63_1991 => "LM-63-1991",
            Self::Lm63_1995 => "LM-63-1995",
            Self::Lm63_2002 => "LM-63-2002",
            Self::Lm63_2019 => "LM-63-2019",
            Self::Eulumdat => "EULUMDAT",
        }
    }

    /// The format's name with its edition: "IES LM-63-1995", "EULUMDAT".
    pub fn label(self) -> String {
        match self {
            Self::Eulumdat => self.name().to_string(),
            _ => format!("IES {}", self.name()),
        }
    }
}

/// C-plane symmetry of a type C table, from its last horizontal angle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Symmetry {
    /// One plane: the same in every direction around the axis.
    Rotational,
    /// 0..90°: mirrored into each quadrant.
    Quadrant,
    /// 0..180°: mirrored about the 0–180° plane.
    Bilateral,
    /// 0..360° (or any other full range): no symmetry.
    None,
}

impl Symmetry {
    /// In words: "rotational symmetry", "no symmetry".
    pub fn words(self) -> &'static str {
        match self {
            Self::Rotational => "rotational symmetry",
            Self::Quadrant => "quadrant symmetry",
            Self::Bilateral => "bilateral symmetry",
            Self::None => "no symmetry",
        }
    }
}

/// A type C intensity distribution in candela, ready to sample, read from an IES LM-63
/// file ([`Ies::parse`]) or a EULUMDAT file ([`crate::scene::ldt::parse`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ies {
    /// The edition the file follows.
    pub version: FileVersion,
    /// `[KEYWORD]` lines as (keyword, text).
    pub keywords: Vec<(String, String)>,
    /// Number of lamps in the luminaire (1 for most track spots).
    pub lamps: u32,
    /// Rated lumens per lamp; `None` for absolute photometry (−1 in the file).
    pub lumens_per_lamp: Option<f64>,
    /// The file's candela multiplier, already applied to [`Ies::candela`] (the bundled
    /// PAR38 file's: 4.1).
    pub candela_multiplier: f64,
    /// The ballast factor, already applied to [`Ies::candela`] (1.00 in both bundled
    /// files).
    pub ballast_factor: f64,
    /// The factor after the ballast factor: ballast-lamp photometric factor (applied) up to
    /// 1995, unused in 2002, the file generation type in 2019.
    pub second_factor: f64,
    /// Electrical input of the luminaire, watts (the bundled ERCO downlight: 35 W).
    pub input_watts: f64,
    /// Luminous opening (width, length, height) in metres; negative values mean round.
    pub opening_m: [f64; 3],
    /// Vertical angles θ in degrees, ascending (0 = nadir, the luminaire's axis).
    pub vertical_deg: Vec<f64>,
    /// Horizontal angles φ in degrees, ascending, as in the file.
    pub horizontal_deg: Vec<f64>,
    /// The symmetry the horizontal angles imply, used to unfold them when sampling.
    pub symmetry: Symmetry,
    /// Candela, all factors applied: `candela[h][v]`.
    pub candela: Vec<Vec<f64>>,
    /// TILT=INCLUDE: (angle°, factor) pairs as read.
    pub tilt: Option<Vec<(f64, f64)>>,
    /// A hash of the file's text as read: the same file, the same digest, each time a
    /// scene is loaded (the rasteriser's cache keys a fixture's shares on it).
    #[serde(skip)]
    pub digest: u64,
}

/// Photometric summary for `vitrine info FILE.ies`.
#[derive(Debug, Clone, Serialize)]
pub struct IesSummary {
    /// The edition the file follows.
    pub version: FileVersion,
    /// Always "C": the only photometric type Vitrine reads.
    pub photometric_type: &'static str,
    /// The C-plane symmetry of the table.
    pub symmetry: Symmetry,
    /// Largest intensity in the table, candela, all factors applied (the bundled ERCO
    /// Lightcast downlight: 7 400 cd).
    pub peak_cd: f64,
    /// Intensity on the axis (θ = 0), candela; see [`Ies::on_axis_cd`].
    pub on_axis_cd: f64,
    /// Total luminous flux: the bilinear distribution integrated over the sphere.
    pub flux_lm: f64,
    /// Full angle where the intensity falls to 50 % of the on-axis value (mean over
    /// C-planes); `None` when the on-axis intensity is zero, or where the beam has no
    /// cut-off (`beam_cut_off` false).
    pub beam_angle_deg: Option<f64>,
    /// Full angle where it falls to 10 %; `None` likewise (`field_cut_off`).
    pub field_angle_deg: Option<f64>,
    /// Whether the intensity falls to 50 % within 90° of the axis (a cone the beam angle
    /// measures). False for a lamp lighting as much sideways and back (a post top, a bare
    /// bulb): a "beam angle" past 180° is no angle.
    pub beam_cut_off: bool,
    /// Whether it falls to 10 % within 90° of the axis.
    pub field_cut_off: bool,
    /// Electrical input, watts, as the file states it.
    pub input_watts: f64,
    /// Number of lamps.
    pub lamps: u32,
    /// Rated lumens per lamp (2 200 lm for the bundled downlight's 35 W lamp); `None` for
    /// absolute photometry.
    pub lumens_per_lamp: Option<f64>,
    /// Number of vertical angles in the table (19 for 0..90° in 5° steps).
    pub vertical_angles: usize,
    /// Number of horizontal angles (C-planes) in the table; 1 for a rotational table.
    pub horizontal_angles: usize,
}

/// Numbers after TILT, with their place for errors.
struct Numbers<'a> {
    tokens: Vec<(usize, &'a str)>,
    next: usize,
}

impl<'a> Numbers<'a> {
    fn take(&mut self, what: &str) -> Result<f64, ParseError> {
        let Some(&(line, tok)) = self.tokens.get(self.next) else {
            return Err(ParseError::new(
                what.to_string(),
                "the file ends early (truncated, or fewer values than its header promises)",
            ));
        };
        self.next += 1;
        let v: f64 = tok.parse().map_err(|_| {
            ParseError::new(format!("line {line} ({what})"), format!("'{tok}' is not a number"))
        })?;
        if !v.is_finite() {
            return Err(ParseError::new(
                format!("line {line} ({what})"),
                format!("'{tok}' is not finite"),
            ));
        }
        Ok(v)
    }

    fn count(&mut self, what: &str) -> Result<usize, ParseError> {
        let line = self.tokens.get(self.next).map(|t| t.0).unwrap_or(0);
        let v = self.take(what)?;
        if v < 1.0 || v.fract() != 0.0 || v as usize > MAX_ANGLES {
            return Err(ParseError::new(
                format!("line {line} ({what})"),
                format!("{v} must be a whole number from 1 to {MAX_ANGLES}"),
            ));
        }
        Ok(v as usize)
    }

    fn line(&self) -> usize {
        self.tokens.get(self.next.saturating_sub(1)).map(|t| t.0).unwrap_or(0)
    }
}

impl Ies {
    /// Parse the text of an IES file.
    pub fn parse(text: &str) -> Result<Self, ParseError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut lines = text.lines().enumerate();
        let mut version = FileVersion::Lm63_1986;
        let mut keywords = Vec::new();
        let mut tilt_line = None;
        for (n, raw) in lines.by_ref() {
            let line = raw.trim();
            if n == 0 {
                let up = line.to_ascii_uppercase();
                let v = match up.as_str() {
                    "IESNA91" | "IESNA:LM-63-1991" => Some(FileVersion::Lm63_1991),
                    "IESNA:LM-63-1995" => Some(FileVersion::Lm63_1995),
                    "IESNA:LM-63-2002" => Some(FileVersion::Lm63_2002),
                    "IES:LM-63-2019" | "IESNA:LM-63-2019" => Some(FileVersion::Lm63_2019),
                    _ if up.starts_with("IESNA") || up.starts_with("IES:") => {
                        return Err(ParseError::new(
                            "line 1",
                            format!("unknown version '{line}' (expected IESNA91, IESNA:LM-63-1995, -2002 or IES:LM-63-2019)"),
                        ))
                    }
                    _ => None,
                };
                if let Some(v) = v {
                    version = v;
                    continue;
                }
            }
            if let Some(rest) = line.strip_prefix("TILT=").or_else(|| line.strip_prefix("TILT =")) {
                tilt_line = Some((n + 1, rest.trim().to_string()));
                break;
            }
            if let Some(rest) = line.strip_prefix('[') {
                if let Some((k, v)) = rest.split_once(']') {
                    keywords.push((k.to_string(), v.trim().to_string()));
                }
            }
            // Other lines before TILT (1986 free text) are descriptive.
        }
        let Some((tilt_at, tilt)) = tilt_line else {
            return Err(ParseError::new("header", "no TILT= line: not an IES LM-63 file"));
        };
        let rest: Vec<(usize, &str)> = lines
            .flat_map(|(n, l)| {
                l.split(|c: char| c.is_whitespace() || c == ',')
                    .filter(|t| !t.is_empty())
                    .map(move |t| (n + 1, t))
            })
            .collect();
        let mut num = Numbers { tokens: rest, next: 0 };
        let tilt = match tilt.to_ascii_uppercase().as_str() {
            "NONE" => None,
            "INCLUDE" => {
                let _geometry = num.take("lamp-to-luminaire geometry")?;
                let n = num.count("number of tilt angles")?;
                let angles: Vec<f64> = (0..n).map(|i| num.take(&format!("tilt angle {i}"))).collect::<Result<_, _>>()?;
                let factors: Vec<f64> = (0..n).map(|i| num.take(&format!("tilt factor {i}"))).collect::<Result<_, _>>()?;
                Some(angles.into_iter().zip(factors).collect::<Vec<_>>())
            }
            other => {
                return Err(ParseError::new(
                    format!("line {tilt_at} (TILT)"),
                    format!("TILT={other} names a separate tilt file, which Vitrine does not read; use TILT=NONE or TILT=INCLUDE"),
                ))
            }
        };
        let lamps = num.take("number of lamps")?;
        let lumens = num.take("lumens per lamp")?;
        let multiplier = num.take("candela multiplier")?;
        let counts_line = num.tokens.get(num.next).map_or(0, |t| t.0);
        let n_v = num.count("number of vertical angles")?;
        let n_h = num.count("number of horizontal angles")?;
        let ptype = num.take("photometric type")?;
        let units = num.take("units type")?;
        let mut opening = [num.take("width")?, num.take("length")?, num.take("height")?];
        let ballast = num.take("ballast factor")?;
        let second = num.take("ballast-lamp factor / future use")?;
        let watts = num.take("input watts")?;
        match ptype as i64 {
            1 => {}
            2 | 3 => {
                return Err(ParseError::new(
                    format!("line {} (photometric type)", num.line()),
                    format!(
                        "photometric type {} is not supported; Vitrine reads type C (1), \
                         the type of architectural and track luminaires — convert the file",
                        if ptype == 2.0 { "B (2, floodlights)" } else { "A (3, automotive)" }
                    ),
                ))
            }
            _ => {
                return Err(ParseError::new(
                    format!("line {} (photometric type)", num.line()),
                    format!("{ptype} is not a photometric type (1 = C, 2 = B, 3 = A)"),
                ))
            }
        }
        let to_m = match units as i64 {
            1 => 0.3048,
            2 => 1.0,
            _ => {
                return Err(ParseError::new(
                    format!("line {} (units type)", num.line()),
                    format!("{units} is not a units type (1 = feet, 2 = metres)"),
                ))
            }
        };
        opening.iter_mut().for_each(|v| *v *= to_m);
        if multiplier < 0.0 || ballast < 0.0 {
            return Err(ParseError::new(
                format!("line {}", num.line()),
                format!("negative multiplier {multiplier} or ballast factor {ballast}"),
            ));
        }
        // The counts must match the table exactly: a file too short for them is refused
        // before the table is allocated, and numbers left after it (a header that
        // understates the counts, whose table would be misread with angles taken for
        // candela values) are refused after it. Words after the table (`END`, a DOS
        // end-of-file mark) are tolerated.
        let needed = n_v.saturating_mul(n_h).saturating_add(n_v + n_h);
        let said = format!(
            "the header says {n_v} vertical x {n_h} horizontal angles, which take {needed} \
             numbers (the angles and the candela table)"
        );
        let counts_place = format!("line {counts_line} (numbers of angles)");
        let held = num.tokens.len() - num.next;
        if held < needed {
            return Err(ParseError::new(
                counts_place,
                format!(
                    "{said}, but the file ends early: it holds only {held} values after the \
                     header (truncated, or counts that disagree with the table: correct them)"
                ),
            ));
        }
        let vertical: Vec<f64> =
            (0..n_v).map(|i| num.take(&format!("vertical angle {i}"))).collect::<Result<_, _>>()?;
        let horizontal: Vec<f64> = (0..n_h)
            .map(|i| num.take(&format!("horizontal angle {i}")))
            .collect::<Result<_, _>>()?;
        let mut table = Vec::with_capacity(n_h);
        for h in 0..n_h {
            let row: Vec<f64> = (0..n_v)
                .map(|v| num.take(&format!("candela value {v} of horizontal angle {h}")))
                .collect::<Result<_, _>>()?;
            table.push(row);
        }
        let rest = &num.tokens[num.next..];
        let extra: Vec<usize> =
            rest.iter().filter(|(_, t)| t.parse::<f64>().is_ok()).map(|t| t.0).collect();
        if let Some(line) = extra.first() {
            return Err(ParseError::new(
                counts_place,
                format!(
                    "{said}, but {} more numbers follow the table (from line {line}): the \
                     counts disagree with the table; correct them",
                    extra.len()
                ),
            ));
        }
        let ascending = |a: &[f64]| a.windows(2).all(|w| w[1] > w[0]);
        if !ascending(&vertical) || vertical[0] < 0.0 || vertical[n_v - 1] > 180.0 {
            return Err(ParseError::new("vertical angles", "must ascend within 0..180°"));
        }
        if !ascending(&horizontal) || horizontal[0] < 0.0 || horizontal[n_h - 1] > 360.0 {
            return Err(ParseError::new("horizontal angles", "must ascend within 0..360°"));
        }
        let last = horizontal[n_h - 1];
        let symmetry = if n_h == 1 {
            Symmetry::Rotational
        } else if horizontal[0] == 0.0 && last == 90.0 {
            Symmetry::Quadrant
        } else if horizontal[0] == 0.0 && last == 180.0 {
            Symmetry::Bilateral
        } else {
            Symmetry::None
        };
        if let Some((_, v)) = table.iter().flatten().enumerate().find(|(_, v)| **v < 0.0) {
            return Err(ParseError::new("candela table", format!("negative intensity {v} cd")));
        }
        let old = matches!(
            version,
            FileVersion::Lm63_1986 | FileVersion::Lm63_1991 | FileVersion::Lm63_1995
        );
        // Every factor that multiplies the table must be non-negative (found by fuzzing: a
        // ballast-lamp factor of −1 in a 1986 file gave negative flux), and their product
        // with the table finite.
        if old && second < 0.0 {
            return Err(ParseError::new(
                format!("line {}", num.line()),
                format!(
                    "negative ballast-lamp photometric factor {second} (files of {} apply it \
                     to the table); give 1 or the factor",
                    version.name()
                ),
            ));
        }
        if let Some((a, f)) = tilt.iter().flatten().find(|(_, f)| *f < 0.0) {
            return Err(ParseError::new(
                format!("line {tilt_at} (TILT)"),
                format!("negative tilt factor {f} at {a}°; tilt factors are at least 0"),
            ));
        }
        let tilt_factor = tilt.as_ref().map(|t| interpolate_pairs(t, 0.0)).unwrap_or(1.0);
        let lamps = lamps.max(0.0) as u32;
        let factor = multiplier * ballast * if old { second } else { 1.0 } * tilt_factor;
        let candela =
            scaled_table(table, factor, &format!("the multiplier {multiplier} and the factors"))?;
        Ok(Self {
            version,
            keywords,
            lamps,
            lumens_per_lamp: (lumens > 0.0).then_some(lumens),
            candela_multiplier: multiplier,
            ballast_factor: ballast,
            second_factor: second,
            input_watts: watts,
            opening_m: opening,
            vertical_deg: vertical,
            horizontal_deg: horizontal,
            symmetry,
            candela,
            tilt,
            digest: digest(text),
        })
    }

    /// Read a photometric file by its extension: `.ldt` as EULUMDAT, anything else as
    /// IES LM-63: for callers handed a bare file (`vitrine info`, the app's palette).
    /// Scenes read by their key (`{"ies": …}`, `{"ldt": …}`), which glTF import picks by
    /// the extension ([`crate::scene::document::PhotometryFile::of_file`]).
    pub fn parse_file(path: &std::path::Path, text: &str) -> Result<Self, ParseError> {
        if is_ldt(path) {
            crate::scene::ldt::parse(text)
        } else {
            Self::parse(text)
        }
    }

    /// Fold any C-plane angle (degrees) into the table's range by its symmetry.
    fn fold_phi(&self, phi_deg: f64) -> f64 {
        let p = phi_deg.rem_euclid(360.0);
        match self.symmetry {
            Symmetry::Rotational => 0.0,
            Symmetry::Quadrant => {
                let q = p % 180.0;
                if q > 90.0 {
                    180.0 - q
                } else {
                    q
                }
            }
            Symmetry::Bilateral => {
                if p > 180.0 {
                    360.0 - p
                } else {
                    p
                }
            }
            Symmetry::None => p,
        }
    }

    /// Intensity in candela at vertical angle `theta_deg` from the axis and C-plane
    /// `phi_deg`; zero outside the table's vertical range.
    pub fn intensity_cd(&self, theta_deg: f64, phi_deg: f64) -> f64 {
        let v = &self.vertical_deg;
        if theta_deg < v[0] || theta_deg > v[v.len() - 1] || !theta_deg.is_finite() {
            return 0.0;
        }
        let (vi, vt) = bracket(v, theta_deg);
        let h = &self.horizontal_deg;
        let row_at = |hi: usize| {
            let r = &self.candela[hi];
            r[vi] + (r[(vi + 1).min(r.len() - 1)] - r[vi]) * vt
        };
        if h.len() == 1 {
            return row_at(0);
        }
        let mut phi = self.fold_phi(phi_deg);
        if self.symmetry == Symmetry::None {
            // A full table may start above 0 or end below 360: wrap between its ends.
            if phi < h[0] {
                phi += 360.0;
            }
            if phi > h[h.len() - 1] {
                let (a, b) = (h[h.len() - 1], h[0] + 360.0);
                let t = if b > a { (phi - a) / (b - a) } else { 0.0 };
                return row_at(h.len() - 1) * (1.0 - t) + row_at(0) * t;
            }
        }
        let (hi, ht) = bracket(h, phi);
        row_at(hi) * (1.0 - ht) + row_at((hi + 1).min(h.len() - 1)) * ht
    }

    /// The C-planes over a full turn with the width each stands for: (φ°, weight in radians).
    fn plane_weights(&self) -> Vec<(f64, f64)> {
        let h = &self.horizontal_deg;
        let (end, copies) = match self.symmetry {
            Symmetry::Rotational => return vec![(0.0, std::f64::consts::TAU)],
            Symmetry::Quadrant => (90.0, 4.0),
            Symmetry::Bilateral => (180.0, 2.0),
            Symmetry::None => (h[0] + 360.0, 1.0),
        };
        // Trapezoid weights of the nodes over [lo, hi] (exact for a linear interpolant).
        let mut nodes: Vec<f64> = h.clone();
        if self.symmetry == Symmetry::None && h[h.len() - 1] < end {
            nodes.push(end); // the wrap-around back to the first plane
        }
        let n = nodes.len();
        (0..n)
            .map(|i| {
                let left = if i > 0 { nodes[i] - nodes[i - 1] } else { 0.0 };
                let right = if i + 1 < n { nodes[i + 1] - nodes[i] } else { 0.0 };
                let phi = if i < h.len() { h[i] } else { h[0] };
                (phi, (left + right) * 0.5 * copies * std::f64::consts::PI / 180.0)
            })
            .collect()
    }

    /// Total flux in lumens: ∫ I dω of the bilinear interpolant, exactly (per θ-segment
    /// the integral of a linear function times sin θ is closed-form; in φ the trapezoid
    /// rule is exact for linear interpolation).
    pub fn flux_lm(&self) -> f64 {
        let v: Vec<f64> = self.vertical_deg.iter().map(|d| d.to_radians()).collect();
        let plane_integral = |row: &[f64]| -> f64 {
            (0..v.len().saturating_sub(1))
                .map(|i| {
                    let (a, b) = (v[i], v[i + 1]);
                    let (ia, ib) = (row[i], row[i + 1]);
                    // ∫_a^b (ia + (ib − ia)(θ − a)/(b − a)) sin θ dθ
                    // ∫_a^b sin θ dθ = cos a − cos b;
                    // ∫_a^b (θ − a) sin θ dθ = [sin θ − (θ − a) cos θ]_a^b = sin b − sin a − d cos b.
                    let d = b - a;
                    let constant = a.cos() - b.cos();
                    let linear = (b.sin() - a.sin() - d * b.cos()) / d;
                    ia * constant + (ib - ia) * linear
                })
                .sum()
        };
        let mut total = 0.0;
        for (phi, weight) in self.plane_weights() {
            let folded = self.fold_phi(phi);
            let hi =
                self.horizontal_deg.iter().position(|h| (*h - folded).abs() < 1e-9).unwrap_or(0);
            total += weight * plane_integral(&self.candela[hi]);
        }
        total
    }

    /// Largest intensity in the table, candela.
    pub fn peak_cd(&self) -> f64 {
        self.candela.iter().flatten().copied().fold(0.0, f64::max)
    }

    /// The on-axis (θ = 0) intensity, candela, as sampled in the C0 plane. Every C-plane
    /// meets at θ = 0, so in a consistent file they agree there; no mean is taken.
    pub fn on_axis_cd(&self) -> f64 {
        self.intensity_cd(0.0, 0.0)
    }

    /// Full angle (degrees) where the intensity first falls to `fraction` of the on-axis
    /// value, averaged over the table's C-planes; `None` if the on-axis intensity is zero
    /// or the intensity never falls that low.
    pub fn spread_angle_deg(&self, fraction: f64) -> Option<f64> {
        let axis = self.on_axis_cd();
        if axis <= 0.0 || self.vertical_deg[0] > 0.0 {
            return None;
        }
        let target = axis * fraction;
        let mut sum = 0.0;
        for row in &self.candela {
            let v = &self.vertical_deg;
            let crossing = (1..v.len()).find(|&i| row[i] <= target).map(|i| {
                let (a, b) = (row[i - 1], row[i]);
                let t = if a > b { (a - target) / (a - b) } else { 0.0 };
                v[i - 1] + (v[i] - v[i - 1]) * t
            })?;
            sum += crossing;
        }
        Some(2.0 * sum / self.candela.len() as f64)
    }

    /// [`Ies::spread_angle_deg`] where it is a cone's, at most 180° (the intensity falls to
    /// `fraction` within 90° of the axis); `None` for a spread with no cut-off.
    pub fn cone_angle_deg(&self, fraction: f64) -> Option<f64> {
        self.spread_angle_deg(fraction).filter(|a| *a <= 180.0)
    }

    /// What `vitrine info FILE.ies` reports: peak, on-axis intensity, flux, beam and field
    /// angles, and the header's figures.
    pub fn summary(&self) -> IesSummary {
        IesSummary {
            version: self.version,
            photometric_type: "C",
            symmetry: self.symmetry,
            peak_cd: self.peak_cd(),
            on_axis_cd: self.on_axis_cd(),
            flux_lm: self.flux_lm(),
            beam_angle_deg: self.cone_angle_deg(0.5),
            field_angle_deg: self.cone_angle_deg(0.1),
            beam_cut_off: self.cone_angle_deg(0.5).is_some(),
            field_cut_off: self.cone_angle_deg(0.1).is_some(),
            input_watts: self.input_watts,
            lamps: self.lamps,
            lumens_per_lamp: self.lumens_per_lamp,
            vertical_angles: self.vertical_deg.len(),
            horizontal_angles: self.horizontal_deg.len(),
        }
    }
}

/// Whether `path` names a EULUMDAT file (`.ldt`, any case).
pub fn is_ldt(path: &std::path::Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("ldt"))
}

/// A hash of a photometric file's text ([`Ies::digest`]).
pub(crate) fn digest(text: &str) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::hash::DefaultHasher::new();
    text.hash(&mut h);
    h.finish()
}

/// The table times `factor`, refused where a value is not finite or passes 1e15 cd
/// (`what` names the factors for the message).
pub(crate) fn scaled_table(
    table: Vec<Vec<f64>>,
    factor: f64,
    what: &str,
) -> Result<Vec<Vec<f64>>, ParseError> {
    let candela: Vec<Vec<f64>> =
        table.into_iter().map(|row| row.into_iter().map(|v| v * factor).collect()).collect();
    if let Some(v) = candela.iter().flatten().find(|v| !v.is_finite() || **v > 1e15) {
        return Err(ParseError::new(
            "candela table",
            format!(
                "intensity {v} cd after {what}: more than 1e15 cd; correct the factors or the \
                 table"
            ),
        ));
    }
    Ok(candela)
}

/// Index i and fraction t with `x` between `nodes[i]` and `nodes[i + 1]` (clamped).
fn bracket(nodes: &[f64], x: f64) -> (usize, f64) {
    if nodes.len() < 2 || x <= nodes[0] {
        return (0, 0.0);
    }
    let i = nodes.partition_point(|&n| n <= x).saturating_sub(1).min(nodes.len() - 2);
    let t = ((x - nodes[i]) / (nodes[i + 1] - nodes[i])).clamp(0.0, 1.0);
    (i, t)
}

/// Linear interpolation in a list of (x, y) pairs, clamped at the ends.
fn interpolate_pairs(pairs: &[(f64, f64)], x: f64) -> f64 {
    match pairs {
        [] => 1.0,
        [(_, y)] => *y,
        _ => {
            let xs: Vec<f64> = pairs.iter().map(|p| p.0).collect();
            let (i, t) = bracket(&xs, x);
            let j = (i + 1).min(pairs.len() - 1);
            pairs[i].1 * (1.0 - t) + pairs[j].1 * t
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(body: &str) -> String {
        format!("IESNA:LM-63-2002\n[TEST] unit\nTILT=NONE\n{body}")
    }

    #[test]
    fn isotropic_source_has_four_pi_flux() {
        // 100 cd everywhere: Φ = 4π · 100.
        let ies =
            Ies::parse(&file("1 -1 1 3 1 1 2 0 0 0\n1 1 10\n0 90 180\n0\n100 100 100\n")).unwrap();
        assert_eq!(ies.symmetry, Symmetry::Rotational);
        assert!((ies.flux_lm() - 400.0 * std::f64::consts::PI).abs() < 1e-9);
        assert_eq!(ies.lumens_per_lamp, None);
        assert!((ies.intensity_cd(45.0, 123.0) - 100.0).abs() < 1e-12);
    }

    #[test]
    fn linear_falloff_integrates_exactly() {
        // I(θ) = 1000 (1 − θ/90°) on 0..90°, 0 beyond: ∫ = 2π · 1000 · (1 − 2/π).
        let ies = Ies::parse(&file("1 1000 1 2 1 1 2 0 0 0\n1 1 10\n0 90\n0\n1000 0\n")).unwrap();
        let want = 2.0 * std::f64::consts::PI * 1000.0 * (1.0 - 2.0 / std::f64::consts::PI);
        assert!((ies.flux_lm() - want).abs() < 1e-9 * want, "{} vs {want}", ies.flux_lm());
        assert!((ies.spread_angle_deg(0.5).unwrap() - 90.0).abs() < 1e-9);
        assert!((ies.spread_angle_deg(0.1).unwrap() - 162.0).abs() < 1e-9);
    }

    #[test]
    fn factors_and_tilt_apply() {
        let t = "IESNA:LM-63-1995\nTILT=INCLUDE\n1\n3\n0 45 90\n0.5 0.4 0.3\n1 1000 2 1 1 1 1 1 1 0\n0.9 0.8 50\n0\n0\n100\n";
        let ies = Ies::parse(t).unwrap();
        // 100 · multiplier 2 · ballast 0.9 · ballast-lamp 0.8 (1995) · tilt(0°) 0.5
        assert!((ies.peak_cd() - 72.0).abs() < 1e-9);
        assert!((ies.opening_m[0] - 0.3048).abs() < 1e-12);
        let t2002 = t.replace("IESNA:LM-63-1995", "IESNA:LM-63-2002");
        assert!((Ies::parse(&t2002).unwrap().peak_cd() - 90.0).abs() < 1e-9);
    }

    #[test]
    fn symmetries_unfold() {
        // Bilateral: 0..180 planes; 270° mirrors to 90°.
        let ies =
            Ies::parse(&file("1 -1 1 2 3 1 2 0 0 0\n1 1 10\n0 90\n0 90 180\n10 0\n20 0\n30 0\n"))
                .unwrap();
        assert_eq!(ies.symmetry, Symmetry::Bilateral);
        assert!((ies.intensity_cd(0.0, 270.0) - 20.0).abs() < 1e-12);
        assert!((ies.intensity_cd(0.0, 45.0) - 15.0).abs() < 1e-12);
        let q =
            Ies::parse(&file("1 -1 1 2 2 1 2 0 0 0\n1 1 10\n0 90\n0 90\n10 0\n20 0\n")).unwrap();
        assert_eq!(q.symmetry, Symmetry::Quadrant);
        assert!((q.intensity_cd(0.0, 135.0) - 15.0).abs() < 1e-12);
        assert!((q.intensity_cd(0.0, 180.0) - 10.0).abs() < 1e-12);
    }

    #[test]
    fn bad_files_are_refused() {
        let bad = |s: &str| Ies::parse(s).unwrap_err();
        assert!(bad("hello\n").problem.contains("TILT"));
        assert!(bad(&file("1 -1 1 3 1 2 2 0 0 0\n1 1 10\n0 90 180\n0\n1 1 1\n"))
            .problem
            .contains("type B"));
        assert!(bad(&file("1 -1 1 3 1 1 2 0 0 0\n1 1 10\n0 90 180\n0\n1 1\n"))
            .problem
            .contains("holds only 6"));
        // Fewer angles said than given: refused, not misread.
        let under = bad(&file("1 -1 1 2 1 1 2 0 0 0\n1 1 10\n0 45 90\n0\n3 2 1\n"));
        assert_eq!(under.place, "line 4 (numbers of angles)");
        assert!(under.problem.contains("2 vertical x 1 horizontal"), "{under}");
        assert!(under.problem.contains("2 more numbers follow"), "{under}");
        // Words after the table are tolerated.
        assert!(Ies::parse(&file("1 -1 1 2 1 1 2 0 0 0\n1 1 10\n0 90\n0\n1 1\nEND\n")).is_ok());
        assert!(bad(&file("1 -1 1 9999 9999 1 2 0 0 0\n1 1 10\n")).problem.contains("truncated"));
        assert!(bad(&file("1 -1 1 99999 1 1 2 0 0 0\n1 1 10\n")).problem.contains("1 to 10000"));
        // Factors below zero or whose product overflows (found by fuzzing: a 1986 file
        // with ballast-lamp factor −1 read as −2.5 lm).
        let v1986 = "[TEST] a 1986 file has no version line\nTILT=NONE\n1 9000 1 3 1 1 1 -0.49 -0.49 0.406\n1 -1 100\n0 5 10\n0\n20 24 30\n";
        assert!(
            bad(v1986).problem.contains("negative ballast-lamp photometric factor -1"),
            "{}",
            bad(v1986)
        );
        let tilt = "IESNA:LM-63-1995\nTILT=INCLUDE\n1\n2\n0 90\n1 -0.5\n1 1000 1 1 1 1 1 1 1 0\n1 1 50\n0\n0\n100\n";
        assert!(bad(tilt).problem.contains("negative tilt factor -0.5"), "{}", bad(tilt));
        let huge = bad(&file("1 -1 1e300 2 1 1 2 0 0 0\n1e300 1 10\n0 90\n0\n1 1\n"));
        assert!(huge.problem.contains("more than 1e15 cd"), "{huge}");
        assert!(bad(&file("1 -1 1 2 1 1 2 0 0 0\n1 1 10\n90 0\n0\n1 1\n"))
            .problem
            .contains("ascend"));
        assert!(bad(&file("1 -1 1 2 1 1 2 0 0 0\n1 1 10\n0 90\n0\n1 -5\n"))
            .problem
            .contains("negative"));
        assert!(bad(&file("1 -1 1 2 1 1 2 0 0 0\n1 1 10\n0 90\n0\n1 NaN\n"))
            .problem
            .contains("not"));
        assert!(bad("IESNA:LM-63-2002\nTILT=lamp.tlt\n").problem.contains("separate tilt file"));
        assert!(bad("IESNA:LM-63-1899\nTILT=NONE\n").problem.contains("unknown version"));
    }
}

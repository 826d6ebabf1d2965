//! The units figures are shown in: SI (lux, metres; the default) or US customary
//! (foot-candles, feet), as a display option of `vitrine lux` and boards. Only what is
//! read converts: scene files, `--json` output and `BOARD.json` stay SI, and limits set in
//! lux (CIE 157's 50 and 200 lx) are said in both.

/// An angle kept in radians, in degrees as given: 3° stays 3, not the 3.0000000000000004
/// the round trip through radians leaves (rounded to 1e-12°, far below any angle's meaning
/// here and above the round trip's error). Map headers' capture widths and LIGHTS.json's
/// merge angle are written through it.
pub fn degrees(rad: f64) -> f64 {
    (rad.to_degrees() * 1e12).round() / 1e12
}

/// A count with its noun: "1 light", "3 lights" (`one` for one, `many` otherwise).
pub fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// Lux in one foot-candle (one lumen per square foot: 1 / 0.3048² lx).
pub const LUX_PER_FOOTCANDLE: f64 = 1.0 / (METRES_PER_FOOT * METRES_PER_FOOT);

/// Metres in one international foot.
pub const METRES_PER_FOOT: f64 = 0.3048;

/// The units figures are shown in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Units {
    /// Lux, lux-hours and metres.
    #[default]
    Metric,
    /// Foot-candles, foot-candle-hours and feet.
    Us,
}

impl crate::choice::Choice for Units {
    const ALL: &'static [Self] = &[Self::Metric, Self::Us];

    fn label(self) -> &'static str {
        match self {
            Self::Metric => "metric",
            Self::Us => "us",
        }
    }

    fn about(self) -> &'static str {
        match self {
            Self::Metric => "lux and metres (files stay SI whatever is shown)",
            Self::Us => "foot-candles and feet (files stay SI whatever is shown)",
        }
    }
}

impl Units {
    /// `lux` in these units' illuminance.
    pub fn illuminance(self, lux: f64) -> f64 {
        match self {
            Self::Metric => lux,
            Self::Us => lux / LUX_PER_FOOTCANDLE,
        }
    }

    /// `v` of these units' illuminance in lux: [`Units::illuminance`] undone.
    pub fn to_lux(self, v: f64) -> f64 {
        match self {
            Self::Metric => v,
            Self::Us => v * LUX_PER_FOOTCANDLE,
        }
    }

    /// The illuminance's unit: "lx" or "fc".
    pub fn lux_unit(self) -> &'static str {
        match self {
            Self::Metric => "lx",
            Self::Us => "fc",
        }
    }

    /// The annual exposure's unit: "lx·h" or "fc·h".
    pub fn exposure_unit(self) -> &'static str {
        match self {
            Self::Metric => "lx·h",
            Self::Us => "fc·h",
        }
    }

    /// `metres` in these units' length.
    pub fn length(self, metres: f64) -> f64 {
        match self {
            Self::Metric => metres,
            Self::Us => metres / METRES_PER_FOOT,
        }
    }

    /// The length's unit: "m" or "ft".
    pub fn length_unit(self) -> &'static str {
        match self {
            Self::Metric => "m",
            Self::Us => "ft",
        }
    }

    /// The spacing of a plan's grid and its scale bar, metres: 1 m, or 2 ft.
    pub fn grid_m(self) -> f64 {
        match self {
            Self::Metric => 1.0,
            Self::Us => 2.0 * METRES_PER_FOOT,
        }
    }

    /// [`Units::grid_m`] in words: "1 m", "2 ft".
    pub fn grid_words(self) -> &'static str {
        match self {
            Self::Metric => "1 m",
            Self::Us => "2 ft",
        }
    }

    /// A length with its unit, two decimals: "2.45 m", "8.04 ft".
    pub fn metres(self, metres: f64) -> String {
        format!("{:.2} {}", self.length(metres), self.length_unit())
    }

    /// Grid lines from `lo` to `hi` (metres) at [`Units::grid_m`]'s multiples.
    pub fn grid_lines(self, lo: f64, hi: f64) -> impl Iterator<Item = f64> {
        let g = self.grid_m();
        let first = (lo / g).ceil() as i64;
        let last = (hi / g).floor() as i64;
        // At most 10 000 lines: a runaway room draws no grid rather than hang.
        let n = if last >= first && last - first < 10_000 { last - first + 1 } else { 0 };
        (0..n).map(move |k| (first + k) as f64 * g)
    }

    /// An illuminance with its unit at [`crate::scene::lux::figure`]'s precision, two
    /// decimals under 10 fc (a tenth of a lux kept): "38.4 lx", "3.57 fc".
    pub fn lux(self, lux: f64) -> String {
        format!("{} {}", self.number(lux), self.lux_unit())
    }

    /// [`Units::lux`]'s number alone: "38.4", "3.57".
    pub fn number(self, lux: f64) -> String {
        let v = self.illuminance(lux);
        match self {
            Self::Us if v.abs() < 10.0 => format!("{v:.2}"),
            _ => crate::scene::lux::figure(v),
        }
    }

    /// A limit set in lux, in these units with the lux it was set in where they differ:
    /// "50 lx", "4.65 fc (50 lx)".
    pub fn limit(self, lux: f64) -> String {
        match self {
            Self::Metric => self.lux(lux),
            Self::Us => format!("{} ({} lx)", self.lux(lux), crate::scene::lux::figure(lux)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_footcandle_is_a_lumen_per_square_foot() {
        assert!((LUX_PER_FOOTCANDLE - 10.763_910_416_709_722).abs() < 1e-12);
        assert!((Units::Us.illuminance(50.0) - 4.645_152).abs() < 1e-6);
        assert!((Units::Us.length(3.048) - 10.0).abs() < 1e-12);
        assert_eq!(Units::Metric.lux(38.4), "38.4 lx");
        assert_eq!(Units::Us.limit(50.0), "4.65 fc (50 lx)");
        assert_eq!(Units::Us.lux(0.3), "0.03 fc");
        assert_eq!(Units::Us.lux(1076.4), "100 fc");
        assert_eq!(Units::Metric.limit(50.0), "50 lx");
    }
}

//! Arguments shared by several commands, and the value parsers that check every number
//! before any work starts (before an artwork is loaded or a map rasterised). Ranges are the
//! library's ([`vitrine::relight::pipeline`]), so the CLI and the app accept the same.

use std::ffi::OsStr;
use std::marker::PhantomData;
use std::ops::RangeInclusive;

use clap::builder::{PossibleValue, TypedValueParser};
use glam::{DVec3, Vec3};
use vitrine::choice::Choice;
use vitrine::limits;
use vitrine::relight::adaptive;
use vitrine::relight::pipeline::{self, Overrides};
use vitrine::rti::Encoding;

/// A clap value parser for any of the library's [`Choice`]s.
#[derive(Clone)]
pub struct ChoiceParser<T>(PhantomData<T>);

/// The value parser of a flag whose values are `T`'s names.
pub fn choice<T: Choice + Clone>() -> ChoiceParser<T> {
    ChoiceParser(PhantomData)
}

impl<T: Choice + Clone> TypedValueParser for ChoiceParser<T> {
    type Value = T;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &OsStr,
    ) -> Result<T, clap::Error> {
        let name = value.to_string_lossy();
        T::from_label(&name).ok_or_else(|| {
            let mut e = clap::Error::new(clap::error::ErrorKind::InvalidValue).with_cmd(cmd);
            if let Some(a) = arg {
                e.insert(
                    clap::error::ContextKind::InvalidArg,
                    clap::error::ContextValue::String(a.to_string()),
                );
            }
            e.insert(
                clap::error::ContextKind::InvalidValue,
                clap::error::ContextValue::String(name.into_owned()),
            );
            e.insert(
                clap::error::ContextKind::ValidValue,
                clap::error::ContextValue::Strings(
                    T::ALL.iter().map(|c| c.label().to_string()).collect(),
                ),
            );
            e
        })
    }

    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = PossibleValue> + '_>> {
        Some(Box::new(T::ALL.iter().map(|c| PossibleValue::new(c.label()).help(c.about()))))
    }
}

fn in_range(s: &str, range: &RangeInclusive<usize>, what: &str) -> Result<usize, String> {
    s.trim()
        .parse::<usize>()
        .ok()
        .filter(|n| range.contains(n))
        .ok_or_else(|| format!("'{s}': {what} must be {}..={}", range.start(), range.end()))
}

/// A map height (texels) in the pipeline's range.
pub fn map_height(s: &str) -> Result<usize, String> {
    in_range(s, &pipeline::MAP_HEIGHTS, "the map height (the width is twice it)")
}

/// K of the K × K grid of environments.
pub fn env_grid(s: &str) -> Result<usize, String> {
    in_range(s, &pipeline::ENV_GRIDS, "K of the K×K grid")
}

/// A number of lights to sample.
pub fn light_count(s: &str) -> Result<usize, String> {
    in_range(s, &pipeline::LIGHT_COUNTS, "the number of lights")
}

/// `--count`: a number of lights, or `auto`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LightCount {
    /// Always this many.
    Fixed(usize),
    /// As few as keep `per-light` within its ΔE95 budget under each environment.
    Auto,
}

/// `auto`, or a number of lights to sample.
pub fn light_count_or_auto(s: &str) -> Result<LightCount, String> {
    if s.trim().eq_ignore_ascii_case("auto") {
        return Ok(LightCount::Auto);
    }
    in_range(s, &pipeline::LIGHT_COUNTS, "the number of lights (or auto)").map(LightCount::Fixed)
}

/// A ΔE95 budget in [`adaptive::BUDGETS_DE95`].
pub fn budget_de95(s: &str) -> Result<f64, String> {
    let r = adaptive::BUDGETS_DE95;
    finite(s).ok().filter(|v| r.contains(v)).ok_or_else(|| {
        format!(
            "'{s}': give a ΔE95 budget from {} to {} (1 is just noticeable)",
            r.start(),
            r.end()
        )
    })
}

/// A finite number.
pub fn finite(s: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| format!("'{s}' is not a finite number"))
}

/// An angle in degrees, 0 up to (not including) 180.
pub fn angle_deg(s: &str) -> Result<f64, String> {
    finite(s)
        .ok()
        .filter(|d| (0.0..180.0).contains(d))
        .ok_or_else(|| format!("'{s}': give an angle of 0 up to 180 degrees"))
}

/// A positive illuminance, lux (or the environment's units), in [`limits::ILLUMINANCE_LUX`].
pub fn lux(s: &str) -> Result<f64, String> {
    let r = limits::ILLUMINANCE_LUX;
    finite(s).ok().filter(|v| r.contains(v)).ok_or_else(|| {
        format!("'{s}': give a positive illuminance in lux, {:e} to {:e}", r.start(), r.end())
    })
}

/// Stops of exposure, in [`limits::EXPOSURE_EV`].
pub fn exposure_ev(s: &str) -> Result<f64, String> {
    let r = limits::EXPOSURE_EV;
    finite(s)
        .ok()
        .filter(|v| r.contains(v))
        .ok_or_else(|| format!("'{s}': give stops from {} to +{}", r.start(), r.end()))
}

/// A positive number (a ridge, a scale).
pub fn positive(s: &str) -> Result<f64, String> {
    finite(s)
        .ok()
        .filter(|v| *v > 0.0)
        .ok_or_else(|| format!("'{s}': give a positive number such as 1e-3"))
}

/// A count of at least one.
pub fn at_least_one(s: &str) -> Result<usize, String> {
    s.trim()
        .parse::<usize>()
        .ok()
        .filter(|n| *n >= 1)
        .ok_or_else(|| format!("'{s}': give a whole number of at least 1"))
}

/// Timing repeats, in [`limits::REPEATS`].
pub fn repeats(s: &str) -> Result<usize, String> {
    in_range(s, &limits::REPEATS, "the number of repeats")
}

/// A light direction `X,Y,Z` (normalised in `f32`, as RTIViewer does; not zero). Vectors
/// too long for `f32` are normalised in `f64` first.
pub fn light_vector(s: &str) -> Result<Vec3, String> {
    match xyz(s)?.as_vec3().try_normalize() {
        Some(v) => Ok(v),
        None => Ok(direction(s)?.as_vec3()),
    }
}

/// A direction `X,Y,Z` (normalised; not zero). Scaled by its largest component first, so
/// that no finite direction overflows on the way.
pub fn direction(s: &str) -> Result<DVec3, String> {
    let v = xyz(s)?;
    let big = v.abs().max_element();
    if big > 0.0 { (v / big).try_normalize() } else { None }
        .ok_or_else(|| format!("'{s}': the direction is zero; give X,Y,Z not all 0"))
}

/// A point `X,Y,Z` in world metres, each within ±[`limits::MAX_COORDINATE_M`].
pub fn point(s: &str) -> Result<DVec3, String> {
    let p = xyz(s)?;
    let m = limits::MAX_COORDINATE_M;
    if p.abs().max_element() > m {
        return Err(format!("'{s}': a point in metres must lie within ±{m:e} m"));
    }
    Ok(p)
}

/// `X,Y,Z` of finite numbers.
fn xyz(s: &str) -> Result<DVec3, String> {
    let parts: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect::<Option<_>>()
        .ok_or_else(|| format!("'{s}': expected X,Y,Z with finite numbers, e.g. -0.5,0.2,0.8"))?;
    match parts[..] {
        [x, y, z] => Ok(DVec3::new(x, y, z)),
        _ => Err(format!("'{s}': expected X,Y,Z, e.g. -0.5,0.2,0.8")),
    }
}

/// `WxH`, whole numbers, or `None` where `s` is not of that form.
fn wxh(s: &str) -> Option<(usize, usize)> {
    let (w, h) = s.split_once(['x', 'X'])?;
    Some((w.trim().parse().ok()?, h.trim().parse().ok()?))
}

/// `WxH` with both sides 1..=16384.
pub fn size(s: &str) -> Result<(usize, usize), String> {
    let (w, h) = wxh(s).ok_or_else(|| format!("'{s}': expected WxH, e.g. 256x256"))?;
    if !(1..=16384).contains(&w) || !(1..=16384).contains(&h) {
        return Err(format!("'{s}': width and height must be 1..16384"));
    }
    Ok((w, h))
}

/// A page `WxH` in pixels at 300 dpi.
pub fn page(s: &str) -> Result<(usize, usize), String> {
    let (w, h) = wxh(s).ok_or_else(|| format!("'{s}': expected WxH, e.g. 4961x3508"))?;
    if w < 1200 || h < 800 || w > 20_000 || h > 20_000 {
        return Err(format!(
            "'{s}': give 1200x800 to 20000x20000 pixels (A3 landscape at 300 dpi is 4961x3508)"
        ));
    }
    Ok((w, h))
}

/// How maps are rasterised from a scene: the preset, the height and the bounce
/// (`envmap`, `sample`, `sh`).
#[derive(clap::Args, Debug, Clone)]
pub struct MapArgs {
    /// The scene's preset to light (default: the scene as saved).
    #[arg(long)]
    pub preset: Option<String>,
    /// The scene's work the map is seen from, by its id (default: the first).
    #[arg(long, value_name = "ID")]
    pub artwork: Option<String>,
    /// Height of the maps rasterised from a scene, texels (the width is twice it).
    #[arg(long, value_name = "TEXELS", default_value_t = pipeline::DEFAULT_MAP_HEIGHT, value_parser = map_height)]
    pub map_height: usize,
    /// Leave out the one bounce off the room's surfaces (direct light only).
    #[arg(long)]
    pub no_bounce: bool,
}

/// How an artwork is lit from a scene (`relight`, `board`): every setting of the one
/// lighting pipeline, each defaulting to the library's.
#[derive(clap::Args, Debug, Clone)]
pub struct LightingArgs {
    /// How the environment reaches the pixels (default: per-light, its light count chosen
    /// within ΔE95 0.75 of reference, at most 1024; lights for a light list).
    #[arg(long, value_parser = choice::<vitrine::relight::Method>())]
    pub method: Option<vitrine::relight::Method>,
    /// Lights to sample for the lights and per-light methods [default: auto for per-light,
    /// 256 for lights], or `auto`:
    /// per-light samples as few (a power of two from 4, at most 1024) as keep its ΔE95
    /// against reference within --budget under each environment, estimated on 8 × 8
    /// pixels of the artwork.
    #[arg(long, value_name = "N|auto", value_parser = light_count_or_auto)]
    pub count: Option<LightCount>,
    /// The ΔE95 budget of --count auto (CIEDE2000, 95th percentile; 1 is just noticeable)
    /// [default: 0.75]. With a number for --count, that number is the most lights.
    #[arg(long, value_name = "DE95", value_parser = budget_de95)]
    pub budget: Option<f64>,
    /// How lights are sampled from a map.
    #[arg(long, default_value = "median-cut", value_parser = choice::<vitrine::sampling::Method>())]
    pub sampler: vitrine::sampling::Method,
    /// Merge sampled lights closer than this, degrees (default: the capture light's
    /// measured angular width where the scene or map states it, else no merge).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true, value_parser = angle_deg)]
    pub min_angle: Option<f64>,
    /// K of the K×K grid of environments over the artwork, scenes only (default: 3 when a
    /// fixture is nearer than five artwork diagonals, else 1).
    #[arg(long, value_name = "K", value_parser = env_grid)]
    pub env_grid: Option<usize>,
    /// Height of the maps rasterised from a scene, texels (the width is twice it).
    #[arg(long, value_name = "TEXELS", default_value_t = pipeline::DEFAULT_MAP_HEIGHT, value_parser = map_height)]
    pub map_height: usize,
    /// Leave out the one bounce off the room's surfaces.
    #[arg(long)]
    pub no_bounce: bool,
    /// How the file's values are encoded, over the scene's capture settings and the
    /// file's sidecar.
    #[arg(long, value_parser = choice::<Encoding>())]
    pub encoding: Option<Encoding>,
    /// How the PNG's colours are adapted to the light on the work [default: visitor]:
    /// visitor (as the eye adapts at that light's level: CIECAM02's degree, von Kries in
    /// CAT02), full (its white shown white) or none (as a daylight-balanced camera records
    /// it). EXR and every figure stay as lit.
    #[arg(long, value_name = "HOW", value_parser = choice::<vitrine::color::adapt::Adaptation>())]
    pub adapt: Option<vitrine::color::adapt::Adaptation>,
}

impl LightingArgs {
    /// Lights to sample for `method`: the number given, or the most the chosen count may
    /// reach (`auto`, `--budget`, or per-light by default), else the default.
    pub fn count(&self, method: vitrine::relight::Method) -> usize {
        match self.count {
            Some(LightCount::Fixed(n)) => n,
            _ if self.auto_de95(method).is_some() => pipeline::STILL_MAX_COUNT,
            _ => pipeline::DEFAULT_LIGHT_COUNT,
        }
    }

    /// The ΔE95 budget per-light's count is chosen within for `method` (`--count auto`,
    /// `--budget`, or by default for per-light without a count), or `None` for a fixed
    /// count.
    pub fn auto_de95(&self, method: vitrine::relight::Method) -> Option<f64> {
        let per_light = method == vitrine::relight::Method::PerLight;
        match (self.count, self.budget) {
            (Some(LightCount::Auto), b) => Some(b.unwrap_or(pipeline::DEFAULT_BUDGET_DE95)),
            (_, Some(b)) => Some(b),
            (None, None) if per_light => Some(pipeline::DEFAULT_BUDGET_DE95),
            (_, None) => None,
        }
    }

    /// These flags as the pipeline's overrides.
    pub fn overrides(&self) -> Overrides {
        Overrides {
            method: self.method,
            encoding: self.encoding,
            min_angle_rad: self.min_angle.map(f64::to_radians),
            env_grid: self.env_grid,
            map_height: Some(self.map_height),
            bounce: Some(!self.no_bounce),
            // Unset where nothing was given: the pipeline's defaults (per-light's count
            // chosen) apply to the method it resolves.
            count: match self.count {
                Some(LightCount::Fixed(n)) => Some(n),
                Some(LightCount::Auto) => Some(pipeline::STILL_MAX_COUNT),
                None => None,
            },
            auto_de95: match (self.count, self.budget) {
                (None, None) => None,
                (Some(LightCount::Auto), b) => {
                    Some(Some(b.unwrap_or(pipeline::DEFAULT_BUDGET_DE95)))
                }
                (_, b) => Some(b),
            },
            sampler: Some(self.sampler),
            adaptation: self.adapt,
            ..Overrides::default()
        }
    }
}

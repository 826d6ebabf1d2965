//! The one path that lights a preset of a scene: every caller (`vitrine relight --scene`,
//! `vitrine board`, `vitrine report` and the app's lighting thread) resolves its settings
//! here ([`Settings::resolve`]) and lights through [`light_preset`], so they cannot
//! disagree on an encoding, a merge angle, a grid or a map height.
//!
//! Defaults are stated once, here: [`DEFAULT_MAP_HEIGHT`], [`DEFAULT_LIGHT_COUNT`], the
//! merge at the capture light's measured width (the paper's §III-B), the grid each preset
//! needs ([`default_grid`]), the bounce on, the scene's capture encoding over the
//! file's sidecar. Ranges ([`MAP_HEIGHTS`], [`ENV_GRIDS`], [`LIGHT_COUNTS`]) are checked
//! here too; the CLI checks the same constants before it loads anything.

use std::ops::RangeInclusive;
use std::time::Instant;

use glam::DVec3;

use super::grid::SumGrid;
use super::sums::Sums;
use super::{frame::ArtworkFrame, Environment, Exposure, Method, Options, RelightError, Relit};
use crate::color::adapt::{Adaptation, Cat};
use crate::envmap::shares::{KeptPartitions, LightKey, RoomKey};
use crate::envmap::{luminance, LatLong, RasterCache, RasterOptions};
use crate::rti::{Encoding, Rti};
use crate::sampling::{self, DirLight};
use crate::scene::lux::{lux_report_with, scene_lux_with, ArtworkLux, LuxReport, SurfaceLux};
use crate::scene::model::SceneError;
use crate::scene::Scene;
use crate::stats::time_ms;

/// Height (texels; the width is twice it) of the maps rasterised from a scene, unless a
/// caller asks otherwise ([`crate::envmap::raster::DEFAULT_HEIGHT`]: 128).
pub const DEFAULT_MAP_HEIGHT: usize = crate::envmap::raster::DEFAULT_HEIGHT;
/// The app's live map height: half the default, a quarter of the rasterising time.
pub const LIVE_MAP_HEIGHT: usize = 64;
/// Map heights a scene may be rasterised at (a 2048-high map is 50 MB of f32 RGB).
pub const MAP_HEIGHTS: RangeInclusive<usize> = 8..=2048;
/// K of the K × K grid of environments over the artwork.
pub const ENV_GRIDS: RangeInclusive<usize> = 1..=9;
/// Lights sampled from a map for `lights` and `per-light` (the paper's 256).
pub const DEFAULT_LIGHT_COUNT: usize = 256;
/// Lights a map may be sampled into.
pub const LIGHT_COUNTS: RangeInclusive<usize> = 1..=65_536;
/// Bands of the SH projection for `hsh-sh` (the paper's 3).
pub const DEFAULT_SH_ORDER: usize = 3;
/// SH orders the projection supports.
pub const SH_ORDERS: RangeInclusive<usize> = 1..=8;

/// Why a preset could not be lit.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// The scene or its preset is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The relighting itself failed.
    #[error(transparent)]
    Relight(#[from] RelightError),
    /// A setting outside its range, or one the artwork cannot take.
    #[error("{scene}: {why}")]
    Setting {
        /// The scene file.
        scene: String,
        /// What is wrong and what would do.
        why: String,
    },
}

/// What a caller asks for instead of the defaults; `None` everywhere is the defaults.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overrides {
    /// The relighting method (default [`default_method`]: per-light, its count chosen).
    pub method: Option<Method>,
    /// How the file's values are encoded (default: the scene's capture settings, else the
    /// file's sidecar).
    pub encoding: Option<Encoding>,
    /// Merge sampled lights closer than this, radians (default: the capture light's
    /// angular width where the scene states it, else no merge).
    pub min_angle_rad: Option<f64>,
    /// K of the K × K grid (default: what each preset needs).
    pub env_grid: Option<usize>,
    /// Map height in texels (default [`DEFAULT_MAP_HEIGHT`]).
    pub map_height: Option<usize>,
    /// The one bounce off the room's surfaces (default on).
    pub bounce: Option<bool>,
    /// Lights sampled for `lights` and `per-light` (default [`DEFAULT_LIGHT_COUNT`]; the
    /// most, where the count is chosen).
    pub count: Option<usize>,
    /// Whether `per-light` chooses its light count per environment: `Some(Some(budget))`
    /// within a ΔE95 budget in [`super::adaptive::BUDGETS_DE95`]
    /// ([`super::adaptive::choose`]), `Some(None)` always `count` (default: chosen within
    /// [`DEFAULT_BUDGET_DE95`] for `per-light` when no `count` is given, else `count`).
    pub auto_de95: Option<Option<f64>>,
    /// How lights are sampled (default median cut).
    pub sampler: Option<sampling::Method>,
    /// SH bands for `hsh-sh` (default [`DEFAULT_SH_ORDER`]).
    pub sh_order: Option<usize>,
    /// `E_c`, the capture light's illuminance at normal incidence in lux (default: the
    /// scene's capture settings, else 1).
    pub capture_lux: Option<f64>,
    /// The display exposure (default: each image exposed for its own centre).
    pub exposure: Option<Exposure>,
    /// The display's chromatic adaptation (default: [`Adaptation::Visitor`]).
    pub adaptation: Option<Adaptation>,
}

/// Settings resolved for one scene and artwork: what every caller lights with.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// The method, one the artwork takes.
    pub method: Method,
    /// How the file's values are encoded.
    pub encoding: Encoding,
    /// Merge angle of sampled lights, radians (0: no merge).
    pub min_angle_rad: f64,
    /// K of the K × K grid; `None`: what each preset needs ([`default_grid`]).
    pub env_grid: Option<usize>,
    /// Map height in texels (width twice).
    pub map_height: usize,
    /// The one bounce off the room's surfaces.
    pub bounce: bool,
    /// Lights sampled for `lights` and `per-light` (the most, where `auto_de95` is set).
    pub count: usize,
    /// `per-light`'s ΔE95 budget where it chooses its light count per environment
    /// ([`Options::auto_de95`]); `None`: always `count`.
    pub auto_de95: Option<f64>,
    /// How lights are sampled.
    pub sampler: sampling::Method,
    /// SH bands for `hsh-sh`.
    pub sh_order: usize,
    /// `E_c` in lux: the illuminance the capture's light gave at normal incidence.
    pub capture_lux: f64,
    /// Whether `capture_lux` was stated (by the scene or the caller) rather than assumed.
    pub capture_lux_known: bool,
    /// The display exposure.
    pub exposure: Exposure,
    /// The display's chromatic adaptation (images only: figures and EXR are as lit).
    pub adaptation: Adaptation,
}

/// The method stills, boards and `relight` use unless told otherwise: `per-light` with its
/// light count chosen per environment within [`DEFAULT_BUDGET_DE95`] (at most
/// [`STILL_MAX_COUNT`] lights), the report's fastest setting invisible against `reference`
/// under every environment it measures (`vitrine report`; the sums of Eq. 3 are not: they
/// decode the total of the lights, which for the sRGB-encoded files museums have is up to
/// ΔE95 24 too dark under broad light). Any file takes it (PTM and HSH).
pub fn default_method(_rti: &Rti) -> Method {
    Method::PerLight
}

/// The ΔE95 budget the default light count is chosen within
/// ([`super::adaptive::DEFAULT_BUDGET_DE95`]: a quarter below the just noticeable 1).
pub const DEFAULT_BUDGET_DE95: f64 = super::adaptive::DEFAULT_BUDGET_DE95;
/// The most lights the default count may reach in a still (broad probes need 512–1024
/// for [`DEFAULT_BUDGET_DE95`]).
pub const STILL_MAX_COUNT: usize = super::adaptive::DEFAULT_MAX_COUNT;
/// The lights of the app's live preview (`per-light`, a fixed count). `vitrine report`
/// over the five probes and every bundled preset measured 512 median-cut lights at worst
/// ΔE95 0.76 and at most 30.7 ms a frame for the bundled 0.16-megapixel icon on the
/// project's 2-core Xeon, within the 33 ms of a live frame (its live pick); on the AMD
/// EPYC of a later run, where the kernel is 2.5 times slower, 57 ms, and the report picks
/// 256 (worst 0.84, 32.5 ms). 512 is kept: 256 lights reached ΔE95 1.82 under a probe
/// turned where the report never looked (`tests/adaptive.rs`), and a drag is drawn from
/// re-weighted lights a level coarser. A fixed count and not the adaptive choice:
/// choosing costs 5–20 ms a lighting change, which a drag pays every frame.
pub const LIVE_COUNT: usize = 512;

/// The encoding an artwork is lit with: what the scene's capture settings state
/// (`capture.encoding`), else what the file's sidecar says.
pub fn encoding_of(scene_states: Option<Encoding>, file_encoding: Encoding) -> Encoding {
    scene_states.unwrap_or(file_encoding)
}

fn in_range<T: PartialOrd + std::fmt::Display>(
    scene: &Scene,
    what: &str,
    v: T,
    range: &RangeInclusive<T>,
) -> Result<T, PipelineError> {
    if range.contains(&v) {
        Ok(v)
    } else {
        Err(PipelineError::Setting {
            scene: scene.path.display().to_string(),
            why: format!("{what} {v} is outside {}..={}", range.start(), range.end()),
        })
    }
}

impl Settings {
    /// Resolve `ov` against the scene's capture settings and the artwork (`rti`, whose
    /// sidecar states `file_encoding`). A method the file cannot take, or a value out of
    /// range, is an error naming the scene.
    pub fn resolve(
        scene: &Scene,
        rti: &Rti,
        file_encoding: Encoding,
        ov: &Overrides,
    ) -> Result<Self, PipelineError> {
        let setting =
            |why: String| PipelineError::Setting { scene: scene.path.display().to_string(), why };
        let method = ov.method.unwrap_or_else(|| default_method(rti));
        if method.applicable(rti) != method {
            let (is, for_) = if matches!(rti, Rti::Hsh(_)) {
                ("HSH", "PTMs and web-format RTIs")
            } else {
                (rti.family(), "HSH files")
            };
            return Err(setting(format!(
                "method {} is for {for_}, and this artwork is {is} (try {})",
                method.name(),
                method.applicable(rti).name()
            )));
        }
        let env_grid = match ov.env_grid {
            Some(k) => Some(in_range(scene, "the environment grid", k, &ENV_GRIDS)?),
            None => None,
        };
        if method == Method::Reference && env_grid.is_some_and(|k| k > 1) {
            return Err(setting(
                "method reference evaluates one environment: use a 1 × 1 grid".into(),
            ));
        }
        let min_angle_rad = match ov.min_angle_rad {
            Some(a) if a.is_finite() && (0.0..std::f64::consts::PI).contains(&a) => a,
            Some(a) => {
                return Err(setting(format!(
                    "merge angle {:.3}° is outside 0..180°",
                    a.to_degrees()
                )))
            }
            None => scene.artwork.capture_angular_width_rad.unwrap_or(0.0),
        };
        let capture_lux = match ov.capture_lux.or(scene.artwork.capture_illuminance_lux) {
            Some(l) if l.is_finite() && l > 0.0 => l,
            Some(l) => return Err(setting(format!("capture illuminance {l} lx must be positive"))),
            None => 1.0,
        };
        let auto_de95 = match ov.auto_de95.flatten() {
            Some(b) if super::adaptive::BUDGETS_DE95.contains(&b) => Some(b),
            Some(b) => {
                let r = super::adaptive::BUDGETS_DE95;
                return Err(setting(format!(
                    "the ΔE95 budget {b} is outside {}..={}",
                    r.start(),
                    r.end()
                )));
            }
            // The default: per-light chooses its count, unless a count was given.
            None if ov.auto_de95.is_none() && ov.count.is_none() && method == Method::PerLight => {
                Some(DEFAULT_BUDGET_DE95)
            }
            None => None,
        };
        let default_count = if auto_de95.is_some() && ov.count.is_none() {
            STILL_MAX_COUNT
        } else {
            DEFAULT_LIGHT_COUNT
        };
        let exposure = ov.exposure.unwrap_or(Exposure::Auto { ev: 0.0 });
        match exposure {
            Exposure::Lux(l) if !(l.is_finite() && l > 0.0) => {
                return Err(setting(format!("exposure {l} lx must be positive")))
            }
            Exposure::Auto { ev } if !ev.is_finite() => {
                return Err(setting(format!("exposure {ev} EV must be finite")))
            }
            _ => {}
        }
        Ok(Self {
            method,
            encoding: ov
                .encoding
                .unwrap_or_else(|| encoding_of(scene.artwork.encoding, file_encoding)),
            min_angle_rad,
            env_grid,
            map_height: in_range(
                scene,
                "the map height",
                ov.map_height.unwrap_or(DEFAULT_MAP_HEIGHT),
                &MAP_HEIGHTS,
            )?,
            bounce: ov.bounce.unwrap_or(true),
            count: in_range(
                scene,
                "the light count",
                ov.count.unwrap_or(default_count),
                &LIGHT_COUNTS,
            )?,
            auto_de95,
            sampler: ov.sampler.unwrap_or(sampling::Method::MedianCut),
            sh_order: in_range(
                scene,
                "the SH order",
                ov.sh_order.unwrap_or(DEFAULT_SH_ORDER),
                &SH_ORDERS,
            )?,
            capture_lux,
            capture_lux_known: ov.capture_lux.is_some()
                || scene.artwork.capture_illuminance_lux.is_some(),
            exposure,
            adaptation: ov.adaptation.unwrap_or_default(),
        })
    }

    /// The relighting options these settings give.
    pub fn relight_options(&self) -> Options {
        Options {
            method: self.method,
            count: self.count,
            sampler: self.sampler,
            min_angle_rad: self.min_angle_rad,
            encoding: self.encoding,
            capture_lux: self.capture_lux,
            rotate_rad: 0.0,
            sh_order: self.sh_order,
            auto_de95: self.auto_de95,
        }
    }

    /// How maps are rasterised (at the artwork's centre; [`environments`] moves it).
    pub fn raster(&self) -> RasterOptions {
        RasterOptions { height: self.map_height, bounce: self.bounce, ..RasterOptions::default() }
    }

    /// K of the grid `scene` (a preset applied) is lit with: 1 for `reference`, else the
    /// asked grid or what the scene needs.
    pub fn grid_for(&self, scene: &Scene) -> usize {
        if self.method == Method::Reference {
            1
        } else {
            self.env_grid.unwrap_or_else(|| default_grid(scene))
        }
    }
}

/// What a caller needs from [`light_preset`] beyond the figures every caller gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Want {
    /// The relit image at the artwork's resolution ([`Lit::relit`]).
    pub image: bool,
    /// Each grid node's sums ([`Lit::nodes`]; sum-based methods) or lights
    /// ([`Lit::node_lights`]; per-light methods).
    pub nodes: bool,
    /// Lights sampled at the centre node: `Some(n)` for `n` median-cut lights merged at the
    /// settings' angle (thumbnails), `None` for the method's own (none for the methods that
    /// sample none).
    pub centre_lights: Option<usize>,
    /// Columns × rows of the lux grid over the artwork.
    pub lux_grid: (usize, usize),
    /// Per-light by a fixed count of median-cut lights: where the cache keeps the nodes'
    /// partitions from a sampling of the same fixtures at weights within a factor of 2 of
    /// these (a dimming gesture), make each node's lights from its partition — the exact
    /// light of the new map in the same regions, merged as before — instead of sampling
    /// afresh ([`Lit::lights_reweighted`]). The app's live frames ask it while a gesture
    /// goes on and sample afresh when it rests; nothing else does.
    pub reweight_lights: bool,
    /// Every work's lux figures and every calculation surface's ([`Lit::artworks_lux`],
    /// [`Lit::surfaces`]), not the lit work's alone: the app's readouts of a wall.
    pub every_work: bool,
}

impl Default for Want {
    fn default() -> Self {
        Self {
            image: true,
            nodes: false,
            centre_lights: None,
            lux_grid: crate::scene::lux::DEFAULT_GRID,
            reweight_lights: false,
            every_work: false,
        }
    }
}

/// Where the time of one [`light_preset`] went, milliseconds (added up over several with
/// `+=`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timings {
    /// Rasterising the K × K maps.
    pub raster_ms: f64,
    /// Sampling, sums and the relit image.
    pub relight_ms: f64,
    /// The lux figures.
    pub lux_ms: f64,
}

impl std::ops::AddAssign for Timings {
    fn add_assign(&mut self, o: Self) {
        self.raster_ms += o.raster_ms;
        self.relight_ms += o.relight_ms;
        self.lux_ms += o.lux_ms;
    }
}

/// One preset lit: what every caller reads.
#[derive(Debug, Clone)]
pub struct Lit {
    /// The preset (`None`: the scene as saved).
    pub preset: Option<String>,
    /// The scene with the preset applied.
    pub scene: Scene,
    /// K of the K × K grid of environments.
    pub k: usize,
    /// The environments at the grid's nodes, rows from the top ([`SumGrid::node_position`]).
    pub environments: Vec<Environment>,
    /// The relit artwork, when asked ([`Want::image`]).
    pub relit: Option<Relit>,
    /// The sums of each node, when asked and the method has sums ([`Want::nodes`]).
    pub nodes: Vec<Sums>,
    /// Each node's lights, when asked and the method evaluates lights per pixel
    /// ([`Want::nodes`]; [`super::per_light_nodes`]): what the GPU paths draw.
    pub node_lights: Vec<Vec<(DVec3, DVec3)>>,
    /// The artwork centre's illuminance by its environment over `E_c`, linear RGB
    /// ([`Lit::centre_ratio`]: its luminance).
    pub centre_rgb: DVec3,
    /// Lights sampled per node (the last node's; 0 for the methods that sample none).
    pub lights_per_node: usize,
    /// Lights sampled at the centre node ([`Want::centre_lights`]).
    pub centre_lights: Vec<DirLight>,
    /// The centre's illuminance by its environment map (bounce included), lux.
    pub centre_map_lux: f64,
    /// `vitrine lux` for this preset on the asked grid.
    pub lux: LuxReport,
    /// Where [`Want::every_work`] asked: each work's figures, in the file's order (the lit
    /// one's equal to `lux`); else empty.
    pub artworks_lux: Vec<ArtworkLux>,
    /// Where [`Want::every_work`] asked: each calculation surface's figures; else empty.
    pub surfaces: Vec<SurfaceLux>,
    /// Fixtures on, of [`Lit::fixtures`].
    pub fixtures_on: usize,
    /// Fixtures in the scene.
    pub fixtures: usize,
    /// Electrical power of the electric fixtures on, dimmed (W).
    pub power_w: f64,
    /// Whether every fixture on states its power.
    pub power_known: bool,
    /// Where the time went.
    pub timings: Timings,
    /// Whether the nodes' lights were made from kept partitions ([`Want::reweight_lights`])
    /// rather than sampled afresh.
    pub lights_reweighted: bool,
}

impl Lit {
    /// The artwork centre's illuminance by its environment over `E_c` (luminance).
    pub fn centre_ratio(&self) -> f64 {
        luminance(self.centre_rgb)
    }

    /// The chromatic adaptation `adaptation` asks for this preset's images: to the light
    /// on the artwork's centre at its illuminance ([`Relit::cat`]'s, from the figures).
    pub fn cat(&self, adaptation: Adaptation, capture_lux: f64) -> Cat {
        Cat::at_centre(adaptation, self.centre_rgb, capture_lux)
    }

    /// The nodes' sums or lights ([`Want::nodes`]) taken out as what
    /// [`super::Prepared::relit_at`] relights any window or band of rows from: for the
    /// pixels of an image not made whole.
    pub fn take_prepared(&mut self, method: Method) -> super::Prepared {
        if method.is_per_light() {
            super::Prepared::PerLight(super::NodeLights {
                nodes: std::mem::take(&mut self.node_lights),
                centre_rgb: self.centre_rgb,
                lights_per_node: self.lights_per_node,
                centre_lights: Vec::new(),
            })
        } else {
            let grid = SumGrid { k: self.k, nodes: std::mem::take(&mut self.nodes) };
            super::Prepared::Sums(grid, self.lights_per_node)
        }
    }

    /// The centre node's environment.
    pub fn centre(&self) -> &Environment {
        &self.environments[centre_index(self.k)]
    }

    /// The centre node's map (a scene's environments are maps).
    pub fn centre_map(&self) -> Option<&LatLong> {
        match self.centre() {
            Environment::Map(m) => Some(m),
            Environment::Lights(_) => None,
        }
    }
}

/// Fixtures nearer than this many artwork diagonals make the light vary across it.
pub const NEAR_DIAGONALS: f64 = 5.0;

/// The grid a scene needs: 3 × 3 when a fixture is nearer than [`NEAR_DIAGONALS`] artwork
/// diagonals to its centre (falloff across the artwork shows), else 1 × 1 (the paper's
/// single point).
pub fn default_grid(scene: &Scene) -> usize {
    use crate::scene::model::Light;
    let a = &scene.artwork;
    let reach = NEAR_DIAGONALS * (a.width_m * a.width_m + a.height_m * a.height_m).sqrt();
    let centroid = |p: &[DVec3]| p.iter().sum::<DVec3>() / p.len().max(1) as f64;
    let near = scene.fixtures.iter().filter(|f| f.output() > 0.0).any(|f| {
        let at = match &f.light {
            Light::Track { position, .. } => Some(*position),
            Light::Area { polygon, .. } => Some(centroid(polygon)),
            Light::Skylight(s) => Some(centroid(&s.polygon)),
            Light::Distant { .. } => None,
        };
        at.is_some_and(|p| p.distance(a.center) < reach)
    });
    if near {
        3
    } else {
        1
    }
}

/// The index of the grid's centre node (the top-left of the middle four for even K).
pub fn centre_index(k: usize) -> usize {
    (k / 2) * k + k / 2
}

/// Maps of `scene` rasterised at the nodes of a `k × k` grid over its artwork (rows from
/// the top, [`SumGrid::node_position`]).
pub fn environments(scene: &Scene, k: usize, raster: &RasterOptions) -> Vec<Environment> {
    environments_with(scene, k, raster, &mut RasterCache::default())
}

/// The raster options of each node of a `k × k` grid over `scene`'s artwork (rows from
/// the top, [`SumGrid::node_position`]): `raster` seen from the node.
pub fn grid_nodes(scene: &Scene, k: usize, raster: &RasterOptions) -> Vec<RasterOptions> {
    let k = k.max(1);
    (0..k * k)
        .map(|n| {
            let (s, t) = SumGrid::node_position(k, n / k, n % k);
            RasterOptions { at: Some(scene.artwork.point(s, t)), ..raster.clone() }
        })
        .collect()
}

/// [`environments`] through `cache` ([`crate::envmap::rasterise_nodes`]): the parts an
/// earlier call made for the same fixtures, room and nodes are reused, so that an edit
/// re-draws only the fixtures it touched; the nodes share the bounce's patch light, and
/// what is drawn and summed is drawn and summed in parallel.
pub fn environments_with(
    scene: &Scene,
    k: usize,
    raster: &RasterOptions,
    cache: &mut RasterCache,
) -> Vec<Environment> {
    crate::envmap::rasterise_nodes(scene, &grid_nodes(scene, k, raster), cache)
        .into_iter()
        .map(|(map, _)| Environment::Map(map))
        .collect()
}

/// Light `preset` of `base` (`None`: the scene as saved) on `rti` with `settings`.
pub fn light_preset(
    base: &Scene,
    preset: Option<&str>,
    rti: &Rti,
    settings: &Settings,
    want: &Want,
) -> Result<Lit, PipelineError> {
    light_preset_with(base, preset, rti, settings, want, &mut RasterCache::default())
}

/// [`light_preset`] rasterising through `cache` ([`environments_with`]): the app's
/// lighting thread keeps one, so that a drag step re-draws the dragged fixture alone.
pub fn light_preset_with(
    base: &Scene,
    preset: Option<&str>,
    rti: &Rti,
    settings: &Settings,
    want: &Want,
    cache: &mut RasterCache,
) -> Result<Lit, PipelineError> {
    let scene = match preset {
        Some(p) => base.with_preset(p)?,
        None => base.clone(),
    };
    let frame = ArtworkFrame::of(&scene.artwork);
    let opts = settings.relight_options();
    let k = settings.grid_for(&scene);
    let (raster_ms, environments) =
        time_ms(|| environments_with(&scene, k, &settings.raster(), cache));

    let t = Instant::now();
    let centre = &environments[centre_index(k)];
    // Per-light's own centre lights come with its nodes' (sampled once).
    let mut centre_lights = match want.centre_lights {
        Some(n) => super::lights_of(
            centre,
            &Options { count: n.max(1), sampler: sampling::Method::MedianCut, ..opts.clone() },
        ),
        None if settings.method == Method::Lights => super::lights_of(centre, &opts),
        None => Vec::new(),
    };
    let mut node_lights = Vec::new();
    let mut lights_reweighted = false;
    let (relit, centre_rgb, nodes, lights_per_node) = if settings.method.is_per_light() {
        // The fixtures' weights and the grid's key, for partitions kept between calls.
        let weights: Vec<(u64, f64)> = scene
            .fixtures
            .iter()
            .filter(|f| f.on && f.output() > 0.0)
            .map(|f| (LightKey::of(f).id(), f.output() * luminance(f.color)))
            .collect();
        let raster = settings.raster();
        let a = &scene.artwork;
        let key = RasterCache::partitions_key(
            &[
                k as u64,
                raster.height as u64,
                u64::from(raster.bounce),
                raster.patch_m.to_bits(),
                opts.count as u64,
                opts.min_angle_rad.to_bits(),
                RoomKey::of(&scene, raster.patch_m).id(),
            ],
            &[a.point(0.0, 0.0), a.point(1.0, 0.0), a.point(0.0, 1.0), a.normal],
        );
        let kept = if want.reweight_lights { cache.partitions(key) } else { None };
        let reuse = kept.as_ref().filter(|kp| kp.fit(&weights)).map(|kp| kp.parts.as_slice());
        let (mut nl, made) = super::per_light_nodes_with(rti, &environments, &frame, &opts, reuse)?;
        lights_reweighted = made.iter().all(|m| matches!(m, super::NodeSampling::Reused));
        // Every node sampled afresh with its partition: those are kept.
        let parts: Option<Vec<_>> = made
            .into_iter()
            .map(|m| match m {
                super::NodeSampling::Sampled(p) => p,
                super::NodeSampling::Reused => None,
            })
            .collect();
        if let Some(parts) = parts {
            cache.keep_partitions(key, KeptPartitions { parts, weights });
        }
        if want.centre_lights.is_none() && settings.method == Method::PerLight {
            centre_lights = std::mem::take(&mut nl.centre_lights);
        }
        let relit = want.image.then(|| {
            nl.relit(
                rti,
                super::per_light::per_light_grid(rti, &nl.nodes, opts.encoding),
                opts.method,
            )
        });
        let ratio = nl.centre_rgb;
        let count = nl.lights_per_node;
        if want.nodes {
            node_lights = nl.nodes;
        }
        (relit, ratio, Vec::new(), count)
    } else {
        let mut nodes = Vec::with_capacity(environments.len());
        let mut lights_per_node = 0;
        for env in &environments {
            let (s, n) = super::sums_of(rti, env, &frame, &opts)?;
            lights_per_node = n;
            nodes.push(s);
        }
        let grid = SumGrid { k, nodes };
        let relit = want.image.then(|| super::relit_from_grid(rti, &grid, lights_per_node, &opts));
        let ratio = super::centre_rgb_of(&grid.nodes, k);
        (relit, ratio, if want.nodes { grid.nodes } else { Vec::new() }, lights_per_node)
    };
    let relight_ms = t.elapsed().as_secs_f64() * 1e3;

    let centre_map_lux = match centre {
        Environment::Map(m) => luminance(m.illuminance(frame.normal)),
        Environment::Lights(l) => luminance(
            l.iter().map(|l| l.rgb * l.direction.dot(frame.normal).max(0.0)).sum::<DVec3>(),
        ),
    };
    let (lux_ms, (lux, artworks_lux, surfaces)) = time_ms(|| {
        if want.every_work {
            let (cols, rows) = want.lux_grid;
            let all = scene_lux_with(&scene, preset, cols, rows, true, cache);
            (all.selected, all.artworks, all.surfaces)
        } else {
            (
                lux_report_with(&scene, preset, want.lux_grid.0, want.lux_grid.1, cache),
                vec![],
                vec![],
            )
        }
    });
    let (power_w, power_known) = scene.power_w();
    Ok(Lit {
        preset: preset.map(str::to_string),
        fixtures_on: scene.fixtures_on(),
        fixtures: scene.fixtures.len(),
        scene,
        k,
        environments,
        relit,
        nodes,
        node_lights,
        centre_rgb,
        lights_per_node,
        centre_lights,
        centre_map_lux,
        lux,
        artworks_lux,
        surfaces,
        power_w,
        power_known,
        timings: Timings { raster_ms, relight_ms, lux_ms },
        lights_reweighted,
    })
}

//! The app's background thread: everything slow — loading the artwork, rasterising the
//! scene at the artwork's grid of points, sampling, the sums (or for `per-light` each
//! node's lights, packed for the GPU preview), the lux figures, CPU images for the files
//! the GPU preview cannot draw, and exports — runs here, so the UI never waits. Jobs
//! coalesce: the thread always takes the newest, and the UI shows the last finished frame
//! until the next arrives.

use std::path::PathBuf;
use std::sync::mpsc::{Receiver, Sender, TryRecvError};
use std::sync::Arc;
use std::time::Instant;

use crate::color::adapt::{Adaptation, Cat};
use crate::gpu::per_light::{PackedLights, PREVIEW_LIGHTS_MAX_BYTES};
use crate::gpu::preview::{Layout, Lighting, NodeGpu, PerLightLighting, PreviewLighting};
use crate::relight::{pipeline, Exposure, Method, NodeLights, Prepared};
use crate::rti::pyramid::{self, Pyramid, Window};
use crate::rti::{Rti, RtiFile};
use crate::sampling::DirLight;
use crate::scene::document::SceneFile;
use crate::scene::lux::LuxReport;
use crate::scene::Scene;

/// Points per side of the lux grid across the artwork for the overlay and readouts
/// (12 × 12 per side of the split).
pub const LUX_GRID: usize = 12;

/// Width the environment panel's map plot is enlarged to (at least): the side panel shows
/// it a few hundred points wide, and it is made and uploaded each lighting frame.
pub const MAP_PLOT_WIDTH: usize = 512;

/// How the preview relights: the app's live choices, handed to the one lighting pipeline
/// ([`pipeline::Settings::resolve`]) as overrides.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// The method asked for (one the file cannot take falls back to the exact one it can).
    pub method: Method,
    /// Lights sampled for `lights` and `per-light` (the most, where `auto`).
    pub count: usize,
    /// `per-light` chooses its count per map within [`pipeline::DEFAULT_BUDGET_DE95`].
    pub auto: bool,
    /// Merge angle of sampled lights (degrees); `None`: the capture light's width.
    pub min_angle_deg: Option<f64>,
    /// How lights are sampled.
    pub sampler: crate::sampling::Method,
    /// Map height in texels (width twice).
    pub map_height: usize,
    /// K of the K × K grid (`None`: what the scene needs, [`pipeline::default_grid`]).
    pub grid: Option<usize>,
    /// The one bounce off the room's surfaces.
    pub bounce: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            // The report's live recommendation: per-light at a fixed count
            // ([`pipeline::LIVE_COUNT`]); the adaptive choice is a checkbox away.
            method: Method::PerLight,
            count: pipeline::LIVE_COUNT,
            auto: false,
            min_angle_deg: None,
            sampler: crate::sampling::Method::MedianCut,
            map_height: pipeline::LIVE_MAP_HEIGHT,
            grid: None,
            bounce: true,
        }
    }
}

impl Settings {
    /// These settings as the pipeline's overrides, for `rti` (a method it cannot take
    /// becomes the exact one it can; `reference` takes one environment, every other method
    /// the grid).
    pub fn overrides(
        &self,
        rti: &crate::rti::Rti,
        exposure: Exposure,
        adaptation: Adaptation,
    ) -> pipeline::Overrides {
        let method = self.method.applicable(rti);
        pipeline::Overrides {
            method: Some(method),
            min_angle_rad: self.min_angle_deg.map(f64::to_radians),
            env_grid: if method == Method::Reference { None } else { self.grid },
            map_height: Some(self.map_height),
            bounce: Some(self.bounce),
            count: Some(self.count),
            auto_de95: Some(self.auto.then_some(pipeline::DEFAULT_BUDGET_DE95)),
            sampler: Some(self.sampler),
            exposure: Some(exposure),
            adaptation: Some(adaptation),
            ..pipeline::Overrides::default()
        }
    }
}

/// One lighting request: a copy of the document and everything the frame depends on.
#[derive(Debug, Clone)]
pub struct Job {
    /// Counts the jobs sent, so the UI knows which state a frame answers.
    pub generation: u64,
    /// The scene document as edited (unsaved edits included).
    pub doc: SceneFile,
    /// The work lit (its index among the document's works).
    pub artwork: usize,
    /// Where the document lives: its relative file references resolve from here.
    pub path: PathBuf,
    /// The presets to light (A, and B for the split view); `None` is the scene as saved.
    pub sides: Vec<Option<String>>,
    /// The method, sampling, map and grid choices of the preview.
    pub settings: Settings,
    /// For the CPU image (no GPU preview, or lights past what it binds): the display
    /// exposure.
    pub exposure: Exposure,
    /// For the CPU image and the export: the display's chromatic adaptation (each side to
    /// the light on its work).
    pub adaptation: Adaptation,
    /// Make display images on the CPU (the GPU preview is unavailable); otherwise the
    /// frame carries the GPU preview's lighting: sums, or for `per-light` every node's
    /// lights.
    pub cpu_image: bool,
    /// Also write the first side's full-resolution image here (PNG).
    pub export: Option<PathBuf>,
    /// For CPU images: the window of the artwork's pyramid the preview shows
    /// ([`crate::rti::pyramid`]), relit besides the whole base level where it is finer;
    /// `None`: the whole artwork at its own resolution.
    pub view: Option<Window>,
}

/// Pixels of the level the CPU preview relights whole beneath the view's window
/// ([`pyramid::base_level`]): a 402 × 395 capture is its own base; a 12 000 × 8 000 one is
/// drawn from its 375 × 250 level where the window does not reach.
pub const BASE_PIXELS: usize = 1 << 18;

/// What the UI asks of the lighting thread; of each kind only the newest queued is done.
pub enum Request {
    /// Load this RTI (a PTM, an HSH or a Relight web folder) as the artwork; lighting jobs
    /// wait for it.
    Artwork(PathBuf),
    /// Light the loaded artwork for this job.
    Light(Box<Job>),
}

/// One lit state.
#[derive(Debug, Clone)]
pub struct Side {
    /// The preset lit (`None`: the scene as saved).
    pub preset: Option<String>,
    /// Illuminance across the artwork on a [`LUX_GRID`] × [`LUX_GRID`] grid, its
    /// uniformity, annual exposure and CIE 157 verdict (lux; the palette's 24° spot of
    /// 2 600 cd gives about 360 lx undimmed from 2.5 m at 30° incidence).
    pub lux: LuxReport,
    /// Every work's figures where the scene has several (the readouts' verdicts of the
    /// others), in the file's order; empty for one work.
    pub artworks_lux: Vec<crate::scene::lux::ArtworkLux>,
    /// Each calculation surface's figures.
    pub surfaces: Vec<crate::scene::lux::SurfaceLux>,
    /// The artwork centre's illuminance over `E_c` by the environment, linear RGB (its
    /// luminance for auto exposure, its colour for the chromatic adaptation).
    pub centre_rgb: glam::DVec3,
    /// The centre node's sampled lights (empty for methods that sample none).
    pub lights: Vec<DirLight>,
    /// The centre node's map tone-mapped with the lights as dots: width, height, RGB.
    pub map_plot: (usize, usize, Vec<u8>),
    /// Fixtures switched on and not dimmed to zero under this preset.
    pub fixtures_on: usize,
    /// Electrical power of the fixtures on, dimmed, in watts (a 12 W LED spot at half
    /// dimming counts 6 W); fixtures that state no power count nothing.
    pub power_w: f64,
    /// Whether every electric fixture on states its power.
    pub power_known: bool,
    /// RGBA8 of the whole artwork, when the job asked for CPU images: at the artwork's
    /// resolution, or (a job with a view) at its pyramid's base level, [`Side::image_window`].
    pub image: Option<Arc<Vec<u8>>>,
    /// Which level [`Side::image`] is, whole.
    pub image_window: Option<Window>,
    /// The view's window relit at its finer level (a job with a view finer than the base).
    pub detail: Option<(Window, Arc<Vec<u8>>)>,
}

impl Side {
    /// The artwork centre's illuminance over `E_c` (luminance), for auto exposure.
    pub fn centre_ratio(&self) -> f64 {
        crate::color::luminance(self.centre_rgb)
    }

    /// The chromatic adaptation `adaptation` asks for this side's picture: to the light
    /// on its work ([`crate::relight::Relit::cat`], from the same figures).
    pub fn cat(&self, adaptation: Adaptation, capture_lux: f64) -> Cat {
        Cat::at_centre(adaptation, self.centre_rgb, capture_lux)
    }
}

/// Where a frame's time went on the lighting thread, in milliseconds.
#[derive(Debug, Clone, Default)]
pub struct Timings {
    /// Rasterising, sums (or the per-light image) and lux figures, summed over the sides.
    pub lighting: pipeline::Timings,
    /// The whole job, scene validation and exports included (ms).
    pub total_ms: f64,
}

/// The lighting thread's answer to a [`Job`]: every side lit, and what the preview needs.
#[derive(Debug, Clone)]
pub struct Frame {
    /// The [`Job::generation`] this answers.
    pub generation: u64,
    /// The settings asked for (the method shown may differ: see `message`).
    pub settings: Settings,
    /// One per side of the job, A first.
    pub sides: Vec<Side>,
    /// K of the K × K grid of environments used.
    pub k: usize,
    /// The GPU preview's lighting and lux: the nodes' sums, or for `per-light` the nodes'
    /// lights (`None`: the sides' CPU images are the preview).
    pub lighting: Option<PreviewLighting>,
    /// Where the time went.
    pub timings: Timings,
    /// `E_c`: the illuminance at normal incidence (lux) that the capture's light gave,
    /// which shows at the capture's brightness (the scene's figure, else 1: relative).
    pub capture_lux: f64,
    /// A note for the status line: an export written, or a method that does not apply.
    pub message: Option<String>,
    /// The method's error against `reference` under side A's centre map, ΔE95 on the
    /// board's evaluation grid ([`crate::report::method_error`]; `None` where it could not
    /// be measured): what the app shows beside the method, and warns of at 1 and above.
    /// The lighting thread sends it after the frame ([`Reply::MethodError`]); [`light`]
    /// fills it in.
    pub method_de95: Option<f64>,
    /// Whether per-light's node lights were re-weighted from the last sampling's
    /// partitions ([`light_reweighting`]): the lighting thread follows such a frame with
    /// one sampled afresh unless a newer job waits.
    pub lights_reweighted: bool,
}

/// What the lighting thread answers; each reply is followed by a call of `notify`.
pub enum Reply {
    /// The artwork of a [`Request::Artwork`] with its pyramid, or why it could not be
    /// loaded.
    Artwork(Result<(Arc<RtiFile>, Arc<Pyramid>), String>),
    /// The averaged pyramid of the artwork loaded last, built after its first frames
    /// ([`PYRAMID_AT_ONCE_PIXELS`]); the last job's frame follows, drawn from it.
    Levels(Arc<Pyramid>),
    /// The frame of a [`Request::Light`], or why the scene could not be lit.
    Frame(Box<Result<Frame, String>>),
    /// The method's error readout of the frame of `generation` ([`Frame::method_de95`]),
    /// measured after it was sent.
    MethodError {
        /// The frame's [`Job::generation`].
        generation: u64,
        /// ΔE95 against `reference`; `None` where it could not be measured.
        de95: Option<f64>,
    },
}

/// The lighting thread could not be started: the system refused a new thread (out of
/// memory, or at its limit of threads or processes).
#[derive(Debug, thiserror::Error)]
#[error(
    "the lighting thread could not start ({0}): nothing can be lit; close other programs \
     (the system is short of memory or threads) and start Vitrine again"
)]
pub struct SpawnError(#[source] std::io::Error);

/// Start the thread; `notify` is called after every reply (the UI asks for a repaint).
/// Returns where requests go and where replies come from, or why the thread did not start.
pub fn spawn(
    notify: impl Fn() + Send + 'static,
) -> Result<(Sender<Request>, Receiver<Reply>), SpawnError> {
    let (tx, rx) = std::sync::mpsc::channel::<Request>();
    let (reply_tx, reply_rx) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name("vitrine-lighting".into())
        .spawn(move || {
            let mut artwork: Option<(Arc<RtiFile>, Arc<Pyramid>)> = None;
            // Every fixture's share of every node's map, kept for the thread's life: a
            // drag step re-draws the dragged fixture alone, dimming re-draws nothing.
            let mut cache = crate::envmap::RasterCache::default();
            // A request that arrived while a readout was due: it goes first.
            let mut waiting: Option<Request> = None;
            // The averaged pyramid of a large artwork, built on a thread of its own while
            // the first frames are drawn from a point-sampled one; the last job, to draw
            // again when it arrives.
            let mut building: Option<Receiver<Pyramid>> = None;
            let mut last_job: Option<Box<Job>> = None;
            loop {
                let next = match waiting.take() {
                    Some(r) => Some(Incoming::Request(r)),
                    None => next_request(&rx, &mut building),
                };
                let first = match next {
                    Some(Incoming::Request(r)) => r,
                    Some(Incoming::Levels(levels)) => {
                        // The averaged levels replace the sampled ones; the view is drawn
                        // again from them.
                        let Some((art, _)) = &artwork else { continue };
                        let levels = Arc::new(levels);
                        artwork = Some((art.clone(), levels.clone()));
                        if reply_tx.send(Reply::Levels(levels)).is_err() {
                            return;
                        }
                        match last_job.take() {
                            Some(j) => Request::Light(j),
                            None => continue,
                        }
                    }
                    None => return,
                };
                // Take the newest of each kind that queued meanwhile.
                let mut load = None;
                let mut job = None;
                let mut take = |r: Request| match r {
                    Request::Artwork(p) => load = Some(p),
                    Request::Light(j) => job = Some(j),
                };
                take(first);
                loop {
                    match rx.try_recv() {
                        Ok(r) => take(r),
                        Err(TryRecvError::Empty) => break,
                        Err(TryRecvError::Disconnected) => return,
                    }
                }
                if let Some(path) = load {
                    let r = RtiFile::load(&path).map_err(|e| e.to_string()).map(|f| {
                        let f = Arc::new(f);
                        let (levels, build) = start_pyramid(&f);
                        building = build;
                        (f, Arc::new(levels))
                    });
                    artwork = r.as_ref().ok().cloned();
                    if reply_tx.send(Reply::Artwork(r)).is_err() {
                        return;
                    }
                    notify();
                }
                if let Some(j) = &job {
                    // Drawn again when the averaged pyramid arrives: without its export.
                    last_job = Some(Box::new(Job { export: None, ..(**j).clone() }));
                }
                if let (Some(job), Some((art, levels))) = (job, &artwork) {
                    // During a gesture the node lights may be re-weighted; at rest (no newer
                    // request) they are sampled afresh and the frame sent again.
                    let mut reweight = true;
                    loop {
                        let lit = light_levels(&job, art, levels, &mut cache, reweight);
                        let (r, check, again) = match lit {
                            Ok((f, check)) => {
                                let again = f.lights_reweighted;
                                (Ok(f), check, again)
                            }
                            Err(e) => (Err(e), None, false),
                        };
                        if reply_tx.send(Reply::Frame(Box::new(r))).is_err() {
                            return;
                        }
                        notify();
                        // A newer request makes this frame old already: it goes first.
                        match rx.try_recv() {
                            Ok(r) => {
                                waiting = Some(r);
                                break;
                            }
                            Err(TryRecvError::Empty) => {}
                            Err(TryRecvError::Disconnected) => return,
                        }
                        if again {
                            reweight = false;
                            continue;
                        }
                        // The readout of the frame as it rests.
                        if let Some(check) = check {
                            let de95 = check.de95(&art.rti);
                            let generation = check.generation;
                            if reply_tx.send(Reply::MethodError { generation, de95 }).is_err() {
                                return;
                            }
                            notify();
                        }
                        break;
                    }
                }
            }
        })
        .map_err(SpawnError)?;
    Ok((tx, reply_rx))
}

/// Artworks of at most this many pixels get their averaged pyramid before the first frame
/// (a 402 × 395 capture in a millisecond); larger ones first draw from a point-sampled one
/// ([`Pyramid::sampled`]) while it is built ([`Reply::Levels`]): 6 s for 12 000 × 8 000
/// LRGB on two cores.
pub const PYRAMID_AT_ONCE_PIXELS: usize = 1 << 22;

/// What the lighting thread takes next: a request of the UI's, or its pyramid built.
enum Incoming {
    Request(Request),
    Levels(Pyramid),
}

/// The next request, or the pyramid under construction where it is done first (polled
/// while one is built: the thread holds no sender of its own requests, so that the UI
/// dropping its sender still ends it); `None` when the UI has gone.
fn next_request(
    rx: &Receiver<Request>,
    building: &mut Option<Receiver<Pyramid>>,
) -> Option<Incoming> {
    loop {
        let Some(b) = building else { return rx.recv().ok().map(Incoming::Request) };
        match b.try_recv() {
            Ok(p) => {
                *building = None;
                return Some(Incoming::Levels(p));
            }
            Err(TryRecvError::Disconnected) => *building = None,
            Err(TryRecvError::Empty) => {}
        }
        match rx.recv_timeout(std::time::Duration::from_millis(50)) {
            Ok(r) => return Some(Incoming::Request(r)),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => return None,
        }
    }
}

/// The pyramid an artwork is first drawn from, and where a better one is being built:
/// the averaged pyramid at once for artworks up to [`PYRAMID_AT_ONCE_PIXELS`], else a
/// point-sampled one now and the averaged one from a thread of its own.
fn start_pyramid(f: &Arc<RtiFile>) -> (Pyramid, Option<Receiver<Pyramid>>) {
    if f.rti.width() * f.rti.height() <= PYRAMID_AT_ONCE_PIXELS {
        return (Pyramid::build(&f.rti, |_, _| {}), None);
    }
    let (tx, rx) = std::sync::mpsc::channel();
    let art = f.clone();
    let started = std::thread::Builder::new()
        .name("vitrine-pyramid".into())
        .spawn(move || {
            let _ = tx.send(Pyramid::build(&art.rti, |_, _| {}));
        })
        .is_ok();
    (Pyramid::sampled(&f.rti), started.then_some(rx))
}

/// Light the artwork for every side of a job, through the one lighting pipeline, with the
/// method's error readout ([`Frame::method_de95`]).
pub fn light(job: &Job, art: &RtiFile) -> Result<Frame, String> {
    let (mut frame, check) = light_with(job, art, &mut crate::envmap::RasterCache::default())?;
    frame.method_de95 = check.and_then(|c| c.de95(&art.rti));
    Ok(frame)
}

/// [`light`] rasterising through `cache` (`pipeline::light_preset_with`), as the lighting
/// thread does, the error readout left to the caller ([`ErrorCheck`]): the thread shows
/// the frame first and measures it after, when no newer job waits.
pub fn light_with(
    job: &Job,
    art: &RtiFile,
    cache: &mut crate::envmap::RasterCache,
) -> Result<(Frame, Option<ErrorCheck>), String> {
    light_levels(job, art, &Pyramid::default(), cache, false)
}

/// [`light_with`] as the lighting thread answers a job first: per-light's node lights
/// re-weighted from the partitions of the last sampling where the cache holds them for
/// the same fixtures at weights within a factor of 2 (`pipeline::Want::reweight_lights`;
/// [`Frame::lights_reweighted`] says so), sampled afresh otherwise.
pub fn light_reweighting(
    job: &Job,
    art: &RtiFile,
    cache: &mut crate::envmap::RasterCache,
) -> Result<(Frame, Option<ErrorCheck>), String> {
    light_levels(job, art, &Pyramid::default(), cache, true)
}

/// [`light_with`] (`reweight`: [`light_reweighting`]) with the artwork's pyramid, as the
/// lighting thread lights: CPU images of a job with a view are its pyramid's base level
/// whole and the view's window at its level ([`Side::detail`]), not the whole artwork.
pub fn light_levels(
    job: &Job,
    art: &RtiFile,
    levels: &Pyramid,
    cache: &mut crate::envmap::RasterCache,
    reweight: bool,
) -> Result<(Frame, Option<ErrorCheck>), String> {
    let start = Instant::now();
    let base = Scene::from_document(&job.path, job.doc.clone())
        .map_err(|e| e.to_string())?
        .with_artwork_index(job.artwork);
    let st = &job.settings;
    let rti = &art.rti;
    let settings = pipeline::Settings::resolve(
        &base,
        rti,
        art.sidecar.encoding,
        &st.overrides(rti, job.exposure, job.adaptation),
    )
    .map_err(|e| e.to_string())?;
    let method = settings.method;
    let per_light = method.is_per_light();
    let gpu_ok = Layout::of(rti).is_some();
    // Per-light drawn by the GPU preview: the pipeline returns each node's lights, as the
    // CPU kernel would evaluate them, and they go to the preview.
    let gpu_lights = per_light && gpu_ok && !job.cpu_image;
    let mut timings = Timings::default();
    let mut sides = Vec::new();
    let mut nodes = Vec::new();
    let mut node_lights = Vec::new();
    let mut centre_rgbs = Vec::new();
    let mut lux = Vec::new();
    let mut k_used = 1;
    let mut lights_reweighted = false;
    let mut message = None;
    let mut error_check = None;
    for (side, preset) in job.sides.iter().enumerate() {
        let export = job.export.as_deref().filter(|_| side == 0);
        // CPU images are relit here from the nodes' sums or lights, of the levels the view
        // needs; an export from the same, at full resolution, in bands of rows.
        let cpu = !gpu_lights && (per_light || job.cpu_image || !gpu_ok);
        let want = pipeline::Want {
            image: false,
            nodes: cpu || export.is_some() || (gpu_ok && (gpu_lights || !per_light)),
            centre_lights: None,
            lux_grid: (LUX_GRID, LUX_GRID),
            reweight_lights: reweight,
            every_work: true,
        };
        let mut lit =
            pipeline::light_preset_with(&base, preset.as_deref(), rti, &settings, &want, cache)
                .map_err(|e| e.to_string())?;
        k_used = lit.k;
        lights_reweighted |= lit.lights_reweighted;
        timings.lighting += lit.timings;
        if side == 0 {
            // As boards print it: the method on the centre map against reference there.
            error_check = lit.centre_map().map(|m| ErrorCheck {
                generation: job.generation,
                map: m.clone(),
                frame: crate::relight::frame::ArtworkFrame::of(&lit.scene.artwork),
                opts: settings.relight_options(),
            });
        }
        let images = if cpu || export.is_some() {
            let t = Instant::now();
            let prepared = lit.take_prepared(method);
            // Side A at the artwork's resolution, from these same maps, in bands of rows
            // (`Prepared::write_png`, as `vitrine relight` writes it).
            // As the work hangs: turned and mirrored as the scene's artwork says.
            if let Some(path) = export {
                let hang = crate::relight::frame::Hang::of(
                    &crate::relight::frame::ArtworkFrame::of(&lit.scene.artwork),
                );
                let r = prepared
                    .write_png(
                        path,
                        rti,
                        &settings.relight_options(),
                        settings.exposure,
                        settings.adaptation,
                        hang,
                    )
                    .map_err(|e| e.to_string())?;
                let (w, h) = (r.width, r.height);
                let how = if hang.is_upright() {
                    String::new()
                } else {
                    format!(", {}", hang.describe())
                };
                message = Some(format!("exported {} ({w}×{h}{how})", path.display()));
            }
            // A frame re-weighted during a gesture is followed at rest by one sampled
            // afresh: it draws the view's window a level coarser (a quarter of the pixels).
            let draft = usize::from(lit.lights_reweighted);
            let im = cpu
                .then(|| view_images(rti, levels, job.view.as_ref(), draft, &prepared, &settings));
            match prepared {
                Prepared::PerLight(nl) => lit.node_lights = nl.nodes,
                Prepared::Sums(g, _) => lit.nodes = g.nodes,
            }
            timings.lighting.relight_ms += t.elapsed().as_secs_f64() * 1e3;
            im
        } else {
            None
        };
        if gpu_lights {
            centre_rgbs.push(lit.centre_rgb);
            node_lights.extend(std::mem::take(&mut lit.node_lights));
        }
        let (image, image_window, detail) = match images {
            Some(ViewImages { base, base_window, detail }) => {
                (Some(Arc::new(base)), Some(base_window), detail.map(|(w, d)| (w, Arc::new(d))))
            }
            None => (None, None, None),
        };
        if gpu_ok && (gpu_lights || !per_light) {
            nodes.extend(lit.nodes.iter().map(|s| NodeGpu::new(rti, s)));
        }
        lux.extend(lit.lux.grid_lux.iter().map(|v| *v as f32));
        let map_plot = match lit.centre_map() {
            Some(m) => {
                crate::sampling::plot::plot_rgb_across(m, &lit.centre_lights, MAP_PLOT_WIDTH)
            }
            None => (1, 1, vec![0; 3]),
        };
        sides.push(Side {
            preset: preset.clone(),
            lux: lit.lux,
            artworks_lux: if lit.artworks_lux.len() > 1 { lit.artworks_lux } else { Vec::new() },
            surfaces: lit.surfaces,
            centre_rgb: lit.centre_rgb,
            lights: lit.centre_lights,
            map_plot,
            fixtures_on: lit.fixtures_on,
            power_w: lit.power_w,
            power_known: lit.power_known,
            image,
            image_window,
            detail,
        });
    }
    let mut lighting = None;
    if !per_light && gpu_ok {
        lighting =
            Some(PreviewLighting::Sums(Lighting { k: k_used, nodes, lux_grid: LUX_GRID, lux }));
    } else if gpu_lights {
        let lights = PackedLights::new(rti, k_used, &node_lights);
        if lights.byte_len() <= PREVIEW_LIGHTS_MAX_BYTES {
            lighting = Some(PreviewLighting::PerLight(PerLightLighting {
                lights,
                lux_grid: LUX_GRID,
                lux,
            }));
        } else {
            // Past what every adapter binds: the sides' images on the CPU from these lights.
            let t = Instant::now();
            let per_side = k_used * k_used;
            for ((s, nodes), ratio) in
                sides.iter_mut().zip(node_lights.chunks(per_side)).zip(&centre_rgbs)
            {
                let prepared = Prepared::PerLight(NodeLights {
                    nodes: nodes.to_vec(),
                    centre_rgb: *ratio,
                    ..NodeLights::default()
                });
                let draft = usize::from(lights_reweighted);
                let im = view_images(rti, levels, job.view.as_ref(), draft, &prepared, &settings);
                s.image = Some(Arc::new(im.base));
                s.image_window = Some(im.base_window);
                s.detail = im.detail.map(|(w, d)| (w, Arc::new(d)));
            }
            timings.lighting.relight_ms += t.elapsed().as_secs_f64() * 1e3;
            message = Some(format!(
                "per-light: {} MiB of lights are more than the GPU preview binds ({} MiB): \
                 drawn on the CPU (fewer lights or a smaller grid draw on the GPU)",
                lights.byte_len().div_ceil(1 << 20),
                PREVIEW_LIGHTS_MAX_BYTES >> 20
            ));
        }
    }
    if method != st.method {
        message = Some(format!(
            "{} does not apply to this {} artwork: showing {}",
            st.method.name(),
            rti.family(),
            method.name()
        ));
    }
    timings.total_ms = start.elapsed().as_secs_f64() * 1e3;
    let frame = Frame {
        generation: job.generation,
        settings: st.clone(),
        sides,
        k: k_used,
        lighting,
        timings,
        capture_lux: settings.capture_lux,
        message,
        method_de95: None,
        lights_reweighted,
    };
    Ok((frame, error_check))
}

/// A side's CPU images: its pyramid's base level whole, and the view's window where it
/// is finer.
struct ViewImages {
    base: Vec<u8>,
    base_window: Window,
    detail: Option<(Window, Vec<u8>)>,
}

/// The CPU images of one side for `view` (`None`: the whole artwork at level 0), each
/// relit from `prepared` (the nodes' sums or lights) by [`Prepared::relit_at`] and
/// displayed at the settings' exposure and adaptation: the base level ([`BASE_PIXELS`]) whole, and the
/// view's window cut from its level (`coarser` levels up, for a draft) where that level is
/// finer. Their cost follows the view, not the capture.
fn view_images(
    rti: &Rti,
    levels: &Pyramid,
    view: Option<&Window>,
    coarser: usize,
    prepared: &Prepared,
    settings: &pipeline::Settings,
) -> ViewImages {
    let opts = settings.relight_options();
    let relit = |r: &Rti, at: &Window| -> Vec<u8> {
        prepared.relit_at(r, at, &opts).display(
            settings.exposure,
            settings.capture_lux,
            settings.adaptation,
        )
    };
    let Some(view) = view else {
        let whole = Window::whole(rti, 0);
        return ViewImages { base: relit(rti, &whole), base_window: whole, detail: None };
    };
    let sizes = pyramid::level_sizes(rti.width(), rti.height());
    let b = pyramid::base_level(&sizes, BASE_PIXELS).min(levels.levels() - 1);
    let base_rti = levels.level(rti, b);
    let base_window = Window::whole(base_rti, b);
    let base = relit(base_rti, &base_window);
    // The view's window as the UI asked it, clipped to its level as built here.
    let l = view.level + coarser;
    let detail = (l < b).then(|| {
        let level = levels.level(rti, l);
        let w = Window::covering((level.width(), level.height()), l, view.uv(), 0.0);
        (w, relit(&w.cut(level), &w))
    });
    ViewImages { base, base_window, detail }
}

/// The method's error readout of a frame, measured after the frame is shown (the
/// lighting thread sends [`Reply::MethodError`] unless a newer job is waiting): the
/// method on side A's centre map against `reference` there, as boards print it
/// (`report::method_error` on a [`crate::report::METHOD_ERROR_SIDE`]-pixel grid).
pub struct ErrorCheck {
    /// The frame's [`Job::generation`].
    pub generation: u64,
    map: crate::envmap::LatLong,
    frame: crate::relight::frame::ArtworkFrame,
    opts: crate::relight::Options,
}

impl ErrorCheck {
    /// ΔE95 of the method against `reference` on `rti`; `None` where it cannot be measured.
    pub fn de95(&self, rti: &crate::rti::Rti) -> Option<f64> {
        let side = crate::report::METHOD_ERROR_SIDE;
        crate::report::method_error(rti, &self.map, &self.frame, &self.opts, side)
            .ok()
            .map(|e| e.de95)
    }
}

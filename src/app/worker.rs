//! The app's background thread: everything slow — loading the artwork, rasterising the
//! scene at the artwork's grid of points, sampling, the sums, the lux figures, CPU images
//! for the methods and files the GPU preview cannot draw, and exports — runs here, so the
//! UI never waits. Jobs coalesce: the thread always takes the newest, and the UI shows the
//! last finished frame until the next arrives.

use std::path::PathBuf;
use std::sync::mpsc::{Receiver, Sender, TryRecvError};
use std::sync::Arc;
use std::time::Instant;

use crate::envmap::raster::RasterOptions;
use crate::gpu::preview::{Layout, Lighting, NodeGpu};
use crate::relight::{self, frame::ArtworkFrame, Environment, Exposure, Method};
use crate::rti::{Encoding, RtiFile};
use crate::sampling::DirLight;
use crate::scene::document::SceneFile;
use crate::scene::lux::{lux_report, LuxReport};
use crate::scene::Scene;

/// Lux grid of the overlay and readouts, per side.
pub const LUX_GRID: usize = 12;

/// How the preview relights.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    pub method: Method,
    pub count: usize,
    pub min_angle_deg: f64,
    pub sampler: crate::sampling::Method,
    /// Map height in texels (width twice).
    pub map_height: usize,
    /// K of the K × K grid (0: what the scene needs, `relight::default_grid`).
    pub grid: usize,
    pub bounce: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            method: Method::Moments,
            count: 64,
            min_angle_deg: 0.0,
            sampler: crate::sampling::Method::MedianCut,
            map_height: 64,
            grid: 0,
            bounce: true,
        }
    }
}

#[derive(Debug, Clone)]
pub struct Job {
    pub generation: u64,
    pub doc: SceneFile,
    pub path: PathBuf,
    /// The presets to light (A, and B for the split view); `None` is the scene as saved.
    pub sides: Vec<Option<String>>,
    pub settings: Settings,
    /// For the CPU image (per-light, or no GPU): the display exposure.
    pub exposure: Exposure,
    /// Make display images on the CPU (the GPU preview is unavailable or the method has no
    /// sums).
    pub cpu_image: bool,
    /// Also write the first side's full-resolution image here (PNG).
    pub export: Option<PathBuf>,
}

pub enum Request {
    Artwork(PathBuf),
    Light(Box<Job>),
}

/// One lit state.
#[derive(Debug, Clone)]
pub struct Side {
    pub preset: Option<String>,
    pub lux: LuxReport,
    /// The artwork centre's illuminance over `E_c` by the environment (for auto exposure).
    pub centre_ratio: f64,
    /// The centre node's sampled lights (empty for methods that sample none).
    pub lights: Vec<DirLight>,
    /// The centre node's map tone-mapped with the lights as dots: width, height, RGB.
    pub map_plot: (usize, usize, Vec<u8>),
    pub fixtures_on: usize,
    pub power_w: f64,
    /// RGBA8 at the artwork's resolution, when the job asked for CPU images.
    pub image: Option<Arc<Vec<u8>>>,
}

#[derive(Debug, Clone, Default)]
pub struct Timings {
    pub raster_ms: f64,
    /// Sampling and sums (or the per-light image).
    pub relight_ms: f64,
    pub lux_ms: f64,
    pub total_ms: f64,
}

#[derive(Debug, Clone)]
pub struct Frame {
    pub generation: u64,
    pub settings: Settings,
    pub sides: Vec<Side>,
    pub k: usize,
    /// Nodes and lux for the GPU preview (sum-based methods).
    pub lighting: Option<Lighting>,
    pub timings: Timings,
    pub capture_lux: f64,
    pub message: Option<String>,
}

pub enum Reply {
    Artwork(Result<Arc<RtiFile>, String>),
    Frame(Box<Result<Frame, String>>),
}

/// Start the thread; `notify` is called after every reply (the UI asks for a repaint).
pub fn spawn(notify: impl Fn() + Send + 'static) -> (Sender<Request>, Receiver<Reply>) {
    let (tx, rx) = std::sync::mpsc::channel::<Request>();
    let (reply_tx, reply_rx) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name("vitrine-lighting".into())
        .spawn(move || {
            let mut artwork: Option<Arc<RtiFile>> = None;
            while let Ok(first) = rx.recv() {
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
                    let r = RtiFile::load(&path).map(Arc::new).map_err(|e| e.to_string());
                    artwork = r.as_ref().ok().cloned();
                    if reply_tx.send(Reply::Artwork(r)).is_err() {
                        return;
                    }
                    notify();
                }
                if let (Some(job), Some(art)) = (job, &artwork) {
                    let r = light(&job, art);
                    if reply_tx.send(Reply::Frame(Box::new(r))).is_err() {
                        return;
                    }
                    notify();
                }
            }
        })
        .ok();
    (tx, reply_rx)
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Light the artwork for every side of a job.
pub fn light(job: &Job, art: &RtiFile) -> Result<Frame, String> {
    let start = Instant::now();
    let base = Scene::from_document(&job.path, job.doc.clone()).map_err(|e| e.to_string())?;
    let st = &job.settings;
    let rti = &art.rti;
    let encoding = encoding_of(&job.doc, art);
    let capture_lux = base.artwork.capture_illuminance_lux.unwrap_or(1.0);
    let is_hsh = matches!(rti, crate::rti::Rti::Hsh(_));
    // A method the file cannot take falls back to the exact one it can.
    let method = st.method.applicable(rti);
    let mut opts = relight::Options::new(method, encoding, capture_lux);
    opts.count = st.count.max(1);
    opts.sampler = st.sampler;
    opts.min_angle_rad = st.min_angle_deg.clamp(0.0, 180.0).to_radians();
    let per_light = matches!(method, Method::PerLight | Method::Reference);
    let mut timings = Timings::default();
    let mut sides = Vec::new();
    let mut nodes = Vec::new();
    let mut lux = Vec::new();
    let mut k_used = 1;
    let frame = ArtworkFrame::of(&base.artwork);
    let gpu_ok = Layout::of(rti).is_some();
    let mut message = None;
    for (side, preset) in job.sides.iter().enumerate() {
        let scene = match preset {
            Some(p) => base.with_preset(p).map_err(|e| e.to_string())?,
            None => base.clone(),
        };
        let k = if per_light {
            1
        } else if st.grid == 0 {
            relight::default_grid(&scene)
        } else {
            st.grid.clamp(1, 5)
        };
        k_used = k;
        let t = Instant::now();
        let raster = RasterOptions {
            height: st.map_height.clamp(8, 1024),
            bounce: st.bounce,
            ..RasterOptions::default()
        };
        let envs = relight::scene_environments(&scene, k, &raster);
        timings.raster_ms += ms(t);
        let t = Instant::now();
        let centre = (k / 2) * k + k / 2;
        let centre_lights = match method {
            Method::Lights | Method::PerLight => {
                relight::lights_of(&envs[centre], frame.normal, &opts)
            }
            _ => Vec::new(),
        };
        let mut centre_ratio = 0.0;
        let mut image = None;
        let export = job.export.as_deref().filter(|_| side == 0);
        if per_light || job.cpu_image || !gpu_ok || export.is_some() {
            let relit = relight::relight(rti, &envs, &frame, &opts).map_err(|e| e.to_string())?;
            centre_ratio = relit.centre_ratio;
            let rgba = relit.display(job.exposure, capture_lux);
            // The export is side A at the artwork's resolution, from these same maps.
            if let Some(path) = export {
                let rgb: Vec<u8> = rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
                crate::imageio::write_png(path, relit.width, relit.height, &rgb)
                    .map_err(|e| e.to_string())?;
                message =
                    Some(format!("exported {} ({}×{})", path.display(), relit.width, relit.height));
            }
            image = Some(Arc::new(rgba));
        }
        if !per_light {
            for (n, env) in envs.iter().enumerate() {
                let (sums, _) =
                    relight::sums_of(rti, env, &frame, &opts).map_err(|e| e.to_string())?;
                if n == centre {
                    centre_ratio = sums.illuminance_ratio();
                }
                nodes.push(NodeGpu::new(rti, &sums));
            }
        }
        timings.relight_ms += ms(t);
        let t = Instant::now();
        let report = lux_report(&scene, preset.as_deref(), LUX_GRID, LUX_GRID);
        lux.extend(report.grid_lux.iter().map(|v| *v as f32));
        timings.lux_ms += ms(t);
        let map_plot = match &envs[centre] {
            Environment::Map(m) => crate::sampling::plot::plot_rgb(m, &centre_lights),
            Environment::Lights(_) => (1, 1, vec![0; 3]),
        };
        let fixtures_on = scene.fixtures_on();
        let power_w = scene.power_w().0;
        sides.push(Side {
            preset: preset.clone(),
            lux: report,
            centre_ratio,
            lights: centre_lights,
            map_plot,
            fixtures_on,
            power_w,
            image,
        });
    }
    let lighting =
        (!per_light && gpu_ok).then_some(Lighting { k: k_used, nodes, lux_grid: LUX_GRID, lux });
    if method != st.method {
        message = Some(format!(
            "{} does not apply to this {} artwork: showing {}",
            st.method.name(),
            if is_hsh { "HSH" } else { "PTM" },
            method.name()
        ));
    }
    timings.total_ms = ms(start);
    Ok(Frame {
        generation: job.generation,
        settings: st.clone(),
        sides,
        k: k_used,
        lighting,
        timings,
        capture_lux,
        message,
    })
}

/// The encoding the preview decodes with.
pub fn encoding_of(doc: &SceneFile, art: &RtiFile) -> Encoding {
    doc.artwork.capture.encoding.unwrap_or(art.sidecar.encoding)
}

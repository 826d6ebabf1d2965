//! The app's state: the [`VitrineApp`] struct and its construction, the key of what a
//! lighting job depends on, sending jobs to the lighting thread and taking its replies.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, Sender, TryRecvError};
use std::sync::Arc;
use std::time::Instant;

use eframe::egui::{self, Vec2};
use eframe::egui_wgpu;

use super::dialogs::Ask;
use super::export::BoardExport;
use super::hooks::Autodrag;
use super::views;

/// Pixels along the longer side of a calculation surface's false-colour picture in the
/// readouts (drawn at half that, sharp on a high-DPI screen).
const SURFACE_PX: usize = 480;
use super::worker::{self, Frame, Job, Reply, Request, Settings};
use super::AppOptions;
use crate::gpu::preview::PreviewRenderer;
use crate::relight::{Exposure, Method};
use crate::rti::pyramid::Window;
use crate::rti::RtiFile;
use crate::scene::edit::Editor;
use crate::{DEFAULT_SCENE, SAMPLE_ARTWORK};

/// The preview's exposure controls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ExposureUi {
    /// Locked: `lux` shows as the capture's level whatever the lighting; unlocked, the
    /// artwork centre does, shifted by `ev`.
    pub(super) locked: bool,
    /// The illuminance (lux) that shows at the capture's brightness while locked; 150 lx
    /// to start (CIE 157 allows a watercolour 50 lx, an oil or tempera painting 200 lx).
    pub(super) lux: f64,
    /// Exposure offset of the unlocked view in stops (EV); +1 shows twice as bright.
    pub(super) ev: f64,
}

/// What a job depends on, so an unchanged state sends none.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct JobKey {
    /// [`Editor::generation`]: bumped by every edit of the document.
    generation: u64,
    /// The presets of the sides (A, and B when splitting).
    sides: Vec<Option<String>>,
    /// The preview's lighting settings.
    settings: Settings,
    /// The exposure as (locked, lux bits, EV bits) and the adaptation, only where the
    /// image is made on the CPU (the GPU preview applies both itself, without a job).
    exposure: Option<(bool, u64, u64, crate::color::adapt::Adaptation)>,
    /// The pyramid window the CPU images are relit for, only where they are.
    view: Option<Window>,
}

/// The UI's ends of the lighting thread ([`worker`]), or why it is not running.
pub(super) enum LightingThread {
    /// Running: requests go to `tx`, replies come from `rx`.
    Running {
        /// Where artwork loads and lighting jobs go.
        tx: Sender<Request>,
        /// Where loaded artworks and lit frames come back.
        rx: Receiver<Reply>,
    },
    /// Not running (it could not start, or it stopped): what the status bar says about it.
    Stopped(String),
}

/// The design app: the document being edited, the view of it, and the UI's side of the
/// lighting thread. eframe runs it ([`super::run`]); tests drive it headless in
/// egui_kittest and read its public fields.
pub struct VitrineApp {
    /// The scene being edited, with its undo history and active preset.
    pub editor: Editor,
    /// The selected fixture (an index into the document's fixtures).
    pub selected: Option<usize>,
    /// How the preview relights: method, sampling, map height, grid, bounce.
    pub settings: Settings,
    /// The exposure controls above the preview.
    pub(super) exposure: ExposureUi,
    /// How the preview's colours are adapted to the light on the work (as a visitor sees
    /// it, to start); exports and boards take it too.
    pub adaptation: crate::color::adapt::Adaptation,
    /// The lux false-colour overlay is on (GPU preview only).
    pub overlay: bool,
    /// The B side of the split view: `None` no split, `Some(None)` the scene as saved,
    /// `Some(Some(name))` a preset.
    pub compare: Option<Option<String>>,
    /// Where the A/B split sits across the preview, 0 (left edge) to 1 (right edge).
    pub(super) split: f32,
    /// Preview zoom: 1 fits the artwork to the panel; 0.1 to 64.
    pub(super) zoom: f32,
    /// Preview pan from the centred position, in points.
    pub(super) pan: Vec2,
    /// The lighting thread's channels, or why there is no thread.
    pub(super) lighting: LightingThread,
    /// The artwork loaded by the lighting thread (`None` until it answers).
    pub(super) artwork: Option<Arc<RtiFile>>,
    /// The artwork file asked for last (shown in the status line).
    pub(super) artwork_path: PathBuf,
    /// eframe's wgpu device, queue and renderer (`None` without a GPU).
    pub(super) render_state: Option<egui_wgpu::RenderState>,
    /// The GPU preview is drawing (renderer built for this artwork).
    pub gpu_preview: bool,
    /// The GPU preview refused per-light lighting for this artwork (more lights than the
    /// adapter binds): `per-light` is drawn on the CPU until another artwork loads.
    pub(super) per_light_on_cpu: bool,
    /// The last finished frame.
    pub frame: Option<Frame>,
    /// The last error readout measured (`Frame::method_de95`) and its method, shown
    /// marked as earlier while the current frame's is measured (during a drag, until the
    /// hand stops).
    pub last_method_de95: Option<(crate::relight::Method, f64)>,
    /// How many frames have arrived from the lighting thread since the app started.
    pub frames_received: u64,
    /// What the last job sent depended on (`None`: send one).
    pub(super) last_key: Option<JobKey>,
    /// Generation of the last job sent, and of the frame shown.
    pub(super) sent: u64,
    /// The CPU images of the sides (A, B), where the lighting thread made them: each
    /// side's base level whole.
    pub(super) textures: Vec<egui::TextureHandle>,
    /// Each side's view window at its finer level, where the frame has one.
    pub(super) detail_textures: Vec<(Window, egui::TextureHandle)>,
    /// The pyramid window the CPU preview asks the lighting thread for: the view at the
    /// level nearest the screen's resolution, with a margin to pan in (set by the preview
    /// panel each frame; a job is sent when the view leaves it).
    pub(super) view_window: Option<Window>,
    /// The artwork's pyramid, as the lighting thread built it (the GPU preview's windows
    /// are cut from it).
    pub(super) levels: Option<Arc<crate::rti::pyramid::Pyramid>>,
    /// Side A's environment map with its sampled lights, for the environment panel.
    pub(super) map_texture: Option<egui::TextureHandle>,
    /// Each side's calculation surfaces in false colour with isolux lines, in the scene's
    /// order (the readouts draw them).
    pub(super) surface_textures: Vec<Vec<egui::TextureHandle>>,
    /// The units `surface_textures`' isolux lines are stepped in.
    pub(super) surface_units: crate::units::Units,
    /// The units the readouts show (and boards exported from the app): files stay SI.
    pub units: crate::units::Units,
    /// The last light preparation time of each method tried (ms), shown beside it.
    pub(super) method_ms: Vec<(Method, f64)>,
    /// The status line: what the last action did, or why it failed.
    pub status: String,
    /// The open dialog and the text typed into it.
    pub(super) ask: Option<(Ask, String)>,
    /// The save-or-discard prompt is open.
    pub(super) quit_prompt: bool,
    /// The user chose to close: the next close request is not intercepted.
    pub(super) allow_close: bool,
    /// Where the plan drew each fixture last frame (for tests).
    pub drawn: views::Drawn,
    /// The preview's rectangle last frame (points).
    pub preview_rect: Option<egui::Rect>,
    /// The artwork's rectangle within the preview last frame (points), zoom and pan
    /// applied.
    pub artwork_rect: Option<egui::Rect>,
    /// Frame intervals while frames come back to back (ms), the last 60.
    pub(super) intervals: std::collections::VecDeque<f64>,
    /// The last UI pass's own time (ms).
    pub(super) pass_ms: f64,
    /// When the last UI pass began.
    pub(super) last_ui: Option<Instant>,
    /// When the last lighting frame arrived.
    pub(super) last_lighting: Option<Instant>,
    /// The adapter is a CPU one (the preview then drafts at half resolution while the
    /// lighting changes).
    pub(super) software_adapter: bool,
    /// `AppOptions::autodrag`: frames left, and what was measured.
    pub(super) autodrag: Option<Autodrag>,
    /// `AppOptions::screenshot`: where the window's screenshot goes, until written.
    pub(super) screenshot: Option<PathBuf>,
    /// `AppOptions::exit_after_screenshot`.
    pub(super) exit_after_screenshot: bool,
    /// Idle lit frames counted before asking for the screenshot (asked at the fifth).
    pub(super) screenshot_sent: u32,
    /// Where the requested screenshot arrives.
    pub(super) shot: Option<Receiver<Arc<egui::ColorImage>>>,
    /// A PNG export to ride on the next job (side A at the artwork's resolution).
    pub(super) export_next: Option<PathBuf>,
    /// The board being made, if any.
    pub(super) board: Option<BoardExport>,
}

impl VitrineApp {
    /// The app on `opts.scene` (the bundled default scene when `None`) with its artwork
    /// (`opts.artwork`, else the scene's, else the bundled sample), and the lighting
    /// thread started. An unreadable or invalid scene is an error; a lighting thread that
    /// cannot start is not: the app opens and says so in its status line.
    pub fn new(cc: &eframe::CreationContext<'_>, opts: AppOptions) -> Result<Self, String> {
        let scene = opts.scene.clone().unwrap_or_else(|| PathBuf::from(DEFAULT_SCENE));
        let editor = Editor::open(&scene).map_err(|e| e.to_string())?;
        let ctx = cc.egui_ctx.clone();
        let lighting = match worker::spawn(move || ctx.request_repaint()) {
            Ok((tx, rx)) => LightingThread::Running { tx, rx },
            Err(e) => LightingThread::Stopped(e.to_string()),
        };
        let mut app = Self {
            editor,
            selected: None,
            settings: Settings::default(),
            exposure: ExposureUi { locked: false, lux: 150.0, ev: 0.0 },
            adaptation: crate::color::adapt::Adaptation::default(),
            overlay: false,
            compare: None,
            split: 0.5,
            zoom: 1.0,
            pan: Vec2::ZERO,
            lighting,
            artwork: None,
            artwork_path: PathBuf::new(),
            render_state: cc.wgpu_render_state.clone(),
            gpu_preview: false,
            per_light_on_cpu: false,
            frame: None,
            last_method_de95: None,
            frames_received: 0,
            last_key: None,
            sent: 0,
            textures: Vec::new(),
            detail_textures: Vec::new(),
            view_window: None,
            levels: None,
            map_texture: None,
            surface_textures: Vec::new(),
            surface_units: crate::units::Units::Metric,
            units: crate::units::Units::Metric,
            method_ms: Vec::new(),
            status: String::new(),
            ask: None,
            quit_prompt: false,
            allow_close: false,
            drawn: views::Drawn::default(),
            preview_rect: None,
            artwork_rect: None,
            intervals: std::collections::VecDeque::new(),
            pass_ms: 0.0,
            last_ui: None,
            last_lighting: None,
            software_adapter: cc.wgpu_render_state.as_ref().is_some_and(|rs| {
                rs.adapter.get_info().device_type == eframe::wgpu::DeviceType::Cpu
            }),
            autodrag: opts.autodrag.map(Autodrag::new),
            screenshot: opts.screenshot,
            exit_after_screenshot: opts.exit_after_screenshot,
            screenshot_sent: 0,
            shot: None,
            export_next: None,
            board: None,
        };
        let art = opts
            .artwork
            .or_else(|| app.editor.artwork_file())
            .unwrap_or_else(|| PathBuf::from(SAMPLE_ARTWORK));
        if let LightingThread::Stopped(why) = &app.lighting {
            log::error!("{why}");
            app.status = why.clone();
        }
        app.load_artwork(&art);
        Ok(app)
    }

    /// Light and preview work `i` of the scene: its RTI loaded where it names one.
    pub fn select_artwork(&mut self, i: usize) {
        self.editor.select_artwork(i);
        match self.editor.artwork_file() {
            Some(rti) if rti != self.artwork_path => self.load_artwork(&rti),
            Some(_) => {}
            None => {
                // Lit and reported as the work chosen, but drawn from the capture loaded.
                let doc = &self.editor.doc;
                let id = doc.artwork_file(self.editor.artwork).and_then(|a| a.id.clone());
                let id = id.unwrap_or_else(|| doc.artwork_path(self.editor.artwork));
                self.status = format!(
                    "the work '{id}' names no RTI: the preview shows {} lit as this work; File > Open RTI… gives it its own",
                    self.artwork_path.file_name().map_or_else(
                        || "the capture loaded".into(),
                        |n| n.to_string_lossy().into_owned()
                    )
                );
            }
        }
    }

    /// Ask the lighting thread to load the RTI at `path` as the artwork.
    pub(super) fn load_artwork(&mut self, path: &Path) {
        self.artwork_path = path.to_path_buf();
        if self.request(Request::Artwork(path.to_path_buf())) {
            self.status = format!("loading {}", path.display());
        }
    }

    /// Send `r` to the lighting thread: false, with the failure logged and shown, where the
    /// thread is not running.
    fn request(&mut self, r: Request) -> bool {
        let LightingThread::Running { tx, .. } = &self.lighting else { return false };
        if tx.send(r).is_ok() {
            return true;
        }
        self.lighting_stopped();
        false
    }

    /// The lighting thread ended while the app runs (it only ends so by panicking): say so
    /// once, in the log and the status bar, and stop talking to it.
    fn lighting_stopped(&mut self) {
        let why = "the lighting thread stopped (its panic message is on stderr): the preview \
                   and readouts no longer change; save the scene and start Vitrine again"
            .to_string();
        log::error!("{why}");
        self.status = why.clone();
        self.lighting = LightingThread::Stopped(why);
    }

    /// The lighting thread is running (it started and has not stopped).
    pub(super) fn lighting_running(&self) -> bool {
        matches!(self.lighting, LightingThread::Running { .. })
    }

    /// No job in flight: the frame shown is for the current state.
    pub fn idle(&self) -> bool {
        self.artwork.is_some()
            && self.frame.as_ref().is_some_and(|f| f.generation == self.sent)
            && self.last_key.as_ref().is_some_and(|k| *k == self.job_key())
    }

    /// The presets lit: the active one (A), and B when splitting.
    fn sides(&self) -> Vec<Option<String>> {
        let mut s = vec![self.editor.preset.clone()];
        if let Some(b) = &self.compare {
            s.push(b.clone());
        }
        s
    }

    /// The lighting thread must make the display image: no GPU preview, or `per-light`
    /// where the preview refused its lights (otherwise the preview relights per light).
    fn cpu_image(&self) -> bool {
        // Per-light on a software adapter is seconds a frame (lavapipe evaluates ~4·10⁷
        // light·pixels a second); the CPU kernel is ~10⁹: draw the CPU's image there.
        !self.gpu_preview
            || ((self.per_light_on_cpu || self.software_adapter)
                && self.settings.method.is_per_light())
    }

    /// What a job for the current state depends on.
    fn job_key(&self) -> JobKey {
        JobKey {
            generation: self.editor.generation,
            sides: self.sides(),
            settings: self.settings.clone(),
            exposure: self.cpu_image().then(|| {
                let e = self.exposure;
                (e.locked, e.lux.to_bits(), e.ev.to_bits(), self.adaptation)
            }),
            // Where the frame is drawn from CPU images (asked for, or per-light lights past
            // what the GPU preview binds), the view's window is part of the job.
            view: self.view_window.filter(|_| {
                self.cpu_image() || self.frame.as_ref().is_some_and(|f| f.lighting.is_none())
            }),
        }
    }

    /// The capture light's angular width the scene states (degrees), the default merge.
    pub(super) fn capture_width_deg(&self) -> Option<f64> {
        self.editor.art().capture.light_angular_width_deg
    }

    /// The lux that shows as the capture's level now.
    pub(super) fn exposure_lux(&self) -> Option<f64> {
        if self.exposure.locked {
            return Some(self.exposure.lux);
        }
        let f = self.frame.as_ref()?;
        let c = f.sides.first()?.centre_ratio() * f.capture_lux;
        (c > 0.0).then(|| c * 2f64.powf(-self.exposure.ev))
    }

    /// Send a job for the current state unless the last one was for it (or there is no
    /// artwork yet); a pending PNG export rides on it.
    pub(super) fn send_job(&mut self) {
        let key = self.job_key();
        if self.last_key.as_ref() == Some(&key) && self.export_next.is_none() {
            return;
        }
        if self.artwork.is_none() {
            return;
        }
        self.sent += 1;
        let exposure = match self.exposure_lux() {
            Some(l) if self.exposure.locked || self.compare.is_some() => Exposure::Lux(l),
            _ => Exposure::Auto { ev: self.exposure.ev },
        };
        let job = Job {
            generation: self.sent,
            doc: self.editor.doc.clone(),
            artwork: self.editor.artwork,
            path: self.editor.path.clone(),
            sides: key.sides.clone(),
            settings: self.settings.clone(),
            exposure,
            adaptation: self.adaptation,
            cpu_image: self.cpu_image(),
            export: self.export_next.take(),
            view: self.view_window,
        };
        self.request(Request::Light(Box::new(job)));
        self.last_key = Some(key);
    }

    /// Take every reply waiting from the lighting thread: a loaded artwork (building the
    /// GPU preview for it), a frame, or an error for the status line.
    pub(super) fn receive(&mut self, ctx: &egui::Context) {
        loop {
            let LightingThread::Running { rx, .. } = &self.lighting else { return };
            let reply = match rx.try_recv() {
                Ok(reply) => reply,
                Err(TryRecvError::Empty) => return,
                Err(TryRecvError::Disconnected) => return self.lighting_stopped(),
            };
            match reply {
                Reply::Artwork(Ok((art, levels))) => {
                    self.gpu_preview = false;
                    self.per_light_on_cpu = false;
                    if let Some(rs) = &self.render_state {
                        let enc = crate::relight::pipeline::encoding_of(
                            self.editor.art().capture.encoding,
                            art.sidecar.encoding,
                        );
                        let fmt = rs.target_format;
                        match PreviewRenderer::with_levels(
                            &rs.device, fmt, &art.rti, &levels, enc, None,
                        ) {
                            Ok(r) => {
                                rs.renderer.write().callback_resources.insert(r);
                                self.gpu_preview = true;
                            }
                            Err(e) => {
                                log::warn!("GPU preview unavailable ({e}): drawing on the CPU")
                            }
                        }
                    }
                    let averaging =
                        art.rti.width() * art.rti.height() > worker::PYRAMID_AT_ONCE_PIXELS;
                    self.status = format!(
                        "{}: {} {}×{}{}",
                        self.artwork_path.display(),
                        art.rti.kind(),
                        art.rti.width(),
                        art.rti.height(),
                        if averaging {
                            " — drawn from sampled preview levels while they are averaged"
                        } else {
                            ""
                        }
                    );
                    self.artwork = Some(art);
                    self.view_window = None;
                    self.levels = Some(levels);
                    self.last_key = None;
                    self.zoom = 1.0;
                    self.pan = Vec2::ZERO;
                }
                Reply::Artwork(Err(e)) => self.status = e,
                Reply::Levels(levels) => {
                    // The GPU preview's level and window are copied again from the averaged
                    // levels.
                    if let Some(rs) = &self.render_state {
                        let mut renderer = rs.renderer.write();
                        let r = renderer.callback_resources.get_mut::<PreviewRenderer>();
                        if let (Some(r), Some(art)) = (r, &self.artwork) {
                            r.set_levels(&rs.queue, &art.rti, &levels);
                        }
                    }
                    self.levels = Some(levels);
                    self.status =
                        format!("{}: preview levels averaged", self.artwork_path.display());
                }
                Reply::MethodError { generation, de95 } => {
                    if let Some(f) = self.frame.as_mut().filter(|f| f.generation == generation) {
                        f.method_de95 = de95;
                        if let Some(de) = de95 {
                            self.last_method_de95 = Some((f.settings.method, de));
                        }
                    }
                }
                Reply::Frame(r) => match *r {
                    Ok(f) => self.show_frame(ctx, f),
                    Err(e) => {
                        self.status = e;
                        // Keep showing the last good frame; mark this state as done.
                        if let Some(f) = &mut self.frame {
                            f.generation = self.sent;
                        }
                    }
                },
            }
        }
    }

    /// Show a finished frame: its lighting (sums or lights) to the GPU preview, its CPU
    /// images and map as textures, its timings and message. Lights the preview refuses
    /// are drawn on the CPU from the next job on.
    fn show_frame(&mut self, ctx: &egui::Context, mut f: Frame) {
        let mut refused = None;
        if let (Some(l), Some(rs)) = (&f.lighting, &self.render_state) {
            if self.gpu_preview {
                let mut renderer = rs.renderer.write();
                if let Some(r) = renderer.callback_resources.get_mut::<PreviewRenderer>() {
                    refused = r.set(&rs.device, &rs.queue, l).err();
                }
            }
        }
        if let Some(e) = refused {
            let why = format!("per-light on the GPU preview: {e}; drawing it on the CPU");
            log::warn!("{why}");
            f.message = Some(why);
            f.lighting = None;
            self.per_light_on_cpu = true;
            // The next job asks for CPU images (the key now holds the exposure).
            self.last_key = None;
        }
        self.textures.clear();
        self.detail_textures.clear();
        if let Some(art) = &self.artwork {
            let whole = [art.rti.width(), art.rti.height()];
            for (n, s) in f.sides.iter().enumerate() {
                if let Some(img) = &s.image {
                    let size = s.image_window.map_or(whole, |w| [w.width, w.height]);
                    let image = egui::ColorImage::from_rgba_unmultiplied(size, img);
                    self.textures.push(ctx.load_texture(
                        format!("preview-{n}"),
                        image,
                        egui::TextureOptions::LINEAR,
                    ));
                }
                if let Some((w, img)) = &s.detail {
                    let image = egui::ColorImage::from_rgba_unmultiplied([w.width, w.height], img);
                    let t = ctx.load_texture(
                        format!("preview-detail-{n}"),
                        image,
                        egui::TextureOptions::LINEAR,
                    );
                    self.detail_textures.push((*w, t));
                }
            }
        }
        self.surface_textures = surface_textures(ctx, &f, self.units);
        self.surface_units = self.units;
        if let Some(s) = f.sides.first() {
            let (w, h, rgb) = &s.map_plot;
            let image = egui::ColorImage::from_rgb([*w, *h], rgb);
            self.map_texture = Some(ctx.load_texture("map", image, egui::TextureOptions::LINEAR));
        }
        let m = f.settings.method;
        let t = f.timings.lighting.relight_ms + f.timings.lighting.raster_ms;
        match self.method_ms.iter_mut().find(|(k, _)| *k == m) {
            Some(e) => e.1 = t,
            None => self.method_ms.push((m, t)),
        }
        if let Some(msg) = &f.message {
            self.status = msg.clone();
        }
        self.frames_received += 1;
        self.last_lighting = Some(Instant::now());
        if let Some(old) = self.frame.as_ref() {
            if let Some(de) = old.method_de95 {
                self.last_method_de95 = Some((old.settings.method, de));
            }
        }
        self.frame = Some(f);
    }
}

/// Each side's calculation surfaces of `f` as false-colour textures, their isolux lines at
/// round steps in `u`.
pub(super) fn surface_textures(
    ctx: &egui::Context,
    f: &Frame,
    u: crate::units::Units,
) -> Vec<Vec<egui::TextureHandle>> {
    f.sides
        .iter()
        .enumerate()
        .map(|(n, side)| {
            side.surfaces
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    let (w, h) = crate::board::isolux::field_size(s, SURFACE_PX);
                    let (rgb, _) = crate::board::isolux::field_rgb(s, w, h, s.max_lux, u);
                    ctx.load_texture(
                        format!("surface-{n}-{i}"),
                        egui::ColorImage::from_rgb([w, h], &rgb),
                        egui::TextureOptions::LINEAR,
                    )
                })
                .collect()
        })
        .collect()
}

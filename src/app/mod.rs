//! The design app (feature `app`): eframe with the wgpu backend and egui.
//!
//! The UI thread only draws and edits: the document ([`crate::scene::edit::Editor`]), the plan and
//! elevation ([`views`]), the inspector, presets, the environment panel and readouts. Every
//! change sends a job to the lighting thread ([`worker`]), which rasterises, samples and
//! sums; the finished frame's grid of sums is uploaded to the GPU preview
//! ([`crate::gpu::preview`]) — the artwork's bytes went up once — and drawn in an egui paint
//! callback with zoom, pan, exposure, the A/B split and the lux overlay as a uniform. Where
//! there is no usable GPU, or for `per-light`, the lighting thread also makes the display
//! image on the CPU and the preview shows it as a texture.

pub mod views;
pub mod worker;

use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, Sender};
use std::sync::Arc;
use std::time::Instant;

use eframe::egui::{self, Color32, RichText, Vec2};
use eframe::egui_wgpu;

use crate::gpu::preview::{PreviewRenderer, ViewGpu};
use crate::relight::{Exposure, Method};
use crate::rti::RtiFile;
use crate::scene::document::{
    AreaShape, ColorFile, EmissionFile, LightFile, PhotometryFile, SkyLevel,
};
use crate::scene::edit::{Editor, PaletteItem};
use crate::scene::lux::thousands;
use crate::{DEFAULT_SCENE, SAMPLE_ARTWORK};
use worker::{Frame, Job, Reply, Request, Settings};

/// How the app starts.
#[derive(Debug, Clone, Default)]
pub struct AppOptions {
    /// The scene to open (the bundled default when `None`).
    pub scene: Option<PathBuf>,
    /// An RTI to show instead of the one the scene names.
    pub artwork: Option<PathBuf>,
    /// Save a screenshot of the window here once the first lit frame is drawn.
    pub screenshot: Option<PathBuf>,
    /// Close after that screenshot (and after `autodrag`).
    pub exit_after_screenshot: bool,
    /// Move the first fixture every frame for this many frames and print the frame times:
    /// a drag by synthetic input, for measuring the live path in a real window.
    pub autodrag: Option<usize>,
}

/// A logger for the binary: warnings and errors to stderr, one line each.
struct StderrLog;

impl log::Log for StderrLog {
    fn enabled(&self, m: &log::Metadata<'_>) -> bool {
        m.level() <= log::Level::Warn
    }
    fn log(&self, r: &log::Record<'_>) {
        if self.enabled(r.metadata()) {
            eprintln!("{} {}: {}", r.level(), r.target(), r.args());
        }
    }
    fn flush(&self) {}
}

static LOGGER: StderrLog = StderrLog;

/// Open the app window (blocks until it closes).
pub fn run(opts: AppOptions) -> Result<(), String> {
    if log::set_logger(&LOGGER).is_ok() {
        log::set_max_level(log::LevelFilter::Warn);
    }
    let mut native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("Vitrine")
            .with_inner_size([1440.0, 900.0]),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    // The preview reads the artwork from storage buffers in a fragment shader: ask for what
    // the adapter has (egui's GL default is WebGL2's, which has none).
    if let egui_wgpu::WgpuSetup::CreateNew(setup) = &mut native.wgpu_options.wgpu_setup {
        setup.device_descriptor = Arc::new(|adapter| {
            let limits = adapter.limits();
            eframe::wgpu::DeviceDescriptor {
                label: Some("vitrine app"),
                required_limits: eframe::wgpu::Limits {
                    max_texture_dimension_2d: limits.max_texture_dimension_2d.min(8192),
                    ..limits
                },
                ..Default::default()
            }
        });
    }
    eframe::run_native(
        "Vitrine",
        native,
        Box::new(move |cc| Ok(Box::new(VitrineApp::new(cc, opts)?) as Box<dyn eframe::App>)),
    )
    .map_err(|e| format!("the app window: {e} (on Linux without a display, run under Xvfb)"))
}

/// The paint callback: the renderer lives in egui-wgpu's callback resources; each frame
/// only the view uniform is written.
struct PreviewCallback {
    view: ViewGpu,
    /// The callback's rectangle in pixels.
    size: [u32; 2],
}

impl egui_wgpu::CallbackTrait for PreviewCallback {
    fn prepare(
        &self,
        device: &eframe::wgpu::Device,
        queue: &eframe::wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        encoder: &mut eframe::wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<eframe::wgpu::CommandBuffer> {
        if let Some(r) = resources.get_mut::<PreviewRenderer>() {
            r.prepare_cached(device, queue, encoder, &self.view, self.size);
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut eframe::wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(r) = resources.get::<PreviewRenderer>() {
            r.paint_cached(pass);
        }
    }
}

/// A path or a name the user types (there is no native file dialog).
#[derive(Debug, Clone, PartialEq)]
enum Ask {
    OpenScene,
    SaveSceneAs,
    ImportGltf,
    OpenRti,
    AddIes,
    ExportPng,
    ExportBoard,
    NewPreset,
    RenamePreset(String),
}

impl Ask {
    fn title(&self) -> &'static str {
        match self {
            Self::OpenScene => "Open scene (.scene.json)",
            Self::SaveSceneAs => "Save scene as",
            Self::ImportGltf => "Import a glTF room (.gltf, .glb)",
            Self::OpenRti => "Open an RTI (.ptm, .rti)",
            Self::AddIes => "Add a fixture from an IES file",
            Self::ExportPng => "Export the preview (PNG)",
            Self::ExportBoard => "Export a board of every preset (.png or .pdf)",
            Self::NewPreset => "Save the lighting as a preset",
            Self::RenamePreset(_) => "Rename preset",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct ExposureUi {
    /// Locked: `lux` shows as the capture's level whatever the lighting; unlocked, the
    /// artwork centre does, shifted by `ev`.
    locked: bool,
    lux: f64,
    ev: f64,
}

/// What a job depends on, so an unchanged state sends none.
#[derive(Debug, Clone, PartialEq)]
struct JobKey {
    generation: u64,
    sides: Vec<Option<String>>,
    settings: Settings,
    exposure: Option<(bool, u64, u64)>,
}

pub struct VitrineApp {
    pub editor: Editor,
    pub selected: Option<usize>,
    pub settings: Settings,
    exposure: ExposureUi,
    pub overlay: bool,
    /// The B side of the split view.
    pub compare: Option<Option<String>>,
    split: f32,
    zoom: f32,
    pan: Vec2,
    tx: Sender<Request>,
    rx: Receiver<Reply>,
    artwork: Option<Arc<RtiFile>>,
    artwork_path: PathBuf,
    render_state: Option<egui_wgpu::RenderState>,
    /// The GPU preview is drawing (renderer built for this artwork).
    pub gpu_preview: bool,
    /// The last finished frame and how many have arrived.
    pub frame: Option<Frame>,
    pub frames_received: u64,
    last_key: Option<JobKey>,
    /// Generation of the last job sent, and of the frame shown.
    sent: u64,
    textures: Vec<egui::TextureHandle>,
    map_texture: Option<egui::TextureHandle>,
    method_ms: Vec<(Method, f64)>,
    pub status: String,
    ask: Option<(Ask, String)>,
    quit_prompt: bool,
    allow_close: bool,
    pub drawn: views::Drawn,
    /// The preview's rectangle last frame (points), and the artwork's within it.
    pub preview_rect: Option<egui::Rect>,
    pub artwork_rect: Option<egui::Rect>,
    /// Frame intervals while frames come back to back (ms), and the UI pass's own time.
    intervals: std::collections::VecDeque<f64>,
    pass_ms: f64,
    last_ui: Option<Instant>,
    /// When the last lighting frame arrived, and whether the adapter is a CPU one (the
    /// preview then drafts at half resolution while the lighting changes).
    last_lighting: Option<Instant>,
    software_adapter: bool,
    /// `AppOptions::autodrag`: frames left, and what was measured.
    autodrag: Option<Autodrag>,
    screenshot: Option<PathBuf>,
    exit_after_screenshot: bool,
    screenshot_sent: u32,
    shot: Option<Receiver<Arc<egui::ColorImage>>>,
    export_next: Option<PathBuf>,
    board: Option<BoardExport>,
}

/// A board being made on its own thread: (steps done, steps, what), and the outcome.
struct BoardExport {
    progress: Arc<std::sync::Mutex<(usize, usize, String)>>,
    done: Receiver<Result<String, String>>,
}

impl VitrineApp {
    pub fn new(cc: &eframe::CreationContext<'_>, opts: AppOptions) -> Result<Self, String> {
        let scene = opts.scene.clone().unwrap_or_else(|| PathBuf::from(DEFAULT_SCENE));
        let editor = Editor::open(&scene).map_err(|e| e.to_string())?;
        let ctx = cc.egui_ctx.clone();
        let (tx, rx) = worker::spawn(move || ctx.request_repaint());
        let mut app = Self {
            editor,
            selected: None,
            settings: Settings::default(),
            exposure: ExposureUi { locked: false, lux: 150.0, ev: 0.0 },
            overlay: false,
            compare: None,
            split: 0.5,
            zoom: 1.0,
            pan: Vec2::ZERO,
            tx,
            rx,
            artwork: None,
            artwork_path: PathBuf::new(),
            render_state: cc.wgpu_render_state.clone(),
            gpu_preview: false,
            frame: None,
            frames_received: 0,
            last_key: None,
            sent: 0,
            textures: Vec::new(),
            map_texture: None,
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
            autodrag: opts.autodrag.map(|frames| Autodrag { frames, ..Default::default() }),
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
        app.load_artwork(&art);
        Ok(app)
    }

    fn load_artwork(&mut self, path: &Path) {
        self.artwork_path = path.to_path_buf();
        let _ = self.tx.send(Request::Artwork(path.to_path_buf()));
        self.status = format!("loading {}", path.display());
    }

    /// No job in flight: the frame shown is for the current state.
    pub fn idle(&self) -> bool {
        self.artwork.is_some()
            && self.frame.as_ref().is_some_and(|f| f.generation == self.sent)
            && self.last_key.as_ref().is_some_and(|k| *k == self.job_key())
    }

    fn sides(&self) -> Vec<Option<String>> {
        let mut s = vec![self.editor.preset.clone()];
        if let Some(b) = &self.compare {
            s.push(b.clone());
        }
        s
    }

    fn cpu_image(&self) -> bool {
        !self.gpu_preview || self.settings.method == Method::PerLight
    }

    fn job_key(&self) -> JobKey {
        JobKey {
            generation: self.editor.generation,
            sides: self.sides(),
            settings: self.settings.clone(),
            exposure: self.cpu_image().then(|| {
                let e = self.exposure;
                (e.locked, e.lux.to_bits(), e.ev.to_bits())
            }),
        }
    }

    /// The capture light's angular width the scene states (degrees), the default merge.
    fn capture_width_deg(&self) -> Option<f64> {
        self.editor.doc.artwork.capture.light_angular_width_deg
    }

    /// The lux that shows as the capture's level now.
    fn exposure_lux(&self) -> Option<f64> {
        if self.exposure.locked {
            return Some(self.exposure.lux);
        }
        let f = self.frame.as_ref()?;
        let c = f.sides.first()?.centre_ratio * f.capture_lux;
        (c > 0.0).then(|| c * 2f64.powf(-self.exposure.ev))
    }

    fn send_job(&mut self) {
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
            path: self.editor.path.clone(),
            sides: key.sides.clone(),
            settings: self.settings.clone(),
            exposure,
            cpu_image: self.cpu_image(),
            export: self.export_next.take(),
        };
        let _ = self.tx.send(Request::Light(Box::new(job)));
        self.last_key = Some(key);
    }

    fn receive(&mut self, ctx: &egui::Context) {
        while let Ok(reply) = self.rx.try_recv() {
            match reply {
                Reply::Artwork(Ok(art)) => {
                    self.gpu_preview = false;
                    if let Some(rs) = &self.render_state {
                        let enc = crate::relight::pipeline::encoding_of(
                            self.editor.doc.artwork.capture.encoding,
                            art.sidecar.encoding,
                        );
                        match PreviewRenderer::new(&rs.device, rs.target_format, &art.rti, enc) {
                            Ok(r) => {
                                rs.renderer.write().callback_resources.insert(r);
                                self.gpu_preview = true;
                            }
                            Err(e) => {
                                log::warn!("GPU preview unavailable ({e}): drawing on the CPU")
                            }
                        }
                    }
                    self.status = format!(
                        "{}: {} {}×{}",
                        self.artwork_path.display(),
                        art.rti.kind(),
                        art.rti.width(),
                        art.rti.height()
                    );
                    self.artwork = Some(art);
                    self.last_key = None;
                    self.zoom = 1.0;
                    self.pan = Vec2::ZERO;
                }
                Reply::Artwork(Err(e)) => self.status = e,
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

    fn show_frame(&mut self, ctx: &egui::Context, f: Frame) {
        if let (Some(l), Some(rs)) = (&f.lighting, &self.render_state) {
            if self.gpu_preview {
                let mut renderer = rs.renderer.write();
                if let Some(r) = renderer.callback_resources.get_mut::<PreviewRenderer>() {
                    r.set_lighting(&rs.device, &rs.queue, l);
                }
            }
        }
        self.textures.clear();
        if let Some(art) = &self.artwork {
            let size = [art.rti.width(), art.rti.height()];
            for (n, s) in f.sides.iter().enumerate() {
                if let Some(img) = &s.image {
                    let image = egui::ColorImage::from_rgba_unmultiplied(size, img);
                    self.textures.push(ctx.load_texture(
                        format!("preview-{n}"),
                        image,
                        egui::TextureOptions::LINEAR,
                    ));
                }
            }
        }
        if let Some(s) = f.sides.first() {
            let (w, h, rgb) = &s.map_plot;
            let image = egui::ColorImage::from_rgb([*w, *h], rgb);
            self.map_texture = Some(ctx.load_texture("map", image, egui::TextureOptions::LINEAR));
        }
        let m = f.settings.method;
        let t = f.timings.relight_ms + f.timings.raster_ms;
        match self.method_ms.iter_mut().find(|(k, _)| *k == m) {
            Some(e) => e.1 = t,
            None => self.method_ms.push((m, t)),
        }
        if let Some(msg) = &f.message {
            self.status = msg.clone();
        }
        self.frames_received += 1;
        self.last_lighting = Some(Instant::now());
        self.frame = Some(f);
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        use egui::{Key, KeyboardShortcut, Modifiers};
        let redo = KeyboardShortcut::new(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
        let redo_y = KeyboardShortcut::new(Modifiers::COMMAND, Key::Y);
        let undo = KeyboardShortcut::new(Modifiers::COMMAND, Key::Z);
        let save = KeyboardShortcut::new(Modifiers::COMMAND, Key::S);
        let dup = KeyboardShortcut::new(Modifiers::COMMAND, Key::D);
        let typing = ctx.egui_wants_keyboard_input();
        let (r, ry, u, s, d, del) = ctx.input_mut(|i| {
            (
                // While a text field has the keyboard, Ctrl+Z is the field's own undo.
                !typing && i.consume_shortcut(&redo),
                !typing && i.consume_shortcut(&redo_y),
                !typing && i.consume_shortcut(&undo),
                i.consume_shortcut(&save),
                i.consume_shortcut(&dup),
                !typing && i.consume_key(Modifiers::NONE, Key::Delete),
            )
        });
        if r || ry {
            self.redo();
        } else if u {
            self.undo();
        }
        if s {
            self.save();
        }
        if d {
            self.duplicate();
        }
        if del {
            self.delete();
        }
    }

    pub fn undo(&mut self) {
        if self.editor.undo() {
            self.clamp_selection();
            self.status = "undone".into();
        }
    }

    pub fn redo(&mut self) {
        if self.editor.redo() {
            self.clamp_selection();
            self.status = "redone".into();
        }
    }

    fn clamp_selection(&mut self) {
        if self.selected.is_some_and(|i| i >= self.editor.doc.fixtures.len()) {
            self.selected = None;
        }
    }

    pub fn save(&mut self) {
        self.status = match self.editor.save() {
            Ok(()) => format!("saved {}", self.editor.path.display()),
            Err(e) => e.to_string(),
        };
    }

    fn duplicate(&mut self) {
        if let Some(i) = self.selected {
            self.editor.checkpoint("duplicate");
            self.editor.end_gesture();
            self.selected = Some(self.editor.duplicate(i));
        }
    }

    fn delete(&mut self) {
        if let Some(i) = self.selected {
            self.editor.checkpoint("delete");
            self.editor.end_gesture();
            self.editor.delete(i);
            self.selected = None;
        }
    }

    /// Replace the scene by a glTF room's lights (the artwork stays where it is); unsaved
    /// until saved, beside the glTF.
    pub fn import_gltf(&mut self, path: &Path) {
        self.answer(Ask::ImportGltf, path.display().to_string());
    }

    /// Show another RTI file (an undoable edit of the scene's artwork).
    pub fn open_rti(&mut self, path: &Path) {
        self.answer(Ask::OpenRti, path.display().to_string());
    }

    /// Write the current view's lighting (side A) at the artwork's full resolution as a
    /// PNG, on the lighting thread; the status line says when it is written.
    pub fn export_png(&mut self, path: &Path) {
        self.export_next = Some(path.to_path_buf());
    }

    /// Make a board of every preset of the scene being edited (unsaved edits included) at
    /// `path` (.png or .pdf, with the figures beside it as .json), on a thread of its own:
    /// the lighting goes on; the status bar shows its progress, then what was written.
    /// The method, map height, grid and bounce are the preview's; the exposure is the
    /// locked lux, else the median of the panels' centres.
    pub fn export_board(&mut self, path: &Path) {
        use crate::board::{self, BoardExposure, BoardOptions};
        if self.board.is_some() {
            self.status = "a board is being made; wait for it".into();
            return;
        }
        if board::Format::of(path).is_none() {
            self.status = format!("{}: write the board as .png or .pdf", path.display());
            return;
        }
        let Some(art) = self.artwork.clone() else {
            self.status = "no artwork loaded yet".into();
            return;
        };
        let doc = self.editor.doc.clone();
        let scene_path = self.editor.path.clone();
        let st = self.settings.clone();
        let exposure = BoardExposure::Common(self.exposure.locked.then_some(self.exposure.lux));
        let name = self
            .artwork_path
            .file_name()
            .map_or("artwork".into(), |n| n.to_string_lossy().into_owned());
        let out = path.to_path_buf();
        let progress = Arc::new(std::sync::Mutex::new((0, 1, "starting".to_string())));
        let (tx, done) = std::sync::mpsc::channel();
        let shared = progress.clone();
        let spawned = std::thread::Builder::new().name("vitrine-board".into()).spawn(move || {
            let r = (|| -> Result<String, String> {
                let s = |e: &dyn std::fmt::Display| e.to_string();
                let scene =
                    crate::scene::Scene::from_document(&scene_path, doc).map_err(|e| s(&e))?;
                let opts = BoardOptions {
                    presets: board::resolve_presets(&scene, &[], true).map_err(|e| s(&e))?,
                    exposure,
                    lighting: st.overrides(&art.rti, crate::relight::Exposure::Auto { ev: 0.0 }),
                    ..BoardOptions::default()
                };
                let b = board::build(&scene, &art, &name, &opts, &|d, t, what| {
                    if let Ok(mut p) = shared.lock() {
                        *p = (d, t + 1, what.to_string());
                    }
                })
                .map_err(|e| s(&e))?;
                if let Ok(mut p) = shared.lock() {
                    p.2 = "drawing".into();
                }
                let w = board::write(&b, &out).map_err(|e| s(&e))?;
                Ok(format!(
                    "wrote {} and {} ({} panels, {:.1} s)",
                    w.board.display(),
                    w.sidecar.display(),
                    b.panels.len(),
                    b.build_s + w.draw_s
                ))
            })();
            let _ = tx.send(r);
        });
        match spawned {
            Ok(_) => {
                self.board = Some(BoardExport { progress, done });
                self.status = format!("making the board {} …", path.display());
            }
            Err(e) => self.status = format!("could not start the board: {e}"),
        }
    }

    /// No board being made.
    pub fn board_idle(&self) -> bool {
        self.board.is_none()
    }

    fn poll_board(&mut self, ctx: &egui::Context) {
        let Some(b) = &self.board else { return };
        match b.done.try_recv() {
            Ok(r) => {
                self.status = r.unwrap_or_else(|e| e);
                self.board = None;
            }
            Err(std::sync::mpsc::TryRecvError::Empty) => {
                ctx.request_repaint_after(std::time::Duration::from_millis(100));
            }
            Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                self.status = "the board's thread stopped without an answer".into();
                self.board = None;
            }
        }
    }

    /// Make `preset` (`None`: the scene as saved) the active lighting.
    pub fn switch_preset(&mut self, preset: Option<String>) {
        if self.editor.preset != preset {
            self.editor.checkpoint("preset");
            self.editor.end_gesture();
            self.editor.preset = preset;
        }
    }

    fn add(&mut self, item: &PaletteItem) {
        self.editor.checkpoint("add");
        self.editor.end_gesture();
        match self.editor.add(item) {
            Ok(i) => self.selected = Some(i),
            Err(e) => self.status = e,
        }
    }

    fn answer(&mut self, ask: Ask, text: String) {
        let path = PathBuf::from(text.trim());
        let result: Result<String, String> = (|| match ask {
            Ask::OpenScene => {
                let ed = Editor::open(&path).map_err(|e| e.to_string())?;
                self.editor = ed;
                self.selected = None;
                self.compare = None;
                if let Some(a) = self.editor.artwork_file() {
                    self.load_artwork(&a);
                }
                self.last_key = None;
                Ok(format!("opened {}", path.display()))
            }
            Ask::SaveSceneAs => {
                self.editor.save_as(&path).map_err(|e| e.to_string())?;
                Ok(format!("saved {}", path.display()))
            }
            Ask::ImportGltf => {
                let a = &self.editor.doc.artwork;
                let placement = crate::scene::gltf_import::ArtworkPlacement {
                    center: glam::DVec3::from_array(a.center),
                    normal: glam::DVec3::from_array(a.normal),
                };
                let imported = crate::scene::gltf_import::import(&path, placement)
                    .map_err(|e| e.to_string())?;
                let mut doc = imported.document;
                let mut artwork = self.editor.doc.artwork.clone();
                if let Some(rti) = self.editor.artwork_file() {
                    artwork.rti = Some(rti.to_string_lossy().into_owned());
                }
                doc.artwork = artwork;
                let out = path.with_extension("scene.json");
                crate::scene::Scene::from_document(&out, doc.clone()).map_err(|e| e.to_string())?;
                let n = doc.fixtures.len();
                self.editor = Editor::new(out.clone(), doc, false);
                self.selected = None;
                self.compare = None;
                self.last_key = None;
                Ok(format!(
                    "imported {} ({n} fixtures{}); save to write {}",
                    path.display(),
                    if imported.notes.is_empty() {
                        String::new()
                    } else {
                        format!("; {}", imported.notes.join("; "))
                    },
                    out.display()
                ))
            }
            Ask::OpenRti => {
                RtiFile::load(&path).map_err(|e| e.to_string())?;
                self.editor.checkpoint("artwork");
                self.editor.end_gesture();
                self.editor.set_artwork_file(&path);
                self.load_artwork(&path);
                Ok(format!("opened {}", path.display()))
            }
            Ask::AddIes => {
                let text = std::fs::read_to_string(&path)
                    .map_err(|e| format!("{}: {e}", path.display()))?;
                crate::scene::ies::Ies::parse(&text)
                    .map_err(|e| format!("{}: {e}", path.display()))?;
                let abs = std::fs::canonicalize(&path).unwrap_or(path.clone());
                self.add(&PaletteItem::Ies(abs));
                Ok(format!("added a fixture with {}", path.display()))
            }
            Ask::ExportPng => {
                self.export_png(&path);
                Ok(format!("exporting {} …", path.display()))
            }
            Ask::ExportBoard => {
                self.export_board(&path);
                Ok(self.status.clone())
            }
            Ask::NewPreset => {
                self.editor.checkpoint("new preset");
                self.editor.end_gesture();
                self.editor.save_preset_as(&text)?;
                Ok(format!("preset '{}' saved in the scene (Ctrl+S writes the file)", text.trim()))
            }
            Ask::RenamePreset(old) => {
                self.editor.checkpoint("rename preset");
                self.editor.end_gesture();
                self.editor.rename_preset(&old, &text)?;
                if self.compare.as_ref().is_some_and(|c| c.as_deref() == Some(old.as_str())) {
                    self.compare = Some(Some(text.trim().to_string()));
                }
                Ok(format!("renamed '{old}' to '{}'", text.trim()))
            }
        })();
        self.status = match result {
            Ok(s) => s,
            Err(e) => e,
        };
    }

    fn menu(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                let items = [
                    ("Open scene…", Ask::OpenScene),
                    ("Import glTF room…", Ask::ImportGltf),
                    ("Open RTI…", Ask::OpenRti),
                    ("Save scene as…", Ask::SaveSceneAs),
                    ("Export PNG…", Ask::ExportPng),
                    ("Export board…", Ask::ExportBoard),
                ];
                for (label, ask) in items {
                    if ui.button(label).clicked() {
                        let initial = match &ask {
                            Ask::SaveSceneAs => self.editor.path.display().to_string(),
                            Ask::ExportPng => "preview.png".into(),
                            Ask::ExportBoard => "board.pdf".into(),
                            _ => String::new(),
                        };
                        self.ask = Some((ask, initial));
                    }
                }
                if ui.button("Save scene (Ctrl+S)").clicked() {
                    self.save();
                }
            });
            ui.menu_button("Edit", |ui| {
                if ui
                    .add_enabled(self.editor.can_undo(), egui::Button::new("Undo (Ctrl+Z)"))
                    .clicked()
                {
                    self.undo();
                }
                if ui
                    .add_enabled(self.editor.can_redo(), egui::Button::new("Redo (Ctrl+Shift+Z)"))
                    .clicked()
                {
                    self.redo();
                }
                if ui
                    .add_enabled(self.selected.is_some(), egui::Button::new("Duplicate (Ctrl+D)"))
                    .clicked()
                {
                    self.duplicate();
                }
                if ui
                    .add_enabled(self.selected.is_some(), egui::Button::new("Delete (Del)"))
                    .clicked()
                {
                    self.delete();
                }
            });
            ui.separator();
            ui.label(RichText::new(&self.editor.doc.name).strong());
            if self.editor.unsaved() {
                ui.label(RichText::new("• unsaved").color(Color32::from_rgb(255, 190, 80)));
            }
        });
    }

    fn palette(&mut self, ui: &mut egui::Ui) {
        ui.heading("Palette");
        ui.horizontal_wrapped(|ui| {
            for item in PaletteItem::BUILT_IN {
                if ui
                    .button(item.label())
                    .on_hover_text("add on the 30° line, aimed at the artwork")
                    .clicked()
                {
                    self.add(&item);
                }
            }
            if ui.button("IES file…").clicked() {
                self.ask = Some((Ask::AddIes, String::new()));
            }
        });
    }

    fn presets(&mut self, ui: &mut egui::Ui) {
        ui.heading("Presets");
        let names = self.editor.preset_names();
        let current = self.editor.preset.clone();
        if ui.selectable_label(current.is_none(), "(as saved)").clicked() {
            self.switch_preset(None);
        }
        for name in &names {
            if ui.selectable_label(current.as_deref() == Some(name.as_str()), name).clicked() {
                self.switch_preset(Some(name.clone()));
            }
        }
        ui.horizontal(|ui| {
            if ui.button("Save as new…").clicked() {
                self.ask = Some((Ask::NewPreset, String::new()));
            }
            if let Some(p) = current.clone() {
                if ui.button("Rename…").clicked() {
                    self.ask = Some((Ask::RenamePreset(p.clone()), p.clone()));
                }
                if ui.button("Delete").clicked() {
                    self.editor.checkpoint("delete preset");
                    self.editor.end_gesture();
                    self.editor.delete_preset(&p);
                }
            }
        });
        let mut ab = self.compare.is_some();
        ui.horizontal(|ui| {
            if ui.checkbox(&mut ab, "A/B split with").changed() {
                self.compare =
                    ab.then(|| names.iter().find(|n| Some(*n) != current.as_ref()).cloned());
            }
            if let Some(b) = &mut self.compare {
                let label = b.clone().unwrap_or_else(|| "(as saved)".into());
                egui::ComboBox::from_id_salt("compare").selected_text(label).show_ui(ui, |ui| {
                    ui.selectable_value(b, None, "(as saved)");
                    for n in &names {
                        ui.selectable_value(b, Some(n.clone()), n);
                    }
                });
            }
        });
    }

    fn inspector(&mut self, ui: &mut egui::Ui) {
        ui.heading("Inspector");
        let Some(i) = self.selected.filter(|i| *i < self.editor.doc.fixtures.len()) else {
            ui.label("Select a fixture in the plan or elevation.");
            return;
        };
        let ed = &mut self.editor;
        let fid = ed.doc.fixtures[i].id.clone();
        let mut done = false;
        egui::Grid::new("inspector").num_columns(2).striped(true).show(ui, |ui| {
            ui.label("Id");
            ui.label(&fid);
            ui.end_row();
            let row = ui.label("Name");
            let mut name = ed.doc.fixtures[i].name.clone();
            let r = ui.text_edit_singleline(&mut name).labelled_by(row.id);
            if r.changed() {
                ed.checkpoint(&format!("name:{fid}"));
                ed.doc.fixtures[i].name = name;
            }
            done |= r.lost_focus();
            ui.end_row();
            let row = ui.label("On");
            let mut on = ed.on(i);
            if ui
                .checkbox(&mut on, if ed.preset.is_some() { "on in this preset" } else { "on" })
                .labelled_by(row.id)
                .changed()
            {
                ed.checkpoint(&format!("on:{fid}"));
                ed.set_on(i, on);
                done = true;
            }
            ui.end_row();
            let row = ui.label("Dimming");
            let mut dim = ed.dimming(i) * 100.0;
            let old = dim;
            let r =
                ui.add(egui::Slider::new(&mut dim, 0.0..=100.0).suffix(" %")).labelled_by(row.id);
            if r.changed() && (dim - old).abs() > 1e-9 {
                ed.checkpoint(&format!("dim:{fid}"));
                ed.set_dimming(i, dim / 100.0);
            }
            done |= r.drag_stopped() || r.lost_focus();
            ui.end_row();
            if let Some(p) = ed.position(i) {
                let row = ui.label("Position");
                let mut v = p.to_array();
                let (moved, finished) = metres_row(ui, row.id, &mut v);
                done |= finished;
                if moved && glam::DVec3::from_array(v).distance(p) > 1e-12 {
                    ed.checkpoint(&format!("pos:{fid}"));
                    ed.set_position(i, glam::DVec3::from_array(v));
                }
                ui.end_row();
            }
            if let Some(aim) = ed.aim_point(i) {
                let row = ui.label("Aim at");
                let mut v = aim.to_array();
                let (moved, finished) = metres_row(ui, row.id, &mut v);
                done |= finished;
                if moved && glam::DVec3::from_array(v).distance(aim) > 1e-12 {
                    ed.checkpoint(&format!("aimv:{fid}"));
                    ed.set_aim_point(i, glam::DVec3::from_array(v));
                }
                ui.end_row();
                if ui.button("Aim at artwork centre").clicked() {
                    ed.checkpoint(&format!("aimc:{fid}"));
                    let c = glam::DVec3::from_array(ed.doc.artwork.center);
                    ed.set_aim_point(i, c);
                    done = true;
                }
                if let Some(p) = ed.position(i) {
                    let c = glam::DVec3::from_array(ed.doc.artwork.center);
                    let d = c - p;
                    let from_vertical =
                        (-d.y / d.length().max(1e-9)).clamp(-1.0, 1.0).acos().to_degrees();
                    ui.label(format!("centre seen at {from_vertical:.1}° from vertical"));
                }
                ui.end_row();
            }
            // Colour temperature.
            let row = ui.label("Colour");
            let cct = match &ed.doc.fixtures[i].color {
                Some(ColorFile::CctK(k)) => Some(*k),
                None => None,
                Some(ColorFile::Rgb(_)) => None,
            };
            match cct {
                Some(mut k) => {
                    let r = ui
                        .add(
                            egui::DragValue::new(&mut k)
                                .range(1500.0..=12000.0)
                                .speed(10.0)
                                .suffix(" K"),
                        )
                        .labelled_by(row.id);
                    if r.changed() {
                        ed.checkpoint(&format!("cct:{fid}"));
                        ed.doc.fixtures[i].color = Some(ColorFile::CctK(k));
                    }
                    done |= r.drag_stopped() || r.lost_focus();
                }
                None => {
                    if ui.button("white (set a CCT)").clicked() {
                        ed.checkpoint(&format!("cct:{fid}"));
                        ed.doc.fixtures[i].color = Some(ColorFile::CctK(3000.0));
                        done = true;
                    }
                }
            }
            ui.end_row();
            let row = ui.label("Power");
            let mut pw = ed.doc.fixtures[i].power_w.unwrap_or(0.0);
            let r = ui
                .add(egui::DragValue::new(&mut pw).range(0.0..=5000.0).suffix(" W"))
                .labelled_by(row.id);
            if r.changed() {
                ed.checkpoint(&format!("power:{fid}"));
                ed.doc.fixtures[i].power_w = (pw > 0.0).then_some(pw);
            }
            done |= r.drag_stopped() || r.lost_focus();
            ui.end_row();
            let before = ed.doc.fixtures[i].light.clone();
            let mut light = before.clone();
            let mut d = false;
            match &mut light {
                LightFile::Track(t) => {
                    let row = ui.label("Photometry");
                    let _ = row.id;
                    match &mut t.photometry {
                        PhotometryFile::Beam(b) => {
                            ui.vertical(|ui| {
                                for (v, s, r) in [
                                    (&mut b.peak_cd, " cd peak", 1.0..=1e6),
                                    (&mut b.beam_angle_deg, "° beam", 1.0..=170.0),
                                    (&mut b.field_angle_deg, "° field", 1.0..=179.0),
                                ] {
                                    let resp = ui
                                        .add(egui::DragValue::new(v).range(r).suffix(s))
                                        .labelled_by(row.id);
                                    d |= resp.drag_stopped() || resp.lost_focus();
                                }
                            });
                        }
                        PhotometryFile::Ies(p) => {
                            ui.label(format!("IES {p}"));
                        }
                        PhotometryFile::Library(id) => {
                            ui.label(format!("library {id}"));
                        }
                        PhotometryFile::IsotropicCd(cd) => {
                            let resp = ui
                                .add(egui::DragValue::new(cd).range(0.0..=1e6).suffix(" cd"))
                                .labelled_by(row.id);
                            d |= resp.drag_stopped() || resp.lost_focus();
                        }
                    }
                    ui.end_row();
                    let row = ui.label("Output");
                    let resp = ui
                        .add(
                            egui::DragValue::new(&mut t.intensity_scale)
                                .range(0.0..=100.0)
                                .speed(0.01)
                                .prefix("× "),
                        )
                        .labelled_by(row.id);
                    d |= resp.drag_stopped() || resp.lost_focus();
                    ui.end_row();
                }
                LightFile::Area(a) => {
                    let row = ui.label("Emission");
                    match &mut a.emission {
                        EmissionFile::LuminanceNits(v) => {
                            let resp = ui
                                .add(egui::DragValue::new(v).range(0.0..=1e7).suffix(" cd/m²"))
                                .labelled_by(row.id);
                            d |= resp.drag_stopped() || resp.lost_focus();
                        }
                        EmissionFile::FluxLm(v) => {
                            let resp = ui
                                .add(egui::DragValue::new(v).range(0.0..=1e7).suffix(" lm"))
                                .labelled_by(row.id);
                            d |= resp.drag_stopped() || resp.lost_focus();
                        }
                    }
                    ui.end_row();
                    if let AreaShape::Rectangle { width_m, height_m } = &mut a.shape {
                        let row = ui.label("Size");
                        ui.horizontal(|ui| {
                            for v in [width_m, height_m] {
                                let resp = ui
                                    .add(
                                        egui::DragValue::new(v)
                                            .range(0.01..=20.0)
                                            .speed(0.01)
                                            .suffix(" m"),
                                    )
                                    .labelled_by(row.id);
                                d |= resp.drag_stopped() || resp.lost_focus();
                            }
                        });
                        ui.end_row();
                    }
                }
                LightFile::Skylight(s) => {
                    let row = ui.label("Opening");
                    ui.horizontal(|ui| {
                        for v in [&mut s.width_m, &mut s.height_m] {
                            let resp = ui
                                .add(
                                    egui::DragValue::new(v)
                                        .range(0.05..=20.0)
                                        .speed(0.01)
                                        .suffix(" m"),
                                )
                                .labelled_by(row.id);
                            d |= resp.drag_stopped() || resp.lost_focus();
                        }
                    });
                    ui.end_row();
                    let row = ui.label("Transmittance");
                    let resp = ui
                        .add(egui::Slider::new(&mut s.transmittance, 0.0..=1.0))
                        .labelled_by(row.id);
                    d |= resp.drag_stopped() || resp.lost_focus();
                    ui.end_row();
                    if let SkyLevel::HorizontalLux(l) = &mut s.sky.level {
                        let row = ui.label("Sky");
                        let resp = ui
                            .add(
                                egui::DragValue::new(l)
                                    .range(0.0..=150_000.0)
                                    .speed(100.0)
                                    .suffix(" lx horizontal"),
                            )
                            .labelled_by(row.id);
                        d |= resp.drag_stopped() || resp.lost_focus();
                        ui.end_row();
                    }
                }
                LightFile::Distant(dl) => {
                    let row = ui.label("Illuminance");
                    let resp = ui
                        .add(
                            egui::DragValue::new(&mut dl.illuminance_lux)
                                .range(0.0..=150_000.0)
                                .suffix(" lx"),
                        )
                        .labelled_by(row.id);
                    d |= resp.drag_stopped() || resp.lost_focus();
                    ui.end_row();
                }
            }
            if light != before {
                ed.checkpoint(&format!("light:{fid}"));
                ed.doc.fixtures[i].light = light;
            }
            done |= d;
        });
        if done {
            ed.end_gesture();
        }
        ui.horizontal(|ui| {
            if ui.button("Duplicate").clicked() {
                self.duplicate();
            }
            if ui.button("Delete").clicked() {
                self.delete();
            }
        });
    }

    fn environment(&mut self, ui: &mut egui::Ui) {
        ui.heading("Environment at the artwork");
        if let Some(t) = &self.map_texture {
            let w = ui.available_width();
            let size = t.size_vec2();
            ui.image((t.id(), Vec2::new(w, w * size.y / size.x.max(1.0))));
            if let Some(f) = &self.frame {
                ui.label(format!(
                    "{}×{} map, {} sampled lights, {}×{} grid",
                    f.settings.map_height * 2,
                    f.settings.map_height,
                    f.sides.first().map_or(0, |s| s.lights.len()),
                    f.k,
                    f.k
                ));
            }
        }
        let hsh = self.artwork.as_ref().is_some_and(|a| matches!(a.rti, crate::rti::Rti::Hsh(_)));
        let methods: &[Method] = if hsh {
            &[Method::HshDirect, Method::HshSh, Method::Lights, Method::PerLight]
        } else {
            &[Method::Moments, Method::Lights, Method::PerLight]
        };
        ui.label("Method (light preparation, ms per frame):");
        for m in methods {
            let t =
                self.method_ms.iter().find(|(k, _)| k == m).map(|(_, t)| format!("  {t:.1} ms"));
            ui.radio_value(
                &mut self.settings.method,
                *m,
                format!("{}{}", m.name(), t.unwrap_or_default()),
            );
        }
        let samples = matches!(self.settings.method, Method::Lights | Method::PerLight);
        ui.add_enabled(
            samples,
            egui::Slider::new(&mut self.settings.count, 1..=1024).logarithmic(true).text("lights"),
        );
        let capture_deg = self.capture_width_deg();
        let mut own_angle = self.settings.min_angle_deg.is_some();
        ui.add_enabled_ui(samples, |ui| {
            let words = match capture_deg {
                Some(d) => format!("merge at the capture light's {d:.1}°"),
                None => "no merge (the capture light's width is not stated)".to_string(),
            };
            if ui.checkbox(&mut own_angle, "own merge angle").on_hover_text(words).changed() {
                self.settings.min_angle_deg = own_angle.then_some(capture_deg.unwrap_or(0.0));
            }
            if let Some(a) = &mut self.settings.min_angle_deg {
                ui.add(egui::Slider::new(a, 0.0..=30.0).suffix("°").text("min angle"));
            }
        });
        if samples {
            egui::ComboBox::from_label("sampler")
                .selected_text(self.settings.sampler.name())
                .show_ui(ui, |ui| {
                    for s in [crate::sampling::Method::MedianCut, crate::sampling::Method::Sis] {
                        ui.selectable_value(&mut self.settings.sampler, s, s.name());
                    }
                });
        }
        egui::ComboBox::from_label("map height")
            .selected_text(format!("{} texels", self.settings.map_height))
            .show_ui(ui, |ui| {
                for h in [32, 64, 128, 256, 512] {
                    ui.selectable_value(&mut self.settings.map_height, h, format!("{h} texels"));
                }
            });
        egui::ComboBox::from_label("grid")
            .selected_text(match self.settings.grid {
                None => "as the scene needs".to_string(),
                Some(k) => format!("{k}×{k}"),
            })
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut self.settings.grid, None, "as the scene needs");
                for k in crate::relight::pipeline::ENV_GRIDS {
                    ui.selectable_value(&mut self.settings.grid, Some(k), format!("{k}×{k}"));
                }
            });
        ui.checkbox(&mut self.settings.bounce, "one bounce off the room");
        if let Some(f) = &self.frame {
            let t = &f.timings;
            ui.label(format!(
                "last frame {:.1} ms: raster {:.1}, relight {:.1}, lux {:.1}",
                t.total_ms, t.raster_ms, t.relight_ms, t.lux_ms
            ));
        }
    }

    fn readouts(&mut self, ui: &mut egui::Ui) {
        ui.heading("Readouts");
        let Some(f) = &self.frame else {
            ui.label("lighting…");
            return;
        };
        for (n, s) in f.sides.iter().enumerate() {
            let r = &s.lux;
            let title = s.preset.clone().unwrap_or_else(|| "(as saved)".into());
            ui.label(
                RichText::new(if f.sides.len() > 1 {
                    format!("{} {title}", ["A", "B"][n.min(1)])
                } else {
                    title
                })
                .strong(),
            );
            egui::Grid::new(("readouts", n)).num_columns(2).show(ui, |ui| {
                ui.label("centre");
                ui.label(format!("{:.1} lx", r.center_lux));
                ui.end_row();
                ui.label("min / max");
                ui.label(format!("{:.1} / {:.1} lx", r.min_lux, r.max_lux));
                ui.end_row();
                ui.label("uniformity");
                ui.label(format!(
                    "{:.2} min/mean, {:.2} min/max",
                    r.uniformity_min_mean, r.uniformity_min_max
                ));
                ui.end_row();
                ui.label("annual");
                ui.label(format!("{} lx·h/yr", thousands(r.annual_lux_hours)));
                ui.end_row();
                let (colour, verdict) = verdict(r);
                ui.label("verdict");
                let limit = r
                    .annual_limit_lux_hours
                    .map_or("no limit".to_string(), |l| format!("limit {} lx·h", thousands(l)));
                ui.label(RichText::new(format!("{verdict} ({limit})")).color(colour));
                ui.end_row();
                if let Some(l) = r.limit_lux {
                    ui.label("limit");
                    ui.label(format!("{l:.0} lx ({:?})", r.conservation));
                    ui.end_row();
                }
                ui.label("fixtures");
                ui.label(format!("{} on, {:.0} W", s.fixtures_on, s.power_w));
                ui.end_row();
            });
        }
    }

    fn preview(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            ui.label("Exposure");
            let lux_now = self.exposure_lux();
            if self.exposure.locked {
                ui.add(
                    egui::DragValue::new(&mut self.exposure.lux)
                        .range(0.01..=1e6)
                        .speed(1.0)
                        .suffix(" lx"),
                )
                .on_hover_text("this illuminance shows at the capture's level for every preset");
            } else {
                ui.add(
                    egui::Slider::new(&mut self.exposure.ev, -6.0..=6.0).step_by(0.1).text("EV"),
                );
                if let Some(l) = lux_now {
                    ui.label(format!("({l:.1} lx shows as captured)"));
                }
            }
            let mut locked = self.exposure.locked;
            if ui.checkbox(&mut locked, "lock exposure").changed() {
                if locked {
                    self.exposure.lux = lux_now.unwrap_or(self.exposure.lux);
                }
                self.exposure.locked = locked;
            }
            ui.separator();
            ui.checkbox(&mut self.overlay, "lux false colour");
            if self.overlay {
                if let Some(s) = self.frame.as_ref().and_then(|f| f.sides.first()) {
                    ui.label(format!("scale 0–{:.0} lx, limit at yellow", overlay_scale(&s.lux)));
                }
            }
            ui.separator();
            if ui.button("Fit").clicked() {
                self.zoom = 1.0;
                self.pan = Vec2::ZERO;
            }
            ui.label(format!("{:.0}%", self.zoom * 100.0));
        });
        let (rect, response) =
            ui.allocate_exact_size(ui.available_size(), egui::Sense::click_and_drag());
        self.preview_rect = Some(rect);
        let Some(art) = self.artwork.clone() else {
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "loading the artwork…",
                egui::FontId::proportional(16.0),
                Color32::GRAY,
            );
            return;
        };
        // Zoom about the pointer, pan by dragging.
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.zoom = (self.zoom * (scroll / 200.0).exp()).clamp(0.1, 64.0);
            }
        }
        if response.dragged_by(egui::PointerButton::Primary)
            && self.compare.is_some()
            && ui.input(|i| i.modifiers.shift)
        {
            self.split = ((response.interact_pointer_pos().map_or(rect.center().x, |p| p.x)
                - rect.left())
                / rect.width())
            .clamp(0.0, 1.0);
        } else if response.dragged() {
            self.pan += response.drag_delta();
        }
        // The artwork fitted to the panel at zoom 1, centred, then zoomed and panned.
        let (aw, ah) = (art.rti.width() as f32, art.rti.height() as f32);
        let fit = (rect.width() / aw).min(rect.height() / ah);
        let size = Vec2::new(aw, ah) * fit * self.zoom;
        let art_rect = egui::Rect::from_center_size(rect.center() + self.pan, size);
        self.artwork_rect = Some(art_rect);
        let frame = self.frame.as_ref();
        let factor = |n: usize| -> f32 {
            let Some(f) = frame else { return 1.0 };
            match self.exposure_lux() {
                Some(l) if l > 0.0 => (f.capture_lux / l) as f32,
                _ => f.sides.get(n).map_or(1.0, |s| {
                    if s.centre_ratio > 0.0 {
                        (1.0 / s.centre_ratio) as f32
                    } else {
                        1.0
                    }
                }),
            }
        };
        let e = factor(0);
        let split_on = self.compare.is_some() && frame.is_some_and(|f| f.sides.len() > 1);
        if self.gpu_preview
            && self.settings.method != Method::PerLight
            && frame.is_some_and(|f| f.lighting.is_some())
        {
            let view = ViewGpu {
                offset: [
                    (rect.left() - art_rect.left()) / size.x,
                    (rect.top() - art_rect.top()) / size.y,
                ],
                scale: [rect.width() / size.x, rect.height() / size.y],
                exposure: [e, e],
                split: if split_on { self.split } else { 2.0 },
                overlay: if self.overlay {
                    frame.and_then(|f| f.sides.first()).map(|s| overlay_scale(&s.lux) as f32)
                } else {
                    None
                },
            };
            // On a software adapter, while the lighting is still changing, draw the cached
            // view at half resolution (a quarter of the fragments); full once it settles.
            let ppp = ui.ctx().pixels_per_point();
            let settling = self.last_lighting.is_some_and(|t| t.elapsed().as_secs_f64() < 0.4);
            let draft = self.software_adapter && (settling || !self.idle());
            let ppp = if draft { ppp / 2.0 } else { ppp };
            if draft {
                ui.ctx().request_repaint_after(std::time::Duration::from_millis(450));
            }
            let size = [(rect.width() * ppp).round() as u32, (rect.height() * ppp).round() as u32];
            ui.painter()
                .add(egui_wgpu::Callback::new_paint_callback(rect, PreviewCallback { view, size }));
        } else {
            let painter = ui.painter_at(rect);
            painter.rect_filled(rect, 0.0, Color32::from_gray(20));
            let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
            if let Some(t) = self.textures.first() {
                painter.image(t.id(), art_rect, uv, Color32::WHITE);
            }
            if split_on {
                if let Some(t) = self.textures.get(1) {
                    let x = rect.left() + rect.width() * self.split;
                    let clip = egui::Rect::from_min_max(egui::pos2(x, rect.top()), rect.max);
                    ui.painter_at(clip).image(t.id(), art_rect, uv, Color32::WHITE);
                    painter.vline(x, rect.y_range(), egui::Stroke::new(1.0, Color32::WHITE));
                }
            }
            if self.overlay {
                painter.text(
                    rect.left_bottom() + Vec2::new(6.0, -6.0),
                    egui::Align2::LEFT_BOTTOM,
                    "(the lux overlay needs the GPU preview)",
                    egui::FontId::proportional(12.0),
                    Color32::GRAY,
                );
            }
        }
        if split_on {
            let f = frame
                .map(|f| {
                    f.sides
                        .iter()
                        .map(|s| s.preset.clone().unwrap_or_else(|| "(as saved)".into()))
                        .collect::<Vec<_>>()
                })
                .unwrap_or_default();
            let p = ui.painter_at(rect);
            let x = rect.left() + rect.width() * self.split;
            p.text(
                egui::pos2(x - 8.0, rect.top() + 8.0),
                egui::Align2::RIGHT_TOP,
                format!("A {}", f.first().cloned().unwrap_or_default()),
                egui::FontId::proportional(14.0),
                Color32::WHITE,
            );
            p.text(
                egui::pos2(x + 8.0, rect.top() + 8.0),
                egui::Align2::LEFT_TOP,
                format!("B {}", f.get(1).cloned().unwrap_or_default()),
                egui::FontId::proportional(14.0),
                Color32::WHITE,
            );
        }
        if !self.idle() {
            ui.painter().text(
                rect.right_top() + Vec2::new(-8.0, 8.0),
                egui::Align2::RIGHT_TOP,
                "relighting…",
                egui::FontId::proportional(12.0),
                Color32::from_rgb(255, 200, 90),
            );
        }
        response.on_hover_text("scroll to zoom, drag to pan; shift-drag moves the A/B split");
    }

    fn status_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            match self.frame_interval() {
                Some(ms) => ui.label(format!("{:.1} ms/frame ({:.0} fps)", ms, 1000.0 / ms)),
                None => ui.label("idle"),
            }
            .on_hover_text(
                "frame interval while frames come back to back; idle when nothing moves",
            );
            ui.label(format!("UI pass {:.1} ms", self.pass_ms));
            if let Some(f) = &self.frame {
                ui.separator();
                ui.label(format!("lighting {:.0} ms", f.timings.total_ms));
            }
            ui.separator();
            let adapter = self.render_state.as_ref().map_or("no GPU".to_string(), |rs| {
                let i = rs.adapter.get_info();
                format!("{} ({:?})", i.name, i.backend)
            });
            ui.label(format!(
                "{} preview · {adapter}",
                if self.gpu_preview { "GPU" } else { "CPU" }
            ));
            ui.separator();
            if let Some(b) = &self.board {
                if let Ok(p) = b.progress.lock() {
                    ui.add(
                        egui::ProgressBar::new(p.0 as f32 / p.1.max(1) as f32)
                            .desired_width(220.0)
                            .text(format!("board: {}", p.2)),
                    );
                }
            }
            ui.label(&self.status);
        });
    }

    fn dialogs(&mut self, ctx: &egui::Context) {
        if let Some((ask, mut text)) = self.ask.take() {
            let mut open = true;
            let mut submit = false;
            let mut cancel = false;
            egui::Window::new(ask.title()).collapsible(false).open(&mut open).show(ctx, |ui| {
                let r = ui.add(egui::TextEdit::singleline(&mut text).desired_width(420.0));
                r.request_focus();
                submit |= r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
                ui.horizontal(|ui| {
                    submit |= ui.button("OK").clicked();
                    cancel |= ui.button("Cancel").clicked();
                });
            });
            if submit {
                self.answer(ask, text);
            } else if open && !cancel {
                self.ask = Some((ask, text));
            }
        }
        if self.quit_prompt {
            let mut choice = None;
            egui::Modal::new(egui::Id::unique("vitrine-quit")).show(ctx, |ui| {
                ui.label(format!("Save the changes to {}?", self.editor.path.display()));
                ui.horizontal(|ui| {
                    if ui.button("Save").clicked() {
                        choice = Some(0);
                    }
                    if ui.button("Discard").clicked() {
                        choice = Some(1);
                    }
                    if ui.button("Cancel").clicked() {
                        choice = Some(2);
                    }
                });
            });
            match choice {
                Some(0) => {
                    self.save();
                    if !self.editor.unsaved() {
                        self.close(ctx);
                    }
                    self.quit_prompt = false;
                }
                Some(1) => {
                    self.quit_prompt = false;
                    self.close(ctx);
                }
                Some(_) => self.quit_prompt = false,
                None => {}
            }
        }
    }

    fn close(&mut self, ctx: &egui::Context) {
        self.allow_close = true;
        ctx.send_viewport_cmd(egui::ViewportCommand::Close);
    }

    /// The median frame interval over the last frames that came back to back.
    pub fn frame_interval(&self) -> Option<f64> {
        if self.intervals.len() < 5 {
            return None;
        }
        let mut v: Vec<f64> = self.intervals.iter().copied().collect();
        v.sort_by(f64::total_cmp);
        Some(v[v.len() / 2])
    }

    /// Synthetic dragging for measurement: the first fixture moves 5 mm every frame, to and
    /// fro; at the end the figures go to stderr as JSON and, with `exit_after_screenshot`,
    /// the app closes.
    fn autodrag_step(&mut self, ctx: &egui::Context) {
        let Some(a) = &mut self.autodrag else { return };
        if self.artwork.is_none() || self.frames_received == 0 {
            return;
        }
        if a.start.is_none() {
            a.start = Some((Instant::now(), self.frames_received));
        }
        if a.done < a.frames {
            a.done += 1;
            let dir = if (a.done / 100) % 2 == 0 { 1.0 } else { -1.0 };
            if std::env::var_os("VITRINE_AUTODRAG_VIEW").is_some() {
                self.exposure.ev = 0.01 * dir;
            } else if let Some(p) = self.editor.position(0) {
                self.editor.checkpoint("autodrag");
                self.editor.set_position(0, p + glam::DVec3::new(0.005 * dir, 0.0, 0.0));
            }
            if let Some(dt) = self.intervals.back() {
                a.intervals.push(*dt);
            }
            if let Some(f) = &self.frame {
                a.lighting.push(f.timings.total_ms);
            }
            a.passes.push(self.pass_ms);
            ctx.request_repaint();
        } else if !a.reported {
            a.reported = true;
            self.editor.end_gesture();
            let (t0, f0) = a.start.unwrap_or((Instant::now(), 0));
            let secs = t0.elapsed().as_secs_f64();
            let med = |v: &mut Vec<f64>| {
                v.sort_by(f64::total_cmp);
                v.get(v.len() / 2).copied().unwrap_or(0.0)
            };
            let adapter = self.render_state.as_ref().map(|rs| rs.adapter.get_info().name);
            eprintln!(
                "{}",
                serde_json::json!({
                    "autodrag_frames": a.frames,
                    "fixtures": self.editor.doc.fixtures.len(),
                    "artwork": [self.artwork.as_ref().map_or(0, |x| x.rti.width()), self.artwork.as_ref().map_or(0, |x| x.rti.height())],
                    "median_frame_ms": med(&mut a.intervals),
                    "fps": a.frames as f64 / secs,
                    "lit_frames_per_s": (self.frames_received - f0) as f64 / secs,
                    "median_lighting_ms": med(&mut a.lighting),
                    "median_ui_pass_ms": med(&mut a.passes),
                    "adapter": adapter,
                    "gpu_preview": self.gpu_preview,
                    "preview_redraws": self.render_state.as_ref().and_then(|rs| {
                        rs.renderer.read().callback_resources.get::<PreviewRenderer>().map(|r| r.cache_draws)
                    }),
                })
            );
            if self.exit_after_screenshot && self.screenshot.is_none() {
                self.close(ctx);
            }
        }
    }

    fn screenshots(&mut self, ctx: &egui::Context) {
        let Some(path) = self.screenshot.clone() else { return };
        if let Some(image) = self.shot.as_ref().and_then(|rx| rx.try_recv().ok()) {
            let rgb: Vec<u8> = image.pixels.iter().flat_map(|c| [c.r(), c.g(), c.b()]).collect();
            match crate::imageio::write_png(&path, image.size[0], image.size[1], &rgb) {
                Ok(()) => eprintln!("wrote {}", path.display()),
                Err(e) => log::error!("screenshot: {e}"),
            }
            self.screenshot = None;
            self.shot = None;
            if self.exit_after_screenshot {
                self.close(ctx);
            }
            return;
        }
        // Once the first lit frame has been drawn for a few frames, ask for one.
        if self.idle() && self.frames_received > 0 && self.shot.is_none() {
            self.screenshot_sent += 1;
            if self.screenshot_sent == 5 {
                let (tx, rx) = std::sync::mpsc::channel();
                let repaint = ctx.clone();
                ctx.request_screenshot(move |image| {
                    let _ = tx.send(image);
                    repaint.request_repaint();
                });
                self.shot = Some(rx);
            }
        }
        ctx.request_repaint();
    }
}

#[derive(Debug, Default)]
struct Autodrag {
    frames: usize,
    done: usize,
    start: Option<(Instant, u64)>,
    intervals: Vec<f64>,
    lighting: Vec<f64>,
    passes: Vec<f64>,
    reported: bool,
}

/// x, y, z in metres, each labelled by the row's label: (changed, editing finished).
fn metres_row(ui: &mut egui::Ui, label: egui::Id, v: &mut [f64; 3]) -> (bool, bool) {
    let (mut changed, mut finished) = (false, false);
    ui.horizontal(|ui| {
        for (value, axis) in v.iter_mut().zip(["x", "y", "z"]) {
            let r = ui
                .add(
                    egui::DragValue::new(value)
                        .speed(0.01)
                        .prefix(format!("{axis} "))
                        .suffix(" m")
                        .max_decimals(3),
                )
                .labelled_by(label);
            changed |= r.changed();
            finished |= r.drag_stopped() || r.lost_focus();
        }
    });
    (changed, finished)
}

fn verdict(r: &crate::scene::lux::LuxReport) -> (Color32, &'static str) {
    use crate::scene::lux::Verdict;
    let v = r.verdict();
    let colour = match v {
        Verdict::Over => Color32::from_rgb(235, 80, 70),
        Verdict::Near => Color32::from_rgb(240, 180, 60),
        Verdict::Within => Color32::from_rgb(110, 200, 110),
    };
    (colour, v.words())
}

/// Full scale of the lux overlay: twice the category's limit (the limit is yellow), else
/// twice the maximum.
fn overlay_scale(r: &crate::scene::lux::LuxReport) -> f64 {
    2.0 * r.limit_lux.unwrap_or(r.max_lux.max(1.0))
}

impl eframe::App for VitrineApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        let now = Instant::now();
        if let Some(t) = self.last_ui {
            let dt = now.duration_since(t).as_secs_f64() * 1e3;
            // Gaps while idle are not frame times.
            if dt < 250.0 {
                self.intervals.push_back(dt);
                if self.intervals.len() > 60 {
                    self.intervals.pop_front();
                }
            } else {
                self.intervals.clear();
            }
        }
        self.last_ui = Some(now);
        self.autodrag_step(&ctx);
        self.receive(&ctx);
        self.poll_board(&ctx);
        self.shortcuts(&ctx);
        if ctx.input(|i| i.viewport().close_requested())
            && self.editor.unsaved()
            && !self.allow_close
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.quit_prompt = true;
        }
        egui::Panel::top("menu").show(ui, |ui| self.menu(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_bar(ui));
        egui::Panel::left("left").exact_size(370.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                self.palette(ui);
                ui.separator();
                self.presets(ui);
                ui.separator();
                self.inspector(ui);
            });
        });
        egui::Panel::right("right").exact_size(340.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                self.environment(ui);
                ui.separator();
                self.readouts(ui);
            });
        });
        egui::CentralPanel::default_margins().show(ui, |ui| {
            let h = ui.available_height();
            let top = (h * 0.58).max(120.0);
            ui.allocate_ui(Vec2::new(ui.available_width(), top), |ui| self.preview(ui));
            ui.separator();
            let rest = ui.available_rect_before_wrap();
            let half = (rest.width() - 8.0) / 2.0;
            let left = egui::Rect::from_min_size(rest.min, Vec2::new(half, rest.height()));
            let right = egui::Rect::from_min_size(
                rest.min + Vec2::new(half + 8.0, 0.0),
                Vec2::new(half, rest.height()),
            );
            let mut events = Vec::new();
            let mut plan_ui = ui.new_child(egui::UiBuilder::new().max_rect(left).id_salt("plan"));
            events.push(views::plan(
                &mut plan_ui,
                &mut self.editor,
                self.selected,
                &mut self.drawn,
            ));
            let mut elev_ui =
                ui.new_child(egui::UiBuilder::new().max_rect(right).id_salt("elevation"));
            events.push(views::elevation(&mut elev_ui, &mut self.editor, self.selected));
            ui.allocate_rect(rest, egui::Sense::hover());
            for e in events {
                if e.selected.is_some() {
                    self.selected = e.selected;
                }
            }
        });
        self.dialogs(&ctx);
        self.send_job();
        self.screenshots(&ctx);
        self.pass_ms = now.elapsed().as_secs_f64() * 1e3;
        if !self.idle() {
            ctx.request_repaint_after(std::time::Duration::from_millis(15));
        }
    }
}

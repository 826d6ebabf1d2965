//! The design app (feature `app`): eframe with the wgpu backend and egui.
//!
//! The UI thread only draws and edits: the document ([`crate::scene::edit::Editor`]), the
//! plan and elevation ([`views`]), the inspector, presets, the environment panel and
//! readouts. Every change sends a job to the lighting thread ([`worker`]), which
//! rasterises, samples and sums; the finished frame's grid of sums (for `per-light`, each
//! node's lights) is uploaded to the GPU preview ([`crate::gpu::preview`]) — the artwork's
//! bytes went up once — and drawn in an egui paint callback with zoom, pan, exposure, the
//! A/B split and the lux overlay as a uniform. Where there is no usable GPU, or for
//! `per-light` on a software adapter (where the CPU kernel is faster), the lighting thread
//! also makes the display image on the CPU and the preview shows it as a texture.
//!
//! The files, each one part of [`VitrineApp`]: this one starts the window ([`run`]) and
//! lays out a UI pass; `state` holds the app's state, sends jobs and takes replies;
//! `commands` the edits (undo, save, duplicate, import, presets); `dialogs` the typed
//! answers and the quit prompt; `inspector`, `panels` and `preview` draw; `export` makes
//! boards on their own thread; `hooks` are the measurement hooks (frame intervals,
//! synthetic drag, screenshots).

mod commands;
mod dialogs;
mod export;
mod hooks;
mod inspector;
mod panels;
pub mod preview;
mod state;
pub mod views;
pub mod worker;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use eframe::egui::{self, Vec2};
use eframe::egui_wgpu;

pub use state::VitrineApp;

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

/// The logger [`run`] installs (tests install their own).
static LOGGER: StderrLog = StderrLog;

/// Open the app window on `opts` and block until it closes. The error names the scene
/// that could not be opened, or why there is no window (without a display: run under
/// Xvfb).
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

impl eframe::App for VitrineApp {
    /// One UI pass: measure, take replies, keys and close requests, draw every panel,
    /// then send a job if the state changed.
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        let now = Instant::now();
        self.measure_interval(now);
        self.autodrag_step(&ctx);
        self.receive(&ctx);
        self.poll_board(&ctx);
        self.shortcuts(&ctx);
        self.intercept_close(&ctx);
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
            self.views(ui);
        });
        self.dialogs(&ctx);
        self.send_job();
        self.screenshots(&ctx);
        self.pass_ms = now.elapsed().as_secs_f64() * 1e3;
        // Poll for the lighting thread's answer (no answer comes once it has stopped).
        if !self.idle() && self.lighting_running() {
            ctx.request_repaint_after(std::time::Duration::from_millis(15));
        }
    }
}

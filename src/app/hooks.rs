//! Measurement hooks for tests, figures and benchmarks: frame intervals, the synthetic
//! drag (`AppOptions::autodrag`) that prints its timings as JSON, and the window
//! screenshot taken once the first lit frame is drawn.

use std::time::Instant;

use eframe::egui;

use super::VitrineApp;
use crate::gpu::preview::PreviewRenderer;

impl VitrineApp {
    /// Record the time since the last UI pass (ms) as a frame interval; a gap of 250 ms or
    /// more is idling, not a frame, and starts the record afresh. Keeps the last 60.
    pub(super) fn measure_interval(&mut self, now: Instant) {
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
    pub(super) fn autodrag_step(&mut self, ctx: &egui::Context) {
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

    /// `AppOptions::screenshot`: once the first lit frame has been shown idle for five
    /// passes, ask egui for a screenshot and write it as PNG; then close, with
    /// `exit_after_screenshot`.
    pub(super) fn screenshots(&mut self, ctx: &egui::Context) {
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

/// The synthetic drag's progress and what it measured, one entry per dragged frame.
#[derive(Debug, Default)]
pub(super) struct Autodrag {
    /// Frames to drag for.
    frames: usize,
    /// Frames dragged so far.
    done: usize,
    /// When the drag began, and how many lit frames had arrived by then.
    start: Option<(Instant, u64)>,
    /// Frame intervals seen while dragging (ms).
    intervals: Vec<f64>,
    /// The lighting thread's time for the frame shown (ms).
    lighting: Vec<f64>,
    /// The UI pass times (ms).
    passes: Vec<f64>,
    /// The figures have been printed.
    reported: bool,
}

impl Autodrag {
    /// A drag of `frames` frames, not started.
    pub(super) fn new(frames: usize) -> Self {
        Self { frames, ..Default::default() }
    }
}

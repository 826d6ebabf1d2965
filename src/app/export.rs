//! File ▸ Export board…: a board of every preset (or, for a scene of several works, of
//! every work and preset) made by [`crate::board`] on a thread of its own while the
//! lighting goes on, and its progress polled each frame.

use std::path::Path;
use std::sync::mpsc::Receiver;
use std::sync::Arc;

use eframe::egui;

use super::VitrineApp;

/// A board being made on its own thread: (steps done, steps, what), and the outcome.
pub(super) struct BoardExport {
    /// (steps done, steps, what is being done), written by the board's thread.
    pub(super) progress: Arc<std::sync::Mutex<(usize, usize, String)>>,
    /// What was written, or why not: one message when the thread ends.
    done: Receiver<Result<String, String>>,
}

impl VitrineApp {
    /// Make a board of every preset of the scene being edited (unsaved edits included) at
    /// `path` (.png or .pdf, with the figures beside it as .json), on a thread of its own:
    /// the lighting goes on; the status bar shows its progress, then what was written.
    /// The method, map height, grid and bounce are the preview's; the exposure is the
    /// locked lux, else the median of the panels' centres. `every_work`: a panel per work
    /// and preset, each work relit from the capture the scene names for it (the one
    /// previewed for the selected work).
    pub fn export_board(&mut self, path: &Path, every_work: bool) {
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
        let work = self.editor.artwork;
        let scene_path = self.editor.path.clone();
        let st = self.settings.clone();
        let exposure = BoardExposure::Common(self.exposure.locked.then_some(self.exposure.lux));
        let units = self.units;
        let adaptation = self.adaptation;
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
                let scene = crate::scene::Scene::from_document(&scene_path, doc)
                    .map_err(|e| s(&e))?
                    .with_artwork_index(work);
                // The works shown, each with its capture: the one loaded for the selected
                // work, the file each other names.
                let others: Vec<crate::rti::RtiFile> = if every_work {
                    let mut loaded = Vec::new();
                    for (_, w) in scene.artworks.iter().enumerate().filter(|(i, _)| *i != work) {
                        let Some(p) = &w.rti else {
                            return Err(format!(
                                "the work '{}' names no RTI: open one for it, or export a board of the selected work",
                                w.id
                            ));
                        };
                        loaded.push(crate::rti::RtiFile::load(p).map_err(|e| s(&e))?);
                    }
                    loaded
                } else {
                    Vec::new()
                };
                let names: Vec<String> = scene
                    .artworks
                    .iter()
                    .map(|w| {
                        w.rti.as_ref().and_then(|p| p.file_name()).map_or_else(
                            || "artwork".into(),
                            |n| n.to_string_lossy().into_owned(),
                        )
                    })
                    .collect();
                let mut rest = others.iter();
                let works: Vec<board::WorkToShow> = if every_work {
                    (0..scene.artworks.len())
                        .filter_map(|i| {
                            let art = if i == work { Some(&*art) } else { rest.next() }?;
                            let name = if i == work { name.as_str() } else { names[i].as_str() };
                            Some(board::WorkToShow { index: i, art, name })
                        })
                        .collect()
                } else {
                    vec![board::WorkToShow { index: work, art: &art, name: &name }]
                };
                let opts = BoardOptions {
                    presets: board::resolve_presets(&scene, &[], true).map_err(|e| s(&e))?,
                    exposure,
                    lighting: st.overrides(
                        &art.rti,
                        crate::relight::Exposure::Auto { ev: 0.0 },
                        adaptation,
                    ),
                    units,
                    nearest_method: true,
                    ..BoardOptions::default()
                };
                let b = board::build_works(&scene, &works, &opts, &|d, t, what| {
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
                    "wrote {} and {} ({}, {:.1} s)",
                    w.board.display(),
                    w.sidecar.display(),
                    crate::units::plural(b.panels.len(), "panel", "panels"),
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

    /// Take the board thread's outcome into the status line when it comes; until then
    /// look again every 100 ms.
    pub(super) fn poll_board(&mut self, ctx: &egui::Context) {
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
}

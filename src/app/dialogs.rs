//! The app's dialogs: the typed answers to File ▸ … and preset prompts ([`Ask`]), what
//! each answer does, and the save-or-discard prompt on quitting with unsaved changes.

use std::path::PathBuf;

use eframe::egui;

use super::VitrineApp;
use crate::rti::RtiFile;
use crate::scene::edit::{Editor, PaletteItem};

/// A path or a name the user types (there is no native file dialog).
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Ask {
    OpenScene,
    SaveSceneAs,
    ImportGltf,
    OpenRti,
    AddIes,
    ExportPng,
    ExportBoard,
    ExportBoardEveryWork,
    NewPreset,
    RenamePreset(String),
}

impl Ask {
    /// The dialog's window title.
    pub(super) fn title(&self) -> &'static str {
        match self {
            Self::OpenScene => "Open scene (.scene.json)",
            Self::SaveSceneAs => "Save scene as",
            Self::ImportGltf => "Import a glTF room (.gltf, .glb)",
            Self::OpenRti => {
                "Open an RTI (.ptm, .rti, a Relight web folder) or a photograph (.jpg, .png, .tif)"
            }
            Self::AddIes => "Add a fixture from an IES or EULUMDAT (.ldt) file",
            Self::ExportPng => "Export the preview (PNG)",
            Self::ExportBoard => "Export a board of every preset (.png or .pdf)",
            Self::ExportBoardEveryWork => "Export a board of every work and preset (.png or .pdf)",
            Self::NewPreset => "Save the lighting as a preset",
            Self::RenamePreset(_) => "Rename preset",
        }
    }
}

impl VitrineApp {
    /// Do what the dialog `ask` asks with the typed `text` (a path or a name); the
    /// status line says what was done or why not.
    pub(super) fn answer(&mut self, ask: Ask, text: String) {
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
                let a = self.editor.art();
                let placement = crate::scene::gltf_import::ArtworkPlacement {
                    center: glam::DVec3::from_array(a.center),
                    normal: glam::DVec3::from_array(a.normal),
                };
                let imported = crate::scene::gltf_import::import(&path, placement)
                    .map_err(|e| e.to_string())?;
                let mut doc = imported.document;
                // The room's lights around the works as they were: every work kept, each
                // RTI resolved to where it is.
                let dir =
                    self.editor.path.parent().unwrap_or(std::path::Path::new("")).to_path_buf();
                let mut works: Vec<_> = self.editor.doc.artwork_files().cloned().collect();
                for w in &mut works {
                    if let Some(rti) = &w.rti {
                        w.rti = Some(dir.join(rti).to_string_lossy().into_owned());
                    }
                }
                if self.editor.doc.artwork.is_some() {
                    doc.artwork = works.pop();
                    doc.artworks = Vec::new();
                } else {
                    doc.artwork = None;
                    doc.artworks = works;
                }
                let out = path.with_extension("scene.json");
                crate::scene::Scene::from_document(&out, doc.clone()).map_err(|e| e.to_string())?;
                let n = doc.fixtures.len();
                self.editor = Editor::new(out.clone(), doc, false);
                self.selected = None;
                self.compare = None;
                self.last_key = None;
                Ok(format!(
                    "imported {} ({}{}); save to write {}",
                    path.display(),
                    crate::units::plural(n, "fixture", "fixtures"),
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
                crate::scene::ies::Ies::parse_file(&path, &text)
                    .map_err(|e| format!("{}: {e}", path.display()))?;
                let abs = std::fs::canonicalize(&path).unwrap_or(path.clone());
                self.add(&PaletteItem::Ies(abs));
                Ok(format!("added a fixture with {}", path.display()))
            }
            Ask::ExportPng => {
                self.export_png(&path);
                Ok(format!("exporting {} …", path.display()))
            }
            a @ (Ask::ExportBoard | Ask::ExportBoardEveryWork) => {
                self.export_board(&path, matches!(a, Ask::ExportBoardEveryWork));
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

    /// A close request (the window's button, the system) with unsaved changes is cancelled
    /// and the save-or-discard prompt shown instead; after the prompt's answer it closes.
    pub(super) fn intercept_close(&mut self, ctx: &egui::Context) {
        if ctx.input(|i| i.viewport().close_requested())
            && self.editor.unsaved()
            && !self.allow_close
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.quit_prompt = true;
        }
    }

    /// Draw the open dialog (OK or Enter answers it, Cancel or its close button drops it)
    /// and the save-or-discard prompt on quitting.
    pub(super) fn dialogs(&mut self, ctx: &egui::Context) {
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

    /// Close the window now, without asking again.
    pub(super) fn close(&mut self, ctx: &egui::Context) {
        self.allow_close = true;
        ctx.send_viewport_cmd(egui::ViewportCommand::Close);
    }
}

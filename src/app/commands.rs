//! What the user does to the document and the view, by shortcut, menu or API: undo, redo,
//! save, reload, merge, duplicate, delete, add from the palette, import a glTF room, open an RTI, export
//! a PNG, switch presets.

use std::path::Path;

use eframe::egui;

use super::dialogs::Ask;
use super::VitrineApp;
use crate::scene::edit::PaletteItem;
use crate::scene::model::SceneError;

impl VitrineApp {
    /// Ctrl+Z undoes, Ctrl+Shift+Z and Ctrl+Y redo, Ctrl+S saves, Ctrl+D duplicates and
    /// Del deletes the selected fixture; while a text field has the keyboard, undo, redo
    /// and Del are the field's own.
    pub(super) fn shortcuts(&mut self, ctx: &egui::Context) {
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

    /// Undo the last step (Ctrl+Z); a selection past the fixtures left is dropped.
    pub fn undo(&mut self) {
        if self.editor.undo() {
            self.clamp_selection();
            self.status = "undone".into();
        }
    }

    /// Redo the last undone step (Ctrl+Shift+Z, Ctrl+Y).
    pub fn redo(&mut self) {
        if self.editor.redo() {
            self.clamp_selection();
            self.status = "redone".into();
        }
    }

    /// Forget a selection that no longer names a fixture.
    fn clamp_selection(&mut self) {
        if self.selected.is_some_and(|i| i >= self.editor.doc.fixtures.len()) {
            self.selected = None;
        }
    }

    /// Validate and write the scene to its path (Ctrl+S); the status line says where, or
    /// why not (the file is then untouched). A file changed on disk since it was opened
    /// (another window, a `vitrine preset` run) is not overwritten: the edits stay, and the
    /// status line offers Save scene as… and Reload scene.
    pub fn save(&mut self) {
        self.status = match self.editor.save() {
            Ok(()) => format!("saved {}", self.editor.path.display()),
            Err(SceneError::Changed { file }) => format!(
                "{}: not saved: the file changed on disk since it was opened; your edits are \
                 kept: File > Merge with the file on disk takes in the other changes (then \
                 save), File > Save scene as… writes yours to another file, File > Reload \
                 scene reads the file as it is now (Ctrl+Z then brings your edits back)",
                file.display()
            ),
            Err(e) => e.to_string(),
        };
    }

    /// Read the scene's file again as it is on disk (File ▸ Reload scene), as one undo
    /// step, so Ctrl+Z brings back the edits made before; the artwork is reloaded if the
    /// file names another.
    pub fn reload(&mut self) {
        let artwork = self.editor.artwork_file();
        self.status = match self.editor.reload() {
            Ok(()) => {
                self.clamp_selection();
                if let Some(a) = self.editor.artwork_file().filter(|a| Some(a) != artwork.as_ref())
                {
                    self.load_artwork(&a);
                }
                self.last_key = None;
                format!("reloaded {} (Ctrl+Z brings back the edits)", self.editor.path.display())
            }
            Err(e) => e.to_string(),
        };
    }

    /// Merge the file as it is on disk now with the edits made here (File ▸ Merge with the
    /// file on disk), as one undo step: each side's changes land, and where both changed a
    /// field the edit made here wins (the status line names those fields).
    pub fn merge(&mut self) {
        let artwork = self.editor.artwork_file();
        self.status = match self.editor.merge_from_disk() {
            Ok(conflicts) => {
                self.clamp_selection();
                if let Some(a) = self.editor.artwork_file().filter(|a| Some(a) != artwork.as_ref())
                {
                    self.load_artwork(&a);
                }
                self.last_key = None;
                let path = self.editor.path.display();
                if conflicts.is_empty() {
                    format!("merged {path} with your edits; save to keep both")
                } else {
                    format!(
                        "merged {path} with your edits ({}); save to keep the merge",
                        conflicts.join("; ")
                    )
                }
            }
            Err(e) => e.to_string(),
        };
    }

    /// Duplicate the selected fixture (one undo step) and select the copy.
    pub(super) fn duplicate(&mut self) {
        if let Some(i) = self.selected {
            self.editor.checkpoint("duplicate");
            self.editor.end_gesture();
            self.selected = Some(self.editor.duplicate(i));
        }
    }

    /// Delete the selected fixture (one undo step).
    pub(super) fn delete(&mut self) {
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

    /// Make `preset` (`None`: the scene as saved) the active lighting.
    pub fn switch_preset(&mut self, preset: Option<String>) {
        if self.editor.preset != preset {
            self.editor.checkpoint("preset");
            self.editor.end_gesture();
            self.editor.preset = preset;
        }
    }

    /// Add a fixture from the palette (one undo step) and select it.
    pub(super) fn add(&mut self, item: &PaletteItem) {
        self.editor.checkpoint("add");
        self.editor.end_gesture();
        match self.editor.add(item) {
            Ok(i) => self.selected = Some(i),
            Err(e) => self.status = e,
        }
    }
}

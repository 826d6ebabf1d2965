//! Presets: named lighting states of a scene (fixtures on, off, dimmed, re-aimed). A scene
//! in a preset's state ([`Scene::with_preset`]) and the edits of `vitrine preset --set`
//! ([`set_preset`]).

use super::{Scene, SceneError};
use crate::scene::document::{LightFile, PresetFile, SceneFile};

impl Scene {
    /// The scene in the lighting state of preset `name`: each fixture the preset names
    /// switched, dimmed or re-aimed as it says, the rest as saved; validated again, with the
    /// same artwork selected. An
    /// unknown name is an error listing the scene's presets.
    pub fn with_preset(&self, name: &str) -> Result<Self, SceneError> {
        let Some(preset) = self.document.presets.iter().find(|p| p.name == name) else {
            let names: Vec<&str> = self.document.presets.iter().map(|p| p.name.as_str()).collect();
            return Err(SceneError::Invalid {
                file: self.path.clone(),
                path: "presets".into(),
                value: format!("\"{name}\""),
                problem: format!("no such preset (the scene has: {})", names.join(", ")),
            });
        };
        let mut doc = self.document.clone();
        for f in doc.fixtures.iter_mut() {
            if let Some(o) = preset.fixtures.get(&f.id) {
                if let Some(on) = o.on {
                    f.on = on;
                }
                if let Some(d) = o.dimming {
                    f.dimming = d;
                }
                if let (Some(aim), LightFile::Track(t)) = (&o.aim, &mut f.light) {
                    t.aim = aim.clone();
                }
            }
        }
        Ok(Self::from_document(&self.path, doc)?.with_artwork_index(self.selected))
    }
}

/// One change of `vitrine preset --set`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PresetChange {
    /// Switch the fixture on.
    On,
    /// Switch the fixture off.
    Off,
    /// Dim the fixture to this fraction of full output (0..1; checked on validation).
    Dimming(f64),
}

/// Add preset `name` (if missing) to `doc` and apply `changes` to it by fixture id. The
/// result is unvalidated: pass it through [`Scene::from_document`] before saving.
pub fn set_preset(doc: &mut SceneFile, name: &str, changes: &[(String, PresetChange)]) {
    let index = match doc.presets.iter().position(|p| p.name == name) {
        Some(i) => i,
        None => {
            doc.presets.push(PresetFile { name: name.to_string(), fixtures: Default::default() });
            doc.presets.len() - 1
        }
    };
    for (id, change) in changes {
        let entry = doc.presets[index].fixtures.entry(id.clone()).or_default();
        match *change {
            PresetChange::On => entry.on = Some(true),
            PresetChange::Off => entry.on = Some(false),
            PresetChange::Dimming(d) => entry.dimming = Some(d),
        }
    }
}

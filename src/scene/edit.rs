//! The scene document being edited, free of any UI type so that it builds and is tested
//! without the app (`--no-default-features`): the active preset, undo and redo by
//! snapshots with one step per gesture, the fixture palette (photometry inline from the
//! bundled library), preset operations and atomic, validated saves that do not overwrite a
//! file changed on disk since it was read (the edits are kept; save as, or reload). The app
//! (`crate::app`, feature `app`) drives it; `bench` drives it headless.
//!
//! The rule for presets: a preset is a lighting state of one layout. With a preset active,
//! switching fixtures on and off, dimming and aiming edit that preset; moving, adding and
//! deleting fixtures and changing their photometry or colour edit the layout (every preset).

use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::fsutil::Snapshot;
use crate::scene::document::{
    AimFile, AreaFile, AreaShape, ArtworkFile, ColorFile, EmissionFile, FixtureFile, LightFile,
    PhotometryFile, PresetFile, PresetFixtureFile, RoomFile, SceneFile, SkyFile, SkyLevel,
    SkyModel, SkylightFile, TrackFile,
};
use crate::scene::model::{Library, LibraryLight, SceneError};
use crate::scene::Scene;

/// [`crate::scene::model::on_wall`] of a work as its file gives it (before validation;
/// a work whose up is parallel to its normal as if upright on a wall facing +Z).
pub fn on_wall_of(a: &ArtworkFile) -> (DVec3, f64, f64) {
    let f = crate::relight::frame::ArtworkFrame::of_file(a).unwrap_or(
        crate::relight::frame::ArtworkFrame { right: DVec3::X, up: DVec3::Y, normal: DVec3::Z },
    );
    crate::scene::model::on_wall(f.normal, f.right, f.up, a.width_m, a.height_m)
}

/// What [`Editor::art`] gives for a document without a work: a 1 m square at the origin
/// facing +Z.
static NO_ARTWORK: std::sync::LazyLock<ArtworkFile> = std::sync::LazyLock::new(|| ArtworkFile {
    id: None,
    center: [0.0, 0.0, 0.0],
    normal: [0.0, 0.0, 1.0],
    up: [0.0, 1.0, 0.0],
    width_m: 1.0,
    height_m: 1.0,
    mirrored: false,
    rti: None,
    capture: Default::default(),
    conservation: crate::scene::document::Conservation::Medium,
    display_hours_per_year: 1000.0,
    uv_limit_uw_per_lm: None,
    cri_floor_ra: None,
});

/// The bundled fixture library (scenes/fixtures.json), for the palette: palette fixtures
/// carry their photometry inline, so they work in scenes saved anywhere.
const LIBRARY: &str = include_str!("../../scenes/fixtures.json");

/// What the palette adds.
#[derive(Debug, Clone, PartialEq)]
pub enum PaletteItem {
    /// LED track spot, 10° beam (20° field), 12 000 cd peak, 3 000 K, 12 W: a small
    /// object picked out from 3 m.
    Spot10,
    /// LED track spot, 24° beam (42° field), 2 600 cd peak, 3 000 K, 12 W: a painting's
    /// usual key light.
    Spot24,
    /// LED track flood, 36° beam (60° field), 1 200 cd peak, 3 000 K, 12 W.
    Spot36,
    /// LED wall-washer on the track, 80° beam (120° field), 700 cd peak, 3 500 K, 20 W:
    /// even light over a whole wall.
    WallWasher,
    /// LED panel 0.6 m × 0.6 m on the ceiling, 3 000 cd/m², 4 000 K, 30 W.
    Panel,
    /// Diffusing roof light 1.2 m × 1.2 m, transmittance 0.6, under a CIE overcast sky of
    /// 10 000 lx horizontal.
    Skylight,
    /// A track fixture with this IES or EULUMDAT file's photometry.
    Ies(PathBuf),
}

impl PaletteItem {
    /// The palette's buttons, in order: every item but [`PaletteItem::Ies`].
    pub const BUILT_IN: [PaletteItem; 6] =
        [Self::Spot10, Self::Spot24, Self::Spot36, Self::WallWasher, Self::Panel, Self::Skylight];

    /// The button's label and the new fixture's name ("Spot 24°", "IES file.ies").
    pub fn label(&self) -> String {
        match self {
            Self::Spot10 => "Spot 10°".into(),
            Self::Spot24 => "Spot 24°".into(),
            Self::Spot36 => "Flood 36°".into(),
            Self::WallWasher => "Wall-washer".into(),
            Self::Panel => "LED panel".into(),
            Self::Skylight => "Skylight".into(),
            Self::Ies(p) => format!(
                "{} {}",
                if crate::scene::ies::is_ldt(p) { "LDT" } else { "IES" },
                p.file_name().unwrap_or_default().to_string_lossy()
            ),
        }
    }

    /// The entry of the bundled library it copies (an IES item takes the 24° spot's
    /// aperture, colour and power).
    fn library_id(&self) -> &'static str {
        match self {
            Self::Spot10 => "track-spot-10",
            Self::Spot24 => "track-spot-24",
            Self::Spot36 => "track-spot-36",
            Self::WallWasher => "wall-washer",
            Self::Panel => "led-panel",
            Self::Skylight => "skylight-diffusing",
            Self::Ies(_) => "track-spot-24",
        }
    }
}

/// One undo step: the document and which preset was active.
#[derive(Debug, Clone, PartialEq)]
struct State {
    doc: SceneFile,
    preset: Option<String>,
}

/// A scene being edited.
#[derive(Debug, Clone)]
pub struct Editor {
    /// The document as it stands now, unsaved edits included; edit it directly only
    /// after [`Self::checkpoint`].
    pub doc: SceneFile,
    /// Where it is saved; relative references in it resolve from here.
    pub path: PathBuf,
    /// The active preset (`None`: the scene as saved, without a preset).
    pub preset: Option<String>,
    /// The work selected (its index among the document's works): the one previewed,
    /// lit and aimed at.
    pub artwork: usize,
    saved: SceneFile,
    /// The file at [`Self::path`] as last read or written, so that a save can tell
    /// whether someone else saved it since.
    disk: Snapshot,
    undo: Vec<State>,
    redo: Vec<State>,
    /// The gesture the last checkpoint was for (a drag, a slider), so that one gesture is
    /// one undo step.
    gesture: Option<String>,
    /// Bumped by every change, so the views know when to recompute.
    pub generation: u64,
}

/// Undo steps kept.
const HISTORY: usize = 200;

impl Editor {
    /// Load and validate the scene at `path` for editing; it counts as saved.
    pub fn open(path: &Path) -> Result<Self, SceneError> {
        let (scene, disk) = Scene::load_with_snapshot(path)?;
        Ok(Self::with_disk(path.to_path_buf(), scene.document, true, disk))
    }

    /// A document to edit; `saved` says whether the file at `path` holds it already. The
    /// file at `path` as it is now (or its absence) is what a save expects to find there.
    pub fn new(path: PathBuf, doc: SceneFile, saved: bool) -> Self {
        let disk = Snapshot::of(&path);
        Self::with_disk(path, doc, saved, disk)
    }

    /// [`Self::new`], with `disk` what a save expects to find at `path`.
    fn with_disk(path: PathBuf, doc: SceneFile, saved: bool, disk: Snapshot) -> Self {
        let saved_doc = if saved {
            doc.clone()
        } else {
            SceneFile {
                name: String::new(),
                fixtures: Vec::new(),
                presets: Vec::new(),
                ..doc.clone()
            }
        };
        Self {
            doc,
            path,
            preset: None,
            artwork: 0,
            saved: saved_doc,
            disk,
            undo: Vec::new(),
            redo: Vec::new(),
            gesture: None,
            generation: 0,
        }
    }

    /// The current undo state.
    fn state(&self) -> State {
        State { doc: self.doc.clone(), preset: self.preset.clone() }
    }

    /// Call before an edit: one undo step per `gesture` (the same gesture until
    /// [`Self::end_gesture`] adds no step).
    pub fn checkpoint(&mut self, gesture: &str) {
        if self.gesture.as_deref() != Some(gesture) {
            self.undo.push(self.state());
            if self.undo.len() > HISTORY {
                self.undo.remove(0);
            }
            self.redo.clear();
            self.gesture = Some(gesture.to_string());
        }
        self.generation += 1;
    }

    /// The gesture is over (a drag released, a field left): the next checkpoint, even of
    /// the same name, starts a new undo step.
    pub fn end_gesture(&mut self) {
        self.gesture = None;
    }

    /// Go to undo state `s` (an active preset that no longer exists is dropped).
    fn restore(&mut self, s: State) {
        self.doc = s.doc;
        self.preset = s.preset.filter(|p| self.doc.presets.iter().any(|q| &q.name == p));
        self.gesture = None;
        self.generation += 1;
    }

    /// Undo steps available.
    pub fn undo_depth(&self) -> usize {
        self.undo.len()
    }

    /// There is a step to undo.
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    /// There is a step to redo (nothing was edited since the last undo).
    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    /// Go back one step (the document and the active preset); false when there is none.
    pub fn undo(&mut self) -> bool {
        let Some(s) = self.undo.pop() else { return false };
        self.redo.push(self.state());
        self.restore(s);
        true
    }

    /// Go forward one undone step; false when there is none.
    pub fn redo(&mut self) -> bool {
        let Some(s) = self.redo.pop() else { return false };
        self.undo.push(self.state());
        self.restore(s);
        true
    }

    /// The document differs from what was last saved (or opened) at [`Self::path`].
    pub fn unsaved(&self) -> bool {
        self.doc != self.saved
    }

    /// Validate and write atomically (the file is replaced only by a whole, valid scene),
    /// unless the file changed on disk since it was opened or last saved: then nothing is
    /// written, the error ([`SceneError::Changed`]) says so, and the edits stay, to
    /// [`Self::save_as`] another file or to [`Self::reload`] under.
    pub fn save(&mut self) -> Result<(), SceneError> {
        Scene::from_document(&self.path, self.doc.clone())?;
        self.disk = Scene::save_document_if_unchanged(&self.doc, &self.path, &self.disk)?;
        self.saved = self.doc.clone();
        Ok(())
    }

    /// [`Self::save`] to `path`, which becomes the document's path; on failure the path
    /// stays what it was. Another file is overwritten as it is (the user named it); the
    /// document's own file only if it has not changed on disk.
    pub fn save_as(&mut self, path: &Path) -> Result<(), SceneError> {
        let same = path == self.path
            || std::fs::canonicalize(path)
                .is_ok_and(|p| std::fs::canonicalize(&self.path).is_ok_and(|q| p == q));
        let old_disk = self.disk.clone();
        if !same {
            self.disk = Snapshot::of(path);
        }
        let old = std::mem::replace(&mut self.path, path.to_path_buf());
        let r = self.save();
        if r.is_err() {
            self.path = old;
            self.disk = old_disk;
        }
        r
    }

    /// Read the file at [`Self::path`] again, as it is now on disk (after another program
    /// or window saved it), as one undo step: undo brings back the document as it was
    /// before, unsaved edits included, to save over the new file.
    pub fn reload(&mut self) -> Result<(), SceneError> {
        let (scene, disk) = Scene::load_with_snapshot(&self.path)?;
        self.checkpoint("reload");
        self.end_gesture();
        self.doc = scene.document;
        self.saved = self.doc.clone();
        self.disk = disk;
        let doc = &self.doc;
        self.preset = self.preset.take().filter(|p| doc.presets.iter().any(|q| &q.name == p));
        Ok(())
    }

    /// Merge the file as it is now on disk (another window or program saved it) with the
    /// edits made here, as one undo step: a three-way merge against the file as it was
    /// read ([`merge_documents`]), so each side's changes land — fixtures matched by id,
    /// presets by name, other fields one by one — and where both changed the same field
    /// differently the edit made here wins. Returns a line for each such field and for each
    /// preset state dropped with its deleted fixture. The merged document must validate,
    /// else nothing changes. A save afterwards writes it.
    pub fn merge_from_disk(&mut self) -> Result<Vec<String>, SceneError> {
        let (theirs, disk) = Scene::load_with_snapshot(&self.path)?;
        let base = match self.disk.bytes() {
            Some(b) => Some(crate::scene::model::parse_json::<SceneFile>(&self.path, b)?),
            None => None,
        };
        let (merged, conflicts) = merge_documents(base.as_ref(), &self.doc, &theirs.document)
            .map_err(|message| SceneError::Serialise { file: self.path.clone(), message })?;
        Scene::from_document(&self.path, merged.clone())?;
        self.checkpoint("merge");
        self.end_gesture();
        self.doc = merged;
        self.saved = theirs.document;
        self.disk = disk;
        let doc = &self.doc;
        self.preset = self.preset.take().filter(|p| doc.presets.iter().any(|q| &q.name == p));
        self.generation += 1;
        Ok(conflicts)
    }

    /// The scene as the pipeline sees it, with the active preset applied.
    pub fn scene(&self) -> Result<Scene, SceneError> {
        let s =
            Scene::from_document(&self.path, self.doc.clone())?.with_artwork_index(self.artwork);
        match &self.preset {
            Some(p) => s.with_preset(p),
            None => Ok(s),
        }
    }

    /// The selected work's entry in the document (the last where the selection is past
    /// the end, as after a work was deleted elsewhere; a placeholder for a document with no
    /// work, which validation refuses).
    pub fn art(&self) -> &ArtworkFile {
        if let Some(a) = &self.doc.artwork {
            return a;
        }
        let i = self.artwork.min(self.doc.artworks.len().saturating_sub(1));
        self.doc.artworks.get(i).unwrap_or(&NO_ARTWORK)
    }

    /// The selected work's entry, to edit (a document with no work gets the placeholder
    /// as its one work, for the edit to land on).
    pub fn art_mut(&mut self) -> &mut ArtworkFile {
        if let Some(a) = self.doc.artwork.as_mut() {
            return a;
        }
        if self.doc.artworks.is_empty() {
            self.doc.artworks.push(NO_ARTWORK.clone());
        }
        let i = self.artwork.min(self.doc.artworks.len() - 1);
        &mut self.doc.artworks[i]
    }

    /// Select work `i` (clamped to the last): the one lit, previewed and aimed at from now.
    pub fn select_artwork(&mut self, i: usize) {
        let i = i.min(self.doc.artwork_files().count().saturating_sub(1));
        if i != self.artwork {
            self.artwork = i;
            self.generation += 1;
        }
    }

    /// The index of the fixture with id `id`.
    pub fn index_of(&self, id: &str) -> Option<usize> {
        self.doc.fixtures.iter().position(|f| f.id == id)
    }

    /// The active preset's entry for fixture `i`, if it has one.
    fn preset_entry(&self, i: usize) -> Option<&PresetFixtureFile> {
        let p = self.preset.as_ref()?;
        let id = &self.doc.fixtures.get(i)?.id;
        self.doc.presets.iter().find(|q| &q.name == p)?.fixtures.get(id)
    }

    /// The active preset's entry for fixture `i`, made if missing; `None` with no
    /// active preset.
    fn preset_entry_mut(&mut self, i: usize) -> Option<&mut PresetFixtureFile> {
        let p = self.preset.clone()?;
        let id = self.doc.fixtures.get(i)?.id.clone();
        Some(self.doc.presets.iter_mut().find(|q| q.name == p)?.fixtures.entry(id).or_default())
    }

    /// Fixture `i` is switched on under the active preset (where the preset says nothing
    /// of it, as the layout says).
    pub fn on(&self, i: usize) -> bool {
        self.preset_entry(i).and_then(|e| e.on).unwrap_or(self.doc.fixtures[i].on)
    }

    /// Fixture `i`'s dimming under the active preset, 0 (off) to 1 (full output).
    pub fn dimming(&self, i: usize) -> f64 {
        self.preset_entry(i).and_then(|e| e.dimming).unwrap_or(self.doc.fixtures[i].dimming)
    }

    /// Switch fixture `i` on or off: in the active preset, else in the layout.
    pub fn set_on(&mut self, i: usize, on: bool) {
        match self.preset_entry_mut(i) {
            Some(e) => e.on = Some(on),
            None => self.doc.fixtures[i].on = on,
        }
    }

    /// Dim fixture `i` to `d` (clamped to 0..=1 of full output): in the active preset,
    /// else in the layout.
    pub fn set_dimming(&mut self, i: usize, d: f64) {
        let d = d.clamp(0.0, 1.0);
        match self.preset_entry_mut(i) {
            Some(e) => e.dimming = Some(d),
            None => self.doc.fixtures[i].dimming = d,
        }
    }

    /// A fixture's position (a track light's lamp, an area's or skylight's centre).
    pub fn position(&self, i: usize) -> Option<DVec3> {
        Some(DVec3::from_array(match &self.doc.fixtures.get(i)?.light {
            LightFile::Track(t) => t.position,
            LightFile::Area(a) => a.center,
            LightFile::Skylight(s) => s.center,
            LightFile::Distant(_) => return None,
        }))
    }

    /// Move a fixture; a track light aimed at a point keeps its aim point.
    pub fn set_position(&mut self, i: usize, p: DVec3) {
        let p = p.to_array();
        match &mut self.doc.fixtures[i].light {
            LightFile::Track(t) => t.position = p,
            LightFile::Area(a) => {
                if let AreaShape::Polygon { vertices } = &mut a.shape {
                    let d = DVec3::from_array(p) - DVec3::from_array(a.center);
                    for v in vertices {
                        *v = (DVec3::from_array(*v) + d).to_array();
                    }
                }
                a.center = p;
            }
            LightFile::Skylight(s) => s.center = p,
            LightFile::Distant(_) => {}
        }
    }

    /// A track light's aim under the active preset.
    fn aim_file(&self, i: usize) -> Option<&AimFile> {
        let LightFile::Track(t) = &self.doc.fixtures.get(i)?.light else { return None };
        Some(self.preset_entry(i).and_then(|e| e.aim.as_ref()).unwrap_or(&t.aim))
    }

    /// Where a track light points, as a point: its aim point, or for an aim by direction
    /// where that direction meets the artwork's wall plane (else 2 m along it).
    pub fn aim_point(&self, i: usize) -> Option<DVec3> {
        let pos = self.position(i)?;
        Some(match self.aim_file(i)? {
            AimFile::Point(p) => DVec3::from_array(*p),
            AimFile::Direction(d) => {
                let d = DVec3::from_array(*d).normalize_or(DVec3::NEG_Y);
                let a = self.art();
                let (c, n) = (DVec3::from_array(a.center), DVec3::from_array(a.normal));
                let denom = d.dot(n);
                let t = if denom.abs() > 1e-6 { (c - pos).dot(n) / denom } else { -1.0 };
                pos + d * if t > 0.0 && t < 50.0 { t } else { 2.0 }
            }
        })
    }

    /// Aim a track light at a point (into the active preset when one is active and already
    /// changes the aim, else the layout).
    pub fn set_aim_point(&mut self, i: usize, p: DVec3) {
        let aim = AimFile::Point(p.to_array());
        if self.preset_entry(i).is_some_and(|e| e.aim.is_some()) {
            if let Some(e) = self.preset_entry_mut(i) {
                e.aim = Some(aim);
            }
        } else if let LightFile::Track(t) = &mut self.doc.fixtures[i].light {
            t.aim = aim;
        }
    }

    /// The ceiling: the room's top, else the highest fixture, else 1.4 m over the artwork.
    pub fn ceiling(&self) -> f64 {
        if let Some(RoomFile::Box { max, .. }) = &self.doc.room {
            return max[1];
        }
        let top = (0..self.doc.fixtures.len()).filter_map(|i| self.position(i)).map(|p| p.y);
        top.fold(None, |m: Option<f64>, y| Some(m.map_or(y, |m| m.max(y))))
            .unwrap_or(self.art().center[1] + 1.4)
    }

    /// Distance from the artwork's wall at which a light at ceiling height meets the
    /// artwork's centre at 30° from vertical (the museum aiming angle).
    pub fn thirty_degree_offset(&self) -> f64 {
        ((self.ceiling() - self.art().center[1]).max(0.0)) * 30f64.to_radians().tan()
    }

    /// `stem` made id-safe with the first free `-n` suffix.
    fn unique_id(&self, stem: &str) -> String {
        let stem: String = stem
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '-' })
            .collect();
        (1..)
            .map(|n| format!("{stem}-{n}"))
            .find(|id| self.index_of(id).is_none())
            .unwrap_or_else(|| stem.clone())
    }

    /// A new fixture from the palette: track lights on the 30° line in front of the
    /// artwork (offset sideways by how many there are), aimed at its centre; panels and
    /// skylights on the ceiling in front of it.
    pub fn add(&mut self, item: &PaletteItem) -> Result<usize, String> {
        let library: Library = serde_json::from_str(LIBRARY).map_err(|e| e.to_string())?;
        let entry = library
            .fixtures
            .iter()
            .find(|e| e.id == item.library_id())
            .ok_or("the bundled library lacks a palette fixture")?;
        let a = self.art();
        let (c, n) = (DVec3::from_array(a.center), DVec3::from_array(a.normal));
        // Beside the work along its wall, however its capture is turned.
        let right = on_wall_of(a).0;
        let ceiling = self.ceiling();
        let count = self.doc.fixtures.len() as f64;
        let side = if (count as usize).is_multiple_of(2) { 1.0 } else { -1.0 };
        let along = right * side * (0.3 + 0.2 * (count / 2.0).floor());
        let at_30 = DVec3::new(c.x, ceiling, c.z) + n * self.thirty_degree_offset() + along;
        let color = Some(ColorFile::CctK(entry.cct_k));
        let light = match (&entry.light, item) {
            (LibraryLight::Track { aperture_diameter_m, .. }, PaletteItem::Ies(path)) => {
                LightFile::Track(TrackFile {
                    position: at_30.to_array(),
                    aim: AimFile::Point(c.to_array()),
                    aperture_diameter_m: *aperture_diameter_m,
                    photometry: PhotometryFile::of_file(&path.to_string_lossy()),
                    intensity_scale: 1.0,
                })
            }
            (LibraryLight::Track { photometry, aperture_diameter_m }, _) => {
                LightFile::Track(TrackFile {
                    position: at_30.to_array(),
                    aim: AimFile::Point(c.to_array()),
                    aperture_diameter_m: *aperture_diameter_m,
                    photometry: photometry.clone(),
                    intensity_scale: 1.0,
                })
            }
            (LibraryLight::Panel { width_m, height_m, luminance_nits }, _) => {
                LightFile::Area(AreaFile {
                    shape: AreaShape::Rectangle { width_m: *width_m, height_m: *height_m },
                    center: (DVec3::new(c.x, ceiling - 0.01, c.z) + n * 1.5 + along).to_array(),
                    normal: [0.0, -1.0, 0.0],
                    up: n.to_array(),
                    emission: EmissionFile::LuminanceNits(*luminance_nits),
                    two_sided: false,
                })
            }
            (LibraryLight::Skylight { width_m, height_m, transmittance, diffusing }, _) => {
                LightFile::Skylight(SkylightFile {
                    center: (DVec3::new(c.x, ceiling, c.z) + n * 2.0 + along).to_array(),
                    normal: [0.0, -1.0, 0.0],
                    up: n.to_array(),
                    width_m: *width_m,
                    height_m: *height_m,
                    sky: SkyFile {
                        model: SkyModel::CieOvercast,
                        level: SkyLevel::HorizontalLux(10_000.0),
                        sun: None,
                    },
                    transmittance: *transmittance,
                    diffusing: *diffusing,
                })
            }
        };
        let id = self.unique_id(item.library_id());
        self.doc.fixtures.push(FixtureFile {
            id,
            name: item.label(),
            on: true,
            dimming: 1.0,
            color,
            power_w: entry.power_w,
            uv_uw_per_lm: entry.uv_uw_per_lm,
            cri_ra: entry.cri_ra,
            cri_r9: entry.cri_r9,
            light,
        });
        Ok(self.doc.fixtures.len() - 1)
    }

    /// A copy of fixture `i` 0.3 m to the artwork's right, with its preset states.
    pub fn duplicate(&mut self, i: usize) -> usize {
        let mut f = self.doc.fixtures[i].clone();
        let old = f.id.clone();
        f.id = self.unique_id(&old);
        f.name = format!("{} (copy)", f.name);
        let id = f.id.clone();
        self.doc.fixtures.push(f);
        for p in &mut self.doc.presets {
            if let Some(e) = p.fixtures.get(&old).cloned() {
                p.fixtures.insert(id.clone(), e);
            }
        }
        let j = self.doc.fixtures.len() - 1;
        let right = on_wall_of(self.art()).0;
        if let Some(p) = self.position(j) {
            self.set_position(j, p + right * 0.3);
        }
        j
    }

    /// Remove fixture `i` and its entries in every preset.
    pub fn delete(&mut self, i: usize) {
        let f = self.doc.fixtures.remove(i);
        for p in &mut self.doc.presets {
            p.fixtures.remove(&f.id);
        }
    }

    /// The scene's presets by name, in file order.
    pub fn preset_names(&self) -> Vec<String> {
        self.doc.presets.iter().map(|p| p.name.clone()).collect()
    }

    /// Store the current lighting of every fixture as a preset named `name` (replacing one
    /// of that name), and make it active.
    pub fn save_preset_as(&mut self, name: &str) -> Result<(), String> {
        let name = name.trim();
        if name.is_empty() {
            return Err("a preset needs a name".into());
        }
        let mut fixtures = std::collections::BTreeMap::new();
        for i in 0..self.doc.fixtures.len() {
            let aim = match (self.aim_file(i), &self.doc.fixtures[i].light) {
                (Some(a), LightFile::Track(t)) if *a != t.aim => Some(a.clone()),
                _ => None,
            };
            fixtures.insert(
                self.doc.fixtures[i].id.clone(),
                PresetFixtureFile { on: Some(self.on(i)), dimming: Some(self.dimming(i)), aim },
            );
        }
        let preset = PresetFile { name: name.to_string(), fixtures };
        match self.doc.presets.iter_mut().find(|p| p.name == name) {
            Some(p) => *p = preset,
            None => self.doc.presets.push(preset),
        }
        self.preset = Some(name.to_string());
        Ok(())
    }

    /// Rename preset `old` to `new` (trimmed), keeping it active if it was; refused for
    /// an empty name, a name taken by another preset, or no preset `old`.
    pub fn rename_preset(&mut self, old: &str, new: &str) -> Result<(), String> {
        let new = new.trim();
        if new.is_empty() {
            return Err("a preset needs a name".into());
        }
        if new != old && self.doc.presets.iter().any(|p| p.name == new) {
            return Err(format!("a preset '{new}' exists already"));
        }
        let p = self
            .doc
            .presets
            .iter_mut()
            .find(|p| p.name == old)
            .ok_or(format!("no preset '{old}'"))?;
        p.name = new.to_string();
        if self.preset.as_deref() == Some(old) {
            self.preset = Some(new.to_string());
        }
        Ok(())
    }

    /// Remove preset `name`; if it was active, the scene as saved becomes active.
    pub fn delete_preset(&mut self, name: &str) {
        self.doc.presets.retain(|p| p.name != name);
        if self.preset.as_deref() == Some(name) {
            self.preset = None;
        }
    }

    /// Point the artwork at another RTI file (relative to the scene when beside it).
    pub fn set_artwork_file(&mut self, rti: &Path) {
        let dir = self.path.parent().unwrap_or(Path::new(""));
        let rel = rti.strip_prefix(dir).unwrap_or(rti);
        self.art_mut().rti = Some(rel.to_string_lossy().into_owned());
    }

    /// Turn the selected work's capture by `quarters` quarter turns, clockwise as seen
    /// from the room (negative: anticlockwise): its `up` turns about its normal, and its
    /// width and height (along the capture's own axes) swap on an odd count, so the work
    /// keeps its place and size on the wall while the picture on it turns. Call
    /// [`Self::checkpoint`] first.
    pub fn turn_artwork(&mut self, quarters: i32) {
        let a = self.art_mut();
        let n = DVec3::from_array(a.normal).normalize_or_zero();
        let raw = DVec3::from_array(a.up);
        let Some(mut up) = (raw - n * raw.dot(n)).try_normalize() else { return };
        let q = quarters.rem_euclid(4);
        for _ in 0..q {
            // Clockwise seen from the front (looking along −n): up to up × n.
            up = up.cross(n);
        }
        // Whole numbers stay whole (an axis turns to an axis, not to 1e-17 off it).
        let tidy = |v: f64| if v.abs() < 1e-12 { 0.0 } else { v };
        a.up = up.to_array().map(tidy);
        if q % 2 == 1 {
            std::mem::swap(&mut a.width_m, &mut a.height_m);
        }
    }

    /// Mirror the selected work's capture left to right (a capture photographed through a
    /// mirror or from the back): `mirrored` toggles. Call [`Self::checkpoint`] first.
    pub fn mirror_artwork(&mut self) {
        let a = self.art_mut();
        a.mirrored = !a.mirrored;
    }

    /// The artwork file the scene names, resolved, if any.
    pub fn artwork_file(&self) -> Option<PathBuf> {
        let rti = self.art().rti.as_ref()?;
        Some(self.path.parent().unwrap_or(Path::new("")).join(rti))
    }
}

/// Three-way merge of scene documents: `base` as the file was read (`None`: there was no
/// file), `mine` as edited here, `theirs` as another program saved it. Each field takes
/// the side that changed it; objects merge key by key, arrays of objects that all carry an
/// `id` (fixtures, presets' fixture states) or a `name` (presets) item by item (theirs'
/// order, then items only mine has; an item one side deleted and the other left alone is
/// deleted); where both sides changed one value differently, `mine` wins and its JSON path
/// is named ("…: both changed it; yours kept"). A preset's state for a fixture that one
/// side deleted is dropped, and named too.
pub fn merge_documents(
    base: Option<&SceneFile>,
    mine: &SceneFile,
    theirs: &SceneFile,
) -> Result<(SceneFile, Vec<String>), String> {
    let value = |d: &SceneFile| serde_json::to_value(d).map_err(|e| e.to_string());
    let base = base.map(value).transpose()?;
    let mut conflicts = Vec::new();
    let merged =
        merge_value(base.as_ref(), Some(&value(mine)?), Some(&value(theirs)?), "", &mut conflicts)
            .unwrap_or(serde_json::Value::Null);
    let mut notes: Vec<String> =
        conflicts.into_iter().map(|c| format!("{c}: both changed it; yours kept")).collect();
    let mut doc: SceneFile = serde_json::from_value(merged).map_err(|e| e.to_string())?;
    let ids: std::collections::BTreeSet<String> =
        doc.fixtures.iter().map(|f| f.id.clone()).collect();
    for p in &mut doc.presets {
        p.fixtures.retain(|id, _| {
            let keep = ids.contains(id);
            if !keep {
                notes.push(format!(
                    "presets[name=\"{}\"].fixtures.{id}: dropped, the fixture was deleted",
                    p.name
                ));
            }
            keep
        });
    }
    Ok((doc, notes))
}

fn merge_value(
    base: Option<&serde_json::Value>,
    mine: Option<&serde_json::Value>,
    theirs: Option<&serde_json::Value>,
    path: &str,
    conflicts: &mut Vec<String>,
) -> Option<serde_json::Value> {
    use serde_json::Value;
    if mine == theirs || theirs == base {
        return mine.cloned();
    }
    if mine == base {
        return theirs.cloned();
    }
    let empty = serde_json::Map::new();
    match (mine, theirs) {
        (Some(Value::Object(m)), Some(Value::Object(t))) => {
            let b = match base {
                Some(Value::Object(b)) => b,
                _ => &empty,
            };
            let mut out = serde_json::Map::new();
            for k in t.keys().chain(m.keys().filter(|k| !t.contains_key(*k))) {
                let at = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                if let Some(v) = merge_value(b.get(k), m.get(k), t.get(k), &at, conflicts) {
                    out.insert(k.clone(), v);
                }
            }
            Some(Value::Object(out))
        }
        (Some(Value::Array(m)), Some(Value::Array(t))) => {
            let no_base = Vec::new();
            let b = match base {
                Some(Value::Array(b)) => b,
                _ => &no_base,
            };
            let Some(key) = ["id", "name"].into_iter().find(|key| {
                [m, t, b]
                    .iter()
                    .all(|a| a.iter().all(|v| v.get(*key).is_some_and(Value::is_string)))
            }) else {
                conflicts.push(path.to_string());
                return mine.cloned();
            };
            let find = |a: &[Value], id: &Value| a.iter().find(|v| v.get(key) == Some(id)).cloned();
            let mut out = Vec::new();
            let ids = t.iter().chain(m.iter().filter(|v| find(t, &v[key]).is_none()));
            for item in ids {
                let id = &item[key];
                let at = format!("{path}[{key}={id}]");
                let (bi, mi, ti) = (find(b, id), find(m, id), find(t, id));
                if let Some(v) = merge_value(bi.as_ref(), mi.as_ref(), ti.as_ref(), &at, conflicts)
                {
                    out.push(v);
                }
            }
            Some(Value::Array(out))
        }
        _ => {
            conflicts.push(path.to_string());
            mine.cloned()
        }
    }
}

//! The rasteriser's cache: what a map is summed from, kept between calls so that an edit
//! re-draws only what it changed.
//!
//! Light is additive. A scene's map is the sum over its fixtures of each one's share
//! (drawn at unit output and white, so that dimming, switching and colour only rescale
//! it), plus one bounce that is linear in the fixtures' direct light on the room's
//! patches. So [`RasterCache`] keeps three kinds of part, each keyed by exactly what it
//! depends on:
//! - a fixture's **share** of the map seen from one point: its light (geometry and
//!   photometry), the point, the artwork's normal and the map height;
//! - a fixture's **direct light on the bounce patches** at unit output: its light, the
//!   room and the patch size (not the point: the patches do not move with the artwork);
//! - the room's **patch table** seen from one point (which patch each subsample of each
//!   texel sees): the room, the patch size, the point, the normal and the map height;
//! - a fixture's **illuminance on the artwork** at unit output, at its centre and on the
//!   lux grid ([`crate::scene::lux::lux_report_with`]): its light, the artwork's placement
//!   and the grid.
//!
//! Moving a fixture changes its key and nothing else's; dimming, switching or recolouring
//! it changes no key at all. The cache is bounded in bytes ([`RasterCache::DEFAULT_BYTES`]
//! unless told otherwise) and evicts the least recently used part first; a part larger
//! than the whole bound is used for its call and not kept.

use std::collections::HashMap;
use std::hash::{DefaultHasher, Hash, Hasher};
use std::sync::Arc;

use glam::DVec3;

use super::raster::{Drawn, PatchTable};
use crate::scene::model::{Fixture, Light, Photometry, Scene};

/// What a fixture's parts depend on: a hash of its light (not its output, colour or
/// name); of an IES table, its file's digest ([`Ies::digest`]: a scene loaded again reads
/// the file again, into the same digest).
pub(crate) struct LightKey {
    hash: u64,
}

impl LightKey {
    /// The hash itself.
    pub(crate) fn id(&self) -> u64 {
        self.hash
    }

    pub(crate) fn of(f: &Fixture) -> Self {
        let mut h = DefaultHasher::new();
        let vec = |v: &DVec3, h: &mut DefaultHasher| v.to_array().map(f64::to_bits).hash(h);
        match &f.light {
            Light::Track { position, aim, aperture_diameter_m, photometry, intensity_scale } => {
                0u8.hash(&mut h);
                vec(position, &mut h);
                vec(aim, &mut h);
                [*aperture_diameter_m, *intensity_scale].map(f64::to_bits).hash(&mut h);
                match photometry {
                    Photometry::Ies(ies) => ies.digest.hash(&mut h),
                    Photometry::Isotropic(cd) => cd.to_bits().hash(&mut h),
                    Photometry::Beam(b) => [b.peak_cd, b.beam_half_rad, b.field_half_rad]
                        .map(f64::to_bits)
                        .hash(&mut h),
                }
            }
            Light::Area { polygon, normal, luminance_nits, two_sided } => {
                1u8.hash(&mut h);
                polygon.iter().for_each(|q| vec(q, &mut h));
                vec(normal, &mut h);
                (luminance_nits.to_bits(), two_sided).hash(&mut h);
            }
            Light::Distant { direction, illuminance_lux } => {
                2u8.hash(&mut h);
                vec(direction, &mut h);
                illuminance_lux.to_bits().hash(&mut h);
            }
            sky => format!("{sky:?}").hash(&mut h),
        }
        Self { hash: h.finish() }
    }
}

/// What the bounce's parts depend on besides the light: the room and the patch size.
pub(crate) struct RoomKey(u64);

impl RoomKey {
    /// The hash itself.
    pub(crate) fn id(&self) -> u64 {
        self.0
    }

    pub(crate) fn of(scene: &Scene, patch_m: f64) -> Self {
        let mut h = DefaultHasher::new();
        for s in &scene.room {
            for v in [s.corner, s.edge_u, s.edge_v] {
                v.to_array().map(f64::to_bits).hash(&mut h);
            }
            (s.reflectance > 0.0).hash(&mut h);
        }
        patch_m.to_bits().hash(&mut h);
        Self(h.finish())
    }
}

/// A grid's sampling partitions ([`crate::sampling::Partition`], one per node), kept with
/// the fixtures' weights they were cut at: `(light key, output × luminance of colour)` of
/// each fixture that gave light, in scene order.
pub(crate) struct KeptPartitions {
    pub(crate) parts: Vec<crate::sampling::Partition>,
    pub(crate) weights: Vec<(u64, f64)>,
}

impl KeptPartitions {
    /// Widest change of a fixture's weight the kept partitions are re-weighted across
    /// (either way); past it, or with any fixture moved, added or switched, the nodes are
    /// sampled afresh.
    pub(crate) const WEIGHT_RATIO: f64 = 2.0;

    /// Whether the partitions still fit fixtures of these weights: the same fixtures
    /// giving light, each within [`KeptPartitions::WEIGHT_RATIO`] of its weight then.
    pub(crate) fn fit(&self, now: &[(u64, f64)]) -> bool {
        self.weights.len() == now.len()
            && self.weights.iter().zip(now).all(|(a, b)| {
                a.0 == b.0 && b.1 <= a.1 * Self::WEIGHT_RATIO && a.1 <= b.1 * Self::WEIGHT_RATIO
            })
    }

    fn bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + self.parts.iter().map(crate::sampling::Partition::bytes).sum::<usize>()
            + self.weights.len() * 16
    }
}

/// One kept part.
#[derive(Clone)]
enum Part {
    Share(Arc<Drawn>),
    Patches(Arc<Vec<f64>>),
    Lux(Arc<Vec<f64>>),
    Partitions(Arc<KeptPartitions>),
    Table(Arc<PatchTable>),
    Forms(Arc<Vec<f32>>),
    Count(usize),
}

struct Entry {
    part: Part,
    bytes: usize,
    used: u64,
}

/// The rasteriser's parts, kept between calls (see the module's docs). One per thread
/// that lights scenes (the app's lighting thread keeps one for its life).
pub struct RasterCache {
    limit: usize,
    bytes: usize,
    tick: u64,
    entries: HashMap<u64, Entry>,
    hits: u64,
    misses: u64,
}

impl Default for RasterCache {
    fn default() -> Self {
        Self::new(Self::DEFAULT_BYTES)
    }
}

impl RasterCache {
    /// The default bound: 256 MiB. The 20-fixture scene of `vitrine bench app` on a 3 × 3
    /// grid keeps 19 MB after its steps at map height 128; the bound leaves room for a few
    /// presets and undo steps at the largest map heights.
    pub const DEFAULT_BYTES: usize = 256 << 20;

    /// An empty cache of at most `limit_bytes`.
    pub fn new(limit_bytes: usize) -> Self {
        Self { limit: limit_bytes, bytes: 0, tick: 0, entries: HashMap::new(), hits: 0, misses: 0 }
    }

    /// Bytes kept now (each part's own size; at most [`RasterCache::limit`]).
    pub fn bytes(&self) -> usize {
        self.bytes
    }

    /// The bound, bytes.
    pub fn limit(&self) -> usize {
        self.limit
    }

    /// Parts kept now.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether nothing is kept.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Parts found and parts made since the cache was made.
    pub fn hits_and_misses(&self) -> (u64, u64) {
        (self.hits, self.misses)
    }

    /// The key of a fixture's share of the map seen from `p` (normal `n`, zero for the
    /// whole sphere) at `height`.
    pub(crate) fn share_key(light: &LightKey, p: DVec3, n: DVec3, height: usize) -> u64 {
        key_of(&[0, light.hash, height as u64], &[p, n])
    }

    /// The share kept under `key` ([`RasterCache::share_key`]), if any.
    pub(crate) fn find_share(&mut self, key: u64) -> Option<Arc<Drawn>> {
        match self.find(key) {
            Some(Part::Share(s)) => Some(s),
            _ => None,
        }
    }

    /// Keep a share drawn under `key`.
    pub(crate) fn keep_share(&mut self, key: u64, drawn: Arc<Drawn>) {
        let bytes = match &*drawn {
            Ok(s) => s.bytes(),
            Err(_) => std::mem::size_of::<Drawn>(),
        };
        self.keep(key, Part::Share(drawn), bytes);
    }

    /// A fixture's direct light at unit output on the room's patches, made by `make`
    /// where not kept.
    pub(crate) fn patches(
        &mut self,
        light: &LightKey,
        room: &RoomKey,
        make: impl FnOnce() -> Vec<f64>,
    ) -> Arc<Vec<f64>> {
        let key = key_of(&[1, light.hash, room.0], &[]);
        if let Some(Part::Patches(e)) = self.find(key) {
            return e;
        }
        let e = Arc::new(make());
        let bytes = std::mem::size_of::<Vec<f64>>() + e.len() * 8;
        self.keep(key, Part::Patches(e.clone()), bytes);
        e
    }

    /// The room's patch table seen from `p` (normal `n`) at `height`, made by `make` where
    /// not kept.
    pub(crate) fn table(
        &mut self,
        room: &RoomKey,
        p: DVec3,
        n: DVec3,
        height: usize,
        make: impl FnOnce() -> PatchTable,
    ) -> Arc<PatchTable> {
        let key = key_of(&[2, room.0, height as u64], &[p, n]);
        if let Some(Part::Table(t)) = self.find(key) {
            return t;
        }
        let t = Arc::new(make());
        let bytes = t.bytes();
        self.keep(key, Part::Table(t.clone()), bytes);
        t
    }

    /// A fixture's illuminance figures at unit output on the artwork (its lux grid, its
    /// search grid, its year of daylight at a point), named by `what` (the kind of figure
    /// and its grid), the artwork placed as `placement` says (three of its points and its
    /// normal, and any point the figure is at), made by `make` where not kept.
    pub(crate) fn lux(
        &mut self,
        light: &LightKey,
        placement: &[DVec3],
        what: &[u64],
        make: impl FnOnce() -> Vec<f64>,
    ) -> Arc<Vec<f64>> {
        let words: Vec<u64> = [4, light.hash].into_iter().chain(what.iter().copied()).collect();
        let key = key_of(&words, placement);
        if let Some(Part::Lux(e)) = self.find(key) {
            return e;
        }
        let e = Arc::new(make());
        let bytes = std::mem::size_of::<Vec<f64>>() + e.len() * 8;
        self.keep(key, Part::Lux(e.clone()), bytes);
        e
    }

    /// The geometric factors of the room's reflecting patches at a calculation surface's
    /// points (`points` with normal `n`), made by `make` where not kept: they do not depend
    /// on the fixtures, so a dimming or a drag multiplies them by new patch luminances.
    pub(crate) fn forms(
        &mut self,
        room: &RoomKey,
        points: &[DVec3],
        n: DVec3,
        make: impl FnOnce() -> Vec<f32>,
    ) -> Arc<Vec<f32>> {
        let mut vectors = vec![n];
        vectors.extend_from_slice(points);
        let key = key_of(&[6, room.0, points.len() as u64], &vectors);
        if let Some(Part::Forms(f)) = self.find(key) {
            return f;
        }
        let f = Arc::new(make());
        let bytes = std::mem::size_of::<Vec<f32>>() + f.len() * 4;
        self.keep(key, Part::Forms(f.clone()), bytes);
        f
    }

    /// The key of a grid's kept partitions: `words` and `vectors` name the grid, the
    /// map and the sampling settings.
    pub(crate) fn partitions_key(words: &[u64], vectors: &[DVec3]) -> u64 {
        let mut w = vec![5];
        w.extend_from_slice(words);
        key_of(&w, vectors)
    }

    /// The partitions kept under `key`, if any.
    pub(crate) fn partitions(&mut self, key: u64) -> Option<Arc<KeptPartitions>> {
        match self.find(key) {
            Some(Part::Partitions(p)) => Some(p),
            _ => None,
        }
    }

    /// Keep a grid's partitions under `key`.
    pub(crate) fn keep_partitions(&mut self, key: u64, kept: KeptPartitions) {
        let bytes = kept.bytes();
        self.keep(key, Part::Partitions(Arc::new(kept)), bytes);
    }

    /// The texels of a map of `height` in front of the plane of normal `n`, counted by
    /// `count` where not kept.
    pub(crate) fn visited(
        &mut self,
        n: DVec3,
        height: usize,
        count: impl FnOnce() -> usize,
    ) -> usize {
        let key = key_of(&[3, height as u64], &[n]);
        if let Some(Part::Count(c)) = self.find(key) {
            return c;
        }
        let c = count();
        self.keep(key, Part::Count(c), std::mem::size_of::<Entry>());
        c
    }

    fn find(&mut self, key: u64) -> Option<Part> {
        self.tick += 1;
        match self.entries.get_mut(&key) {
            Some(e) => {
                e.used = self.tick;
                self.hits += 1;
                Some(e.part.clone())
            }
            None => {
                self.misses += 1;
                None
            }
        }
    }

    /// Keep `part`, then evict the least recently used parts until the bound holds; a part
    /// larger than the bound is not kept.
    fn keep(&mut self, key: u64, part: Part, bytes: usize) {
        if bytes > self.limit {
            return;
        }
        self.tick += 1;
        let entry = Entry { part, bytes, used: self.tick };
        if let Some(old) = self.entries.insert(key, entry) {
            self.bytes -= old.bytes;
        }
        self.bytes += bytes;
        while self.bytes > self.limit {
            let Some((&oldest, _)) =
                self.entries.iter().filter(|(k, _)| **k != key).min_by_key(|(_, e)| e.used)
            else {
                break;
            };
            if let Some(e) = self.entries.remove(&oldest) {
                self.bytes -= e.bytes;
            }
        }
    }
}

/// One key from words and vectors (their exact bits).
fn key_of(words: &[u64], vectors: &[DVec3]) -> u64 {
    let mut h = DefaultHasher::new();
    words.hash(&mut h);
    for v in vectors {
        for c in v.to_array() {
            c.to_bits().hash(&mut h);
        }
    }
    h.finish()
}

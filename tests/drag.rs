//! Re-lighting only what an edit changed (`envmap::RasterCache`): after long random edit
//! sequences on a 20-fixture scene (moves, aims, dimming, on/off, add, delete, undo, redo,
//! preset switches), the maps rasterised through one kept cache, the sums and the lux
//! figures are those of a full re-light to the bit; the cache stays under its bound
//! (and still answers right once it evicts); a move re-draws the moved fixture alone and
//! dimming re-draws nothing; the lux figures through the cache are each fixture's own,
//! summed, and dimming recomputes none of them.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use glam::DVec3;
use vitrine::envmap::{RasterCache, RasterOptions};
use vitrine::relight::pipeline::{self, Overrides, Settings, Want};
use vitrine::relight::{Environment, Method};
use vitrine::rti::RtiFile;
use vitrine::scene::document::{LightFile, PhotometryFile};
use vitrine::scene::edit::{Editor, PaletteItem};
use vitrine::scene::Scene;

/// The default scene filled up to 20 fixtures, as `vitrine bench app` drags it.
fn twenty() -> Editor {
    let mut ed = Editor::open(std::path::Path::new(vitrine::DEFAULT_SCENE)).unwrap();
    let kinds = [
        PaletteItem::Spot10,
        PaletteItem::Spot24,
        PaletteItem::Spot36,
        PaletteItem::WallWasher,
        PaletteItem::Panel,
        PaletteItem::Skylight,
    ];
    let mut k = 0;
    while ed.doc.fixtures.len() < 20 {
        ed.add(&kinds[k % kinds.len()]).unwrap();
        k += 1;
    }
    // Two spots measured by IES files, read again each time the scene is loaded.
    let mut ies = 0;
    for f in ed.doc.fixtures.iter_mut() {
        if let LightFile::Track(t) = &mut f.light {
            if ies < 2 {
                let file = ["erco-par38-display.ies", "erco-lightcast-downlight.ies"][ies];
                t.photometry = PhotometryFile::Ies(format!("ies/{file}"));
                t.intensity_scale = 1.0;
                ies += 1;
            }
        }
    }
    assert_eq!(ies, 2);
    ed
}

/// A small deterministic generator (xorshift64*), so that a failure replays.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// One random edit of the kinds a designer makes; returns what it was.
fn edit(ed: &mut Editor, rng: &mut Rng) -> &'static str {
    let n = ed.doc.fixtures.len();
    let i = rng.below(n);
    ed.checkpoint("edit");
    let what = match rng.below(9) {
        0 | 1 => {
            if let Some(p) = ed.position(i) {
                let d = DVec3::new(rng.unit() - 0.5, 0.0, rng.unit() - 0.5) * 0.4;
                ed.set_position(i, p + d);
            }
            "move"
        }
        2 => {
            if let Some(a) = ed.aim_point(i) {
                ed.set_aim_point(i, a + DVec3::new(rng.unit() - 0.5, rng.unit() - 0.5, 0.0) * 0.3);
            }
            "aim"
        }
        3 => {
            ed.set_dimming(i, rng.unit());
            "dim"
        }
        4 => {
            let on = ed.on(i);
            ed.set_on(i, !on);
            "switch"
        }
        5 if n < 24 => {
            let kinds = [PaletteItem::Spot24, PaletteItem::Panel, PaletteItem::WallWasher];
            ed.add(&kinds[rng.below(kinds.len())]).unwrap();
            "add"
        }
        5 | 6 if n > 12 => {
            ed.delete(i);
            "delete"
        }
        7 => {
            ed.end_gesture();
            ed.undo();
            "undo"
        }
        _ => {
            ed.end_gesture();
            ed.redo();
            "redo"
        }
    };
    ed.end_gesture();
    what
}

/// The scene as the editor holds it, with one of its presets applied half the time.
fn scene_of(ed: &Editor, rng: &mut Rng) -> Scene {
    let scene = ed.scene().unwrap();
    let presets = ed.preset_names();
    if presets.is_empty() || rng.below(2) == 0 {
        scene
    } else {
        scene.with_preset(&presets[rng.below(presets.len())]).unwrap()
    }
}

fn maps_bits(envs: &[Environment]) -> Vec<u32> {
    envs.iter()
        .flat_map(|e| match e {
            Environment::Map(m) => m.texels().iter().flat_map(|t| t.to_array()).collect::<Vec<_>>(),
            Environment::Lights(_) => panic!("a scene's environments are maps"),
        })
        .map(f32::to_bits)
        .collect()
}

/// Through `cache`, `steps` random edits each compared with a full re-light; returns the
/// cache's largest size seen.
fn hold_through_edits(cache: &mut RasterCache, steps: usize, seed: u64, height: usize) -> usize {
    let mut ed = twenty();
    let mut rng = Rng(seed);
    let raster = RasterOptions { height, ..RasterOptions::default() };
    let mut largest = 0;
    for step in 0..steps {
        let what = edit(&mut ed, &mut rng);
        let scene = scene_of(&ed, &mut rng);
        let full = pipeline::environments(&scene, 3, &raster);
        let kept = pipeline::environments_with(&scene, 3, &raster, cache);
        let (a, b) = (maps_bits(&full), maps_bits(&kept));
        assert_eq!(a.len(), b.len());
        let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
        assert_eq!(differ, 0, "step {step} ({what}): {differ} values differ from a full re-light");
        assert!(
            cache.bytes() <= cache.limit(),
            "step {step}: {} > {}",
            cache.bytes(),
            cache.limit()
        );
        largest = largest.max(cache.bytes());
    }
    largest
}

#[test]
fn maps_through_the_cache_are_a_full_relights_after_random_edits() {
    let mut cache = RasterCache::default();
    let largest = hold_through_edits(&mut cache, 60, 0x5EED_0001, 16);
    let (hits, misses) = cache.hits_and_misses();
    // Not vacuous: most parts came from the cache, and it kept something.
    assert!(hits > 3 * misses, "{hits} hits, {misses} misses");
    assert!(largest > 0);
}

#[test]
fn a_small_bound_holds_and_evicted_parts_are_made_again_right() {
    // A bound far below one step's parts: eviction on every step, the maps still right.
    let mut cache = RasterCache::new(96 << 10);
    let largest = hold_through_edits(&mut cache, 25, 0x5EED_0002, 16);
    assert!(largest <= 96 << 10 && largest > 0, "{largest}");
    let (hits, misses) = cache.hits_and_misses();
    assert!(misses > 0 && hits > 0, "{hits} hits, {misses} misses");
}

#[test]
fn a_move_redraws_the_moved_fixture_alone_and_dimming_nothing() {
    let mut ed = twenty();
    let raster = RasterOptions { height: 32, ..RasterOptions::default() };
    let mut cache = RasterCache::default();
    let scene = ed.scene().unwrap();
    assert!(scene.room.iter().any(|s| s.reflectance > 0.0), "the room must bounce");
    let k = pipeline::default_grid(&scene);
    let nodes = k * k;
    pipeline::environments_with(&scene, k, &raster, &mut cache);
    // Move fixture 0 (a track light that sends light to the artwork; its IES file is
    // read again with the scene, into the same digest).
    assert!(matches!(
        &ed.doc.fixtures[0].light,
        LightFile::Track(t) if matches!(t.photometry, PhotometryFile::Ies(_))
    ));
    let p = ed.position(0).unwrap();
    ed.set_position(0, p + DVec3::new(0.05, 0.0, 0.0));
    let (_, before) = cache.hits_and_misses();
    pipeline::environments_with(&ed.scene().unwrap(), k, &raster, &mut cache);
    let (_, after) = cache.hits_and_misses();
    // Its share at each node, and its light on the bounce patches once.
    assert_eq!(after - before, nodes as u64 + 1, "k = {k}");
    // Dimming and switching another fixture: nothing re-drawn.
    ed.set_dimming(1, 0.3);
    ed.set_on(2, !ed.on(2));
    pipeline::environments_with(&ed.scene().unwrap(), k, &raster, &mut cache);
    let (_, dimmed) = cache.hits_and_misses();
    assert_eq!(dimmed, after);
}

#[test]
fn sums_and_lux_through_the_cache_are_a_full_relights() {
    let art = RtiFile::load(std::path::Path::new(vitrine::SAMPLE_ARTWORK)).unwrap();
    let sub = vitrine::relight::metrics::subsample(&art.rti, 24);
    let mut ed = twenty();
    let mut rng = Rng(0x5EED_0003);
    let mut cache = RasterCache::default();
    for step in 0..12 {
        let what = edit(&mut ed, &mut rng);
        let base = ed.scene().unwrap();
        let ov = Overrides {
            method: Some(Method::Moments),
            map_height: Some(16),
            ..Overrides::default()
        };
        let st = Settings::resolve(&base, &sub, art.sidecar.encoding, &ov).unwrap();
        let want = Want { nodes: true, lux_grid: (4, 4), ..Want::default() };
        let full = pipeline::light_preset(&base, None, &sub, &st, &want).unwrap();
        let kept = pipeline::light_preset_with(&base, None, &sub, &st, &want, &mut cache).unwrap();
        assert_eq!(
            format!("{:?}", full.nodes),
            format!("{:?}", kept.nodes),
            "step {step} ({what}): sums"
        );
        assert!(!full.nodes.is_empty());
        assert_eq!(full.lux.grid_lux, kept.lux.grid_lux, "step {step} ({what}): lux");
        assert_eq!(full.centre_map_lux.to_bits(), kept.centre_map_lux.to_bits());
        let (a, b) = (full.relit.unwrap().linear, kept.relit.unwrap().linear);
        assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()), "step {step}: image");
    }
}

#[test]
fn lux_through_the_cache_is_each_fixtures_own_sum_and_dimming_recomputes_nothing() {
    use vitrine::scene::lux::{fixture_illuminance, lux_report_with};
    let mut ed = twenty();
    let mut rng = Rng(0x5EED_0004);
    let mut cache = RasterCache::default();
    let (cols, rows) = (6, 4);
    for step in 0..40 {
        let what = edit(&mut ed, &mut rng);
        let scene = scene_of(&ed, &mut rng);
        let kept = lux_report_with(&scene, None, cols, rows, &mut cache);
        // Independently: every fixture's illuminance at every grid point, summed here.
        let a = &scene.artwork;
        for r in 0..rows {
            for c in 0..cols {
                let s = (c as f64 + 0.5) / cols as f64 - 0.5;
                let t = 0.5 - (r as f64 + 0.5) / rows as f64;
                let p = a.point(s, t);
                let want: f64 =
                    scene.fixtures.iter().map(|f| fixture_illuminance(f, p, a.normal)).sum();
                let got = kept.grid_lux[r * cols + c];
                assert!(
                    (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                    "step {step} ({what}): point ({c}, {r}) {got} lx, summed here {want} lx"
                );
            }
        }
        assert!(cache.bytes() <= cache.limit());
    }
    // Dimming and switching: every fixture's part is kept, nothing recomputed.
    for i in [1, 2] {
        ed.set_on(i, true);
        ed.set_dimming(i, 0.8);
    }
    lux_report_with(&ed.scene().unwrap(), None, cols, rows, &mut cache);
    let (_, before) = cache.hits_and_misses();
    ed.set_dimming(1, 0.37);
    ed.set_on(2, false);
    lux_report_with(&ed.scene().unwrap(), None, cols, rows, &mut cache);
    ed.set_on(2, true);
    let dimmed = lux_report_with(&ed.scene().unwrap(), None, cols, rows, &mut cache);
    assert_eq!(cache.hits_and_misses().1, before, "dimming recomputed a fixture's lux");
    let fresh = vitrine::scene::lux::lux_report(&ed.scene().unwrap(), None, cols, rows);
    assert_eq!(dimmed.grid_lux, fresh.grid_lux);
    assert_eq!(dimmed.center_lux.to_bits(), fresh.center_lux.to_bits());
}

/// The fixture that gives the artwork's centre the most light.
fn brightest(scene: &Scene) -> usize {
    let lux = vitrine::scene::lux::lux_report(scene, None, 1, 1);
    (0..lux.per_fixture.len())
        .max_by(|&a, &b| lux.per_fixture[a].center_lux.total_cmp(&lux.per_fixture[b].center_lux))
        .unwrap()
}

#[test]
fn reweighted_lights_are_the_maps_own_light_and_invisible_across_a_dimming_gesture() {
    use vitrine::relight::frame::ArtworkFrame;
    use vitrine::relight::metrics::{in_artwork, map_reference, subsample};
    use vitrine::relight::per_light::per_light_image;
    let art = RtiFile::load(std::path::Path::new(vitrine::SAMPLE_ARTWORK)).unwrap();
    let sub = subsample(&art.rti, 32);
    let mut ed = twenty();
    // The fixture that lights the artwork most, at half output: dimmed to a quarter and
    // brought up to full in the gesture.
    let i = brightest(&ed.scene().unwrap());
    ed.set_on(i, true);
    ed.set_dimming(i, 0.5);
    let base = ed.scene().unwrap();
    let ov = Overrides {
        method: Some(Method::PerLight),
        map_height: Some(64),
        count: Some(pipeline::LIVE_COUNT),
        auto_de95: Some(None),
        ..Overrides::default()
    };
    let st = Settings::resolve(&base, &art.rti, art.sidecar.encoding, &ov).unwrap();
    let opts = st.relight_options();
    let raster = st.raster();
    let frame = ArtworkFrame::of(&base.artwork);
    let map0 = vitrine::envmap::rasterise(&base, &raster).0;
    let (lights0, part) =
        vitrine::sampling::lights_partitioned(&map0, pipeline::LIVE_COUNT, opts.min_angle_rad);
    // The same map: the same lights, to the bit, as sampling gives.
    assert_eq!(part.lights(&map0).unwrap(), lights0);
    assert_eq!(
        lights0,
        vitrine::sampling::lights(
            &map0,
            vitrine::sampling::Method::MedianCut,
            pipeline::LIVE_COUNT,
            opts.min_angle_rad
        )
    );
    for factor in [0.5, 0.7, 1.4, 2.0] {
        ed.set_dimming(i, 0.5 * factor);
        let scene = ed.scene().unwrap();
        let map = vitrine::envmap::rasterise(&scene, &raster).0;
        let lights = part.lights(&map).unwrap();
        // Each light is the new map's own light in its regions: they sum to its ∫ L dω.
        let sum: DVec3 = lights.iter().map(|l| l.rgb).sum();
        let integral = map.integral();
        assert!(
            (sum - integral).length() <= 1e-6 * integral.length(),
            "×{factor}: lights {sum:?}, map {integral:?}"
        );
        let truth = map_reference(&sub, opts.encoding, &map, &frame, opts.capture_lux);
        let de = |l: &[vitrine::sampling::DirLight]| {
            truth
                .compare(&per_light_image(
                    &sub,
                    &in_artwork(l, &frame, opts.capture_lux),
                    opts.encoding,
                ))
                .de95
        };
        let fresh =
            vitrine::sampling::lights_partitioned(&map, pipeline::LIVE_COUNT, opts.min_angle_rad).0;
        let (reweighted, sampled) = (de(&lights), de(&fresh));
        eprintln!(
            "fixture {i} ×{factor}: ΔE95 re-weighted {reweighted:.3}, sampled afresh {sampled:.3}"
        );
        assert!(reweighted < 1.0, "×{factor}: re-weighted ΔE95 {reweighted:.2}");
    }
}

#[test]
fn the_pipeline_reweights_within_a_factor_of_two_of_the_same_fixtures_and_samples_afresh_otherwise()
{
    let art = RtiFile::load(std::path::Path::new(vitrine::SAMPLE_ARTWORK)).unwrap();
    let sub = vitrine::relight::metrics::subsample(&art.rti, 16);
    let mut ed = twenty();
    let mut cache = RasterCache::default();
    let ov = Overrides {
        method: Some(Method::PerLight),
        map_height: Some(16),
        count: Some(64),
        auto_de95: Some(None),
        ..Overrides::default()
    };
    let light = |ed: &Editor, reweight: bool, cache: &mut RasterCache| {
        let base = ed.scene().unwrap();
        let st = Settings::resolve(&base, &sub, art.sidecar.encoding, &ov).unwrap();
        let want = Want { nodes: true, image: false, reweight_lights: reweight, ..Want::default() };
        pipeline::light_preset_with(&base, None, &sub, &st, &want, cache).unwrap()
    };
    let i = brightest(&ed.scene().unwrap());
    ed.set_on(i, true);
    ed.set_dimming(i, 0.8);
    let first = light(&ed, true, &mut cache);
    assert!(!first.lights_reweighted, "nothing kept yet: sampled afresh");
    assert_eq!(first.k, 3);
    ed.set_dimming(i, 0.5);
    let dimmed = light(&ed, true, &mut cache);
    assert!(dimmed.lights_reweighted, "0.8 → 0.5 is within a factor of 2");
    assert_eq!(dimmed.node_lights.len(), 9);
    // Not asked (a frame at rest): sampled afresh, and that sampling is kept.
    assert!(!light(&ed, false, &mut cache).lights_reweighted, "not asked: sampled afresh");
    ed.set_dimming(i, 0.2);
    assert!(!light(&ed, true, &mut cache).lights_reweighted, "0.5 → 0.2 is past a factor of 2");
    ed.set_dimming(i, 0.35);
    assert!(light(&ed, true, &mut cache).lights_reweighted, "0.2 → 0.35 is within it");
    // A move, a switch: sampled afresh.
    let p = ed.position(i).unwrap();
    ed.set_position(i, p + DVec3::new(0.02, 0.0, 0.0));
    assert!(!light(&ed, true, &mut cache).lights_reweighted, "moved");
    let j = (i + 1) % ed.doc.fixtures.len();
    ed.set_on(j, !ed.on(j));
    assert!(!light(&ed, true, &mut cache).lights_reweighted, "switched");
}

#[test]
fn a_beam_that_reaches_no_node_is_left_out_of_every_map_and_still_lights_the_room() {
    let mut ed = twenty();
    // Fixture 0 reads erco-par38-display.ies, a table that ends at 90°: aimed at the
    // room straight away from the artwork, it sends nothing toward it.
    let p = ed.position(0).unwrap();
    let c = ed.scene().unwrap().artwork.center;
    ed.set_aim_point(0, p - (c - p));
    let scene = ed.scene().unwrap();
    let id = scene.fixtures[0].id.clone();
    let raster = RasterOptions { height: 32, ..RasterOptions::default() };
    let nodes = pipeline::grid_nodes(&scene, 3, &raster);
    let maps = vitrine::envmap::rasterise_nodes(&scene, &nodes, &mut RasterCache::default());
    for (n, (_, stats)) in maps.iter().enumerate() {
        let s = stats.skipped.iter().find(|s| s.id == id);
        assert_eq!(s.map(|s| s.reason), Some("sends no light toward the artwork"), "node {n}");
    }
    // Independently: no light of it at any node's point.
    for o in &nodes {
        let at = o.at.unwrap();
        let e =
            vitrine::scene::lux::fixture_illuminance(&scene.fixtures[0], at, scene.artwork.normal);
        assert_eq!(e, 0.0);
    }
    // Its light on the room still comes back: switched off, the maps are darker.
    ed.set_on(0, false);
    let off =
        vitrine::envmap::rasterise_nodes(&ed.scene().unwrap(), &nodes, &mut RasterCache::default());
    for ((on, _), (off, _)) in maps.iter().zip(&off) {
        let (a, b) = (on.integral(), off.integral());
        assert!(a.x > b.x && a.y > b.y && a.z > b.z, "on {a:?}, off {b:?}");
    }
}

#[cfg(feature = "app")]
#[test]
fn the_lighting_thread_answers_a_dimming_step_reweighted_then_sampled_afresh_at_rest() {
    use vitrine::app::worker::{spawn, Job, Reply, Request, Settings};
    let (tx, rx) = spawn(|| {}).unwrap();
    tx.send(Request::Artwork(vitrine::SAMPLE_ARTWORK.into())).unwrap();
    assert!(matches!(rx.recv().unwrap(), Reply::Artwork(Ok(_))));
    let mut ed = twenty();
    let i = brightest(&ed.scene().unwrap());
    ed.set_on(i, true);
    ed.set_dimming(i, 0.8);
    let job = |ed: &Editor, generation: u64| {
        Box::new(Job {
            generation,
            doc: ed.doc.clone(),
            artwork: 0,
            path: ed.path.clone(),
            sides: vec![None],
            settings: Settings { map_height: 16, ..Settings::default() },
            exposure: vitrine::relight::Exposure::Auto { ev: 0.0 },
            adaptation: Default::default(),
            cpu_image: false,
            export: None,
            view: None,
        })
    };
    // Every reply up to the readout of `generation`: (generation, re-weighted) per frame.
    let replies = |generation: u64| {
        let mut frames = Vec::new();
        loop {
            match rx.recv_timeout(std::time::Duration::from_secs(120)).unwrap() {
                Reply::Frame(f) => {
                    let f = (*f).unwrap();
                    frames.push((f.generation, f.lights_reweighted));
                }
                Reply::MethodError { generation: g, de95 } => {
                    assert_eq!(g, generation);
                    assert!(de95.is_some_and(|d| d < 1.0), "{de95:?}");
                    return frames;
                }
                Reply::Artwork(_) | Reply::Levels(_) => panic!("no artwork was asked"),
            }
        }
    };
    tx.send(Request::Light(job(&ed, 1))).unwrap();
    assert_eq!(replies(1), [(1, false)], "the first frame is sampled");
    ed.set_dimming(i, 0.6);
    tx.send(Request::Light(job(&ed, 2))).unwrap();
    assert_eq!(replies(2), [(2, true), (2, false)], "re-weighted, then sampled at rest");
    let p = ed.position(i).unwrap();
    ed.set_position(i, p + DVec3::new(0.03, 0.0, 0.0));
    tx.send(Request::Light(job(&ed, 3))).unwrap();
    assert_eq!(replies(3), [(3, false)], "a move is sampled at once");
}

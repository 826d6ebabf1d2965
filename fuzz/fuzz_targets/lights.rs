//! LIGHTS.json (`vitrine sample`'s output, `vitrine relight --lights`): any bytes give a
//! light set or an error, never a panic; what reads has unit, finite directions and
//! finite, non-negative light, so the illuminance it gives is finite, and merging it keeps
//! its energy.
#![no_main]
use glam::DVec3;
use libfuzzer_sys::fuzz_target;
use vitrine::sampling::LightSet;

fuzz_target!(|data: &[u8]| {
    let Ok(set) = LightSet::from_json(std::path::Path::new("fuzz.lights.json"), data) else {
        return;
    };
    for l in &set.lights {
        assert!(l.direction.is_finite() && (l.direction.length() - 1.0).abs() < 1e-9, "{l:?}");
        assert!(l.rgb.is_finite() && l.rgb.min_element() >= 0.0, "{l:?}");
        let e = l.illuminance(DVec3::NEG_Z);
        assert!(e.is_finite() && e.min_element() >= 0.0, "{e}");
    }
    if set.lights.len() <= 256 {
        let total: DVec3 = set.lights.iter().map(|l| l.rgb).sum();
        let merged = vitrine::sampling::merge::merge_min_angle(set.lights, 0.05);
        let after: DVec3 = merged.iter().map(|l| l.rgb).sum();
        assert!((after - total).abs().max_element() <= 1e-9 * total.max_element().max(1e-300));
    }
});

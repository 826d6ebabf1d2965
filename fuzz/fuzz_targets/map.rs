//! Environment map readers (.hdr RGBE and OpenEXR): any bytes give a map or an error, never
//! a panic or a huge allocation; what reads is finite and non-negative, and sampling it
//! keeps its energy.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;
use vitrine::envmap::io::decode_map;

fuzz_target!(|data: &[u8]| {
    let Some((&kind, bytes)) = data.split_first() else { return };
    let path = if kind % 2 == 0 { Path::new("fuzz.hdr") } else { Path::new("fuzz.exr") };
    if let Ok(map) = decode_map(path, bytes) {
        assert!(map.texels().iter().all(|t| t.is_finite() && t.min_element() >= 0.0));
        if map.texels().len() <= 1 << 16 {
            let total = map.integral();
            let set = vitrine::sampling::sample(&map, vitrine::sampling::Method::MedianCut, 16, 0.0, glam::DVec3::NEG_Z);
            let sum: glam::DVec3 = set.lights.iter().map(|l| l.rgb).sum();
            assert!((sum - total).abs().max_element() <= 1e-6 * total.max_element().max(1e-300));
        }
    }
});

//! EULUMDAT parser: any text gives a distribution or an error, never a panic; what parses
//! gives finite, non-negative photometry in every direction.
#![no_main]
use libfuzzer_sys::fuzz_target;
use vitrine::scene::ldt;

fuzz_target!(|data: &[u8]| {
    if let Ok(t) = ldt::parse(&String::from_utf8_lossy(data)) {
        let s = t.summary();
        assert!(s.flux_lm.is_finite() && s.flux_lm >= 0.0);
        assert!(s.peak_cd.is_finite() && s.peak_cd >= 0.0);
        for c in [0.0, 77.0, 181.0, 300.0, 359.9] {
            let v = t.intensity_cd(12.5, c);
            assert!(v.is_finite() && v >= 0.0);
        }
    }
});

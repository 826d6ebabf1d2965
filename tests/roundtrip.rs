//! Write → read → write is byte-identical for every format Vitrine writes, and no input
//! bytes make a parser panic.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use proptest::prelude::*;
use vitrine::rti::capture::parse_lp;
use vitrine::rti::ptm::{Ptm, PtmFormat, PtmVersion};
use vitrine::rti::{Hsh, Rti};

fn ptm_strategy() -> impl Strategy<Value = Ptm> {
    (
        prop_oneof![Just(PtmFormat::Rgb), Just(PtmFormat::Lrgb), Just(PtmFormat::Lum)],
        1usize..7,
        1usize..7,
        prop::array::uniform6(-1e4f32..1e4),
        prop::array::uniform6(-300i32..300),
        any::<u64>(),
    )
        .prop_map(|(format, w, h, scale, bias, seed)| {
            let mut state = seed | 1;
            let mut next = move || {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                state as u8
            };
            let polys = format.polynomials();
            Ptm {
                version: PtmVersion::V1_2,
                format,
                width: w,
                height: h,
                scale,
                bias,
                coeffs: (0..w * h * polys * 6).map(|_| next()).collect(),
                rgb: if format.has_rgb() {
                    (0..w * h * 3).map(|_| next()).collect()
                } else {
                    Vec::new()
                },
            }
        })
}

fn hsh_strategy() -> impl Strategy<Value = Hsh> {
    (prop_oneof![Just(4usize), Just(9), Just(16)], 1usize..6, 1usize..6, any::<u64>()).prop_map(
        |(terms, w, h, seed)| {
            let bytes: Vec<u8> = (0..w * h * 3 * terms)
                .map(|i| (seed.rotate_left(i as u32 % 64) as u8) ^ i as u8)
                .collect();
            Hsh {
                width: w,
                height: h,
                terms,
                basis_type: 2,
                scale: (0..terms).map(|k| 0.1 + k as f32 * 0.37 + (seed % 7) as f32).collect(),
                bias: (0..terms).map(|k| -0.5 + k as f32 * 0.01).collect(),
                data: bytes,
            }
        },
    )
}

proptest! {
    #[test]
    fn ptm_write_read_write_is_identical(ptm in ptm_strategy()) {
        let once = ptm.to_bytes();
        let back = Ptm::parse(&once).unwrap();
        prop_assert_eq!(&back, &ptm);
        prop_assert_eq!(back.to_bytes(), once);
    }

    #[test]
    fn hsh_write_read_write_is_identical(hsh in hsh_strategy()) {
        let once = hsh.to_bytes();
        let back = Hsh::parse(&once).unwrap();
        prop_assert_eq!(&back, &hsh);
        prop_assert_eq!(back.to_bytes(), once);
    }

    /// Truncating or corrupting a valid file gives an error or a file, never a panic.
    #[test]
    fn damaged_files_never_panic(ptm in ptm_strategy(), hsh in hsh_strategy(), cut in 0usize..400, flip in 0usize..400, value in any::<u8>()) {
        for mut bytes in [ptm.to_bytes(), hsh.to_bytes()] {
            if !bytes.is_empty() {
                let i = flip % bytes.len();
                bytes[i] = value;
            }
            let _ = Rti::parse(&bytes);
            bytes.truncate(cut.min(bytes.len()));
            if let Ok(rti) = Rti::parse(&bytes) {
                // Whatever parses has the pixels its header promises.
                prop_assert!(rti.width() * rti.height() > 0);
            }
        }
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        let _ = Rti::parse(&bytes);
        let _ = parse_lp(&String::from_utf8_lossy(&bytes));
    }
}

/// The real PTMfitter file reads, writes and reads back to the same bytes.
#[test]
fn real_ptm_round_trips() {
    let Some(path) = common::shared_data("rti/ptmfitter_reference_8x5/reference_8x5.ptm") else {
        return;
    };
    let original = std::fs::read(&path).unwrap();
    let rti = Rti::parse(&original).unwrap();
    let once = rti.to_bytes().unwrap();
    // Same payload as PTMfitter's (the header's number formatting is Vitrine's own).
    assert_eq!(once[once.len() - 360..], original[original.len() - 360..]);
    assert_eq!(Rti::parse(&once).unwrap().to_bytes().unwrap(), once);
}

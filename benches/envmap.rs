//! Criterion benches of rasterisation and light sampling, on the same deterministic inputs
//! as `vitrine bench envmap` and `vitrine bench sample`.
#![allow(clippy::unwrap_used, clippy::expect_used)] // bench code: a failed unwrap is a failed run

use criterion::{criterion_group, criterion_main, Criterion};
use vitrine::bench::{bundled_presets, sample_workload};
use vitrine::envmap::raster::{rasterise, RasterOptions};
use vitrine::sampling::{median_cut::median_cut, sis::structured_importance};

fn bench_rasterise(c: &mut Criterion) {
    let mut group = c.benchmark_group("rasterise");
    group.sample_size(10);
    for (name, scene) in bundled_presets().unwrap().into_iter().filter(|(n, _)| !n.contains('/')) {
        for height in [128, 256] {
            let opts = RasterOptions { height, ..RasterOptions::default() };
            group.bench_function(format!("{name}-{height}"), |b| {
                b.iter(|| rasterise(&scene, &opts))
            });
        }
    }
    group.finish();
}

fn bench_sample(c: &mut Criterion) {
    let map = sample_workload();
    let mut group = c.benchmark_group("sample-1024x512");
    group.sample_size(10);
    for count in [64, 256, 1024] {
        group.bench_function(format!("median-cut-{count}"), |b| b.iter(|| median_cut(&map, count)));
        group.bench_function(format!("sis-{count}"), |b| {
            b.iter(|| structured_importance(&map, count))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_rasterise, bench_sample);
criterion_main!(benches);

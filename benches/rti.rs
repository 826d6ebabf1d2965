//! Criterion benches of the RTI hot paths, on the same deterministic inputs as
//! `vitrine bench`.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use glam::Vec3;
use vitrine::bench::{fit_workload, relight_workload};
use vitrine::rti::eval::{Decode, PointLight};
use vitrine::rti::fit::{fit, FitOptions, Model};

fn bench_fit(c: &mut Criterion) {
    let (w, h) = (256, 256);
    let capture = fit_workload(w, h);
    let mut group = c.benchmark_group("fit-48-lights");
    group.sample_size(10).throughput(Throughput::Elements((w * h) as u64));
    for model in [Model::PtmLrgb, Model::PtmRgb, Model::Hsh9] {
        let opts = FitOptions { model, ridge: None, linear: false };
        group.bench_function(model.name(), |b| b.iter(|| fit(&capture, &opts, &|_| {})));
    }
    group.finish();
}

fn bench_relight(c: &mut Criterion) {
    let (w, h) = (2048, 2048);
    let rti = relight_workload(w, h);
    let light = Vec3::new(-0.5, 0.2, 0.8).normalize();
    let mut group = c.benchmark_group("relight-point");
    group.sample_size(10).throughput(Throughput::Elements((w * h) as u64));
    for decode in [Decode::Viewer, Decode::Exact] {
        group.bench_function(format!("lrgb-2048-{decode:?}"), |b| {
            b.iter(|| PointLight::new(&rti, light, decode).image_8bit())
        });
    }
    group.finish();
}

/// A linear image to display bytes: as lit, and adapted to 3000 K light (the 3 × 3 matrix
/// per pixel every adapted still, board panel and CPU preview pays).
fn bench_display(c: &mut Criterion) {
    use vitrine::color::adapt::{Adaptation, Cat};
    use vitrine::relight::display::display_adapted;
    let (w, h) = (2048, 2048);
    let linear: Vec<f32> = (0..w * h * 3).map(|i| ((i * 7919) % 1000) as f32 / 700.0).collect();
    let warm = vitrine::scene::photometry::cct_to_rgb(3000.0);
    let mut group = c.benchmark_group("display-2048");
    group.sample_size(10).throughput(Throughput::Elements((w * h) as u64));
    for (name, cat) in
        [("none", Cat::IDENTITY), ("visitor-3000k", Cat::new(Adaptation::Visitor, warm, 200.0))]
    {
        group.bench_function(name, |b| b.iter(|| display_adapted(&linear, 1.0, &cat)));
    }
    group.finish();
}

criterion_group!(benches, bench_fit, bench_relight, bench_display);
criterion_main!(benches);

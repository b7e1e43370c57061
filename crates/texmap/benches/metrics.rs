//! Benchmarks of the quality metrics at the default `texmap compare` size, 1024×768: each
//! metric alone, and `quality` + `spectral` over the whole image and the top half, as one
//! filter's row of the report costs.

#[path = "../tests/common/mod.rs"]
mod common;

use common::noise_image;
use criterion::{criterion_group, criterion_main, Criterion};
use texmap::metrics::{self, Region};

fn metrics_1024x768(c: &mut Criterion) {
    let reference = noise_image(1024, 768, 1);
    let test = noise_image(1024, 768, 2);
    let (whole, top) = (Region::whole(&reference), Region::top_half(&reference));
    let mut group = c.benchmark_group("metrics_1024x768");
    group.sample_size(10);
    group.bench_function("psnr", |b| b.iter(|| metrics::psnr(&test, &reference, whole).expect("valid")));
    group.bench_function("ssim", |b| b.iter(|| metrics::ssim(&test, &reference, whole).expect("valid")));
    group.bench_function("flip", |b| b.iter(|| metrics::flip(&test, &reference).expect("valid")));
    group.bench_function("spectral", |b| {
        b.iter(|| metrics::spectral(&test, &reference, whole).expect("valid"))
    });
    group.bench_function("spectral-top-half", |b| {
        b.iter(|| metrics::spectral(&test, &reference, top).expect("valid"))
    });
    group.bench_function("error-map", |b| b.iter(|| metrics::error_map(&test, &reference).expect("valid")));
    group.bench_function("report-row", |b| {
        b.iter(|| {
            let q = metrics::quality_regions(&test, &reference, &[whole, top]).expect("valid");
            let s = [whole, top].map(|r| metrics::spectral(&test, &reference, r).expect("valid"));
            (q, s)
        })
    });
    group.finish();
}

criterion_group!(benches, metrics_1024x768);
criterion_main!(benches);

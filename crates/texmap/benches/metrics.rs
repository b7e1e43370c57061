//! Benchmarks of the quality metrics at the default `texmap compare` size, 1024×768: each
//! metric alone, and `quality` + `spectral` over the whole image and the top half, as one
//! filter's row of the report costs.

use criterion::{criterion_group, criterion_main, Criterion};
use glam::Vec4;
use texmap::metrics::{self, Region};
use texmap::Image;

/// A deterministic pseudo-random opaque image (splitmix64 colours in [0, 1)).
fn noise(width: u32, height: u32, seed: u64) -> Image {
    let mut state = seed;
    let mut next = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    };
    Image::from_fn(width, height, |_, _| Vec4::new(next(), next(), next(), 1.0)).expect("valid size")
}

fn metrics_1024x768(c: &mut Criterion) {
    let reference = noise(1024, 768, 1);
    let test = noise(1024, 768, 2);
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

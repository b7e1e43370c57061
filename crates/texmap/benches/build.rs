//! Benchmarks of building every prefiltered structure for the figure-5 texture (2048² RGBA
//! f32): texels per second, to compare with memory bandwidth.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use texmap::prefilter::{
    no_progress, Pyramid, PyramidKernel, PyramidOptions, RepeatedIntegral, RipMap, SummedAreaTable,
    SummedSquaresTable,
};
use texmap::scene;

fn builds(c: &mut Criterion) {
    let scene = scene::figure5(64, 48).expect("built-in scene");
    let texture = &scene.texture;
    let mut group = c.benchmark_group("build_2048x2048");
    group.throughput(Throughput::Elements(u64::from(texture.width() * texture.height())));
    group.sample_size(10);
    for kernel in PyramidKernel::ALL {
        let options = PyramidOptions { kernel };
        group.bench_function(format!("pyramid-{kernel}"), |b| {
            b.iter(|| Pyramid::build(texture, &options, no_progress()).expect("builds"));
        });
    }
    group.bench_function("ripmap-box", |b| {
        b.iter(|| RipMap::build(texture, &PyramidOptions::default(), no_progress()).expect("builds"));
    });
    group.bench_function("summed-area-table", |b| {
        b.iter(|| SummedAreaTable::build(texture, no_progress()).expect("builds"));
    });
    group.bench_function("summed-squares-table", |b| {
        b.iter(|| SummedSquaresTable::build(texture, no_progress()).expect("builds"));
    });
    for order in [2, 3] {
        group.bench_function(format!("repeated-{order}"), |b| {
            b.iter(|| RepeatedIntegral::build(texture, order, no_progress()).expect("builds"));
        });
    }
    group.finish();
}

criterion_group!(benches, builds);
criterion_main!(benches);

//! Render a built-in scene with one filter many times, for profilers:
//! `cargo run --release --example render -- [filter] [scene] [renders] [count]` (ewa-mip, figure5,
//! 20; `count` also prints the texel reads).

use std::time::Instant;

use texmap::filter::FilterKind;
use texmap::scan::{self, Target};
use texmap::scene;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let filter = args.first().map_or("ewa-mip", String::as_str);
    let name = args.get(1).map_or("figure5", String::as_str);
    let renders: usize = args.get(2).map_or(Ok(20), |s| s.parse())?;
    let kind: FilterKind = filter.parse()?;
    let (w, h) = scene::default_size(name, false);
    let scene = scene::builtin(name, w, h)?;
    let target = Target::new(scene.width, scene.height).with_border(scene.texture.wrap().border);
    let built = kind.build(&scene.texture)?;
    if args.get(3).is_some_and(|a| a == "count") {
        let (_, probe) = scan::warp_counted(&built, &scene.mapping, &target)?;
        println!("texel reads: mean {:.1}, max {}", probe.mean_texel_reads(), probe.max_texel_reads);
    }
    let mut times = Vec::with_capacity(renders);
    for _ in 0..renders {
        let start = Instant::now();
        std::hint::black_box(scan::warp(&built, &scene.mapping, &target)?);
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    println!(
        "{filter} on {name} {w}x{h}: median {:.2} ms, {:.1} Mpix/s (fastest {:.2} ms)",
        median * 1e3,
        f64::from(w * h) / median / 1e6,
        times[0] * 1e3
    );
    Ok(())
}

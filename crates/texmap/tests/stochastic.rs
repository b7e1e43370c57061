//! Stochastic texture filtering (`stochastic`): exactly `samples` reads per lookup, the same
//! image for any thread count, constancy, and convergence to `ewa-mip` as samples grow.

mod common;

use common::noise_image;
use glam::Vec4;
use texmap::filter::{EwaMip, EwaMipOptions, Filter, FilterKind, Stochastic, StochasticOptions};
use texmap::mapping::Homography;
use texmap::probe::{CountingProbe, NoProbe};
use texmap::scan::{self, Target};
use texmap::{scene, Image, Texture, Wrap, WrapMode};

/// A noise texture seen as a plane in perspective: footprints from magnification (bottom) to
/// strong minification and anisotropy (top), so every level and the blends between them occur.
fn tilted_plane() -> (Texture, Homography, Target<'static>) {
    let texture = Texture::new(noise_image(256, 256, 9), WrapMode::uniform(Wrap::Repeat));
    let mapping = Homography::from_rows([[1.2, 0.3, 5.0], [0.1, 0.9, 3.0], [0.0, -0.011, 1.0]]).unwrap();
    (texture, mapping, Target::new(96, 80))
}

fn render<F: Filter>(filter: &F, mapping: &Homography, target: &Target<'_>) -> Image {
    scan::scan::<_, _, NoProbe>(filter, mapping, target).unwrap().0
}

/// RMS difference over all pixels and the three colour channels.
fn rms(a: &Image, b: &Image) -> f64 {
    let sum: f64 = a
        .texels()
        .iter()
        .zip(b.texels())
        .map(|(x, y)| (*x - *y).truncate().as_dvec3().length_squared())
        .sum();
    (sum / (3 * a.texels().len()) as f64).sqrt()
}

fn stochastic(texture: &Texture, samples: u32, seed: u64) -> Stochastic {
    Stochastic::new(texture, &StochasticOptions { samples, seed, ..Default::default() }).unwrap()
}

/// Each lookup reads exactly `samples` texels (one per sample), also past the horizon rows of
/// figure 5 and at the coarsest level.
#[test]
fn cost_is_exactly_samples_reads_per_lookup() {
    let scene = scene::figure5(128, 96).unwrap();
    let target = Target::new(scene.width, scene.height);
    for samples in [1, 7, 64] {
        let filter =
            Stochastic::new(&scene.texture, &StochasticOptions { samples, ..Default::default() }).unwrap();
        let (_, probe) = scan::scan::<_, _, CountingProbe>(&filter, &scene.mapping, &target).unwrap();
        assert!(probe.lookups > 0);
        assert_eq!(probe.texel_reads, u64::from(samples) * probe.lookups, "samples {samples}");
        assert_eq!(probe.max_texel_reads, u64::from(samples), "samples {samples}");
    }
}

/// The image depends on the pixel and the seed only: rayon pools of 1 and 3 threads give the
/// same bits; another seed gives another image.
#[test]
fn output_is_independent_of_the_thread_count() {
    let (texture, mapping, target) = tilted_plane();
    let filter = FilterKind::Stochastic.build(&texture).unwrap();
    let in_pool = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| scan::warp(&filter, &mapping, &target).unwrap())
    };
    let (one, three) = (in_pool(1), in_pool(3));
    assert!(one
        .texels()
        .iter()
        .zip(three.texels())
        .all(|(a, b)| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits)));
    let other = render(&stochastic(&texture, 1, 12345), &mapping, &target);
    assert!(rms(&one, &other) > 0.05, "a different seed should give different noise");
}

/// A constant texture gives exactly that constant (every sample reads it).
#[test]
fn constant_texture_gives_constant_output() {
    let c = Vec4::new(0.25, 0.5, 0.125, 1.0);
    for wrap in Wrap::ALL {
        let texture = Texture::new(Image::new(37, 20, c).unwrap(), WrapMode::uniform(wrap).with_border(c));
        let (_, mapping, target) = tilted_plane();
        let out = render(&stochastic(&texture, 3, 1), &mapping, &target);
        assert!(out.texels().iter().all(|t| *t == c), "{wrap}");
    }
}

/// Averaged over many samples the estimate converges to `ewa-mip` (same clamp, levels and
/// Gaussian): the RMS difference falls as `1/√samples` — each 4× more samples halves it,
/// within 15% (the RMS of a few thousand pixel errors is itself within a few percent) — and
/// 16 384 samples come within 0.0035 RMS of it. Their pure noise is about 0.0017 (the
/// 1-sample error / 128), so the bias of drawing "the texel containing a continuous Gaussian
/// offset" instead of EWA's weights at texel centres is below 0.003 RMS, 1% of the texture's
/// standard deviation (0.29).
#[test]
fn converges_to_ewa_mip_as_samples_grow() {
    let (texture, mapping, target) = tilted_plane();
    let reference = render(&EwaMip::new(&texture, &EwaMipOptions::default()).unwrap(), &mapping, &target);
    let errors: Vec<(u32, f64)> = [1, 4, 16, 64, 256, 1024]
        .into_iter()
        .map(|s| (s, rms(&render(&stochastic(&texture, s, 7), &mapping, &target), &reference)))
        .collect();
    // The floor: 16 independent seeds of 1024 samples averaged (16 384 samples a pixel).
    let mut mean = vec![Vec4::ZERO; reference.texels().len()];
    for seed in 0..16 {
        let out = render(&stochastic(&texture, 1024, 100 + seed), &mapping, &target);
        for (m, t) in mean.iter_mut().zip(out.texels()) {
            *m += *t / 16.0;
        }
    }
    let floor = rms(&Image::from_texels(reference.width(), reference.height(), mean).unwrap(), &reference);
    for (s, e) in &errors {
        eprintln!("samples {s:>5}: RMS difference to ewa-mip {e:.5}");
    }
    eprintln!("16 384 samples: {floor:.5} (the bias floor plus 1/128 of the 1-sample noise)");
    for pair in errors.windows(2) {
        let ratio = pair[0].1 / pair[1].1;
        assert!(
            (1.7..=2.3).contains(&ratio),
            "samples {} → {}: error fell {ratio:.2}×",
            pair[0].0,
            pair[1].0
        );
    }
    assert!(floor < 0.0035, "16 384 samples are {floor:.5} from ewa-mip");
}

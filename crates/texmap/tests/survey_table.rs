//! The survey's prefiltering comparison, checked: texel reads per lookup against its TIME
//! column, memory against its MEMORY column, and the quality direction of its figure 5 (every
//! prefiltered filter aliases less than `point`/`bilinear` in the distance; `sat` and `ripmap`
//! blur less than `trilinear` where the footprint is anisotropic).

mod common;

use texmap::filter::FilterKind;
use texmap::mapping::{Homography, Mapping};
use texmap::scan::{self, Target};
use texmap::{scene, Texture, Wrap, WrapMode};

fn kind(name: &str) -> FilterKind {
    name.parse().unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// A random opaque texture.
fn noise_texture(size: u32, wrap: Wrap) -> Texture {
    Texture::new(common::noise_image(size, size, 0x1234_5678), WrapMode::uniform(wrap))
}

/// The survey's TIME column (texel accesses per screen pixel) for the prefiltered methods,
/// measured with the probe on a minifying warp whose footprints lie inside the texture.
#[test]
fn texel_reads_per_lookup_match_the_survey_time_column() {
    let texture = noise_texture(256, Wrap::Clamp);
    // 4:1 minification (level 2 exactly) over the middle of the texture, slightly rotated so
    // fractional levels and offsets occur; the footprints stay well inside the texture.
    let mapping = Homography::from_rows([[3.9, 0.5, 40.0], [-0.4, 4.1, 40.0], [0.0, 0.0, 1.0]]).unwrap();
    let target = Target::new(40, 40);
    for (name, reads) in [
        ("point", 1),
        ("bilinear", 4),
        ("mip-point", 1),
        ("mip-bilinear", 4),
        ("trilinear", 8),
        ("ripmap", 16),
        ("sat", 4),
        ("sat-bilinear", 16),
        ("repeated-2", 9),
        ("repeated-3", 16),
    ] {
        let filter = kind(name).build(&texture).unwrap();
        let (_, probe) = scan::warp_counted(&filter, &mapping, &target).unwrap();
        assert_eq!(probe.lookups, 1600, "{name}");
        assert_eq!(probe.max_texel_reads, reads, "{name}: max reads per lookup");
        assert_eq!(probe.texel_reads, reads * probe.lookups, "{name}: every lookup reads {reads}");
    }
}

/// The survey's MEMORY column: 4/3 for pyramids, about 4 for the rip-map, 2–4 for the
/// summed-area table, 2–6 for order-2 repeated integration (relative to the texture).
#[test]
fn structure_memory_matches_the_survey_memory_column() {
    let texture = noise_texture(512, Wrap::Repeat);
    const WIDE: f64 = 22_740.0 / (512.0 * 512.0);
    // `ewa-mip` also holds each level's rows' starts: `H + 131` four-byte entries a level of
    // height `H`, 2 333 for the ten levels of a 512² texture (of 16-byte texels).
    const STARTS: f64 = 4.0 * 2_333.0 / (16.0 * 512.0 * 512.0);
    // And the seam strips of its largest levels wider than 64 texels within a seventh of
    // level 0 (37 449 texels): not levels 0 and 1 (128 · 640 and 128 · 384 texels), level 2
    // (128 · 256).
    const SEAMS: f64 = 128.0 * 256.0 / (512.0 * 512.0);
    for (name, lo, hi) in [
        ("point", 1.0, 1.0),
        ("trilinear", 1.33, 1.3334),
        ("mip-point", 1.33, 1.3334),
        ("ripmap", 3.9, 4.0),
        ("sat", 2.0, 4.0),
        ("sat-bilinear", 2.0, 4.0),
        ("repeated-2", 2.0, 6.0),
        // The direct methods read the texture itself (supersample) or, for their texel budget,
        // a pyramid; the EWA family and feline read the pyramid.
        ("supersample", 1.0, 1.0),
        ("catmull", 1.33, 1.3334),
        // `ewa` and `ewa-mip` also widen the rows of the levels at most 64 texels wide by 64
        // texels either side: (H + 1)(W + 128) texels each, 22 740 for a 512² texture (0.5%
        // of a 2048² one).
        ("ewa", 1.33, 1.3334 + WIDE),
        ("ewa-mip", 1.33 + WIDE + STARTS + SEAMS, 1.3334 + WIDE + STARTS + SEAMS),
        ("feline", 1.33, 1.3334),
        ("stochastic", 1.33, 1.3334),
    ] {
        let filter = kind(name).build(&texture).unwrap();
        let ratio = filter.structure_bytes() as f64 / texture.image().memory_bytes() as f64;
        assert!((lo..=hi).contains(&ratio), "{name}: memory ratio {ratio:.4} outside [{lo}, {hi}]");
    }
}

#[test]
fn prefiltering_reduces_aliasing_and_rectangles_blur_less_than_trilinear() {
    let scene = scene::figure5(256, 192).unwrap();
    let reference = common::supersampled_reference(&scene);
    let target = Target::new(scene.width, scene.height).with_border(scene.texture.wrap().border);
    let render = |name: &str| {
        let filter = kind(name).build(&scene.texture).unwrap();
        scan::warp(&filter, &scene.mapping, &target).unwrap()
    };
    // The horizon is at row 24; the distant half is rows 25..96.
    let distant = 25..96;
    let error = |name: &str| common::rms_rows(&render(name), &reference, distant.clone());
    let aliased = error("point").min(error("bilinear"));
    let prefiltered = [
        "mip-point",
        "mip-bilinear",
        "trilinear",
        "ripmap",
        "sat",
        "sat-bilinear",
        "repeated-2",
        "repeated-3",
        "glassner",
        "catmull",
        "blinn-newell",
        "feibush",
        "gangnet",
        "ewa",
        "ewa-mip",
        "feline",
    ];
    let errors: Vec<(&str, f64)> = prefiltered.iter().map(|&name| (name, error(name))).collect();
    for (name, e) in &errors {
        eprintln!("{name}: distant-half RMS error {e:.4} (point/bilinear best {aliased:.4})");
    }
    for (name, e) in errors {
        assert!(e < 0.8 * aliased, "{name}: {e:.4} is not clearly below the aliasing filters' {aliased:.4}");
    }
    // Rows where the footprint is strongly anisotropic but the checks are still partly
    // resolved vertically (dv/dy of 4..16 texels per pixel at these rows): squares blur the
    // resolved direction away, rectangles keep it.
    let fp_rows: Vec<u32> = (25..192)
        .filter(|&y| {
            let fp = scene.mapping.footprint(128.5, f64::from(y) + 0.5).unwrap();
            (4.0..16.0).contains(&fp.dv_dy.abs())
        })
        .collect();
    let band = fp_rows[0]..fp_rows[fp_rows.len() - 1] + 1;
    let band_error = |name: &str| common::rms_rows(&render(name), &reference, band.clone());
    let tri = band_error("trilinear");
    let errors: Vec<(&str, f64)> = [
        "sat",
        "sat-bilinear",
        "ripmap",
        "repeated-2",
        "glassner",
        "mip-bilinear",
        "ewa",
        "ewa-mip",
        "feline",
    ]
    .iter()
    .map(|&name| (name, band_error(name)))
    .collect();
    for (name, e) in &errors {
        eprintln!("{name}: anisotropic band {band:?} RMS error {e:.4} (trilinear {tri:.4})");
    }
    // The rectangles and the ellipses; the others are printed for the record (mip-bilinear is
    // a square too, repeated-2 and glassner trade sharpness for their kernels).
    let asserted = ["sat", "sat-bilinear", "ripmap", "ewa", "ewa-mip", "feline"];
    for (name, e) in errors.into_iter().filter(|(name, _)| asserted.contains(name)) {
        assert!(e < 0.9 * tri, "{name}: {e:.4} does not blur clearly less than trilinear's {tri:.4}");
    }
}

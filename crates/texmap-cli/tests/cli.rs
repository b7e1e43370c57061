//! The `texmap` binary: happy paths, conventions, and every kind of bad input (a one-line
//! error naming the argument, exit status 2, nothing written).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use glam::Vec4;
use texmap::io::{self, ColorEncoding, SampleDepth, WriteOptions};
use texmap::Image;

fn texmap(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_texmap")).args(args).output().expect("texmap runs")
}

/// A small sRGB-coded RGBA PNG with distinct texels.
fn write_input(dir: &Path, name: &str, width: u32, height: u32) -> PathBuf {
    let img = Image::from_fn(width, height, |i, j| {
        Vec4::new((i % 7) as f32 / 6.0, (j % 5) as f32 / 4.0, ((i + j) % 3) as f32 / 2.0, 1.0)
    })
    .unwrap();
    let path = dir.join(name);
    io::write_image(
        &path,
        &img,
        &WriteOptions { channels: 4, depth: Some(SampleDepth::U8), encoding: ColorEncoding::Linear },
    )
    .unwrap();
    path
}

fn read(path: &Path) -> Image {
    io::read_image(path, ColorEncoding::Linear).unwrap().0
}

/// Asserts a failed run: status 2, one stderr line naming `needle`, `out` not written.
fn assert_refused(out: &Output, needle: &str, written: &Path) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {stderr}");
    assert!(stderr.contains(needle), "expected {needle:?} in: {stderr}");
    assert!(!stderr.contains("panicked") && !stderr.contains("RUST_BACKTRACE"), "{stderr}");
    assert!(!written.exists(), "{} must not be written", written.display());
}

#[test]
fn identity_warps_reproduce_the_input() {
    let dir = tempfile::tempdir().unwrap();
    let input = write_input(dir.path(), "in.png", 40, 30);
    let want = read(&input);
    // -I is the same projective map as I (OpenCV ignores the sign of w; texmap orients it).
    let maps = [
        ["--quad", "0,0 40,0 40,30 0,30"],
        ["--homography", "1,0,0,0,1,0,0,0,1"],
        ["--homography", "-1,0,0,0,-1,0,0,0,-1"],
    ];
    for (n, map) in maps.iter().enumerate() {
        for filter in ["point", "bilinear"] {
            let output = dir.path().join(format!("out{n}{filter}.png"));
            let out = texmap(&[
                "warp",
                input.to_str().unwrap(),
                output.to_str().unwrap(),
                map[0],
                map[1],
                "--filter",
                filter,
            ]);
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
            // sRGB decode, exact identity warp, sRGB encode: the 8-bit values come back.
            assert_eq!(read(&output), want, "{map:?} {filter}");
        }
    }
}

#[test]
fn homography_follows_opencv_conventions() {
    // OpenCV: dst(x, y) = src(H^-1 (x, y)) with pixel centres at integers. A translation by
    // (2, 3) moves texel (i, j) to pixel (i + 2, j + 3) exactly.
    let dir = tempfile::tempdir().unwrap();
    let input = write_input(dir.path(), "in.png", 20, 16);
    let output = dir.path().join("out.png");
    let out = texmap(&[
        "warp",
        input.to_str().unwrap(),
        output.to_str().unwrap(),
        "--homography",
        "1,0,2, 0,1,3, 0,0,1",
        "--filter",
        "bilinear",
        "--size",
        "24x20",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (src, dst) = (read(&input), read(&output));
    assert_eq!((dst.width(), dst.height()), (24, 20));
    for j in 0..16 {
        for i in 0..20 {
            assert_eq!(dst.get(i + 2, j + 3), src.get(i, j), "texel ({i},{j})");
        }
    }
    // Outside the moved image: the default border, transparent black.
    assert_eq!(dst.get(0, 0), Vec4::ZERO);
    // A non-singular matrix whose w vanishes at the input's centre (but not on most of it)
    // is accepted, as OpenCV accepts it.
    let output3 = dir.path().join("horizon.png");
    let out = texmap(&[
        "warp",
        input.to_str().unwrap(),
        output3.to_str().unwrap(),
        "--homography",
        "1,0,0,0,1,0,-0.1,0,1",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // A scaling about the origin by 2 in OpenCV's convention maps pixel centre 0 to 0:
    // output pixel (2k) samples input (k) exactly, so point and bilinear agree there.
    let output2 = dir.path().join("scaled.png");
    let out = texmap(&[
        "warp",
        input.to_str().unwrap(),
        output2.to_str().unwrap(),
        "--homography",
        "2,0,0,0,2,0,0,0,1",
        "--size",
        "40x32",
        "--filter",
        "bilinear",
    ]);
    assert!(out.status.success());
    let scaled = read(&output2);
    for j in 0..16 {
        for i in 0..20 {
            assert_eq!(scaled.get(2 * i, 2 * j), src.get(i, j), "texel ({i},{j})");
        }
    }
}

#[test]
fn quad_warps_to_the_requested_size_and_format() {
    let dir = tempfile::tempdir().unwrap();
    let input = write_input(dir.path(), "in.png", 64, 48);
    for ext in ["png", "tif", "exr", "jpg", "hdr"] {
        let output = dir.path().join(format!("out.{ext}"));
        let out = texmap(&[
            "warp",
            input.to_str().unwrap(),
            output.to_str().unwrap(),
            "--quad",
            "10,5 90,12 95,70 3,60",
            "--size",
            "100x80",
            "--wrap",
            "repeat,clamp",
            "--border",
            "1,0,0,1",
        ]);
        assert!(out.status.success(), "{ext}: {}", String::from_utf8_lossy(&out.stderr));
        let img = io::read_image(&output, ColorEncoding::Srgb).unwrap().0;
        assert_eq!((img.width(), img.height()), (100, 80), "{ext}");
    }
}

#[test]
fn filters_lists_every_registered_filter() {
    let out = texmap(&["filters"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for kind in texmap::filter::REGISTRY {
        assert!(text.lines().any(|l| l.starts_with(kind.name())), "{kind} missing from:\n{text}");
    }
}

#[test]
fn the_default_filter_is_ewa_mip_and_options_reach_the_filter() {
    let dir = tempfile::tempdir().unwrap();
    let input = write_input(dir.path(), "in.png", 64, 64);
    let inp = input.to_str().unwrap();
    // A strong perspective squeeze, so the anisotropy clamp matters.
    let quad = ["--quad", "20,0 44,0 64,64 0,64", "--size", "64x64"];
    let run = |name: &str, extra: &[&str]| {
        let output = dir.path().join(name);
        let mut args = vec!["warp", inp, output.to_str().unwrap()];
        args.extend_from_slice(&quad);
        args.extend_from_slice(extra);
        let out = texmap(&args);
        assert!(out.status.success(), "{extra:?}: {}", String::from_utf8_lossy(&out.stderr));
        std::fs::read(&output).unwrap()
    };
    let default = run("default.png", &[]);
    assert_eq!(default, run("ewa.png", &["--filter", "ewa-mip"]), "the default is ewa-mip");
    assert_ne!(default, run("trilinear.png", &["--filter", "trilinear"]));
    assert_ne!(
        default,
        run("aniso1.png", &["--option", "max-anisotropy=1"]),
        "the option reaches the filter"
    );
    assert_eq!(default, run("aniso16.png", &["-o", "max-anisotropy=16"]), "16 is the default clamp");
}

#[test]
fn compare_quick_writes_sheets_report_and_plot_and_reuses_its_references() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("cmp");
    let out = texmap(&["compare", "--quick", "--out", out_dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let table = std::fs::read_to_string(out_dir.join("report.md")).unwrap();
    for kind in texmap::filter::REGISTRY {
        assert!(table.contains(&format!("| {kind} |")), "{kind} missing from:\n{table}");
    }
    assert!(table.contains("The survey's prefiltering table"), "{table}");
    for name in texmap::scene::NAMES {
        assert!(table.contains(&format!("## Scene `{name}`")), "{name} missing");
        let sheet = read(&out_dir.join(format!("{name}.png")));
        assert!(sheet.width() >= 4 * 64 && sheet.height() >= 192, "{name}");
    }
    let plot = read(&out_dir.join("quality_vs_cost.png"));
    assert!(plot.width() >= 1000);
    // report.json is valid JSON with every filter of every scene (parsed by Python's json).
    let json = out_dir.join("report.json");
    let check = Command::new("python3")
        .args([
            "-c",
            "import json, sys; r = json.load(open(sys.argv[1])); \
             assert len(r['scenes']) == 5 and all(len(s['filters']) == int(sys.argv[2]) for s in r['scenes'])",
            json.to_str().unwrap(),
            &texmap::filter::REGISTRY.len().to_string(),
        ])
        .output()
        .expect("python3 runs");
    assert!(check.status.success(), "{}", String::from_utf8_lossy(&check.stderr));
    assert!(table.matches("sampled in").count() == 5, "first run samples every reference");
    // A second run loads the references from the cache in OUT/cache.
    let again = texmap(&["compare", "--quick", "--filters", "trilinear", "--out", out_dir.to_str().unwrap()]);
    assert!(again.status.success(), "{}", String::from_utf8_lossy(&again.stderr));
    let table = std::fs::read_to_string(out_dir.join("report.md")).unwrap();
    assert_eq!(table.matches("loaded from the cache").count(), 5, "{table}");
}

#[test]
fn reference_writes_the_ground_truth() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ref.exr");
    let out = texmap(&["reference", path.to_str().unwrap(), "--scene", "magnify", "--size", "64x48"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let image = read(&path);
    assert_eq!((image.width(), image.height()), (64, 48));
    assert!(image.texels().iter().all(|t| t.is_finite() && t.w > 0.99));
}

#[test]
fn bad_input_is_refused_with_a_clear_error_and_nothing_written() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let input = write_input(d, "in.png", 16, 16);
    let inp = input.to_str().unwrap();
    let out_path = d.join("out.png");
    let outp = out_path.to_str().unwrap();
    let corrupt = d.join("corrupt.png");
    std::fs::write(&corrupt, b"\x89PNG\r\n\x1a\nthis is not a png").unwrap();
    let truncated = d.join("truncated.png");
    std::fs::write(&truncated, &std::fs::read(&input).unwrap()[..60]).unwrap();
    let unknown = d.join("in.xyz");
    std::fs::copy(&input, &unknown).unwrap();
    let q = "0,0 16,0 16,16 0,16";
    let out_xyz = d.join("out.xyz");
    let cmp_dir = d.join("cmp");

    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["warp", "/no/such/file.png", outp, "--quad", q], "/no/such/file.png"),
        (vec!["warp", corrupt.to_str().unwrap(), outp, "--quad", q], "corrupt.png"),
        (vec!["warp", truncated.to_str().unwrap(), outp, "--quad", q], "truncated.png"),
        (vec!["warp", unknown.to_str().unwrap(), outp, "--quad", q], "in.xyz"),
        (vec!["warp", inp, out_xyz.to_str().unwrap(), "--quad", q], "out.xyz"),
        (vec!["warp", inp, outp, "--homography", "1,2,3,2,4,6,0,0,1"], "--homography"),
        (vec!["warp", inp, outp, "--homography", "0,0,0,0,0,0,0,0,0"], "--homography"),
        (vec!["warp", inp, outp, "--homography", "1,0,0,0,inf,0,0,0,1"], "--homography"),
        (vec!["warp", inp, outp, "--homography", "1,0,0,0,1,0,0,0"], "--homography"),
        (vec!["warp", inp, outp, "--quad", "0,0 8,8 16,16 0,16"], "--quad"),
        (vec!["warp", inp, outp, "--quad", "0,0 16,16 16,0 0,16"], "--quad"),
        (vec!["warp", inp, outp, "--quad", "0,0 16,0 16,16"], "--quad"),
        (vec!["warp", inp, outp, "--quad", "0,0 16,0 16,x 0,16"], "--quad"),
        (vec!["warp", inp, outp, "--quad", q, "--size", "0x10"], "--size"),
        (vec!["warp", inp, outp, "--quad", q, "--size", "10x65536"], "--size"),
        (vec!["warp", inp, outp, "--quad", q, "--size", "ten"], "--size"),
        (vec!["warp", inp, outp, "--quad", q, "--filter", "magic"], "point"),
        (vec!["warp", inp, outp, "--quad", q, "--option", "no-such=1"], "--option"),
        (vec!["warp", inp, outp, "--quad", q, "--option", "max-anisotropy"], "KEY=VALUE"),
        (vec!["warp", inp, outp, "--quad", q, "--option", "max-anisotropy=lots"], "max-anisotropy"),
        (vec!["warp", inp, outp, "--quad", q, "--option", "max-anisotropy=0.5"], "max_anisotropy"),
        (vec!["warp", inp, outp, "--quad", q, "--filter", "ewa", "-o", "max-texels=0"], "max-texels"),
        (vec!["warp", inp, outp, "--quad", q, "--wrap", "tile"], "--wrap"),
        (vec!["warp", inp, outp, "--quad", q, "--border", "1,0"], "--border"),
        (vec!["warp", inp, outp], "--quad"),
        (vec!["compare", "--size", "0x0", "--out", cmp_dir.to_str().unwrap()], "--size"),
        (vec!["compare", "--scenes", "figure5,nope", "--out", cmp_dir.to_str().unwrap()], "scene"),
        (
            vec!["compare", "--samples-per-texel", "0", "--out", cmp_dir.to_str().unwrap()],
            "samples_per_texel",
        ),
        (vec!["compare", "--texture", "/no/such.png", "--out", cmp_dir.to_str().unwrap()], "/no/such.png"),
        (vec!["reference", outp, "--scene", "nope"], "scene"),
        (vec!["reference", outp, "--pixel-filter", "tent"], "--pixel-filter"),
        (vec!["reference", outp, "--max-samples", "0"], "max_samples"),
        (vec!["reference", out_xyz.to_str().unwrap()], "out.xyz"),
    ];
    for (args, needle) in cases {
        let out = texmap(&args);
        assert_refused(&out, needle, &out_path);
        assert!(!d.join("out.xyz").exists() && !d.join("cmp").exists(), "{args:?}");
    }
    // A warp that would need 65535² pixels of memory is refused up front, not attempted.
    let out = texmap(&["warp", inp, outp, "--quad", q, "--size", "65535x65535"]);
    assert_refused(&out, "size", &out_path);
}

#[test]
fn an_existing_output_survives_a_failed_run() {
    let dir = tempfile::tempdir().unwrap();
    let input = write_input(dir.path(), "in.png", 8, 8);
    let output = dir.path().join("keep.png");
    std::fs::write(&output, b"precious").unwrap();
    let out =
        texmap(&["warp", input.to_str().unwrap(), output.to_str().unwrap(), "--quad", "0,0 1,1 2,2 3,3"]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(std::fs::read(&output).unwrap(), b"precious");
}

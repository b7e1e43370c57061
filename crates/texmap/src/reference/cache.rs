//! References cached on disk, keyed by everything they depend on, so a second `texmap compare`
//! does not sample them again.
//!
//! The key is a 64-bit FNV-1a hash of: a format version, the scene's name, screen size and
//! mapping (f64 bits), its texture's size, wrap modes, border and every texel (f32 bits), and
//! the [`ReferenceOptions`]. A file `reference-<key>.bin` holds a header line, the sizes, the
//! sample statistics, both images in f32 and a trailing checksum; a file that does not match
//! its key or checksum (truncated, corrupt, another version) is recomputed and replaced, never
//! trusted. Files are written to a temporary name and renamed, so a crash leaves no
//! half-written reference.

use std::fs;
use std::path::{Path, PathBuf};

use glam::Vec4;

use crate::error::{Error, Result};
use crate::reference::{render, Bilinear, ReferenceOptions, References};
use crate::scene::Scene;
use crate::texture::{Image, Wrap};

/// Bumped whenever the sampler's output changes for the same inputs.
const VERSION: u32 = 2;

/// The header line that opens every cache file.
const MAGIC: &[u8] = b"texmap reference v1\n";

/// FNV-1a over 32-bit words (fast enough for a 2048² texture: 16 M words).
#[derive(Clone, Copy, Debug)]
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    fn word(&mut self, w: u32) {
        self.0 = (self.0 ^ u64::from(w)).wrapping_mul(0x0000_0100_0000_01b3);
    }

    fn u64(&mut self, w: u64) {
        self.word(w as u32);
        self.word((w >> 32) as u32);
    }

    fn bytes(&mut self, b: &[u8]) {
        self.word(b.len() as u32);
        for &c in b {
            self.word(u32::from(c));
        }
    }

    fn rgba(&mut self, c: Vec4) {
        for x in c.to_array() {
            self.word(x.to_bits());
        }
    }
}

/// The cache key of `scene`'s references under `options`.
pub fn key(scene: &Scene, options: &ReferenceOptions) -> u64 {
    let mut h = Fnv::new();
    h.word(VERSION);
    h.bytes(scene.name.as_bytes());
    h.word(scene.width);
    h.word(scene.height);
    for row in scene.mapping.rows() {
        for x in row {
            h.u64(x.to_bits());
        }
    }
    let texture = &scene.texture;
    h.word(texture.width());
    h.word(texture.height());
    let wrap = texture.wrap();
    for w in [wrap.s, wrap.t] {
        h.word(Wrap::ALL.iter().position(|&m| m == w).unwrap_or(usize::MAX) as u32);
    }
    h.rgba(wrap.border);
    for &t in texture.image().texels() {
        h.rgba(t);
    }
    h.u64(options.samples_per_texel.to_bits());
    h.word(options.min_side);
    h.word(options.max_samples);
    h.u64(options.seed);
    h.0
}

/// The path of the cache file for `key` in `dir`.
pub fn path(dir: &Path, key: u64) -> PathBuf {
    dir.join(format!("reference-{key:016x}.bin"))
}

/// `scene`'s references: from `dir` when a valid file for them is there, else sampled (see
/// [`render`]) and, when `dir` is given, stored there. Returns whether they came from the
/// cache. `progress` is told the rows sampled.
///
/// # Errors
/// As [`render`]; [`Error::Write`] for a cache directory that cannot be created or written (a file that cannot be read is a miss, not an error).
pub fn cached(
    scene: &Scene,
    options: &ReferenceOptions,
    dir: Option<&Path>,
    progress: &(dyn Fn(u32) + Sync),
) -> Result<(References, bool)> {
    let key = key(scene, options);
    if let Some(dir) = dir {
        if let Some(refs) = load(&path(dir, key), key, scene.width, scene.height) {
            return Ok((refs, true));
        }
    }
    let border = scene.texture.wrap().border;
    let source = Bilinear::new(&scene.texture);
    let refs = render(&source, &scene.mapping, scene.width, scene.height, border, options, progress)?;
    if let Some(dir) = dir {
        store(dir, key, &refs)?;
    }
    Ok((refs, false))
}

/// Write `refs` under `key` in `dir` (created if missing), atomically.
///
/// # Errors
/// An error naming the directory or file when it cannot be written.
pub fn store(dir: &Path, key: u64, refs: &References) -> Result<()> {
    fs::create_dir_all(dir).map_err(|e| io_error(dir, &e))?;
    let mut data = Vec::with_capacity(64 + refs.box_filter.texels().len() * 32);
    data.extend_from_slice(MAGIC);
    data.extend_from_slice(&key.to_le_bytes());
    data.extend_from_slice(&refs.box_filter.width().to_le_bytes());
    data.extend_from_slice(&refs.box_filter.height().to_le_bytes());
    data.extend_from_slice(&refs.samples_mean.to_le_bytes());
    data.extend_from_slice(&refs.samples_max.to_le_bytes());
    for image in [&refs.box_filter, &refs.gaussian] {
        for t in image.texels() {
            for x in t.to_array() {
                data.extend_from_slice(&x.to_le_bytes());
            }
        }
    }
    let sum = checksum(&data);
    data.extend_from_slice(&sum.to_le_bytes());
    let target = path(dir, key);
    let temporary = target.with_extension(format!("tmp{}", std::process::id()));
    fs::write(&temporary, &data).map_err(|e| io_error(&temporary, &e))?;
    fs::rename(&temporary, &target).map_err(|e| {
        let _ = fs::remove_file(&temporary);
        io_error(&target, &e)
    })
}

/// The references in `file` if it is a valid cache file for `key` and a `width × height` screen.
pub fn load(file: &Path, key: u64, width: u32, height: u32) -> Option<References> {
    let data = fs::read(file).ok()?;
    let body_len = data.len().checked_sub(8)?;
    let (body, tail) = data.split_at(body_len);
    if u64::from_le_bytes(tail.try_into().ok()?) != checksum(body) {
        return None;
    }
    let mut r = Reader { data: body.strip_prefix(MAGIC)? };
    if r.u64()? != key || r.u32()? != width || r.u32()? != height {
        return None;
    }
    let samples_mean = f64::from_bits(r.u64()?);
    let samples_max = r.u32()?;
    let n = width as usize * height as usize;
    let mut image = || -> Option<Image> {
        let texels = (0..n)
            .map(|_| Some(Vec4::new(r.f32()?, r.f32()?, r.f32()?, r.f32()?)))
            .collect::<Option<Vec<_>>>()?;
        Image::from_texels(width, height, texels).ok()
    };
    let box_filter = image()?;
    let gaussian = image()?;
    r.data.is_empty().then_some(References { box_filter, gaussian, samples_mean, samples_max })
}

/// FNV-1a over the bytes, 8 at a time.
fn checksum(data: &[u8]) -> u64 {
    let mut h = Fnv::new();
    let chunks = data.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        h.u64(u64::from_le_bytes(c.try_into().expect("8 bytes")));
    }
    h.bytes(rest);
    h.0
}

struct Reader<'a> {
    data: &'a [u8],
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Option<[u8; N]> {
        let (head, rest) = self.data.split_first_chunk::<N>()?;
        self.data = rest;
        Some(*head)
    }
    fn u32(&mut self) -> Option<u32> {
        self.take::<4>().map(u32::from_le_bytes)
    }
    fn u64(&mut self) -> Option<u64> {
        self.take::<8>().map(u64::from_le_bytes)
    }
    fn f32(&mut self) -> Option<f32> {
        self.take::<4>().map(f32::from_le_bytes)
    }
}

fn io_error(path: &Path, e: &std::io::Error) -> Error {
    Error::Write { path: path.to_path_buf(), reason: format!("reference cache: {e}") }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> References {
        let a = Image::from_fn(3, 2, |i, j| Vec4::new(i as f32, j as f32, 0.5, 1.0)).unwrap();
        let b = Image::from_fn(3, 2, |i, j| Vec4::new(j as f32, i as f32, 0.25, 1.0)).unwrap();
        References { box_filter: a, gaussian: b, samples_mean: 12.5, samples_max: 99 }
    }

    #[test]
    fn stored_references_load_back_and_corrupt_files_are_misses() {
        let dir = tempfile::tempdir().unwrap();
        let refs = tiny();
        store(dir.path(), 42, &refs).unwrap();
        let file = path(dir.path(), 42);
        let back = load(&file, 42, 3, 2).unwrap();
        assert_eq!(back.box_filter.texels(), refs.box_filter.texels());
        assert_eq!(back.gaussian.texels(), refs.gaussian.texels());
        assert_eq!((back.samples_mean, back.samples_max), (12.5, 99));
        // Another key or size: a miss.
        assert!(load(&file, 43, 3, 2).is_none());
        assert!(load(&file, 42, 2, 3).is_none());
        // One flipped byte, a truncation, garbage: misses, never a panic.
        let mut bytes = fs::read(&file).unwrap();
        bytes[40] ^= 1;
        fs::write(&file, &bytes).unwrap();
        assert!(load(&file, 42, 3, 2).is_none());
        fs::write(&file, &bytes[..bytes.len() / 2]).unwrap();
        assert!(load(&file, 42, 3, 2).is_none());
        fs::write(&file, b"x").unwrap();
        assert!(load(&file, 42, 3, 2).is_none());
        assert!(load(&dir.path().join("missing"), 42, 3, 2).is_none());
        // No temporary files left behind.
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn the_key_changes_with_the_scene_and_the_options() {
        let a = crate::scene::figure5(32, 24).unwrap();
        let o = ReferenceOptions::default();
        assert_eq!(key(&a, &o), key(&a, &o));
        assert_ne!(key(&a, &o), key(&crate::scene::figure5(32, 25).unwrap(), &o));
        assert_ne!(key(&a, &o), key(&a, &o.scaled(2.0)));
        let mut b = a.clone();
        let mut image = b.texture.image().clone();
        image.set(5, 5, Vec4::splat(0.5));
        b.texture = crate::texture::Texture::new(image, *a.texture.wrap());
        assert_ne!(key(&a, &o), key(&b, &o));
    }
}

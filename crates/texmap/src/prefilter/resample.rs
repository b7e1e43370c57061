//! Downsampling kernels shared by the image pyramid and the rip-map (survey, "Prefiltering";
//! ALGORITHMS.md §4): one coarser level from the one above it, one axis at a time.
//!
//! Conventions: destination texel `i` of an axis shrunk from `W` to `W'` texels covers the
//! source interval `[i·W/W', (i+1)·W/W')` (texel-edge units), so its centre is at
//! `(i + ½)·W/W'`: no half-texel shift for odd or non-power-of-two sizes. Source indices
//! outside the level go through the texture's wrap mode; [`Wrap::Border`] reads the border
//! colour. Values stay linear light with premultiplied alpha, as the texture holds them.

use std::f64::consts::PI;
use std::fmt;
use std::mem::MaybeUninit;
use std::str::FromStr;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::texture::{Image, Rgba, Texture, Wrap};

/// The kernel that makes each coarser level from the one above it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum PyramidKernel {
    /// The box over each destination texel's source interval, with exact area weights
    /// (Williams 1983). Halving an even size is the 2×2 average; an odd size `2n + 1` spreads
    /// each destination texel over 3 source texels with weights `(n−i, n, i+1)/(2n+1)`.
    /// Never reads outside the level, so the wrap mode does not matter. Preserves the mean
    /// exactly (up to rounding) and reproduces linear ramps exactly on even sizes; on odd sizes
    /// a ramp's texel can be off its centre by up to 1/8 of a source texel per halving,
    /// because the box treats each source texel as constant over the cells it cuts (the error
    /// does not drift across the image, as a naive 2×2 box's half-texel shift does).
    #[default]
    Box,
    /// Lanczos-3, `sinc(x)·sinc(x/3)` for `|x| < 3`, with `x` in destination texels (12 taps
    /// when halving), weights normalised to sum to one, wrap-aware at the borders. Sharper than
    /// the box; its negative lobes ring at hard edges, so negative results are clamped to 0
    /// (which can raise a level's mean slightly where the texture has hard edges).
    Lanczos3,
}

impl PyramidKernel {
    /// All kernels, in the order they are documented.
    pub const ALL: [PyramidKernel; 2] = [PyramidKernel::Box, PyramidKernel::Lanczos3];

    /// The lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            PyramidKernel::Box => "box",
            PyramidKernel::Lanczos3 => "lanczos3",
        }
    }
}

impl fmt::Display for PyramidKernel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for PyramidKernel {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        PyramidKernel::ALL.into_iter().find(|k| k.name() == s).ok_or_else(|| {
            Error::invalid("kernel", format!("unknown pyramid kernel {s:?}; valid kernels: box, lanczos3"))
        })
    }
}

/// The weights of a 1-D resampling from `src` to `dst` texels along one axis.
#[derive(Clone, Debug)]
struct Taps {
    /// Destination texel `k` reads `index[spans[k]..spans[k + 1]]` (resolved, in range).
    spans: Vec<usize>,
    index: Vec<u32>,
    weight: Vec<f32>,
    /// Weight of the border colour for each destination texel (non-zero only for
    /// [`Wrap::Border`] taps that fall outside the level).
    border: Vec<f32>,
    /// `src == 2·dst` with the box: every destination texel is the mean of two source texels.
    halving_box: bool,
}

impl Taps {
    fn new(kernel: PyramidKernel, src: u32, dst: u32, wrap: Wrap) -> Self {
        let mut taps = Taps {
            spans: Vec::with_capacity(dst as usize + 1),
            index: Vec::new(),
            weight: Vec::new(),
            border: Vec::with_capacity(dst as usize),
            halving_box: kernel == PyramidKernel::Box && src == 2 * dst,
        };
        taps.spans.push(0);
        let mut raw: Vec<(Option<u32>, f64)> = Vec::new();
        for i in 0..dst {
            raw.clear();
            match kernel {
                PyramidKernel::Box => box_weights(src, dst, i, &mut raw),
                PyramidKernel::Lanczos3 => lanczos_weights(src, dst, i, wrap, &mut raw),
            }
            let total: f64 = raw.iter().map(|&(_, w)| w).sum();
            let mut border = 0.0;
            for &(j, w) in &raw {
                let w = w / total;
                match j {
                    Some(j) => {
                        taps.index.push(j);
                        taps.weight.push(w as f32);
                    }
                    None => border += w,
                }
            }
            taps.border.push(border as f32);
            taps.spans.push(taps.index.len());
        }
        taps
    }

    /// The in-range taps and the border weight of destination texel `k`.
    #[inline]
    fn of(&self, k: usize) -> (&[u32], &[f32], f32) {
        let span = self.spans[k]..self.spans[k + 1];
        (&self.index[span.clone()], &self.weight[span], self.border[k])
    }
}

/// Exact area weights of destination texel `i` (`src` and `dst` in texels, `dst < src`).
///
/// In units of `1/dst` source texels the destination interval is `[i·src, (i+1)·src)` and
/// source texel `j` is `[j·dst, (j+1)·dst)`, so every overlap is an exact integer.
fn box_weights(src: u32, dst: u32, i: u32, out: &mut Vec<(Option<u32>, f64)>) {
    let (src, dst, i) = (u64::from(src), u64::from(dst), u64::from(i));
    let (lo, hi) = (i * src, (i + 1) * src);
    for j in lo / dst..hi.div_ceil(dst) {
        let overlap = hi.min((j + 1) * dst) - lo.max(j * dst);
        if overlap > 0 {
            out.push((Some(j as u32), overlap as f64 / src as f64));
        }
    }
}

/// Lanczos-3 weights (unnormalised) of destination texel `i`, source indices resolved
/// through `wrap` (`None` is the border colour).
fn lanczos_weights(src: u32, dst: u32, i: u32, wrap: Wrap, out: &mut Vec<(Option<u32>, f64)>) {
    const RADIUS: f64 = 3.0;
    let ratio = f64::from(src) / f64::from(dst);
    let centre = (f64::from(i) + 0.5) * ratio;
    let reach = RADIUS * ratio;
    let first = (centre - reach - 0.5).floor() as i64;
    let last = (centre + reach - 0.5).ceil() as i64;
    for j in first..=last {
        let x = (j as f64 + 0.5 - centre) / ratio;
        let w = lanczos3(x);
        if w != 0.0 {
            // `j` is within a few texel-widths of the level, far inside i32.
            out.push((wrap.resolve(j as i32, src), w));
        }
    }
}

/// `sinc(x)·sinc(x/3)` on `|x| < 3`, zero outside.
fn lanczos3(x: f64) -> f64 {
    if x == 0.0 {
        return 1.0;
    }
    if x.abs() >= 3.0 {
        return 0.0;
    }
    let px = PI * x;
    3.0 * px.sin() * (px / 3.0).sin() / (px * px)
}

/// `texture` resampled to `width × height` (each no larger than the texture's side) with
/// `kernel`: along u, then along v; an axis that keeps its size is copied.
///
/// Rows run in parallel; every texel is computed the same way whatever the thread count.
///
/// # Errors
/// [`Error::InvalidArgument`] naming `size` if a requested side is 0 or larger than the
/// texture's.
pub(crate) fn downsample(texture: &Texture, width: u32, height: u32, kernel: PyramidKernel) -> Result<Image> {
    let (src_w, src_h) = (texture.width(), texture.height());
    if width == 0 || height == 0 || width > src_w || height > src_h {
        return Err(Error::invalid("size", format!("cannot downsample {src_w}×{src_h} to {width}×{height}")));
    }
    let wrap = texture.wrap();
    let taps_u = (width != src_w).then(|| Taps::new(kernel, src_w, width, wrap.s));
    let taps_v = (height != src_h).then(|| Taps::new(kernel, src_h, height, wrap.t));
    let clamp = kernel == PyramidKernel::Lanczos3;
    let image = texture.image();
    let out = match (&taps_u, &taps_v) {
        (None, None) => copy(image)?,
        (Some(u), Some(v)) if u.halving_box && v.halving_box => halve_both(image)?,
        (Some(u), None) => pass_u(image, u, wrap.border, clamp)?,
        (None, Some(v)) => pass_v(image, v, wrap.border, clamp)?,
        (Some(u), Some(v)) => pass_v(&pass_u(image, u, wrap.border, false)?, v, wrap.border, clamp)?,
    };
    Ok(out)
}

/// A copy of `image`, rows copied in parallel.
pub(crate) fn copy(image: &Image) -> Result<Image> {
    par_image(image.width(), image.height(), |j, out| {
        for (o, t) in out.iter_mut().zip(image.row(j)) {
            o.write(*t);
        }
    })
}

/// The 2×2 box of an image with even sides (Williams' construction).
fn halve_both(image: &Image) -> Result<Image> {
    par_image(image.width() / 2, image.height() / 2, |j, out| {
        let (r0, r1) = (image.row(2 * j), image.row(2 * j + 1));
        for (o, (a, b)) in out.iter_mut().zip(r0.chunks_exact(2).zip(r1.chunks_exact(2))) {
            o.write(((a[0] + a[1]) + (b[0] + b[1])) * 0.25);
        }
    })
}

/// Resample every row along u.
fn pass_u(image: &Image, taps: &Taps, border: Rgba, clamp: bool) -> Result<Image> {
    let width = (taps.spans.len() - 1) as u32;
    par_image(width, image.height(), |j, out| {
        let row = image.row(j);
        if taps.halving_box {
            for (o, a) in out.iter_mut().zip(row.chunks_exact(2)) {
                o.write((a[0] + a[1]) * 0.5);
            }
            return;
        }
        for (k, o) in out.iter_mut().enumerate() {
            let (index, weight, border_weight) = taps.of(k);
            let mut acc = border * border_weight;
            for (&i, &w) in index.iter().zip(weight) {
                acc += row[i as usize] * w;
            }
            o.write(finish(acc, clamp));
        }
    })
}

/// Resample every column along v.
fn pass_v(image: &Image, taps: &Taps, border: Rgba, clamp: bool) -> Result<Image> {
    let height = (taps.spans.len() - 1) as u32;
    par_image(image.width(), height, |j, out| {
        let (index, weight, border_weight) = taps.of(j as usize);
        if taps.halving_box {
            let (r0, r1) = (image.row(2 * j), image.row(2 * j + 1));
            for (o, (a, b)) in out.iter_mut().zip(r0.iter().zip(r1)) {
                o.write((*a + *b) * 0.5);
            }
            return;
        }
        let rows: Vec<&[Rgba]> = index.iter().map(|&i| image.row(i)).collect();
        for (x, o) in out.iter_mut().enumerate() {
            let mut acc = border * border_weight;
            for (row, &w) in rows.iter().zip(weight) {
                acc += row[x] * w;
            }
            o.write(finish(acc, clamp));
        }
    })
}

/// Ringing of a kernel with negative lobes clamped when `clamp`: every channel to at least 0,
/// and alpha, which is coverage, to at most 1 (an opaque edge overshoots). Colour is not
/// clamped to alpha: premultiplied HDR colour may exceed it.
#[inline(always)]
fn finish(value: Rgba, clamp: bool) -> Rgba {
    if clamp {
        let v = value.max(Rgba::ZERO);
        v.with_w(v.w.min(1.0))
    } else {
        value
    }
}

/// A `width × height` image whose row `j` is written by `fill(j, row)`, rows in parallel.
///
/// `fill` must write every element of the row it is given.
fn par_image(width: u32, height: u32, fill: impl Fn(u32, &mut [MaybeUninit<Rgba>]) + Sync) -> Result<Image> {
    let n = crate::texture::check_size("size", width, height)?;
    let mut texels: Vec<Rgba> = Vec::with_capacity(n);
    // Written straight into uninitialised memory by the workers: no serial zero-fill pass.
    texels.spare_capacity_mut()[..n]
        .par_chunks_mut(width as usize)
        .enumerate()
        .for_each(|(j, row)| fill(j as u32, row));
    // SAFETY: the chunks cover all `n` slots and every `fill` above writes each slot of its
    // row (each loop zips the whole output row with a source of at least its length).
    unsafe { texels.set_len(n) };
    Image::from_texels(width, height, texels)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::WrapMode;
    use glam::Vec4;

    #[test]
    fn box_weights_of_odd_sizes_match_the_closed_form() {
        // ALGORITHMS.md §4: W = 2n + 1 → n, weights (n−i, n, i+1)/(2n+1) on 2i, 2i+1, 2i+2.
        for n in 1..20u32 {
            let taps = Taps::new(PyramidKernel::Box, 2 * n + 1, n, Wrap::Repeat);
            for i in 0..n {
                let (index, weight, border) = taps.of(i as usize);
                assert_eq!(index, [2 * i, 2 * i + 1, 2 * i + 2], "n {n} i {i}");
                let want = [n - i, n, i + 1].map(|k| k as f32 / (2 * n + 1) as f32);
                for (w, v) in weight.iter().zip(want) {
                    assert!((w - v).abs() <= f32::EPSILON, "n {n} i {i}: {weight:?} vs {want:?}");
                }
                assert_eq!(border, 0.0);
            }
        }
    }

    #[test]
    fn weights_sum_to_one_and_columns_receive_equal_shares() {
        for kernel in PyramidKernel::ALL {
            for wrap in Wrap::ALL {
                for (src, dst) in [(2, 1), (3, 1), (7, 3), (64, 32), (37, 18), (5, 2), (9, 4)] {
                    let taps = Taps::new(kernel, src, dst, wrap);
                    let mut received = vec![0f64; src as usize];
                    for k in 0..dst as usize {
                        let (index, weight, border) = taps.of(k);
                        let sum: f32 = weight.iter().sum::<f32>() + border;
                        assert!((sum - 1.0).abs() < 1e-6, "{kernel} {wrap} {src}->{dst} at {k}: {sum}");
                        for (&i, &w) in index.iter().zip(weight) {
                            received[i as usize] += f64::from(w);
                        }
                    }
                    // The box tiles the source: every source texel gives exactly dst/src of
                    // itself, which is what preserves the mean. (Lanczos only approximately.)
                    if kernel == PyramidKernel::Box {
                        for (i, r) in received.iter().enumerate() {
                            let want = f64::from(dst) / f64::from(src);
                            assert!((r - want).abs() < 1e-6, "{src}->{dst} texel {i}: {r} vs {want}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn lanczos_is_interpolating_and_has_radius_three() {
        assert_eq!(lanczos3(0.0), 1.0);
        for k in 1..3 {
            assert!(lanczos3(f64::from(k)).abs() < 1e-15);
        }
        assert_eq!(lanczos3(3.0), 0.0);
        assert!(lanczos3(1.5) < 0.0, "the first negative lobe");
        let taps = Taps::new(PyramidKernel::Lanczos3, 64, 32, Wrap::Clamp);
        let (index, _, _) = taps.of(16);
        assert_eq!(index.len(), 12, "halving reaches 6 source texels each side");
    }

    #[test]
    fn border_taps_read_the_border_colour() {
        let red = Vec4::new(1.0, 0.0, 0.0, 1.0);
        let img = Image::new(4, 4, Vec4::ZERO).unwrap();
        let tex = Texture::new(img, WrapMode::uniform(Wrap::Border).with_border(red));
        let out = downsample(&tex, 2, 2, PyramidKernel::Lanczos3).unwrap();
        // The kernel reaches past the edge, so some of the border colour comes in.
        assert!(out.texels().iter().all(|t| t.x > 0.0 && t.y == 0.0), "{:?}", out.texels());
        let boxed = downsample(&tex, 2, 2, PyramidKernel::Box).unwrap();
        assert!(boxed.texels().iter().all(|t| *t == Vec4::ZERO), "the box stays inside");
    }

    #[test]
    fn names_round_trip() {
        for k in PyramidKernel::ALL {
            assert_eq!(k.to_string().parse::<PyramidKernel>().unwrap(), k);
        }
        let err = "gauss".parse::<PyramidKernel>().unwrap_err().to_string();
        assert!(err.starts_with("kernel:") && err.contains("lanczos3"), "{err}");
    }
}

//! Building a [`super::RepeatedIntegral`]: quantization, then `n` prefix sums along each row
//! and `n` along each column, in parallel.

use std::mem::MaybeUninit;
use std::sync::atomic::{AtomicUsize, Ordering};

use glam::Vec4;
use rayon::prelude::*;

use super::axis::MAX_ORDER;
use super::Entry;
use crate::error::{Error, Result};
use crate::prefilter::Progress;
use crate::texture::{Image, Rgba, Texture, Wrap};

/// The entries of the order-`n` table of `image` (see [`super::RepeatedIntegral`] for the layout):
/// rows integrated along u in parallel, then bands of columns along v in parallel, reporting to
/// `progress`.
///
/// # Errors
/// [`Error::InvalidArgument`] naming `texture` when the table cannot be allocated.
pub(super) fn integrate(
    image: &Image,
    quant: &Quantizer,
    n: usize,
    stride: usize,
    progress: Progress<'_>,
) -> Result<Vec<Entry>> {
    let height = image.height() as usize;
    let rows = height + 1 + n + 2;
    let len = stride * rows;
    // Allocate up front, refusing (not aborting) when memory is short.
    let mut entries: Vec<Entry> = Vec::new();
    entries.try_reserve_exact(len).map_err(|_| {
        Error::invalid(
            "texture",
            format!(
                "an order-{n} table for {}×{height} texels needs {} MiB, which cannot be allocated",
                image.width(),
                (len * std::mem::size_of::<Entry>()) >> 20
            ),
        )
    })?;
    let bands = stride.div_ceil(BAND);
    let work = Work::new(height + bands, progress);

    // Rows: integrate each texture row along u, writing its table columns and layer columns.
    let spare = &mut entries.spare_capacity_mut()[..len];
    let (texture_rows, rest) = spare.split_at_mut(height * stride);
    texture_rows.par_chunks_mut(stride).enumerate().for_each(|(j, out)| {
        match n {
            1 => integrate_row::<1>(image.row(j as u32), quant, out),
            2 => integrate_row::<2>(image.row(j as u32), quant, out),
            3 => integrate_row::<3>(image.row(j as u32), quant, out),
            _ => integrate_row::<4>(image.row(j as u32), quant, out),
        }
        work.done(1);
    });
    for slot in rest {
        slot.write(Entry::default());
    }
    // SAFETY: the capacity is at least `len` (reserved above); the first `height` rows were
    // written by `integrate_row` (every slot) and the remaining rows just above, so all `len`
    // entries are initialised.
    unsafe { entries.set_len(len) };

    // Columns: integrate every column (table and layer columns alike) along v, in bands of
    // adjacent columns so each row visit reads a contiguous run.
    let mut band_rows: Vec<Vec<&mut [Entry]>> = (0..bands).map(|_| Vec::with_capacity(rows)).collect();
    for row in entries.chunks_mut(stride) {
        for (band, run) in band_rows.iter_mut().zip(row.chunks_mut(BAND)) {
            band.push(run);
        }
    }
    band_rows.into_par_iter().for_each(|mut band| {
        match n {
            1 => integrate_columns::<1>(&mut band, height),
            2 => integrate_columns::<2>(&mut band, height),
            3 => integrate_columns::<3>(&mut band, height),
            _ => integrate_columns::<4>(&mut band, height),
        }
        work.done(1);
    });
    progress(1.0);
    Ok(entries)
}

/// Columns per band in the column pass: 32 entries, 2 KiB of each row per visit.
const BAND: usize = 32;

/// Per-channel fixed point: `q = round((f − offset)/step)`.
pub(super) struct Quantizer {
    pub(super) offset: [f64; 4],
    pub(super) step: [f64; 4],
    inverse: [f64; 4],
}

impl Quantizer {
    /// The offsets and power-of-two steps for `texture`, `bits` bits of fixed point (see
    /// [`super::RepeatedIntegral`]).
    pub(super) fn for_texture(texture: &Texture, bits: u32) -> Result<Quantizer> {
        let texels = texture.image().texels();
        // One pass for the range and finiteness: `0·t` is 0 for finite texels, NaN otherwise.
        let empty = (Vec4::INFINITY, Vec4::NEG_INFINITY, Vec4::ZERO);
        let (lo, hi, nan) = texels
            .par_chunks(4096)
            .map(|chunk| chunk.iter().fold(empty, |(lo, hi, nan), &t| (lo.min(t), hi.max(t), nan + t * 0.0)))
            .reduce(|| empty, |a, b| (a.0.min(b.0), a.1.max(b.1), a.2 + b.2));
        if nan != Vec4::ZERO {
            let k = texels.iter().position(|t| !t.is_finite()).unwrap_or(0);
            let w = texture.width() as usize;
            return Err(Error::invalid(
                "texture",
                format!("texel ({}, {}) is {}, not finite", k % w, k / w, texels[k]),
            ));
        }
        let wrap = texture.wrap();
        let border = wrap.s == Wrap::Border || wrap.t == Wrap::Border;
        if border && !wrap.border.is_finite() {
            return Err(Error::invalid("border", format!("the border colour {} is not finite", wrap.border)));
        }
        let mut q = Quantizer { offset: [0.0; 4], step: [1.0; 4], inverse: [1.0; 4] };
        for c in 0..4 {
            let (lo, hi) = (f64::from(lo[c]), f64::from(hi[c]));
            // From f32 values, so the mid-range is exact in f64 and the deviations are exact or
            // rounded at 2^-53 of themselves, at or below the fixed point (`bits ≤ 53`).
            let offset = if border { f64::from(wrap.border[c]) } else { 0.5 * (lo + hi) };
            let deviation = (hi - offset).max(offset - lo);
            q.offset[c] = offset;
            if deviation > 0.0 {
                // The smallest e with deviation ≤ 2^e, then |q| ≤ 2^bits for step 2^(e − bits).
                let mut e = deviation.log2().ceil() as i32;
                while 2f64.powi(e) < deviation {
                    e += 1;
                }
                while 2f64.powi(e - 1) >= deviation {
                    e -= 1;
                }
                q.step[c] = 2f64.powi(e - bits as i32);
                q.inverse[c] = 2f64.powi(bits as i32 - e);
            }
        }
        Ok(q)
    }

    /// The fixed-point texel.
    #[inline]
    pub(super) fn apply(&self, t: Rgba) -> [i128; 4] {
        std::array::from_fn(|c| {
            // A power-of-two scale (exact), then round half away from zero by truncation.
            let x = (f64::from(t[c]) - self.offset[c]) * self.inverse[c];
            let r = x as i64;
            let frac = x - r as f64;
            i128::from(r + i64::from(frac >= 0.5) - i64::from(frac <= -0.5))
        })
    }
}

/// Progress over a fixed number of work units, reported about 64 times.
struct Work<'a> {
    total: usize,
    every: usize,
    done: AtomicUsize,
    progress: Progress<'a>,
}

impl<'a> Work<'a> {
    fn new(total: usize, progress: Progress<'a>) -> Self {
        Work { total, every: total.div_ceil(64).max(1), done: AtomicUsize::new(0), progress }
    }

    fn done(&self, units: usize) {
        let before = self.done.fetch_add(units, Ordering::Relaxed);
        if (before + units) / self.every != before / self.every {
            (self.progress)((before + units) as f32 / self.total as f32);
        }
    }
}

/// `a + b` per channel, wrapping.
#[inline(always)]
fn add(a: [i128; 4], b: [i128; 4]) -> [i128; 4] {
    std::array::from_fn(|c| a[c].wrapping_add(b[c]))
}

/// One texture row integrated `n` times along u: `out[a] = I_n(a)` for `a = 0..=W`, then the
/// layers `I_n(W), …, I_1(W)`, `q(W−1)`, `q(0)`.
fn integrate_row<const N: usize>(texels: &[Rgba], quant: &Quantizer, out: &mut [MaybeUninit<Entry>]) {
    let (width, n) = (texels.len(), N);
    // sums[k] = I_k(a): the exclusive prefix cascade, one pass for all orders.
    let mut sums = [[0i128; 4]; MAX_ORDER + 1];
    for (slot, &t) in out[..width].iter_mut().zip(texels) {
        slot.write(Entry::new(sums[n]));
        for k in (2..=n).rev() {
            sums[k] = add(sums[k], sums[k - 1]);
        }
        sums[1] = add(sums[1], quant.apply(t));
    }
    out[width].write(Entry::new(sums[n]));
    let layers = &mut out[width + 1..];
    for l in 0..n {
        layers[l].write(Entry::new(sums[n - l]));
    }
    layers[n].write(Entry::new(quant.apply(texels[width - 1])));
    layers[n + 1].write(Entry::new(quant.apply(texels[0])));
}

/// A band of columns integrated `n` times along v, in place: `band[j]` is the band's run of
/// row `j`; rows `0..height` hold the row-integrated texture on entry, and on return rows
/// `0..=height` hold `I_n` and the next `n + 2` rows the layers.
fn integrate_columns<const N: usize>(band: &mut [&mut [Entry]], height: usize) {
    let (columns, n) = (band[0].len(), N);
    let mut sums = [[[0i128; 4]; MAX_ORDER + 1]; BAND];
    let mut first = [[0i128; 4]; BAND];
    let mut last = [[0i128; 4]; BAND];
    for (j, run) in band[..height].iter_mut().enumerate() {
        for (c, entry) in run.iter_mut().enumerate() {
            let value = entry.value();
            let s = &mut sums[c];
            *entry = Entry::new(s[n]);
            for k in (2..=n).rev() {
                s[k] = add(s[k], s[k - 1]);
            }
            s[1] = add(s[1], value);
            if j == 0 {
                first[c] = value;
            }
            last[c] = value;
        }
    }
    let (table_end, layers) = band[height..].split_at_mut(1);
    for c in 0..columns {
        table_end[0][c] = Entry::new(sums[c][n]);
        for l in 0..n {
            layers[l][c] = Entry::new(sums[c][n - l]);
        }
        layers[n][c] = Entry::new(last[c]);
        layers[n + 1][c] = Entry::new(first[c]);
    }
}

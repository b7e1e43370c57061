//! Screen-order scanning (survey, "Scanning Order": SCREEN SCANNING).
//!
//! For each destination pixel centre the mapping gives the footprint — incrementally along
//! the row for a homography (3 adds + 2 divides per pixel, re-seeded every row) — and the
//! filter turns it into a colour. Rows are independent and run in parallel with rayon; each
//! pixel depends only on its own coordinates, so the output is identical for any thread count.

use std::mem::MaybeUninit;

use rayon::prelude::*;

use crate::error::Result;
use crate::filter::{AnyFilter, Filter, FilterVisitor, Pixel};
use crate::mapping::{Footprint, Mapping};
use crate::probe::{CountingProbe, NoProbe, Probe};
use crate::texture::{check_size, Image, Rgba};

/// The destination of a warp.
#[derive(Clone, Copy)]
pub struct Target<'a> {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The value of pixels with no pre-image (behind the eye, past the horizon, outside a
    /// patch): premultiplied linear RGBA, normally the texture's border colour.
    pub border: Rgba,
    /// Called from worker threads with the number of rows just finished (for progress bars).
    pub progress: Option<&'a (dyn Fn(u32) + Sync)>,
}

impl<'a> Target<'a> {
    /// A `width × height` target with a transparent black border and no progress reports.
    pub fn new(width: u32, height: u32) -> Self {
        Self { width, height, border: Rgba::ZERO, progress: None }
    }

    /// This target with another border value.
    pub fn with_border(self, border: Rgba) -> Self {
        Self { border, ..self }
    }

    /// This target reporting finished rows to `progress`.
    pub fn with_progress(self, progress: &'a (dyn Fn(u32) + Sync)) -> Self {
        Self { progress: Some(progress), ..self }
    }
}

impl std::fmt::Debug for Target<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Target")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("border", &self.border)
            .finish_non_exhaustive()
    }
}

/// Warp with any built filter: the destination image, premultiplied linear RGBA.
///
/// # Errors
/// [`crate::Error::InvalidArgument`] naming `size` when the target size is 0 or too large.
pub fn warp<M: Mapping>(filter: &AnyFilter<'_>, mapping: &M, target: &Target<'_>) -> Result<Image> {
    struct Job<'m, 't, M> {
        mapping: &'m M,
        target: &'t Target<'t>,
    }
    impl<M: Mapping> FilterVisitor for Job<'_, '_, M> {
        type Output = Result<Image>;
        fn visit<F: Filter>(self, f: &F) -> Result<Image> {
            scan::<_, _, NoProbe>(f, self.mapping, self.target).map(|(image, _)| image)
        }
    }
    filter.visit(Job { mapping, target })
}

/// [`warp`], counting the filter's work: the image and the merged per-pixel counts.
///
/// # Errors
/// As [`warp`].
pub fn warp_counted<M: Mapping>(
    filter: &AnyFilter<'_>,
    mapping: &M,
    target: &Target<'_>,
) -> Result<(Image, CountingProbe)> {
    struct Job<'m, 't, M> {
        mapping: &'m M,
        target: &'t Target<'t>,
    }
    impl<M: Mapping> FilterVisitor for Job<'_, '_, M> {
        type Output = Result<(Image, CountingProbe)>;
        fn visit<F: Filter>(self, f: &F) -> Self::Output {
            scan::<_, _, CountingProbe>(f, self.mapping, self.target)
        }
    }
    filter.visit(Job { mapping, target })
}

/// Rows handed to one rayon task: enough to amortise scheduling, few enough to balance load.
const ROWS_PER_TASK: usize = 4;

/// The scanner proper, generic over filter, mapping and probe.
///
/// Each worker starts from `P::default()`; the probes are merged at the end (integer sums and
/// maxima, so the counts are the same for any thread count). Pixels without a pre-image get
/// `target.border` and count no lookup.
///
/// # Errors
/// As [`warp`].
pub fn scan<F, M, P>(filter: &F, mapping: &M, target: &Target<'_>) -> Result<(Image, P)>
where
    F: Filter,
    M: Mapping,
    P: Probe + Default + Send,
{
    let n = check_size("size", target.width, target.height)?;
    let width = target.width as usize;
    // The output is written straight into uninitialised memory by the workers: no serial fill
    // pass, and each page is first touched by the thread that computes it.
    let mut texels: Vec<Rgba> = Vec::with_capacity(n);
    let total = texels.spare_capacity_mut()[..n]
        .par_chunks_mut(width * ROWS_PER_TASK)
        .enumerate()
        .fold(
            || (vec![None::<Footprint>; width], P::default()),
            |(mut footprints, mut probe), (task, rows)| {
                for (k, row) in rows.chunks_mut(width).enumerate() {
                    let y = (task * ROWS_PER_TASK + k) as u32;
                    scan_row(filter, mapping, y, target.border, row, &mut footprints, &mut probe);
                }
                if let Some(progress) = target.progress {
                    progress((rows.len() / width) as u32);
                }
                (footprints, probe)
            },
        )
        .map(|(_, probe)| probe)
        .reduce(P::default, |mut a, b| {
            a.merge(&b);
            a
        });
    // SAFETY: the chunks cover all `n` slots and `scan_row` writes every slot of its row
    // (a filtered value or the border), so the first `n` elements are initialised.
    unsafe { texels.set_len(n) };
    Ok((Image::from_texels(target.width, target.height, texels)?, total))
}

/// One destination row: footprints for the whole row, then the lookups, two at a time where
/// both pixels have a footprint ([`Filter::sample_pair`], which a filter may interleave).
/// Writes every slot of `row`.
#[inline]
fn scan_row<F: Filter, M: Mapping, P: Probe>(
    filter: &F,
    mapping: &M,
    y: u32,
    border: Rgba,
    row: &mut [MaybeUninit<Rgba>],
    footprints: &mut [Option<Footprint>],
    probe: &mut P,
) {
    mapping.row_footprints(0, y, footprints);
    let one = |x: usize, fp: &Option<Footprint>, probe: &mut P| match fp {
        Some(fp) => {
            let value = filter.sample(fp, &Pixel { x: x as u32, y, mapping }, probe);
            probe.end_lookup();
            value
        }
        None => border,
    };
    let last = row.len().wrapping_sub(1);
    let mut outs = row.chunks_exact_mut(2);
    let mut pairs = footprints.chunks_exact(2);
    for (k, (out, fp)) in outs.by_ref().zip(pairs.by_ref()).enumerate() {
        let x = 2 * k;
        if let [Some(a), Some(b)] = fp {
            let (pa, pb) = (Pixel { x: x as u32, y, mapping }, Pixel { x: x as u32 + 1, y, mapping });
            let (va, vb) = filter.sample_pair((a, &pa), (b, &pb), probe);
            out[0].write(va);
            out[1].write(vb);
        } else {
            out[0].write(one(x, &fp[0], probe));
            out[1].write(one(x + 1, &fp[1], probe));
        }
    }
    if let ([out], [fp]) = (outs.into_remainder(), pairs.remainder()) {
        out.write(one(last, fp, probe));
    }
}

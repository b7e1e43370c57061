//! Lines of texels for the EWA sum ([`super::sum`]): how a line is read (a slice of the level,
//! a column of it, or texel by texel across an edge) and the weighted sums along it.

use glam::Vec4;

use crate::filter::ewa::weights::Profile;
use crate::probe::{NoProbe, Probe};
use crate::texture::{Rgba, Strided, Texture, Window};

/// A line of texels: `len` texels, texel `k` read by `at`.
pub(super) trait Line {
    fn len(&self) -> usize;
    fn at<P: Probe>(&self, k: usize, probe: &mut P) -> Rgba;

    /// Texel `min(k, len − 1)`, a read reported only for `k < len` (a lane past the end
    /// repeats the last texel, already counted). Slices report nothing here: their reads were
    /// reported when they were cut.
    ///
    /// # Safety
    /// The line is not empty.
    unsafe fn at_or_last<P: Probe>(&self, k: usize, probe: &mut P) -> Rgba;
}

/// A row slice (its reads already reported).
impl Line for &[Rgba] {
    #[inline(always)]
    fn len(&self) -> usize {
        <[Rgba]>::len(self)
    }

    #[inline(always)]
    fn at<P: Probe>(&self, k: usize, _probe: &mut P) -> Rgba {
        self[k]
    }

    #[inline(always)]
    unsafe fn at_or_last<P: Probe>(&self, k: usize, _probe: &mut P) -> Rgba {
        // SAFETY: `min(k, len − 1) < len` for a non-empty slice (the caller's promise).
        unsafe { *self.get_unchecked(k.min(self.len() - 1)) }
    }
}

/// A column slice (its reads already reported).
impl Line for Strided<'_> {
    #[inline(always)]
    fn len(&self) -> usize {
        Strided::len(self)
    }

    #[inline(always)]
    fn at<P: Probe>(&self, k: usize, _probe: &mut P) -> Rgba {
        self.get(k)
    }

    #[inline(always)]
    unsafe fn at_or_last<P: Probe>(&self, k: usize, _probe: &mut P) -> Rgba {
        // SAFETY: the line is not empty (the caller's promise).
        unsafe { self.get_or_last(k) }
    }
}

/// A line across an edge or a period's end, read texel by texel through [`Texture::fetch`].
pub(super) struct Fetched<'a> {
    texture: &'a Texture,
    /// The first texel along the line and the line's index.
    x0: i32,
    y: i32,
    len: usize,
    /// Rows (`(x0 + k, y)`) or columns (`(y, x0 + k)`).
    rows: bool,
}

impl Line for Fetched<'_> {
    #[inline(always)]
    fn len(&self) -> usize {
        self.len
    }

    #[inline(always)]
    fn at<P: Probe>(&self, k: usize, probe: &mut P) -> Rgba {
        let x = self.x0.wrapping_add(k as i32);
        if self.rows {
            self.texture.fetch(x, self.y, probe)
        } else {
            self.texture.fetch(self.y, x, probe)
        }
    }

    #[inline(always)]
    unsafe fn at_or_last<P: Probe>(&self, k: usize, probe: &mut P) -> Rgba {
        if k < self.len {
            self.at(k, probe)
        } else {
            self.at(self.len - 1, &mut NoProbe)
        }
    }
}

/// Texels `x0..=x1` of line `y`.
#[derive(Clone, Copy)]
pub(super) struct Span {
    pub x0: i32,
    pub x1: i32,
    pub y: i32,
}

/// The sums of one run of texels: `Σ w·T`, and `Σ w` and `Σ |w|` in four lanes (the last 0
/// unless [`Profile::SIGNED`]).
pub(super) type RunSums = (Vec4, Vec4, Vec4);

/// How the walks of [`super::sum`] read a [`Span`]: piece by piece ([`Pieces`]: one slice
/// inside the level, two across a repeat period's end), the rest past an edge texel by texel;
/// the weighted sums of `run` over it.
pub(super) trait Lines {
    fn sum<P: Probe, W: Profile>(&self, span: Span, probe: &mut P, run: Run<'_, W>) -> RunSums;
}

impl<T: Pieces> Lines for T {
    #[inline(always)]
    fn sum<P: Probe, W: Profile>(&self, span: Span, probe: &mut P, run: Run<'_, W>) -> RunSums {
        let (mut sum, mut weight, mut magnitude) = (Vec4::ZERO, Vec4::ZERO, Vec4::ZERO);
        let mut start = span.x0;
        while start <= span.x1 {
            let run = Run { t0: run.t0 + (start - span.x0) as f32, ..run };
            let (s, w, a) = match self.piece(start, span.x1, span.y, probe) {
                Some((line, last)) => {
                    start = last + 1;
                    run.over(&line, probe)
                }
                None => {
                    let rest = Span { x0: start, ..span };
                    start = span.x1 + 1;
                    run.over(&self.fetched(rest), probe)
                }
            };
            sum += s;
            weight += w;
            magnitude += a;
        }
        (sum, weight, magnitude)
    }
}

/// Lines are rows: `x = i`, `y = j`.
pub(super) struct Rows<'a>(pub &'a Texture);

/// Lines are columns: `x = j`, `y = i`.
pub(super) struct Columns<'a>(pub &'a Texture);

/// Rows of a [`Window`] (which holds every span whole: see [`super::sum`]).
pub(super) struct WindowRows<'a>(pub Window<'a>);

/// Columns of a [`Window`], as [`WindowRows`].
pub(super) struct WindowColumns<'a>(pub Window<'a>);

/// Lines as slices of the level, for walks that read them their own way.
pub(super) trait Pieces {
    type Line: Line;

    /// The longest run of texels `x0..=last` of line `y` (`last ≤ x1`) that is one slice of
    /// the level, with `last`, its reads reported; `None` (nothing read) when texel `x0` is not
    /// in the level as given or moved by whole periods: read the rest with [`Pieces::fetched`].
    fn piece<P: Probe>(&self, x0: i32, x1: i32, y: i32, probe: &mut P) -> Option<(Self::Line, i32)>;

    /// The span texel by texel (wrap modes applied).
    fn fetched(&self, span: Span) -> Fetched<'_>;
}

impl<'a> Pieces for WindowRows<'a> {
    type Line = &'a [Rgba];
    /// The whole span: the window holds it.
    #[inline(always)]
    fn piece<P: Probe>(&self, x0: i32, x1: i32, y: i32, probe: &mut P) -> Option<(&'a [Rgba], i32)> {
        Some((self.0.row(x0, x1, y, probe), x1))
    }

    #[cold]
    fn fetched(&self, _span: Span) -> Fetched<'_> {
        unreachable!("a window holds every span of its walk")
    }
}

impl<'a> Pieces for WindowColumns<'a> {
    type Line = Strided<'a>;
    #[inline(always)]
    fn piece<P: Probe>(&self, x0: i32, x1: i32, y: i32, probe: &mut P) -> Option<(Strided<'a>, i32)> {
        Some((self.0.column(y, x0, x1, probe), x1))
    }

    #[cold]
    fn fetched(&self, _span: Span) -> Fetched<'_> {
        unreachable!("a window holds every span of its walk")
    }
}

impl<'a> Pieces for Rows<'a> {
    type Line = &'a [Rgba];
    #[inline(always)]
    fn piece<P: Probe>(&self, x0: i32, x1: i32, y: i32, probe: &mut P) -> Option<(&'a [Rgba], i32)> {
        self.0.row_piece(x0, x1, y, probe)
    }

    fn fetched(&self, span: Span) -> Fetched<'_> {
        fetched(self.0, span, true)
    }
}

impl<'a> Pieces for Columns<'a> {
    type Line = Strided<'a>;
    #[inline(always)]
    fn piece<P: Probe>(&self, x0: i32, x1: i32, y: i32, probe: &mut P) -> Option<(Strided<'a>, i32)> {
        self.0.column_piece(y, x0, x1, probe)
    }

    fn fetched(&self, span: Span) -> Fetched<'_> {
        fetched(self.0, span, false)
    }
}

/// The span read through [`Texture::fetch`] (empty when `x1 < x0`).
#[cold]
fn fetched(texture: &Texture, span: Span, rows: bool) -> Fetched<'_> {
    let len = (i64::from(span.x1) - i64::from(span.x0) + 1).max(0) as usize;
    Fetched { texture, x0: span.x0, y: span.y, len, rows }
}

/// The weights along one line: texel `k` has `s = 2Q − 1 = a2 (t0 + k)² + k2`.
#[derive(Clone, Copy)]
pub(super) struct Run<'w, W> {
    pub weights: &'w W,
    pub a2: Vec4,
    pub k2: Vec4,
    pub t0: f32,
}

/// Lane offsets `0, 1, 2, 3`.
pub(super) const LANES: Vec4 = Vec4::new(0.0, 1.0, 2.0, 3.0);

impl<W: Profile> Run<'_, W> {
    /// `(Σ w·T, Σ w, Σ |w|)` over `line` (the weight sums in four lanes, the magnitude only
    /// for [`Profile::SIGNED`]): the weights four at a time, each texel scaled by its lane, two
    /// accumulators.
    ///
    /// The last group of four takes no branch on the line's length: lanes past the end get
    /// weight 0, and their reads repeat the line's last texel (already counted), so a short
    /// line costs one pass of the loop.
    #[inline(always)]
    pub(super) fn over<L: Line, P: Probe>(self, line: &L, probe: &mut P) -> RunSums {
        let n = line.len();
        let (mut s0, mut s1) = (Vec4::ZERO, Vec4::ZERO);
        let (mut weight, mut magnitude) = (Vec4::ZERO, Vec4::ZERO);
        if n == 0 {
            return (s0, weight, magnitude);
        }
        let mut t = LANES + self.t0;
        let mut k = 0;
        loop {
            // Lanes `k + lane ≥ n` are past the line: weight 0.
            let inside = LANES.cmplt(Vec4::splat((n - k) as u32 as f32));
            let w = Vec4::select(inside, self.weights.at(self.a2 * (t * t) + self.k2), Vec4::ZERO);
            weight += w;
            if W::SIGNED {
                magnitude += w.abs();
            }
            // SAFETY: the line is not empty (n ≥ 1 above).
            let at = |i: usize, probe: &mut P| unsafe { line.at_or_last(i, probe) };
            s0 += at(k, probe) * Vec4::splat(w.x) + at(k + 2, probe) * Vec4::splat(w.z);
            s1 += at(k + 1, probe) * Vec4::splat(w.y) + at(k + 3, probe) * Vec4::splat(w.w);
            k += 4;
            if k >= n {
                break;
            }
            t += 4.0;
        }
        (s0 + s1, weight, magnitude)
    }
}

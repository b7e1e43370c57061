//! Texture storage: [`Image`] (linear premultiplied RGBA texels), [`Wrap`] modes, and
//! [`Texture`], whose [`Texture::fetch`] is the one accessor every filter reads texels through.

mod image;
mod wrap;

pub use self::image::{check_size, Image, Rgba, MAX_SIDE, MAX_TEXELS};
pub use self::wrap::{Wrap, WrapMode};

use std::mem::MaybeUninit;

use crate::probe::{NoProbe, Probe};

/// An [`Image`] with its wrap modes: what the filters sample.
///
/// Texel coordinates: texel `(i, j)` covers `[i, i+1) × [j, j+1)`, centre `(i + 0.5, j + 0.5)`.
/// Values are linear light with premultiplied alpha.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    image: Image,
    wrap: WrapMode,
    s: Axis,
    t: Axis,
}

impl Texture {
    /// A texture over `image` with `wrap`.
    pub fn new(image: Image, wrap: WrapMode) -> Self {
        let s = Axis::new(wrap.s, image.width());
        let t = Axis::new(wrap.t, image.height());
        Self { image, wrap, s, t }
    }

    /// The texels.
    #[inline]
    pub fn image(&self) -> &Image {
        &self.image
    }

    /// The wrap modes and border colour.
    #[inline]
    pub fn wrap(&self) -> &WrapMode {
        &self.wrap
    }

    /// Width in texels.
    #[inline]
    pub fn width(&self) -> u32 {
        self.image.width()
    }

    /// Height in texels.
    #[inline]
    pub fn height(&self) -> u32 {
        self.image.height()
    }

    /// Texel `(i, j)` with the wrap modes applied; reports one read to `probe`.
    #[inline(always)]
    pub fn fetch<P: Probe>(&self, i: i32, j: i32, probe: &mut P) -> Rgba {
        probe.texel_reads(1);
        let w = self.image.width();
        if (i as u32) < w && (j as u32) < self.image.height() {
            return self.image.texels()[j as usize * w as usize + i as usize];
        }
        match (self.s.resolve(i), self.t.resolve(j)) {
            (Some(i), Some(j)) => self.image.get(i, j),
            _ => self.wrap.border,
        }
    }

    /// The 2×2 block of texels `(i, j), (i+1, j), (i, j+1), (i+1, j+1)` with wrap modes
    /// applied; reports four reads. Equal to four [`Texture::fetch`] calls, with a fast path
    /// for blocks inside the texture.
    #[inline(always)]
    pub fn fetch_2x2<P: Probe>(&self, i: i32, j: i32, probe: &mut P) -> [Rgba; 4] {
        probe.texel_reads(4);
        match self.inside_2x2(i, j) {
            Some(block) => block,
            None => self.fetch_2x2_outside(i, j),
        }
    }

    /// Texels `(i0, j), (i0 + 1, j), …, (i1, j)` in order, wrap modes applied, each passed to
    /// `f`; reports `i1 − i0 + 1` reads (none when `i1 < i0`). Equal to a [`Texture::fetch`]
    /// per texel, with the row resolved once and a slice walk when the span is inside the
    /// texture (or one period of a repeating axis): the access path of the direct filters.
    #[inline(always)]
    pub fn fetch_row<P: Probe>(&self, i0: i32, i1: i32, j: i32, probe: &mut P, mut f: impl FnMut(Rgba)) {
        if i1 < i0 {
            return;
        }
        let count = (i64::from(i1) - i64::from(i0) + 1) as u64;
        probe.texel_reads(count.min(u64::from(u32::MAX)) as u32);
        let w = self.image.width();
        let Some(row) = self.t.resolve(j) else {
            for _ in 0..count {
                f(self.wrap.border);
            }
            return;
        };
        let start = row as usize * w as usize;
        let texels = &self.image.texels()[start..start + w as usize];
        // Inside as given, or after moving a periodic span by whole periods.
        let r0 = self.s.reduce(i0);
        let r1 = i64::from(r0) + count as i64 - 1;
        if r0 >= 0 && r1 < i64::from(w) {
            texels[r0 as usize..=r1 as usize].iter().for_each(|&t| f(t));
            return;
        }
        if self.s.wrap == Wrap::Repeat && (0..w as i32).contains(&r0) {
            // Walk the period with a wrapping index.
            let mut k = r0 as u32;
            for _ in 0..count {
                f(texels[k as usize]);
                k += 1;
                if k == w {
                    k = 0;
                }
            }
            return;
        }
        let mut i = i0;
        for _ in 0..count {
            f(match self.s.resolve(i) {
                Some(k) => texels[k as usize],
                None => self.wrap.border,
            });
            i = i.wrapping_add(1);
        }
    }

    /// Texels `(i0, j), …, (i1, j)` as one slice of the image when they lie inside it as given
    /// or after moving the span by whole periods (the same texels [`Texture::fetch`] gives),
    /// reporting `i1 − i0 + 1` reads; `None` (nothing read) when they do not (an empty span,
    /// a border row, a span across a clamp, border or mirror edge or a period's end: use
    /// [`Texture::fetch_row`] there).
    #[inline(always)]
    pub fn row_slice<P: Probe>(&self, i0: i32, i1: i32, j: i32, probe: &mut P) -> Option<&[Rgba]> {
        let row = self.t.resolve(j)?;
        let r0 = self.s.reduce(i0);
        let r1 = i64::from(r0) + i64::from(i1) - i64::from(i0);
        let w = self.image.width();
        if r0 < 0 || r1 < i64::from(r0) || r1 >= i64::from(w) {
            return None;
        }
        let n = (r1 - i64::from(r0)) as usize + 1;
        probe.texel_reads(n as u32);
        let start = row as usize * w as usize + r0 as usize;
        Some(&self.image.texels()[start..start + n])
    }

    /// The longest run `(i0, j), …, (last, j)`, `last ≤ i1`, that is one slice of the image as
    /// given or after moving it by whole periods (a span across a repeat period's end comes in
    /// two pieces), with `last`, reporting its texels as reads; `None` (nothing read) when
    /// texel `(i0, j)` itself is not in the image that way (past a clamp, border or mirror
    /// edge, a border row) or `i1 < i0`: read those through [`Texture::fetch`].
    #[inline(always)]
    pub fn row_piece<P: Probe>(&self, i0: i32, i1: i32, j: i32, probe: &mut P) -> Option<(&[Rgba], i32)> {
        let row = self.t.resolve(j)?;
        let r0 = self.s.reduce(i0);
        let w = self.image.width();
        if i1 < i0 || r0 < 0 || r0 >= w as i32 {
            return None;
        }
        let n = (i64::from(i1) - i64::from(i0)).min(i64::from(w as i32 - 1 - r0)) as usize + 1;
        probe.texel_reads(n as u32);
        let start = row as usize * w as usize + r0 as usize;
        Some((&self.image.texels()[start..start + n], i0 + (n as i32 - 1)))
    }

    /// The `buffer.len()` texels `(i0, j), (i0 + 1, j), …` with the wrap modes applied, as
    /// [`Texture::fetch`] gives them: a slice of the image when they lie in one of its rows as
    /// given or after moving a periodic axis by whole periods, otherwise written into `buffer`
    /// (whole slices where they run along the image's row, one texel at a time elsewhere).
    /// Reports nothing (for walks that report their reads in bulk).
    #[inline(always)]
    pub(crate) fn row_run<'a>(&'a self, i0: i32, j: i32, buffer: &'a mut [MaybeUninit<Rgba>]) -> &'a [Rgba] {
        let last = i0.saturating_add(buffer.len() as i32 - 1);
        match self.row_piece(i0, last, j, &mut NoProbe) {
            Some((piece, end)) if end == last => piece,
            _ => self.row_run_copied(i0, j, buffer),
        }
    }

    /// [`Texture::row_run`] where the run leaves the image's row: written into `buffer`, in
    /// the pieces [`Texture::row_piece`] gives, texel by texel through [`Texture::fetch`]
    /// where none starts.
    #[inline(never)]
    fn row_run_copied<'a>(&'a self, i0: i32, j: i32, buffer: &'a mut [MaybeUninit<Rgba>]) -> &'a [Rgba] {
        let n = buffer.len();
        let last = i0.saturating_add(n as i32 - 1);
        let mut k = 0;
        while k < n {
            let i = i0.saturating_add(k as i32);
            match self.row_piece(i, last, j, &mut NoProbe) {
                Some((piece, _)) => {
                    for (slot, &texel) in buffer[k..].iter_mut().zip(piece) {
                        slot.write(texel);
                    }
                    k += piece.len();
                }
                None => {
                    buffer[k].write(self.fetch(i, j, &mut NoProbe));
                    k += 1;
                }
            }
        }
        // SAFETY: every element of `buffer` was written above.
        unsafe { &*(buffer as *const [MaybeUninit<Rgba>] as *const [Rgba]) }
    }

    /// The texture's rows widened by `apron` texels on either side of one period along `s`
    /// (`[−apron, P + apron)`, `P` the width, twice it for mirror), wrap modes applied, plus
    /// one row of the border colour: a walk whose lines stay within the apron reads them
    /// straight from memory instead of copying each line across the edge. Meant for small
    /// levels: it holds `(height + 1) · (P + 2·apron)` texels.
    pub(crate) fn wide_rows(&self, apron: u32) -> WideRows {
        let span = self.s_span();
        let stride = (span + 2 * apron) as usize;
        let a = apron as i32;
        let mut texels = Vec::with_capacity(stride * (self.image.height() as usize + 1));
        for j in 0..self.image.height() as i32 {
            texels.extend((-a..span as i32 + a).map(|i| self.fetch(i, j, &mut NoProbe)));
        }
        texels.resize(texels.len() + stride, self.wrap.border);
        WideRows { texels, stride, apron: a, span: span as i32, border_row: self.image.height() }
    }

    /// The texels across this level's left edge along `s`: columns `[−apron, apron)` of rows
    /// `[−apron, height + apron)`, wrap modes applied, so a row walk across the edge (or, on a
    /// periodic axis, across the right one, a period away) reads them straight from memory
    /// instead of copying each line. Holds `2·apron · (height + 2·apron)` texels.
    pub(crate) fn seam_strip(&self, apron: u32) -> SeamStrip {
        let a = apron as i32;
        let rows = self.image.height() as i32 + 2 * a;
        let stride = 2 * apron as usize;
        let mut texels = Vec::with_capacity(stride * rows as usize);
        for j in -a..rows - a {
            texels.extend((-a..a).map(|i| self.fetch(i, j, &mut NoProbe)));
        }
        let periodic = matches!(self.s.wrap, Wrap::Repeat | Wrap::Mirror);
        SeamStrip { texels, stride, apron: a, rows, span: self.s_span() as i32, periodic }
    }

    /// Where each line of a row walk starts in this level's own texels: row `j`'s first texel
    /// with the wrap mode along `t` applied, for `j` within `apron` rows of the level (only
    /// the level's rows under a border along `t`, where other rows are the border colour);
    /// columns `0..width` as given.
    pub(crate) fn row_starts(&self, apron: u32) -> RowStarts {
        let (w, h) = (self.image.width() as i32, self.image.height() as i32);
        let a = if self.t.wrap == Wrap::Border { 0 } else { apron as i32 };
        RowStarts::new(-a, h - 1 + a, (0, w - 1), |j| self.t.resolve(j).map(|row| row as i32 * w))
    }

    /// [`Texture::row_starts`] in the level's widened rows `wide` ([`Texture::wide_rows`]):
    /// the wrap modes along both axes applied (the border row under a border), for rows
    /// within `apron` of the level and columns within the rows' apron.
    pub(crate) fn wide_row_starts(&self, wide: &WideRows, apron: u32) -> RowStarts {
        let (h, a) = (self.image.height() as i32, apron as i32);
        let stride = wide.stride as i32;
        RowStarts::new(-a, h - 1 + a, (-wide.apron, wide.span + wide.apron - 1), |j| {
            Some(self.wide_row(wide, j) as i32 * stride + wide.apron)
        })
    }

    /// One period along `s`: the width, twice it for mirror (the width for clamp and border).
    #[inline]
    pub(crate) fn s_span(&self) -> u32 {
        self.s.period.max(self.image.width())
    }

    /// Line `j`'s row of `wide` ([`Texture::wide_rows`]): its image row with the wrap modes
    /// applied, or the border row.
    #[inline(always)]
    pub(crate) fn wide_row(&self, wide: &WideRows, j: i32) -> u32 {
        self.t.resolve(j).unwrap_or(wide.border_row)
    }

    /// [`Texture::row_piece`] for the column `i`: texels `(i, j0), …, (i, last)`.
    #[inline(always)]
    pub fn column_piece<P: Probe>(
        &self,
        i: i32,
        j0: i32,
        j1: i32,
        probe: &mut P,
    ) -> Option<(Strided<'_>, i32)> {
        let column = self.s.resolve(i)?;
        let r0 = self.t.reduce(j0);
        let h = self.image.height();
        if j1 < j0 || r0 < 0 || r0 >= h as i32 {
            return None;
        }
        let n = (i64::from(j1) - i64::from(j0)).min(i64::from(h as i32 - 1 - r0)) as usize + 1;
        probe.texel_reads(n as u32);
        let w = self.image.width() as usize;
        let start = r0 as usize * w + column as usize;
        let texels = &self.image.texels()[start..start + (n - 1) * w + 1];
        Some((Strided { texels, stride: w, len: n }, j0 + (n as i32 - 1)))
    }

    /// [`Texture::row_slice`] for the column `i`: texels `(i, j0), …, (i, j1)` as a
    /// [`Strided`] view of the image, reporting `j1 − j0 + 1` reads; `None` (nothing read)
    /// under the same conditions along the column.
    #[inline(always)]
    pub fn column_slice<P: Probe>(&self, i: i32, j0: i32, j1: i32, probe: &mut P) -> Option<Strided<'_>> {
        let column = self.s.resolve(i)?;
        let r0 = self.t.reduce(j0);
        let r1 = i64::from(r0) + i64::from(j1) - i64::from(j0);
        if r0 < 0 || r1 < i64::from(r0) || r1 >= i64::from(self.image.height()) {
            return None;
        }
        let n = (r1 - i64::from(r0)) as usize + 1;
        probe.texel_reads(n as u32);
        let w = self.image.width() as usize;
        let start = r0 as usize * w + column as usize;
        Some(Strided { texels: &self.image.texels()[start..start + (n - 1) * w + 1], stride: w, len: n })
    }

    /// The rectangle of texels `i0..=i1 × j0..=j1` as a [`RawWindow`] when it lies inside the
    /// image as given (no periodic axis moved: cheaper than [`Texture::window`] for callers
    /// whose coordinates are already reduced to one period); `None` otherwise.
    #[inline(always)]
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    pub(crate) fn raw_window(&self, i0: i32, i1: i32, j0: i32, j1: i32) -> Option<RawWindow<'_>> {
        let (w, h) = (self.image.width() as i32, self.image.height() as i32);
        if !(0 <= i0 && i0 <= i1 && i1 < w && 0 <= j0 && j0 <= j1 && j1 < h) {
            return None;
        }
        let stride = w as usize;
        let origin = j0 as usize * stride + i0 as usize;
        Some(RawWindow { texels: self.image.texels(), origin, stride, i0, i1, j0 })
    }

    /// The rectangle of texels `i0..=i1 × j0..=j1` as a [`Window`] when it lies inside the
    /// image as given or after moving periodic axes by whole periods (which reads the same
    /// texels); `None` otherwise (near a clamp, border or mirror edge, or across a period's end).
    /// Reads nothing by itself.
    #[inline(always)]
    pub fn window(&self, i0: i32, i1: i32, j0: i32, j1: i32) -> Option<Window<'_>> {
        let (r0, s0) = (self.s.reduce(i0), self.t.reduce(j0));
        let r1 = i64::from(r0) + i64::from(i1) - i64::from(i0);
        let s1 = i64::from(s0) + i64::from(j1) - i64::from(j0);
        let (w, h) = (self.image.width(), self.image.height());
        if i1 < i0 || j1 < j0 || r0 < 0 || s0 < 0 || r1 >= i64::from(w) || s1 >= i64::from(h) {
            return None;
        }
        Some(Window {
            texels: self.image.texels(),
            width: w as usize,
            origin: s0 as usize * w as usize + r0 as usize,
            i0,
            j0,
            columns: (i1 - i0) as u32,
            rows: (j1 - j0) as u32,
        })
    }

    /// [`Texture::fetch_2x2`] for blocks not inside the texture as given (kept apart so the
    /// compiler can keep it out of the hot loops that inline the fast path).
    #[inline]
    fn fetch_2x2_outside(&self, i: i32, j: i32) -> [Rgba; 4] {
        // Reduce periodic axes when outside, so a tiled texture takes the fast path away from
        // the origin too; every wrap mode is periodic with the reduction's period, so the slow
        // path may resolve the reduced indices.
        let (i, j) = (self.s.reduce(i), self.t.reduce(j));
        if let Some(block) = self.inside_2x2(i, j) {
            return block;
        }
        // Near or past an edge: resolve each of the two columns and rows once.
        let (i0, i1) = (self.s.resolve(i), self.s.resolve(i.saturating_add(1)));
        let (j0, j1) = (self.t.resolve(j), self.t.resolve(j.saturating_add(1)));
        let at = |i: Option<u32>, j: Option<u32>| match (i, j) {
            (Some(i), Some(j)) => self.image.get(i, j),
            _ => self.wrap.border,
        };
        [at(i0, j0), at(i1, j0), at(i0, j1), at(i1, j1)]
    }

    /// The 2×2 block at `(i, j)` when it lies inside the texture, with one bounds check: the
    /// slice from `(i, j)` to `(i+1, j+1)` fits exactly when `0 ≤ j < height − 1` (a negative
    /// `j` is a huge row) given `0 ≤ i < width − 1`.
    #[inline(always)]
    fn inside_2x2(&self, i: i32, j: i32) -> Option<[Rgba; 4]> {
        let w = self.image.width();
        if (i as u32) >= w - 1 {
            return None;
        }
        let w = w as usize;
        let k = (j as u32) as usize * w + i as usize;
        let block = self.image.texels().get(k..k + w + 2)?;
        Some([block[0], block[1], block[w], block[w + 1]])
    }
}

/// A rectangle of a [`Texture`] that lies inside its image (periodic axes moved by whole
/// periods, [`Texture::window`]): its rows and columns are read as slices with no wrap logic,
/// the same texels [`Texture::fetch`] gives, each read reported to the probe.
///
/// Coordinates are the texture's; lines are clipped to the rectangle.
#[derive(Clone, Copy, Debug)]
pub struct Window<'a> {
    texels: &'a [Rgba],
    width: usize,
    /// Image index of texel `(i0, j0)`.
    origin: usize,
    i0: i32,
    j0: i32,
    /// `i1 − i0` and `j1 − j0`.
    columns: u32,
    rows: u32,
}

impl<'a> Window<'a> {
    /// The window's rectangle and where it lies in the image, for walks that index it
    /// themselves (SIMD loads of several texels at once); reports nothing.
    #[inline(always)]
    pub(crate) fn raw(&self) -> RawWindow<'a> {
        RawWindow {
            texels: self.texels,
            origin: self.origin,
            stride: self.width,
            i0: self.i0,
            i1: self.i0 + self.columns as i32,
            j0: self.j0,
        }
    }

    /// Row `j`'s texels `i0..=i1`, clipped to the window (empty outside it); reports the
    /// texels returned as reads.
    #[inline(always)]
    pub fn row<P: Probe>(&self, i0: i32, i1: i32, j: i32, probe: &mut P) -> &'a [Rgba] {
        let y = j.wrapping_sub(self.j0) as u32;
        let x0 = i0.wrapping_sub(self.i0).max(0);
        let x1 = i1.wrapping_sub(self.i0).min(self.columns as i32);
        if y > self.rows || x1 < x0 {
            return &[];
        }
        let n = (x1 - x0) as usize + 1;
        probe.texel_reads(n as u32);
        let start = self.origin + y as usize * self.width + x0 as usize;
        &self.texels[start..start + n]
    }

    /// Column `i`'s texels `j0..=j1`, clipped to the window (empty outside it); reports the
    /// texels returned as reads.
    #[inline(always)]
    pub fn column<P: Probe>(&self, i: i32, j0: i32, j1: i32, probe: &mut P) -> Strided<'a> {
        let x = i.wrapping_sub(self.i0) as u32;
        let y0 = j0.wrapping_sub(self.j0).max(0);
        let y1 = j1.wrapping_sub(self.j0).min(self.rows as i32);
        if x > self.columns || y1 < y0 {
            return Strided { texels: &[], stride: self.width, len: 0 };
        }
        let n = (y1 - y0) as usize + 1;
        probe.texel_reads(n as u32);
        let start = self.origin + y0 as usize * self.width + x as usize;
        Strided { texels: &self.texels[start..start + (n - 1) * self.width + 1], stride: self.width, len: n }
    }
}

/// A texture's rows widened by an apron on either side ([`Texture::wide_rows`]): texel
/// `(i, row)` for `i ∈ [−apron, span + apron)` is `texels[row · stride + (i + apron)]`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct WideRows {
    pub texels: Vec<Rgba>,
    pub stride: usize,
    pub apron: i32,
    /// One period along `s` (the width, twice it for mirror).
    pub span: i32,
    /// The row index of the border row (the texture's height).
    pub border_row: u32,
}

impl WideRows {
    /// Bytes held.
    pub(crate) fn memory_bytes(&self) -> usize {
        self.texels.len() * std::mem::size_of::<Rgba>()
    }
}

/// A level's texels across its left edge along `s` ([`Texture::seam_strip`]): texel `(i, j)`
/// for `i ∈ [−apron, apron)` and `j ∈ [−apron, rows − apron)` is
/// `texels[(j + apron)·stride + (i + apron)]`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct SeamStrip {
    pub texels: Vec<Rgba>,
    pub stride: usize,
    pub apron: i32,
    pub rows: i32,
    /// One period along `s` ([`Texture::s_span`]).
    pub span: i32,
    /// Whether `s` repeats or mirrors, so that texel `(i, j)` is texel `(i − span, j)`.
    pub periodic: bool,
}

impl SeamStrip {
    /// The rectangle `i0..=i1 × j0..=j1` (`|i|, |j|` below 2^29) as a window on the strip when
    /// it lies within it: as given where `i0 < 0`, a period to the left on a periodic axis
    /// otherwise; `None` when it does not fit.
    #[inline(always)]
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    pub(crate) fn window(&self, i0: i32, i1: i32, j0: i32, j1: i32) -> Option<RawWindow<'_>> {
        let shift = match (i0 < 0, self.periodic) {
            (true, _) => 0,
            (false, true) => self.span,
            (false, false) => return None,
        };
        let (a0, a1, a) = (i0 - shift, i1 - shift, self.apron);
        if !(-a <= a0 && a0 <= a1 && a1 < a && -a <= j0 && j0 <= j1 && j1 < self.rows - a) {
            return None;
        }
        let origin = (j0 + a) as usize * self.stride + (a0 + a) as usize;
        Some(RawWindow { texels: &self.texels, origin, stride: self.stride, i0, i1, j0 })
    }

    /// Bytes held.
    pub(crate) fn memory_bytes(&self) -> usize {
        self.texels.len() * std::mem::size_of::<Rgba>()
    }
}

/// The first texels of a level's rows for the row walk ([`Texture::row_starts`],
/// [`Texture::wide_row_starts`]): texel `(i, j)` is `texels[starts[j − first] + i]` in the
/// texels they were made for, for rows `j` in `first..=last` and columns `i` in `columns`,
/// with the wrap modes applied. Three more entries past `last` (its own again) let four
/// consecutive rows be loaded from any row.
#[derive(Clone, Debug)]
pub(crate) struct RowStarts {
    pub starts: Vec<i32>,
    pub first: i32,
    pub last: i32,
    pub columns: (i32, i32),
}

impl RowStarts {
    /// Rows `first..=last` with their starts from `start` (`None`: not one of the texels'
    /// rows); `last` is lowered to the row before the first without a start.
    fn new(first: i32, last: i32, columns: (i32, i32), start: impl Fn(i32) -> Option<i32>) -> Self {
        let mut starts: Vec<i32> = (first..=last).map_while(start).collect();
        let last = first + starts.len() as i32 - 1;
        let end = starts.last().copied().unwrap_or(0);
        starts.extend([end; 3]);
        Self { starts, first, last, columns }
    }

    /// Bytes held.
    pub(crate) fn memory_bytes(&self) -> usize {
        self.starts.len() * std::mem::size_of::<i32>()
    }
}

/// A [`Window`] as indices: texel `(i, j)` of its rectangle `i0..=i1 × j0..=j1` is
/// `texels[origin + (j − j0)·stride + (i − i0)]`, and every such index is in bounds.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RawWindow<'a> {
    pub texels: &'a [Rgba],
    pub origin: usize,
    pub stride: usize,
    pub i0: i32,
    pub i1: i32,
    pub j0: i32,
}

/// Texels `k·stride` of a slice, `k < len`: one column of the image ([`Texture::column_slice`]).
#[derive(Clone, Copy, Debug)]
pub struct Strided<'a> {
    texels: &'a [Rgba],
    stride: usize,
    len: usize,
}

impl<'a> Strided<'a> {
    /// How many texels.
    #[inline(always)]
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when there are none.
    #[inline(always)]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Texel `k`.
    ///
    /// # Panics
    /// When `k ≥ len`.
    #[inline(always)]
    pub fn get(&self, k: usize) -> Rgba {
        self.texels[k * self.stride]
    }

    /// Texel `min(k, len − 1)`, with no bounds check: for inner loops whose last lanes repeat
    /// the last texel.
    ///
    /// # Safety
    /// `len ≥ 1`.
    #[inline(always)]
    pub unsafe fn get_or_last(&self, k: usize) -> Rgba {
        let k = k.min(self.len - 1);
        // SAFETY: `texels` holds `(len − 1)·stride + 1` texels (see `Texture::column_slice`
        // and `Window::column`), and `k ≤ len − 1` (`len ≥ 1` by the caller).
        unsafe { *self.texels.get_unchecked(k * self.stride) }
    }
}

/// One axis's wrap mode with what makes it fast: integer division is the costliest step of a
/// texel read on a tiled plane, so the modulus uses Lemire's multiply-shift `fastmod`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Axis {
    wrap: Wrap,
    size: u32,
    /// The period: `size` for repeat, `2·size` for mirror (1 otherwise, unused).
    period: u32,
    /// `⌈2^64 / period⌉`, the fastmod multiplier.
    magic: u64,
    /// A multiple of `period` of at least 2^30, so `i + bias` is non-negative for the
    /// indices the fast path takes (|i| ≤ 2^30).
    bias: u32,
}

impl Axis {
    fn new(wrap: Wrap, size: u32) -> Self {
        let period = match wrap {
            Wrap::Repeat => size,
            Wrap::Mirror => 2 * size,
            Wrap::Clamp | Wrap::Border => 1,
        };
        let magic = (u64::MAX / u64::from(period)).wrapping_add(1);
        let bias = (1u32 << 30).div_ceil(period) * period;
        Self { wrap, size, period, magic, bias }
    }

    /// `a mod period` for any u32 `a` (Lemire, Kaser & Kurz 2019).
    #[inline(always)]
    fn fastmod(&self, a: u32) -> u32 {
        let low = self.magic.wrapping_mul(u64::from(a));
        ((u128::from(low) * u128::from(self.period)) >> 64) as u32
    }

    /// `i` moved by a whole number of periods into `[0, period)` for repeat and mirror (which
    /// does not change what it reads); other modes, and indices beyond the fast range, as they
    /// are.
    #[inline(always)]
    fn reduce(&self, i: i32) -> i32 {
        const FAST: i32 = 1 << 30;
        match self.wrap {
            Wrap::Repeat | Wrap::Mirror if (i as u32) >= self.period && (-FAST..=FAST).contains(&i) => {
                self.fastmod((i as u32).wrapping_add(self.bias)) as i32
            }
            _ => i,
        }
    }

    /// As [`Wrap::resolve`], faster.
    #[inline(always)]
    fn resolve(&self, i: i32) -> Option<u32> {
        if (i as u32) < self.size {
            return Some(i as u32);
        }
        const FAST: i32 = 1 << 30;
        if !(-FAST..=FAST).contains(&i) {
            return self.wrap.resolve(i, self.size);
        }
        let reduced = || self.fastmod((i as u32).wrapping_add(self.bias));
        match self.wrap {
            Wrap::Repeat => Some(reduced()),
            Wrap::Mirror => {
                let k = reduced();
                Some(if k < self.size { k } else { self.period - 1 - k })
            }
            Wrap::Clamp => Some(if i < 0 { 0 } else { self.size - 1 }),
            Wrap::Border => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::probe::CountingProbe;
    use glam::Vec4;

    #[test]
    fn fetch_applies_wrap_and_counts() {
        let img = Image::from_fn(3, 2, |i, j| Vec4::new(i as f32, j as f32, 0.0, 1.0)).unwrap();
        let red = Vec4::new(1.0, 0.0, 0.0, 1.0);
        let tex = Texture::new(img, WrapMode { s: Wrap::Repeat, t: Wrap::Border, border: red });
        let mut p = CountingProbe::new();
        assert_eq!(tex.fetch(-1, 1, &mut p), Vec4::new(2.0, 1.0, 0.0, 1.0));
        assert_eq!(tex.fetch(0, 2, &mut p), red);
        assert_eq!(p.pending_texel_reads(), 2);
    }

    #[test]
    fn fast_axis_resolution_equals_the_definition() {
        for wrap in Wrap::ALL {
            for size in [1, 2, 3, 7, 64, 1000, 2048, 65_535] {
                let axis = Axis::new(wrap, size);
                let probes = (-5000..5000)
                    .chain([-(1 << 30), (1 << 30), (1 << 30) + 1, -(1 << 30) - 1, i32::MIN, i32::MAX])
                    .chain((0..2000).map(|k| k * 536_870 - 536_870_000));
                for i in probes {
                    assert_eq!(axis.resolve(i), wrap.resolve(i, size), "{wrap} size {size} index {i}");
                    let r = axis.reduce(i);
                    assert_eq!(wrap.resolve(r, size), wrap.resolve(i, size), "{wrap} size {size} reduce {i}");
                    assert_eq!(
                        wrap.resolve(r.saturating_add(1), size),
                        wrap.resolve(i.saturating_add(1), size),
                        "{wrap} size {size} reduce {i} + 1"
                    );
                }
            }
        }
    }

    #[test]
    fn fetch_and_fetch_2x2_equal_the_wrap_definition_everywhere() {
        let img = Image::from_fn(4, 3, |i, j| Vec4::new(i as f32, j as f32, (i * j) as f32, 1.0)).unwrap();
        for wrap in Wrap::ALL {
            let mode = WrapMode::uniform(wrap).with_border(Vec4::splat(0.5));
            let tex = Texture::new(img.clone(), mode);
            // The definition: Wrap::resolve per axis, border colour otherwise.
            let want = |i: i32, j: i32| match (wrap.resolve(i, 4), wrap.resolve(j, 3)) {
                (Some(i), Some(j)) => img.get(i, j),
                _ => mode.border,
            };
            for j in -4..6 {
                for i in -5..7 {
                    let mut p = CountingProbe::new();
                    let q = tex.fetch_2x2(i, j, &mut p);
                    assert_eq!(
                        q,
                        [want(i, j), want(i + 1, j), want(i, j + 1), want(i + 1, j + 1)],
                        "{wrap} ({i},{j})"
                    );
                    assert_eq!(tex.fetch(i, j, &mut p), want(i, j), "{wrap} ({i},{j})");
                    assert_eq!(p.pending_texel_reads(), 5);
                }
            }
        }
    }

    #[test]
    fn pieces_are_the_fetched_texels_in_order() {
        // Walking a span piece by piece (a texel by `fetch` wherever no piece starts) reads
        // exactly the texels `fetch` gives, counting each once, for rows and columns; a
        // repeat span across a period's end comes in two pieces.
        let img = Image::from_fn(5, 4, |i, j| Vec4::new(i as f32, j as f32, (i * j) as f32, 1.0)).unwrap();
        for s in Wrap::ALL {
            for t in Wrap::ALL {
                let mode = WrapMode { s, t, border: Vec4::splat(0.5) };
                let tex = Texture::new(img.clone(), mode);
                for line in [-3, -1, 0, 2, 3, 6] {
                    for a0 in [-13, -6, -1, 0, 2, 3, 4, 9, 1 << 29] {
                        for len in [1, 2, 4, 5, 11] {
                            let a1 = a0 + len - 1;
                            for rows in [true, false] {
                                let fetch = |a: i32| match rows {
                                    true => tex.fetch(a, line, &mut NoCount),
                                    false => tex.fetch(line, a, &mut NoCount),
                                };
                                let mut p = CountingProbe::new();
                                let (mut got, mut pieces, mut a) = (Vec::new(), 0, a0);
                                while a <= a1 {
                                    let piece = match rows {
                                        true => {
                                            tex.row_piece(a, a1, line, &mut p).map(|(l, e)| (l.to_vec(), e))
                                        }
                                        false => tex
                                            .column_piece(line, a, a1, &mut p)
                                            .map(|(l, e)| ((0..l.len()).map(|k| l.get(k)).collect(), e)),
                                    };
                                    match piece {
                                        Some((texels, last)) => {
                                            assert!(
                                                last >= a
                                                    && last <= a1
                                                    && texels.len() as i32 == last - a + 1
                                            );
                                            got.extend(texels);
                                            pieces += 1;
                                            a = last + 1;
                                        }
                                        None => {
                                            got.push(fetch(a));
                                            p.texel_reads(1);
                                            a += 1;
                                        }
                                    }
                                }
                                let want: Vec<Rgba> = (a0..=a1).map(fetch).collect();
                                let case = format!("{s}/{t} rows {rows} line {line} from {a0} len {len}");
                                assert_eq!(got, want, "{case}");
                                assert_eq!(p.pending_texel_reads(), len as u64, "{case}");
                                let size = if rows { 5 } else { 4 };
                                let wrap = if rows { s } else { t };
                                if wrap == Wrap::Repeat
                                    && len <= size
                                    && (rows && t != Wrap::Border || !rows && s != Wrap::Border)
                                {
                                    assert!(pieces <= 2, "{case}: {pieces} pieces");
                                }
                            }
                        }
                    }
                }
            }
        }
        assert!(Texture::new(img, WrapMode::default()).row_piece(3, 2, 0, &mut NoCount).is_none());
    }

    #[test]
    fn fetch_row_equals_fetch_per_texel() {
        let img = Image::from_fn(5, 3, |i, j| Vec4::new(i as f32, j as f32, (i * j) as f32, 1.0)).unwrap();
        for s in Wrap::ALL {
            for t in Wrap::ALL {
                let mode = WrapMode { s, t, border: Vec4::splat(0.5) };
                let tex = Texture::new(img.clone(), mode);
                for j in [-4, -1, 0, 2, 3, 7] {
                    for i0 in [-13, -6, -1, 0, 2, 4, 5, 9, 1 << 29] {
                        for len in [0, 1, 3, 5, 6, 17] {
                            let i1 = i0 + len - 1;
                            let mut p = CountingProbe::new();
                            let mut got = Vec::new();
                            tex.fetch_row(i0, i1, j, &mut p, |t| got.push(t));
                            let want: Vec<Rgba> = (i0..=i1).map(|i| tex.fetch(i, j, &mut NoCount)).collect();
                            assert_eq!(got, want, "{s}/{t} row {j} from {i0} len {len}");
                            assert_eq!(p.pending_texel_reads(), len.max(0) as u64);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn slices_and_windows_equal_fetch_per_texel() {
        let img = Image::from_fn(5, 4, |i, j| Vec4::new(i as f32, j as f32, (i * j) as f32, 1.0)).unwrap();
        for s in Wrap::ALL {
            for t in Wrap::ALL {
                let tex = Texture::new(img.clone(), WrapMode { s, t, border: Vec4::splat(0.5) });
                let texel = |i: i32, j: i32| tex.fetch(i, j, &mut NoCount);
                for a in [-13, -6, -1, 0, 1, 2, 4, 5, 9] {
                    for len in [1, 2, 3, 5, 6] {
                        let b = a + len - 1;
                        for c in [-5, -1, 0, 2, 3, 4, 8] {
                            let mut p = CountingProbe::new();
                            // A span inside the image as given always takes the slice.
                            let inside_row = a >= 0 && b < 5 && (0..4).contains(&c);
                            match tex.row_slice(a, b, c, &mut p) {
                                Some(row) => {
                                    let want: Vec<Rgba> = (a..=b).map(|i| texel(i, c)).collect();
                                    assert_eq!(row, &want[..], "{s}/{t} row {c} {a}..={b}");
                                    assert_eq!(p.pending_texel_reads(), len as u64);
                                }
                                None => {
                                    assert!(!inside_row, "{s}/{t} row {c} {a}..={b}");
                                    assert_eq!(p.pending_texel_reads(), 0);
                                }
                            }
                            let mut p = CountingProbe::new();
                            let inside_column = a >= 0 && b < 4 && (0..5).contains(&c);
                            match tex.column_slice(c, a, b, &mut p) {
                                Some(column) => {
                                    assert_eq!(column.len(), len as usize);
                                    for (k, j) in (a..=b).enumerate() {
                                        assert_eq!(
                                            column.get(k),
                                            texel(c, j),
                                            "{s}/{t} column {c} {a}..={b}"
                                        );
                                    }
                                    assert_eq!(p.pending_texel_reads(), len as u64);
                                }
                                None => {
                                    assert!(!inside_column, "{s}/{t} column {c} {a}..={b}");
                                    assert_eq!(p.pending_texel_reads(), 0);
                                }
                            }
                            // A window a..=b × c..=c+1: its rows and columns are the fetched texels.
                            let inside = a >= 0 && b < 5 && c >= 0 && c + 1 < 4;
                            let Some(w) = tex.window(a, b, c, c + 1) else {
                                assert!(!inside, "{s}/{t} window {a}..={b} × {c}..={}", c + 1);
                                continue;
                            };
                            for j in c..=c + 1 {
                                let mut p = CountingProbe::new();
                                let want: Vec<Rgba> = (a..=b).map(|i| texel(i, j)).collect();
                                assert_eq!(w.row(a, b, j, &mut p), &want[..], "{s}/{t} window row {j}");
                                assert_eq!(p.pending_texel_reads(), len as u64);
                            }
                            for i in a..=b {
                                let column = w.column(i, c, c + 1, &mut NoCount);
                                assert_eq!([column.get(0), column.get(1)], [texel(i, c), texel(i, c + 1)]);
                            }
                            // Outside the window: nothing.
                            assert!(w.row(a, b, c + 2, &mut NoCount).is_empty());
                            assert!(w.column(b + 1, c, c + 1, &mut NoCount).is_empty());
                        }
                    }
                }
            }
        }
    }

    /// A probe that ignores everything (the crate's `NoProbe`, named locally for clarity).
    use crate::probe::NoProbe as NoCount;

    /// `row_run` and `wide_rows` give the texels `fetch` gives, for every pair of wrap modes,
    /// across edges and periods and far outside the image.
    #[test]
    fn row_runs_and_wide_rows_are_the_fetched_texels() {
        let image = Image::from_fn(5, 3, |i, j| Rgba::new(i as f32, j as f32, 0.0, 1.0)).unwrap();
        for s in Wrap::ALL {
            for t in Wrap::ALL {
                let wrap = WrapMode { s, t, border: Rgba::splat(-1.0) };
                let texture = Texture::new(image.clone(), wrap);
                let fetched = |i: i32, j: i32| texture.fetch(i, j, &mut NoCount);
                let mut buffer = [MaybeUninit::uninit(); 32];
                for j in [-40, -7, -1, 0, 1, 2, 3, 4, 9, 1000] {
                    for i0 in (-60..60).chain([-100_000, 100_000]) {
                        for n in [1, 4, 8, 32] {
                            let run = texture.row_run(i0, j, &mut buffer[..n]);
                            let want: Vec<Rgba> = (0..n as i32).map(|k| fetched(i0 + k, j)).collect();
                            assert_eq!(run, &want[..], "{s}/{t} ({i0}, {j}) × {n}");
                        }
                    }
                    let wide = texture.wide_rows(8);
                    let row = texture.wide_row(&wide, j) as usize;
                    for i in -8..wide.span + 8 {
                        let got = wide.texels[row * wide.stride + (i + 8) as usize];
                        assert_eq!(got, fetched(i, j), "{s}/{t} wide ({i}, {j})");
                    }
                }
            }
        }
    }

    /// A seam strip's windows give the texels `fetch` gives, for every pair of wrap modes: the
    /// rectangles across the left edge within the apron as given, those across the right edge
    /// a period away where `s` repeats or mirrors; none elsewhere.
    #[test]
    fn seam_windows_hold_the_fetched_texels() {
        let image = Image::from_fn(11, 6, |i, j| Rgba::new(i as f32, j as f32, 0.5, 1.0)).unwrap();
        for s in Wrap::ALL {
            for t in Wrap::ALL {
                let wrap = WrapMode { s, t, border: Rgba::splat(-1.0) };
                let texture = Texture::new(image.clone(), wrap);
                let strip = texture.seam_strip(4);
                let span = texture.s_span() as i32;
                let periodic = matches!(s, Wrap::Repeat | Wrap::Mirror);
                for (j0, j1) in [(-4, 9), (-5, 0), (0, 5), (7, 10), (3, 3)] {
                    for i0 in -6..span + 4 {
                        for i1 in [i0, i0 + 2, i0 + 7] {
                            let window = strip.window(i0, i1, j0, j1);
                            let left = (-4..0).contains(&i0) && i1 < 4;
                            let right = periodic && i0 >= span - 4 && i1 < span + 4;
                            let fits = (left || right) && j0 >= -4 && j1 < 10;
                            let case = format!("{s}/{t} {i0}..={i1} × {j0}..={j1}");
                            assert_eq!(window.is_some(), fits, "{case}");
                            let Some(w) = window else { continue };
                            for j in j0..=j1 {
                                for i in i0..=i1 {
                                    let k = w.origin + (j - w.j0) as usize * w.stride + (i - w.i0) as usize;
                                    assert_eq!(
                                        w.texels[k],
                                        texture.fetch(i, j, &mut NoCount),
                                        "{case} ({i}, {j})"
                                    );
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

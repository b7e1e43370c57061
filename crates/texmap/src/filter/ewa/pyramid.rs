//! EWA on the image pyramid (Greene, in Greene & Heckbert 1986; survey, "EWA on pyramid";
//! ALGORITHMS.md §3 "EWA on a pyramid", pbrt-v4's `MIPMap::EWA`): [`EwaMip`], and the level
//! choice it shares with [`crate::filter::Stochastic`].

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::filter::ellipse::Ellipse;
#[cfg(target_arch = "x86_64")]
use crate::filter::ewa::block::Block;
#[cfg(target_arch = "x86_64")]
use crate::filter::ewa::parallelogram::{avx2::Started, Parallelogram};
#[cfg(target_arch = "x86_64")]
use crate::filter::ewa::sum::normalized;
use crate::filter::ewa::sum::{filtered, texel_at};
#[cfg(target_arch = "x86_64")]
use crate::filter::ewa::weights::Short;
use crate::filter::ewa::weights::Weights;
use crate::filter::mip::{fractional_level_with, top_d2, Periods};
use crate::filter::{Filter, Pixel};
use crate::kernel::Kernel;
use crate::mapping::{Footprint, Mapping};
use crate::prefilter::{no_progress, Progress, Pyramid, PyramidOptions, MAX_LEVELS};
use crate::probe::Probe;
#[cfg(target_arch = "x86_64")]
use crate::texture::RawWindow;
use crate::texture::{Rgba, RowStarts, SeamStrip, Texture, WideRows};

/// Options of [`EwaMip`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EwaMipOptions {
    /// How the pyramid is built (box, Williams, by default).
    pub pyramid: PyramidOptions,
    /// The radial weight over the ellipse, its support mapped onto the ellipse; the Gaussian
    /// `exp(−2 r²)` by default (rim weight `e^−2`).
    pub kernel: Kernel,
    /// The largest major/minor axis ratio filtered as it is (16); more eccentric ellipses get
    /// a wider minor axis (blur rather than alias). In `[1, 65536]`.
    pub max_anisotropy: f32,
}

impl Default for EwaMipOptions {
    fn default() -> Self {
        Self { pyramid: PyramidOptions::default(), kernel: Kernel::default(), max_anisotropy: 16.0 }
    }
}

/// Check `max_anisotropy` (shared with `stochastic`).
pub(crate) fn check_max_anisotropy(n: f32) -> Result<f64> {
    if !(n.is_finite() && (1.0..=EwaMip::MAX_ANISOTROPY).contains(&n)) {
        return Err(Error::invalid(
            "max_anisotropy",
            format!("{n} must be a finite number in [1, {}]", EwaMip::MAX_ANISOTROPY),
        ));
    }
    Ok(f64::from(n))
}

impl EwaMipOptions {
    /// Check every option.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming `max_anisotropy` or `kernel`.
    pub fn validate(&self) -> Result<()> {
        check_max_anisotropy(self.max_anisotropy)?;
        self.kernel.validate()?;
        Ok(())
    }

    /// [`EwaMipOptions::validate`], and `max_anisotropy · s` within [`EwaMip::MAX_ANISOTROPY`]
    /// for the kernel's support `s` (the longest span's guarantee).
    fn check(&self, weights: &Weights) -> Result<()> {
        self.validate()?;
        let s = weights.support();
        if f64::from(self.max_anisotropy) * s > f64::from(EwaMip::MAX_ANISOTROPY) {
            return Err(Error::invalid(
                "max_anisotropy",
                format!(
                    "{} times kernel {}'s support of {s:.2} texels exceeds {}",
                    self.max_anisotropy,
                    self.kernel,
                    EwaMip::MAX_ANISOTROPY
                ),
            ));
        }
        Ok(())
    }
}

// --- The level choice -----------------------------------------------------------------------

/// What one pyramid lookup does.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Plan {
    /// The centre is not finite: the border colour.
    Border,
    /// Past the coarsest level (or a non-finite Jacobian): the coarsest level's texel at the
    /// level-0 point `(u, v)`.
    Coarsest { u: f64, v: f64 },
    /// Levels `level` and `level + 1`, weighted `1 − coarse` and `coarse`.
    Levels(LevelPair),
}

/// The footprint on the pyramid: the clamped ellipse and the two levels around `λ`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LevelPair {
    /// Level-0 texel coordinates of the centre (texel-edge convention), periodic axes reduced.
    pub u: f64,
    /// See `u`.
    pub v: f64,
    /// The level-0 ellipse after the anisotropy clamp.
    pub ellipse: Ellipse,
    /// `⌊λ⌋`, 0 when magnifying; at most the coarsest level.
    pub level: usize,
    /// `frac(λ)`, the weight of `level + 1` (0 when magnifying).
    pub coarse: f64,
}

/// Which of the pair a level is: the two have different size limits (see [`EwaLevels::ellipse`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Role {
    Fine,
    Coarse,
}

/// A shared pyramid with what EWA lookups need at hand.
#[derive(Clone, Debug)]
pub(crate) struct EwaLevels {
    pyramid: Arc<Pyramid>,
    periods: Periods,
    /// `(W_l/W, H_l/H)` in f64.
    scales: [(f64, f64); MAX_LEVELS],
    /// Levels where a side has stopped halving (it reached one texel before the other side):
    /// there an ellipse scaled from level 0 can be larger than `2^-l` of its size.
    overgrown: [bool; MAX_LEVELS],
    top: usize,
    max_anisotropy: f64,
    /// `1/N²`.
    inverse_anisotropy2: f64,
    /// The least semi-axis at the level read, `s` (1, or a signed kernel's support), and
    /// `1/s²`.
    support: f64,
    inverse_support2: f64,
    /// `4^(top + 1)`: minor axes² from here on are past the coarsest level.
    past_top_d2: f32,
    /// The widened rows ([`Texture::wide_rows`]) of levels at most [`WIDE_SPAN`] texels wide,
    /// where an ellipse near the horizon covers the level many times over.
    wide: Vec<Option<WideRows>>,
    /// Each level's rows' first texels for the row walk's lines across its edges along `t`
    /// (in its widened rows where it has them, [`Texture::wide_row_starts`], else in its own
    /// texels, [`Texture::row_starts`]), for `ewa-mip` ([`Self::with_row_starts`]).
    starts: Vec<RowStarts>,
    /// The texels across the left edge along `s` ([`Texture::seam_strip`], [`SEAM_APRON`]
    /// texels either side) of the largest levels without widened rows, within
    /// [`SEAM_SHARE`] of level 0 ([`Self::with_row_starts`]), for `ewa-mip`'s fast path across
    /// that edge: walks there cost several times more through the general walk's copied lines.
    seams: Vec<Option<SeamStrip>>,
}

/// Levels at most this wide along `s` (one period) get widened rows: for a square texture
/// the seven smallest, about 22 000 texels in all.
const WIDE_SPAN: u32 = 64;

/// The widened rows' apron: the reach of an ellipse at the anisotropy clamp's default (16)
/// along a line, with its SIMD lanes.
const WIDE_APRON: u32 = 64;

/// The most texels one level's widened rows may hold (1 MiB): a square level of
/// [`WIDE_SPAN`] texels needs 12 480.
const WIDE_TEXELS: u64 = 1 << 16;

/// The seam strips' apron: as [`WIDE_APRON`], the reach of an ellipse at the default clamp.
const SEAM_APRON: u32 = WIDE_APRON;

/// The most the seam strips may hold, as a share of level 0's texels: all of a 2048² square
/// texture's five (14.05%).
const SEAM_SHARE: f64 = 1.0 / 7.0;

impl EwaLevels {
    /// The levels for ellipses whose semi-axes at the level read are at least a texel.
    pub(crate) fn new(pyramid: Arc<Pyramid>, max_anisotropy: f64) -> Self {
        Self::with_support(pyramid, max_anisotropy, 1.0)
    }

    /// The levels for ellipses whose semi-axes at the level read are at least `support ≥ 1`
    /// texels: `λ = log2(b/s)`, and the shrink of [`Self::ellipse`] scaled by `s`.
    pub(crate) fn with_support(pyramid: Arc<Pyramid>, max_anisotropy: f64, support: f64) -> Self {
        let base = pyramid.level(0);
        let (w, h) = (f64::from(base.width()), f64::from(base.height()));
        let periods = Periods::new(pyramid.wrap(), base.width(), base.height());
        let mut scales = [(1.0, 1.0); MAX_LEVELS];
        let mut overgrown = [false; MAX_LEVELS];
        for (l, level) in pyramid.levels().iter().enumerate() {
            let s = (f64::from(level.width()) / w, f64::from(level.height()) / h);
            scales[l] = s;
            let nominal = 0.5f64.powi(l as i32);
            overgrown[l] = s.0 > nominal || s.1 > nominal;
        }
        let top = pyramid.len() - 1;
        let inverse_anisotropy2 = 1.0 / (max_anisotropy * max_anisotropy);
        Self {
            pyramid,
            periods,
            scales,
            overgrown,
            top,
            max_anisotropy,
            inverse_anisotropy2,
            support,
            inverse_support2: 1.0 / (support * support),
            past_top_d2: top_d2(top + 1),
            wide: Vec::new(),
            starts: Vec::new(),
            seams: Vec::new(),
        }
    }

    /// With widened rows for the levels at most [`WIDE_SPAN`] texels wide whose widened rows
    /// hold at most [`WIDE_TEXELS`] texels (so a tall, narrow texture gets none for its large
    /// levels), for the filters that walk rows, `ewa` and `ewa-mip`.
    pub(crate) fn with_wide_rows(mut self) -> Self {
        let fits = |l: &Texture| {
            let texels = (u64::from(l.height()) + 1) * u64::from(l.s_span() + 2 * WIDE_APRON);
            l.s_span() <= WIDE_SPAN && texels <= WIDE_TEXELS
        };
        self.wide =
            (self.pyramid.levels().iter()).map(|l| fits(l).then(|| l.wide_rows(WIDE_APRON))).collect();
        self
    }

    /// With each level's rows' starts ([`Self::starts`]; in the widened rows where
    /// [`Self::with_wide_rows`] made them), for `ewa-mip`'s fast path: `H + 131` entries of
    /// four bytes a level of height `H`; and the seam strips ([`Self::seam`]) of levels
    /// without widened rows, `128 (H + 128)` texels each, from level 0 down while they hold
    /// at most [`SEAM_SHARE`] of level 0's texels in all (a level that does not fit is
    /// skipped): every such level of a square texture from 2048² up (+14% of the texture at
    /// 2048², +7% at 4096²), the largest ones of smaller textures.
    pub(crate) fn with_row_starts(mut self) -> Self {
        self.starts = (self.pyramid.levels().iter().enumerate())
            .map(|(l, level)| match self.wide(l) {
                Some(wide) => level.wide_row_starts(wide, WIDE_APRON),
                None => level.row_starts(WIDE_APRON),
            })
            .collect();
        let base = self.level(0);
        let mut budget = (u64::from(base.width()) * u64::from(base.height())) as f64 * SEAM_SHARE;
        let mut seams = Vec::with_capacity(self.pyramid.len());
        for (l, level) in self.pyramid.levels().iter().enumerate() {
            let texels = f64::from(2 * SEAM_APRON) * (f64::from(level.height()) + f64::from(2 * SEAM_APRON));
            let fits = self.wide(l).is_none() && texels <= budget;
            if fits {
                budget -= texels;
            }
            seams.push(fits.then(|| level.seam_strip(SEAM_APRON)));
        }
        self.seams = seams;
        self
    }

    /// Level `l`'s seam strip, where it has one ([`Self::with_row_starts`]).
    #[inline(always)]
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    pub(crate) fn seam(&self, l: usize) -> Option<&SeamStrip> {
        self.seams.get(l)?.as_ref()
    }

    /// The texels level `l`'s row walks across its edges read, and where its rows start in
    /// them ([`Self::with_row_starts`]; `None` without).
    #[inline(always)]
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    pub(crate) fn starts(&self, l: usize) -> Option<(&[Rgba], &RowStarts)> {
        let starts = self.starts.get(l)?;
        match self.wide(l) {
            Some(wide) => Some((&wide.texels, starts)),
            None => Some((self.level(l).image().texels(), starts)),
        }
    }

    /// Level `l`'s widened rows, where it has them.
    #[inline(always)]
    pub(crate) fn wide(&self, l: usize) -> Option<&WideRows> {
        self.wide.get(l)?.as_ref()
    }

    /// Bytes of the widened rows, the rows' starts and the seam strips.
    pub(crate) fn wide_bytes(&self) -> usize {
        self.wide.iter().flatten().map(WideRows::memory_bytes).sum::<usize>()
            + self.starts.iter().map(RowStarts::memory_bytes).sum::<usize>()
            + self.seams.iter().flatten().map(SeamStrip::memory_bytes).sum::<usize>()
    }

    pub(crate) fn pyramid(&self) -> &Arc<Pyramid> {
        &self.pyramid
    }

    pub(crate) fn level(&self, l: usize) -> &Texture {
        self.pyramid.level(l)
    }

    pub(crate) fn top(&self) -> usize {
        self.top
    }

    pub(crate) fn border(&self) -> Rgba {
        self.pyramid.wrap().border
    }

    /// The footprint's centre with periodic axes reduced to one period, in f64; `None` when
    /// not finite.
    #[inline(always)]
    pub(crate) fn centre(&self, fp: &Footprint) -> Option<(f64, f64)> {
        // Both finite in one test (in f64 the sum of two f32s cannot overflow).
        if !(f64::from(fp.u) + f64::from(fp.v)).is_finite() {
            return None;
        }
        let r = self.periods.reduce(fp.u, fp.v);
        Some((f64::from(r.x), f64::from(r.y)))
    }

    /// Clamp the ellipse and choose the levels (Greene; pbrt-v4):
    /// 1. widen the minor semi-axis `b` to at least `major / max_anisotropy`;
    /// 2. `λ = log2(b/s)`, the level where the minor axis is `s` texels (one, but for a signed
    ///    kernel's support; the fraction within 1e-5); `λ ≤ 0` is magnification (level 0 alone,
    ///    the reconstruction term reconstructs);
    /// 3. levels `⌊λ⌋` and `⌊λ⌋ + 1` blended by `frac(λ)`; a level past the coarsest one is the
    ///    coarsest level's texel.
    #[inline(always)]
    pub(crate) fn plan(&self, fp: &Footprint) -> Plan {
        self.plan_with::<false>(fp)
    }

    /// [`Self::plan`], the level's fraction in fused multiply-adds with `FMA` (for callers
    /// compiled with FMA; [`fractional_level_with`]), equal up to rounding.
    #[inline(always)]
    pub(crate) fn plan_with<const FMA: bool>(&self, fp: &Footprint) -> Plan {
        let Some((u, v)) = self.centre(fp) else { return Plan::Border };
        let e = Ellipse::from_footprint(fp);
        // `e.is_finite()` in one test: a NaN or an infinity among the terms makes their sum NaN
        // or infinite (opposite infinities give NaN), and products of f32s cannot overflow it.
        if !(e.m00 + e.m01 + e.m11).is_finite() {
            return Plan::Coarsest { u, v };
        }
        // The eigenvalues of M, the squared semi-axes (the small one from the determinant,
        // which does not cancel).
        let (p, d) = (e.m00 + e.m11, e.m00 - e.m11);
        let major2 = 0.5 * (p + (d * d + 4.0 * e.m01 * e.m01).sqrt());
        let minor2 = if major2 > 0.0 { e.det() / major2 } else { 0.0 };
        // Clamp ellipse eccentricity: widen the minor axis to major/N, adding the difference
        // along the minor eigenvector, M + k (major² I − M) with P = (major² I − M)/(major² −
        // minor²) the projection onto it (no eigenvector, no square root).
        let floor2 = major2 * self.inverse_anisotropy2;
        let (ellipse, minor2) = if minor2 < floor2 {
            let k = (floor2 - minor2) / (major2 - minor2);
            let widened = Ellipse {
                m00: e.m00 + k * (major2 - e.m00),
                m01: e.m01 - k * e.m01,
                m11: e.m11 + k * (major2 - e.m11),
            };
            (widened, floor2)
        } else {
            (e, minor2)
        };
        // Choose the level from the minor axis: λ = ½ log2 b², its integer part exact from the
        // exponent bits, the fraction from trilinear's polynomial log2 (within 1e-5).
        let d2 = minor2 * self.inverse_support2;
        let (level, coarse) = fractional_level_with::<FMA>(d2 as f32, self.top + 1, self.past_top_d2);
        if level > self.top {
            return Plan::Coarsest { u, v };
        }
        Plan::Levels(LevelPair { u, v, ellipse, level, coarse: f64::from(coarse) })
    }

    /// The level-0 ellipse `e` in level `l`'s texels, before the reconstruction term.
    ///
    /// On levels with a side that stopped halving ([`Self::overgrown`]) the scaled ellipse can
    /// outgrow `2^-l` of its level-0 size; there it is shrunk uniformly to semi-axes of at most
    /// `(2N, 2)·s` texels as the fine level of a pair and `(N, 1)·s` as the coarse one, the sizes
    /// `λ` gives everywhere else, so [`EwaMip::max_texel_reads`] holds for every texture. (It
    /// then spans more than the whole level along that axis; the shrink narrows it, and can
    /// make `λ` crossing an integer visible on such textures.)
    #[inline(always)]
    pub(crate) fn scaled(&self, e: &Ellipse, l: usize, role: Role) -> Ellipse {
        let (su, sv) = self.scales[l];
        let scaled = e.scaled(su, sv);
        if self.overgrown[l] {
            self.shrink(&scaled, role)
        } else {
            scaled
        }
    }

    /// [`Self::scaled`] with Heckbert's `+1` (for a support of 1 texel).
    #[inline(always)]
    pub(crate) fn ellipse(&self, e: &Ellipse, l: usize, role: Role) -> Ellipse {
        self.scaled(e, l, role).plus_identity()
    }

    #[cold]
    fn shrink(&self, e: &Ellipse, role: Role) -> Ellipse {
        let axes = e.axes();
        let (major, minor) = match role {
            Role::Fine => (2.0 * self.max_anisotropy, 2.0),
            Role::Coarse => (self.max_anisotropy, 1.0),
        };
        let (major, minor) = (major * self.support, minor * self.support);
        let k = (major / axes.major).min(minor / axes.minor).min(1.0);
        if k.is_nan() {
            return *e;
        }
        Ellipse { m00: e.m00 * k * k, m01: e.m01 * k * k, m11: e.m11 * k * k }
    }

    /// `(W_l/W, H_l/H)`: level-0 texel coordinates times this are level `l`'s.
    #[inline(always)]
    pub(crate) fn scale(&self, l: usize) -> (f64, f64) {
        self.scales[l]
    }

    /// Level-0 texel-edge coordinates in level `l`'s texel-edge coordinates.
    #[inline(always)]
    pub(crate) fn to_level(&self, l: usize, u: f64, v: f64) -> (f64, f64) {
        let (su, sv) = self.scales[l];
        (u * su, v * sv)
    }

    /// The coarsest level's texel under the level-0 point `(u, v)`: 1 read.
    #[inline]
    pub(crate) fn coarsest<P: Probe>(&self, u: f64, v: f64, probe: &mut P) -> Rgba {
        let (u, v) = self.to_level(self.top, u, v);
        texel_at(self.level(self.top), u, v, probe)
    }
}

// --- The filter -----------------------------------------------------------------------------

/// Elliptical weighted average on the image pyramid (Greene; Greene & Heckbert 1986):
/// texmap's default filter.
///
/// Conventions: `(u, v)` in level-0 texels with texel centres at `+½`; the Jacobian holds full
/// pixel-to-pixel derivatives; the pixel is a disc of radius 1 whose image is the ellipse
/// `M = J Jᵀ` (ALGORITHMS.md §2.2). Each lookup
/// 1. widens the minor semi-axis to at least `major / max_anisotropy` (blur rather than alias);
/// 2. takes `λ = log2 b` from the minor semi-axis `b` (level-0 texels); `λ ≤ 0` reads level 0
///    alone (magnification: the `+1` reconstruction);
/// 3. on levels `⌊λ⌋` and `⌊λ⌋ + 1`: scales the ellipse to the level ([`Pyramid::scale`],
///    exact for odd sizes), adds the identity (Heckbert's `+1`: a one-texel Gaussian
///    reconstruction, so semi-axes are at least a texel), and sums the texels under it line by
///    line (with polynomial weights each line spans the ellipse's widest chord, a
///    parallelogram holding the ellipse with weight 0 outside it and no per-line square root:
///    rows set up four at a time and read two texels per 256-bit load in AVX2 where the CPU
///    has it, four per 512-bit load with AVX-512F, and an ellipse at most four (eight) texels
///    wide inside the level summed over
///    the four (eight) columns of its bounding box, rows sharing them; otherwise rows, or
///    columns for ellipses taller than wide, each line's exact span for other weights),
///    weighted by
///    [`EwaMipOptions::kernel`] at `Q = dᵀ M⁻¹ d < 1` (a function of `Q`, no square root per
///    texel; within 2e-6 of the default Gaussian), normalized by the weight sum;
/// 4. blends the two by `frac(λ)`. A level past the coarsest returns the coarsest (1×1) texel
///    under the centre, wrap modes applied (the texture's average, or the border).
///
/// Every wrap mode; periodic axes are reduced by whole periods first, so far-away coordinates
/// keep their precision. A non-finite centre gives the border colour; a non-finite Jacobian the
/// coarsest texel.
///
/// Kernels with negative lobes (Catmull-Rom, Mitchell, Lanczos with `a > 1`) read ellipses at
/// least `s = R/r₀` texels wide (the kernel's radius over its first zero: 2 for Catmull-Rom):
/// the level comes from `b/s` and the reconstruction term is `+s² I`, so the positive core
/// covers whole texels; a level whose weights still cancel below `τ = ρ/2` of their magnitude
/// is replaced by the default Gaussian's sum over the same ellipse. Every output is then within
/// [`EwaMip::overshoot_bound`] of the texels' range (the derivation is on the weights,
/// `filter/ewa/weights.rs`), at about `s²` times the reads ([`EwaMip::texel_read_bound`];
/// figure 5 at 256×192: 127 reads a lookup on average for Catmull-Rom, 73 for the Gaussian,
/// whose AVX2 blocks read texels of weight 0 beside its ellipses).
///
/// Cost: at the fine level `b_l ∈ [1, 2)` and `a_l ≤ N b_l < 2N` (`N = max_anisotropy`), at the
/// coarse level half that; reads are bounded by [`EwaMip::max_texel_reads`] (436 for the default
/// `N = 16`; the parallelogram is walked only when it reads no more than its level's share of
/// that bound, `R(2N, 2)` or `R(N, 1)`, or the exact spans' bound for its ellipse), about
/// `π (√(a_l²+1) √(b_l²+1) + √(a_l²/4+1) √(b_l²/4+1))` on exact spans, up to `4/π` times more
/// on the parallelogram, and on a block of eight columns around a tilted ellipse up to `8/3` of
/// the parallelogram's, whose lines are at least three texels long (no lines to set up: faster
/// all the same): proportional to the eccentricity, as the survey says (figure 5 at 1024×768:
/// 72.4 reads a lookup on average, 416 at most). One multiply per texel read, plus one per
/// level and one for the blend. Levels at most 64 texels wide also keep their rows widened
/// by 64 texels of wrapped texels on either side (at most 65 536 texels a level; about 22 000
/// in all for a square texture, counted in [`EwaMip::structure_bytes`]), so walks near the
/// horizon, which cover such a level many times over, read memory directly; and the largest
/// wider levels keep the 64 texels either side of their left edge along `s` for every row and
/// 64 rows beyond (seam strips, within a seventh of level 0 in all: +14% of a 2048² texture's
/// memory, +7% at 4096²), so walks across a repeating texture's seam read memory directly too.
#[derive(Clone, Debug)]
pub struct EwaMip {
    levels: EwaLevels,
    weights: Weights,
    options: EwaMipOptions,
    /// The read bounds of the fine and the coarse level of a pair, `R_s(2N, 2)` and
    /// `R_s(N, 1)` ([`level_reads`]): a walk may read up to these.
    caps: (f64, f64),
}

impl EwaMip {
    /// The largest accepted `max_anisotropy`: keeps every span below 2^18 texels (exact f32
    /// offsets in the inner loop) and [`EwaMip::max_texel_reads`] far inside `u32`.
    pub const MAX_ANISOTROPY: f32 = 65_536.0;

    /// Build the pyramid of `texture` and the filter over it.
    ///
    /// # Errors
    /// Invalid options ([`EwaMipOptions::validate`]); whatever [`Pyramid::build`] reports.
    pub fn new(texture: &Texture, options: &EwaMipOptions) -> Result<Self> {
        Self::with_progress(texture, options, no_progress())
    }

    /// [`EwaMip::new`], reporting the pyramid build's progress.
    ///
    /// # Errors
    /// As [`EwaMip::new`].
    pub fn with_progress(texture: &Texture, options: &EwaMipOptions, progress: Progress) -> Result<Self> {
        options.validate()?;
        let pyramid = Pyramid::build(texture, &options.pyramid, progress)?;
        Self::from_pyramid(Arc::new(pyramid), options)
    }

    /// The filter over an existing (possibly shared) pyramid; `options.pyramid` is not used.
    ///
    /// # Errors
    /// Invalid options ([`EwaMipOptions::validate`]).
    pub fn from_pyramid(pyramid: Arc<Pyramid>, options: &EwaMipOptions) -> Result<Self> {
        options.validate()?;
        let weights = Weights::new(options.kernel);
        options.check(&weights)?;
        let n = f64::from(options.max_anisotropy);
        let s = weights.support();
        let caps = (level_reads(2.0 * n, 2.0, s), level_reads(n, 1.0, s));
        let levels = EwaLevels::with_support(pyramid, n, s).with_wide_rows().with_row_starts();
        Ok(Self { levels, weights, options: *options, caps })
    }

    /// The options the filter was built with.
    pub fn options(&self) -> &EwaMipOptions {
        &self.options
    }

    /// The pyramid read.
    pub fn pyramid(&self) -> &Arc<Pyramid> {
        self.levels.pyramid()
    }

    /// Bytes of the structure read: the whole pyramid (4/3 of the texture) and the small
    /// levels' widened rows.
    pub fn structure_bytes(&self) -> usize {
        self.levels.pyramid().memory_bytes() + self.levels.wide_bytes()
    }

    /// The most texels one lookup reads with a non-negative kernel (the default Gaussian) and
    /// anisotropy clamp `N = max_anisotropy`:
    ///
    /// `⌊R(2N, 2) + R(N, 1)⌋ + 2`, with `R(A, B) = π √((A²+1)(B²+1)) + 2√(2(A²+B²+2)) + 1`.
    ///
    /// `R(A, B)` bounds one level whose ellipse has semi-axes at most `A ≥ B` before the `+1`
    /// (`a' = √(A²+1)`, `b' = √(B²+1)` after): each row reads at most its chord + 1 texels,
    /// there are at most `2 hv + 1` rows, and the chords at unit spacing sum to at most the area
    /// `π a' b'` plus the longest chord `2 hu`, with `hu + hv ≤ √(2(a'² + b'²))`. The fine level
    /// has `b_l < 2`, `a_l ≤ N b_l`; the coarse level half of each (magnification, level 0
    /// alone, is within the coarse term). The `+2` covers rounding at the spans' ends.
    /// `N = 16` gives 436, `N = 8` 221, `N = 1` 40.
    pub fn max_texel_reads(max_anisotropy: f32) -> u32 {
        Self::read_bound(max_anisotropy, 1.0)
    }

    /// [`EwaMip::max_texel_reads`] for ellipses whose semi-axes at the level read are at
    /// least `s` texels (all of them scaled by `s`): `⌊R_s(2N, 2) + R_s(N, 1)⌋ + 2` ([`level_reads`]).
    fn read_bound(max_anisotropy: f32, s: f64) -> u32 {
        let n = f64::from(max_anisotropy.clamp(1.0, EwaMip::MAX_ANISOTROPY));
        (level_reads(2.0 * n, 2.0, s) + level_reads(n, 1.0, s)).floor() as u32 + 2
    }

    /// The most texels one lookup of this filter reads: [`EwaMip::max_texel_reads`] for a
    /// non-negative kernel; for one with negative lobes twice the same bound with the
    /// ellipses at least `s` texels wide (`s` the kernel's radius over its first zero, the
    /// second pass the fallback of a level whose weights cancel): 2 922 for Catmull-Rom and
    /// `N = 16`.
    pub fn texel_read_bound(&self) -> u32 {
        match self.weights.lobes() {
            None => Self::max_texel_reads(self.options.max_anisotropy),
            Some(lobes) => 2 * Self::read_bound(self.options.max_anisotropy, lobes.support),
        }
    }

    /// The bound `K` on the overshoot: every output channel lies within `[lo − K(hi − lo),
    /// hi + K(hi − lo)]` for pyramid texels (and border colour) read in `[lo, hi]` (the box
    /// pyramid's levels lie within level 0's range), up to f32 rounding.
    ///
    /// As [`Ewa::overshoot_bound`](crate::filter::Ewa::overshoot_bound): 0 for non-negative
    /// kernels, `1/ρ − ½` for signed ones (1.5 for Catmull-Rom); the two levels' blend is
    /// convex, so it keeps the bound.
    pub fn overshoot_bound(&self) -> f64 {
        self.weights.overshoot()
    }

    /// EWA on level `l` of the pair `p`.
    #[inline(always)]
    fn level<P: Probe>(&self, p: &LevelPair, l: usize, role: Role, probe: &mut P) -> Rgba {
        let (m, uc, vc, cap) = self.on_level(p, l, role);
        filtered(self.levels.level(l), &self.weights, &m, uc, vc, cap, self.levels.wide(l), probe)
    }

    /// [`Self::level`] out of line, for [`Self::level_avx2`]'s levels that [`Self::fast`]
    /// declines (walks across the edge along `s` of a large level without a seam strip,
    /// overgrown levels, walks past their read cap; 566 of figure 5's 996 518 level walks,
    /// all of them past the cap): its general dispatch,
    /// inlined, made the fast path's function large (a 3.4 KB stack frame) and measurably
    /// slower.
    #[cold]
    #[inline(never)]
    fn level_general<P: Probe>(&self, p: &LevelPair, l: usize, role: Role, probe: &mut P) -> Rgba {
        self.level(p, l, role, probe)
    }

    /// Level `l`'s walk for the pair `p`: the ellipse in its texels with the reconstruction
    /// term, the centre `(uc, vc)` in texel-centre coordinates, and the walk's read cap.
    #[inline(always)]
    fn on_level(&self, p: &LevelPair, l: usize, role: Role) -> (Ellipse, f64, f64, f64) {
        let m = self.weights.reconstructed(&self.levels.scaled(&p.ellipse, l, role));
        let (u, v) = self.levels.to_level(l, p.u, p.v);
        let cap = match role {
            Role::Fine => self.caps.0,
            Role::Coarse => self.caps.1,
        };
        (m, u - 0.5, v - 0.5, cap)
    }
}

/// `R(A, B)` of [`EwaMip::max_texel_reads`] scaled by the support `s` (1 there): the read
/// bound of one level whose ellipse has semi-axes at most `(A s, B s)`, `A ≥ B`, before the
/// reconstruction term `s² I`, so `π s² √((A²+1)(B²+1)) + 2 s √(2(A²+B²+2)) + 1`.
fn level_reads(a: f64, b: f64, s: f64) -> f64 {
    std::f64::consts::PI * (s * s) * ((a * a + 1.0) * (b * b + 1.0)).sqrt()
        + 2.0 * s * (2.0 * (a * a + b * b + 2.0)).sqrt()
        + 1.0
}

/// A level's walk on [`EwaMip`]'s fast path ([`EwaMip::fast`]).
#[cfg(target_arch = "x86_64")]
enum Fast<'a> {
    /// The bounding box's columns of a narrow ellipse.
    Block(Block<'a>),
    /// The row walk inside the level: the walk, its window and lanes.
    Rows(Parallelogram, RawWindow<'a>, i32),
    /// The row walk across the level's edges along `t`, or within its widened rows: the walk,
    /// its lines and lanes.
    Started(Parallelogram, Started<'a>, i32),
}

impl Filter for EwaMip {
    #[inline]
    fn sample<M: Mapping + ?Sized, P: Probe>(
        &self,
        fp: &Footprint,
        _pixel: &Pixel<'_, M>,
        probe: &mut P,
    ) -> Rgba {
        #[cfg(target_arch = "x86_64")]
        if crate::filter::ewa::avx2_available() {
            // SAFETY: the CPU has AVX2 and FMA.
            return unsafe { self.lookup_avx2(fp, probe) };
        }
        self.lookup(fp, probe)
    }

    #[inline]
    fn sample_pair<M: Mapping + ?Sized, P: Probe>(
        &self,
        a: (&Footprint, &Pixel<'_, M>),
        b: (&Footprint, &Pixel<'_, M>),
        probe: &mut P,
    ) -> (Rgba, Rgba) {
        #[cfg(target_arch = "x86_64")]
        if crate::filter::ewa::avx2_available() {
            // SAFETY: the CPU has AVX2 and FMA.
            return unsafe { self.pair_avx2(a.0, b.0, probe) };
        }
        crate::filter::sample_each(self, a, b, probe)
    }
}

impl EwaMip {
    /// [`Self::lookup_avx2`] on two footprints, `a` then `b`, each followed by
    /// `probe.end_lookup()`, interleaved: both plans, then the four levels' set-ups, then the
    /// walks. A lookup is a chain of dependent steps (a square root and a division in the
    /// level choice, a division and two square roots a level, the walk, a division to
    /// normalise) longer than the CPU holds in flight, so lookups one after another hardly
    /// overlap; two set up together do. The same values and counts as two calls of
    /// [`Self::lookup_avx2`], which is what a pair with a plan other than two levels gets.
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn pair_avx2<P: Probe>(&self, a: &Footprint, b: &Footprint, probe: &mut P) -> (Rgba, Rgba) {
        let short = self.weights.short_unsigned();
        let (Some(short), Plan::Levels(pa), Plan::Levels(pb)) =
            (short, self.levels.plan_with::<true>(a), self.levels.plan_with::<true>(b))
        else {
            // SAFETY (both): the CPU has AVX2 and FMA.
            let va = unsafe { self.lookup_avx2(a, probe) };
            probe.end_lookup();
            let vb = unsafe { self.lookup_avx2(b, probe) };
            probe.end_lookup();
            return (va, vb);
        };
        let (two_a, two_b) = (self.two(&pa), self.two(&pb));
        let fine_a = self.fast(&pa, pa.level, Role::Fine);
        let fine_b = self.fast(&pb, pb.level, Role::Fine);
        let coarse_a = if two_a { self.fast(&pa, pa.level + 1, Role::Coarse) } else { None };
        let coarse_b = if two_b { self.fast(&pb, pb.level + 1, Role::Coarse) } else { None };
        // SAFETY (both): the CPU has AVX2 and FMA.
        let va = unsafe { self.finish_avx2(&pa, two_a, &fine_a, &coarse_a, short, probe) };
        probe.end_lookup();
        let vb = unsafe { self.finish_avx2(&pb, two_b, &fine_b, &coarse_b, short, probe) };
        probe.end_lookup();
        (va, vb)
    }

    /// Whether the pair `p` reads two levels: some of the coarse one, and it is a level, not
    /// the texel past the coarsest.
    #[inline(always)]
    #[cfg(target_arch = "x86_64")]
    fn two(&self, p: &LevelPair) -> bool {
        p.coarse != 0.0 && p.level < self.levels.top()
    }

    /// [`Self::lookup_avx2`]'s walks of the pair `p`, set up by [`Self::fast`] (`None`: the
    /// general [`Self::level`]; the coarse one only where [`Self::two`]), then blended.
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn finish_avx2<P: Probe>(
        &self,
        p: &LevelPair,
        two: bool,
        fine_walk: &Option<(Fast<'_>, f64, f64)>,
        coarse_walk: &Option<(Fast<'_>, f64, f64)>,
        short: &Short,
        probe: &mut P,
    ) -> Rgba {
        // SAFETY (both): the CPU has AVX2 and FMA.
        let fine = unsafe { self.level_avx2(p, p.level, Role::Fine, fine_walk, short, probe) };
        if p.coarse == 0.0 {
            return fine;
        }
        let coarse = if two {
            unsafe { self.level_avx2(p, p.level + 1, Role::Coarse, coarse_walk, short, probe) }
        } else {
            self.levels.coarsest(p.u, p.v, probe)
        };
        probe.multiplies(1);
        let f = p.coarse as f32;
        fine * (1.0 - f) + coarse * f
    }

    /// [`Self::lookup`] compiled for AVX2 and FMA, with the common cases set up directly: for
    /// the default weights (a short polynomial, [`Weights::short_unsigned`]) each level whose
    /// ellipse fits a narrow block inside it is summed there ([`Block`]), and each whose row
    /// walk needs no copied lines is walked directly ([`Self::fast`]); the rest as
    /// [`Self::level`] does.
    /// The same sums as [`Self::lookup`] (the block's over the same texels with `Q < 1`),
    /// without its general dispatch on weights, sources and wrap modes.
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn lookup_avx2<P: Probe>(&self, fp: &Footprint, probe: &mut P) -> Rgba {
        let Some(short) = self.weights.short_unsigned() else { return self.lookup(fp, probe) };
        let p = match self.levels.plan_with::<true>(fp) {
            Plan::Levels(p) => p,
            Plan::Coarsest { u, v } => return self.levels.coarsest(u, v, probe),
            Plan::Border => return self.levels.border(),
        };
        // Both levels' set-ups before either walk: they do not depend on the walks, so the CPU
        // overlaps their chains of square roots and divisions with each other and with the
        // walks.
        let two = self.two(&p);
        let fine_walk = self.fast(&p, p.level, Role::Fine);
        let coarse_walk = if two { self.fast(&p, p.level + 1, Role::Coarse) } else { None };
        // SAFETY: the CPU has AVX2 and FMA.
        unsafe { self.finish_avx2(&p, two, &fine_walk, &coarse_walk, short, probe) }
    }

    /// Level `l` of the pair `p` for [`Self::lookup_avx2`]: its block or row walk inside the
    /// level (`fast`, from [`Self::fast`]), normalized; [`Self::level`] otherwise. Reports the
    /// texels read, as many multiplies, and one more for the normalization. (`fast` comes by
    /// reference: a walk is about 140 bytes, and copying the four of a pair into the calls
    /// measured about 1% slower.)
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn level_avx2<P: Probe>(
        &self,
        p: &LevelPair,
        l: usize,
        role: Role,
        fast: &Option<(Fast<'_>, f64, f64)>,
        short: &Short,
        probe: &mut P,
    ) -> Rgba {
        let Some((fast, uc, vc)) = fast else { return self.level_general(p, l, role, probe) };
        let (uc, vc) = (*uc, *vc);
        // SAFETY (both): the CPU has AVX2 and FMA; `fast` checked the walk and its window.
        let (reads, (sum, weight)) = match fast {
            Fast::Block(block) => (block.reads(), unsafe { block.sums(short) }),
            Fast::Rows(walk, window, lanes) => {
                (walk.reads as u32, unsafe { walk.rows_inside(window, *lanes, short) })
            }
            Fast::Started(walk, source, lanes) => {
                (walk.reads as u32, unsafe { walk.rows_started(source, *lanes, short) })
            }
        };
        probe.texel_reads(reads);
        probe.multiplies(reads);
        normalized(sum, weight, self.levels.level(l), uc, vc, probe)
    }

    /// Level `l`'s walk for the pair `p` when it reads at most its share of the read bound: a
    /// [`Block`] of four columns for an ellipse at most four texels wide inside the level as
    /// given, or of eight for one at most eight wide ([`Block::columns`]), else the row walk
    /// [`filtered`] takes there, its lines read straight from the level when the walk lies
    /// inside it and through the rows' starts ([`Started`]) when it crosses the level's edges
    /// along `t` only, or anywhere within a small level's widened rows; with the centre
    /// `(uc, vc)` in texel-centre coordinates, or across its left edge along `s` (the right
    /// one, a period away) through its seam strip ([`EwaLevels::seam`]). `None` otherwise
    /// (walks across the edge along `s` of a large level without a strip, or past its apron;
    /// the levels [`EwaLevels::scaled`] shrinks).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn fast(&self, p: &LevelPair, l: usize, role: Role) -> Option<(Fast<'_>, f64, f64)> {
        // Far centres and huge ellipses (NaN included) go the general way, which bounds them.
        const LIMIT: f64 = (1u64 << 28) as f64;
        if self.levels.overgrown[l] {
            return None;
        }
        let (m, uc, vc, cap) = self.on_level(p, l, role);
        if !(uc.abs() < LIMIT && vc.abs() < LIMIT && m.m00 < LIMIT && m.m11 < LIMIT) {
            return None;
        }
        let texture = self.levels.level(l);
        if let Some(columns) = Block::columns(&m) {
            let block = Block::new(texture, &m, uc, vc, columns).filter(|b| f64::from(b.reads()) <= cap);
            if let Some(block) = block {
                return Some((Fast::Block(block), uc, vc));
            }
        }
        let walk = Parallelogram::new(m.m00, m.m01, m.m11, uc, vc, m.m11.sqrt());
        // (NaN reads fail.)
        (walk.reads <= cap).then_some(())?;
        let lanes = walk.lanes()?;
        let (x0, x1) = walk.reach(lanes);
        if let Some(window) = texture.raw_window(x0, x1, walk.y0, walk.y1) {
            return Some((Fast::Rows(walk, window, lanes), uc, vc));
        }
        // Across the level's edges along `t`: through its rows' starts where they cover the walk.
        if let Some((texels, starts)) = self.levels.starts(l) {
            if let Some(source) = Started::new(texels, starts, (x0, x1), (walk.y0, walk.y1), lanes) {
                return Some((Fast::Started(walk, source, lanes), uc, vc));
            }
        }
        // Across its left edge along `s` (or the right one, a period away): its seam strip.
        let window = self.levels.seam(l)?.window(x0, x1, walk.y0, walk.y1)?;
        Some((Fast::Rows(walk, window, lanes), uc, vc))
    }

    /// One lookup ([`EwaMip`]'s steps).
    #[inline(always)]
    fn lookup<P: Probe>(&self, fp: &Footprint, probe: &mut P) -> Rgba {
        let p = match self.levels.plan(fp) {
            Plan::Levels(p) => p,
            Plan::Coarsest { u, v } => return self.levels.coarsest(u, v, probe),
            Plan::Border => return self.levels.border(),
        };
        let fine = self.level(&p, p.level, Role::Fine, probe);
        if p.coarse == 0.0 {
            return fine;
        }
        let coarse = if p.level < self.levels.top() {
            self.level(&p, p.level + 1, Role::Coarse, probe)
        } else {
            self.levels.coarsest(p.u, p.v, probe)
        };
        probe.multiplies(1);
        let f = p.coarse as f32;
        fine * (1.0 - f) + coarse * f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn max_texel_reads_matches_the_documented_values() {
        assert_eq!(EwaMip::max_texel_reads(16.0), 436);
        assert_eq!(EwaMip::max_texel_reads(8.0), 221);
        assert_eq!(EwaMip::max_texel_reads(1.0), 40);
    }

    /// Widened rows: every level at most 64 texels wide of a square texture, in
    /// `structure_bytes`; none for the levels of a tall, narrow texture that would hold more
    /// than `WIDE_TEXELS`.
    #[test]
    fn small_levels_and_only_they_get_widened_rows() {
        let square = Texture::new(crate::Image::new(256, 256, Rgba::ONE).unwrap(), Default::default());
        let filter = EwaMip::new(&square, &EwaMipOptions::default()).unwrap();
        let levels = &filter.levels;
        for l in 0..=levels.top() {
            assert_eq!(levels.wide(l).is_some(), levels.level(l).width() <= WIDE_SPAN, "level {l}");
        }
        assert_eq!(filter.structure_bytes(), filter.pyramid().memory_bytes() + levels.wide_bytes());
        // No seam strips: level 0's (128 · 384 texels) and level 1's (128 · 256) each hold more
        // than a seventh of level 0 (9 362).
        assert!((0..=levels.top()).all(|l| levels.seam(l).is_none()));
        let tall = Texture::new(crate::Image::new(64, 4096, Rgba::ONE).unwrap(), Default::default());
        let filter = EwaMip::new(&tall, &EwaMipOptions::default()).unwrap();
        let levels = &filter.levels;
        assert!(levels.wide(0).is_none() && levels.wide(levels.top()).is_some());
        // Level 0's strip would hold 128 · 4224 texels, more than a seventh of its 262 144.
        assert!(levels.seam(0).is_none());
        // A square texture of 2048²: strips on the five levels without widened rows, 14% of
        // level 0, counted.
        let large = Texture::new(crate::Image::new(2048, 2048, Rgba::ONE).unwrap(), Default::default());
        let filter = EwaMip::new(&large, &EwaMipOptions::default()).unwrap();
        let levels = &filter.levels;
        for l in 0..=levels.top() {
            assert_eq!(levels.seam(l).is_some(), levels.level(l).width() > WIDE_SPAN, "level {l}");
        }
        let strips: usize =
            (0..=levels.top()).filter_map(|l| levels.seam(l)).map(SeamStrip::memory_bytes).sum();
        assert_eq!(strips, 128 * (2048 + 1024 + 512 + 256 + 128 + 5 * 128) * 16);
        assert!(strips as f64 <= large.image().memory_bytes() as f64 / 7.0);
        assert!(levels.wide_bytes() > strips);
        for l in 0..=levels.top() {
            if let Some(wide) = levels.wide(l) {
                assert!(wide.texels.len() as u64 <= WIDE_TEXELS, "level {l}");
            }
        }
    }

    /// The AVX2 lookup (blocks and row walks inside the levels, the general walk elsewhere)
    /// gives the general lookup's value within 2e-5 for every wrap mode and footprints from
    /// magnified to past the anisotropy clamp, at centres inside the texture, across its edges
    /// and far outside it, and reads at most `max_texel_reads`.
    #[test]
    fn the_avx2_lookup_equals_the_general_one() {
        #[cfg(target_arch = "x86_64")]
        {
            use crate::probe::{CountingProbe, NoProbe};
            use crate::texture::{Wrap, WrapMode};
            if !crate::filter::ewa::avx2_available() {
                eprintln!("no AVX2 and FMA: the general lookup alone");
                return;
            }
            let image = crate::Image::from_fn(96, 80, |i, j| {
                let check = ((i / 4 + j / 4) % 2) as f32;
                glam::Vec4::new(check, (i % 7) as f32 / 7.0, (j % 5) as f32 / 5.0, 1.0)
            })
            .unwrap();
            crate::filter::ewa::each_isa(|isa| {
                let mut next = crate::filter::ewa::uniform(3);
                let bound = u64::from(EwaMip::max_texel_reads(16.0));
                let mut cases = 0;
                for wrap in Wrap::ALL {
                    let texture =
                        Texture::new(image.clone(), WrapMode::uniform(wrap).with_border(Rgba::splat(0.25)));
                    let filter = EwaMip::new(&texture, &EwaMipOptions::default()).unwrap();
                    for k in 0..1500 {
                        // Scales from 0.2 (magnified) to 40 texels a pixel, stretched up to 60:1.
                        let scale = 0.2 * 200f64.powf(next());
                        let stretch = 60f64.powf(next());
                        let angle = std::f64::consts::PI * next();
                        let (c, s) = (angle.cos(), angle.sin());
                        let (a, b) = (scale * stretch.sqrt(), scale / stretch.sqrt());
                        let far = if k % 10 == 0 { 50.0 } else { 1.0 };
                        let (u, v) = ((-20.0 + 136.0 * next()) * far, (-20.0 + 120.0 * next()) * far);
                        let fp = Footprint::from_f64(u, v, [[a * c, -b * s], [a * s, b * c]]);
                        let general = filter.lookup(&fp, &mut NoProbe);
                        let mut probe = CountingProbe::new();
                        // SAFETY: the CPU has AVX2 and FMA.
                        let fast = unsafe { filter.lookup_avx2(&fp, &mut probe) };
                        let case = format!("{isa} {wrap}: {fp:?}");
                        assert!((fast - general).abs().max_element() <= 2e-5, "{case}: {fast} vs {general}");
                        assert!(
                            probe.pending_texel_reads() <= bound,
                            "{case}: {} reads",
                            probe.pending_texel_reads()
                        );
                        cases += 1;
                    }
                }
                assert_eq!(cases, 1500 * Wrap::ALL.len());
            });
        }
    }

    /// Walks across a large level's edge along `s` take the fast path through its seam strip
    /// (across the left edge, and the right one where `s` repeats or mirrors) and give the
    /// general lookup's value, for every wrap mode.
    #[test]
    fn walks_across_the_seam_read_the_strip() {
        #[cfg(target_arch = "x86_64")]
        {
            use crate::probe::NoProbe;
            use crate::texture::{Wrap, WrapMode};
            if !crate::filter::ewa::avx2_available() {
                eprintln!("no AVX2 and FMA: the general lookup alone");
                return;
            }
            // Large enough for a strip on level 0 (128 · 1152 texels, within a seventh of it).
            let image = crate::Image::from_fn(1024, 1024, |i, j| {
                glam::Vec4::new(
                    ((i / 3 + j / 4) % 2) as f32,
                    (i % 11) as f32 / 11.0,
                    (j % 6) as f32 / 6.0,
                    1.0,
                )
            })
            .unwrap();
            crate::filter::ewa::each_isa(|isa| {
                let mut next = crate::filter::ewa::uniform(5);
                for wrap in Wrap::ALL {
                    let texture =
                        Texture::new(image.clone(), WrapMode::uniform(wrap).with_border(Rgba::splat(0.25)));
                    let filter = EwaMip::new(&texture, &EwaMipOptions::default()).unwrap();
                    let periodic = matches!(wrap, Wrap::Repeat | Wrap::Mirror);
                    let mut through_strip = 0;
                    for k in 0..400 {
                        // Level 0 (magnified to 1.5 texels a pixel), stretched up to 8:1, centred
                        // within two texels of u = 0 or (every other one) of u = 1024, anywhere in v.
                        let scale = 0.3 * 5f64.powf(next());
                        let stretch = 8f64.powf(next());
                        let (c, s) =
                            ((std::f64::consts::PI * next()).cos(), (std::f64::consts::PI * next()).sin());
                        let (a, b) = (scale * stretch.sqrt(), scale / stretch.sqrt());
                        let right = k % 2 == 1;
                        let u = if right { 1024.0 } else { 0.0 } + 4.0 * next() - 2.0;
                        let fp = Footprint::from_f64(u, 1024.0 * next(), [[a * c, -b * s], [a * s, b * c]]);
                        let Plan::Levels(p) = filter.levels.plan(&fp) else {
                            panic!("{fp:?}: not a level pair")
                        };
                        let fast = filter.fast(&p, p.level, Role::Fine);
                        // A mirror's period is two widths: u = 1024 is its fold, not its seam.
                        let seam = !right || (periodic && wrap != Wrap::Mirror);
                        if seam && p.level == 0 {
                            // (Neither the level's window nor its rows' starts reach left of
                            // column 0: only the strip does.)
                            assert!(fast.is_some(), "{wrap}: {fp:?}");
                            through_strip += 1;
                        }
                        let general = filter.lookup(&fp, &mut NoProbe);
                        // SAFETY: the CPU has AVX2 and FMA.
                        let value = unsafe { filter.lookup_avx2(&fp, &mut NoProbe) };
                        assert!(
                            (value - general).abs().max_element() <= 2e-5,
                            "{isa} {wrap}: {fp:?}: {value} vs {general}"
                        );
                    }
                    assert!(through_strip >= 150, "{wrap}: {through_strip} walks through the strip");
                }
            });
        }
    }

    /// Pairs of lookups, interleaved, give exactly the values and counts of the same lookups
    /// one after another: footprints magnified to past the coarsest level, in and far outside
    /// the texture (the border), for every wrap mode.
    #[test]
    fn pairs_equal_lookups_one_after_another() {
        #[cfg(target_arch = "x86_64")]
        {
            use crate::probe::CountingProbe;
            use crate::texture::{Wrap, WrapMode};
            if !crate::filter::ewa::avx2_available() {
                eprintln!("no AVX2 and FMA: pairs are two lookups");
                return;
            }
            let image = crate::Image::from_fn(70, 90, |i, j| {
                glam::Vec4::new(((i / 3 + j / 5) % 2) as f32, (i % 9) as f32 / 9.0, (j % 4) as f32 / 4.0, 1.0)
            })
            .unwrap();
            let mut next = crate::filter::ewa::uniform(11);
            let mut footprint = || {
                // Scales from 0.1 (magnified) to 400 texels a pixel (past the coarsest level).
                let scale = 0.1 * 4000f64.powf(next());
                let stretch = 40f64.powf(next());
                let (c, s) = ((std::f64::consts::PI * next()).cos(), (std::f64::consts::PI * next()).sin());
                let (a, b) = (scale * stretch.sqrt(), scale / stretch.sqrt());
                let far = if next() < 0.1 { 1e3 } else { 1.0 };
                let (u, v) = ((-20.0 + 110.0 * next()) * far, (-20.0 + 130.0 * next()) * far);
                Footprint::from_f64(u, v, [[a * c, -b * s], [a * s, b * c]])
            };
            for wrap in Wrap::ALL {
                let texture =
                    Texture::new(image.clone(), WrapMode::uniform(wrap).with_border(Rgba::splat(0.5)));
                let filter = EwaMip::new(&texture, &EwaMipOptions::default()).unwrap();
                let (mut paired, mut single) = (CountingProbe::new(), CountingProbe::new());
                for _ in 0..1000 {
                    let (a, b) = (footprint(), footprint());
                    // SAFETY (all): the CPU has AVX2 and FMA.
                    let (va, vb) = unsafe { filter.pair_avx2(&a, &b, &mut paired) };
                    let wa = unsafe { filter.lookup_avx2(&a, &mut single) };
                    single.end_lookup();
                    let wb = unsafe { filter.lookup_avx2(&b, &mut single) };
                    single.end_lookup();
                    assert_eq!((va, vb), (wa, wb), "{wrap}: {a:?}, {b:?}");
                }
                assert_eq!(
                    (paired.lookups, paired.texel_reads, paired.max_texel_reads, paired.multiplies),
                    (single.lookups, single.texel_reads, single.max_texel_reads, single.multiplies),
                    "{wrap}"
                );
                assert_eq!(paired.lookups, 2000);
            }
        }
    }

    #[test]
    fn options_are_validated() {
        let tex = Texture::new(crate::Image::new(4, 4, Rgba::ONE).unwrap(), Default::default());
        for n in [0.5, f32::NAN, f32::INFINITY, 1e6] {
            let o = EwaMipOptions { max_anisotropy: n, ..Default::default() };
            let err = EwaMip::new(&tex, &o).unwrap_err().to_string();
            assert!(err.contains("max_anisotropy"), "{err}");
        }
        let o = EwaMipOptions { kernel: Kernel::Gaussian { alpha: -1.0 }, ..Default::default() };
        assert!(EwaMip::new(&tex, &o).unwrap_err().to_string().contains("kernel"));
    }
}

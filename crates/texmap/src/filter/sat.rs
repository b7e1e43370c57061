//! Summed-area-table filters (Crow 1984; survey, "Prefiltering"; ALGORITHMS.md §2.4, §5): the
//! mean of the texture over the axis-aligned box around the pixel's footprint.

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::filter::{Filter, Pixel};
use crate::mapping::{Footprint, Mapping};
use crate::prefilter::{no_progress, SummedAreaTable, TexelRect};
use crate::probe::Probe;
use crate::texture::{Rgba, Texture};

/// The box a summed-area filter averages over: centred on the footprint, half-widths
/// `hu = (|du_dx| + |du_dy|)/2`, `hv = (|dv_dx| + |dv_dy|)/2` (the bounding box of the unit
/// pixel's tangent parallelogram, ALGORITHMS.md §2.4), each at least `min_half_width`.
#[inline(always)]
pub(crate) fn footprint_box(fp: &Footprint, min_half_width: f32) -> TexelRect {
    let (hu, hv) = fp.box_half_widths();
    // Not `f32::max`: its NaN handling costs a handful of instructions on the hot path.
    let at_least = |h: f32| if h < min_half_width { min_half_width } else { h };
    TexelRect::centered(f64::from(fp.u), f64::from(fp.v), f64::from(at_least(hu)), f64::from(at_least(hv)))
}

/// Check a minimum half-width option.
pub(crate) fn check_min_half_width(value: f32) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid("min_half_width_texels", format!("{value} must be a positive number of texels")))
    }
}

/// Options of [`Sat`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SatOptions {
    /// The smallest box half-width, in texels (0.5: the box is never narrower than a texel).
    pub min_half_width_texels: f32,
    /// Corners are rounded to texel corners along an axis whose footprint box is at least this
    /// wide (before clamping); narrower axes keep their real corners (1.0: rounding is used
    /// when minifying, interpolation when magnifying).
    pub round_min_width_texels: f32,
}

impl Default for SatOptions {
    fn default() -> Self {
        Self { min_half_width_texels: 0.5, round_min_width_texels: 1.0 }
    }
}

impl SatOptions {
    /// Check every option's range.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming the option when `min_half_width_texels` is not
    /// positive or `round_min_width_texels` is negative or NaN.
    pub fn validate(&self) -> Result<()> {
        check_min_half_width(self.min_half_width_texels)?;
        let r = self.round_min_width_texels;
        if r >= 0.0 {
            Ok(())
        } else {
            Err(Error::invalid("round_min_width_texels", format!("{r} must be at least 0")))
        }
    }
}

/// Crow's summed-area table with corners rounded to table entries: the mean over the
/// footprint's bounding box, 4 table reads and 2 multiplies (survey's TIME column: "4,2").
///
/// Rounding moves each corner by at most half a texel, so the box's extent along an axis of
/// width `w` is off by at most one texel, a relative error of at most `1/w` in its size (and a
/// shift of up to half a texel). Where the footprint box is narrower than
/// [`SatOptions::round_min_width_texels`] (magnification), that axis keeps its real corners
/// and the box clamped to one texel wide: there the filter is exactly linear interpolation
/// between texel centres (a 1-texel box over a piecewise-constant texture), at 8 reads with
/// one axis interpolated and 16 with both (ALGORITHMS.md §5: "below that, use bilinear").
/// Boxes that straddle a texture edge read more (each distinct table entry once, at most 25).
#[derive(Clone, Debug)]
pub struct Sat {
    table: Arc<SummedAreaTable>,
    options: SatOptions,
}

impl Sat {
    /// Build the summed-area table of `texture` and the filter over it.
    ///
    /// # Errors
    /// As [`SatOptions::validate`] and [`SummedAreaTable::build`].
    pub fn new(texture: &Texture, options: &SatOptions) -> Result<Self> {
        options.validate()?;
        Self::from_table(Arc::new(SummedAreaTable::build(texture, no_progress())?), options)
    }

    /// The filter over an already built (possibly shared) table.
    ///
    /// # Errors
    /// As [`SatOptions::validate`].
    pub fn from_table(table: Arc<SummedAreaTable>, options: &SatOptions) -> Result<Self> {
        options.validate()?;
        Ok(Self { table, options: *options })
    }

    /// The table read.
    pub fn table(&self) -> &Arc<SummedAreaTable> {
        &self.table
    }

    /// The options.
    pub fn options(&self) -> &SatOptions {
        &self.options
    }

    /// Bytes of the structure the filter reads (the table).
    pub fn structure_bytes(&self) -> usize {
        self.table.memory_bytes()
    }
}

impl Filter for Sat {
    #[inline]
    fn sample<M: Mapping + ?Sized, P: Probe>(&self, fp: &Footprint, _: &Pixel<'_, M>, probe: &mut P) -> Rgba {
        let (hu, hv) = fp.box_half_widths();
        let min_width = self.options.round_min_width_texels;
        let rect = footprint_box(fp, self.options.min_half_width_texels);
        self.table.rounded_box_mean(&rect, 2.0 * hu >= min_width, 2.0 * hv >= min_width, probe).as_vec4()
    }
}

/// Options of [`SatBilinear`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SatBilinearOptions {
    /// The smallest box half-width, in texels (0.5: at magnification the filter is bilinear
    /// interpolation).
    pub min_half_width_texels: f32,
}

impl Default for SatBilinearOptions {
    fn default() -> Self {
        Self { min_half_width_texels: 0.5 }
    }
}

impl SatBilinearOptions {
    /// Check every option's range.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming `min_half_width_texels` when it is not positive.
    pub fn validate(&self) -> Result<()> {
        check_min_half_width(self.min_half_width_texels)
    }
}

/// The summed-area table interpolated at the box's real-valued corners: the exact mean of the
/// piecewise-constant texture over the footprint's bounding box (survey: 16 accesses,
/// 14 multiplies; here 16 reads and 10 multiplies, since the nine exact integer sub-box sums
/// are each scaled once).
///
/// At magnification the box is clamped to one texel wide, which makes this exactly bilinear
/// interpolation. Corners that fall on texel corners need fewer reads.
#[derive(Clone, Debug)]
pub struct SatBilinear {
    table: Arc<SummedAreaTable>,
    options: SatBilinearOptions,
}

impl SatBilinear {
    /// Build the summed-area table of `texture` and the filter over it.
    ///
    /// # Errors
    /// As [`SatBilinearOptions::validate`] and [`SummedAreaTable::build`].
    pub fn new(texture: &Texture, options: &SatBilinearOptions) -> Result<Self> {
        options.validate()?;
        Self::from_table(Arc::new(SummedAreaTable::build(texture, no_progress())?), options)
    }

    /// The filter over an already built (possibly shared) table.
    ///
    /// # Errors
    /// As [`SatBilinearOptions::validate`].
    pub fn from_table(table: Arc<SummedAreaTable>, options: &SatBilinearOptions) -> Result<Self> {
        options.validate()?;
        Ok(Self { table, options: *options })
    }

    /// The table read.
    pub fn table(&self) -> &Arc<SummedAreaTable> {
        &self.table
    }

    /// The options.
    pub fn options(&self) -> &SatBilinearOptions {
        &self.options
    }

    /// Bytes of the structure the filter reads (the table).
    pub fn structure_bytes(&self) -> usize {
        self.table.memory_bytes()
    }
}

impl Filter for SatBilinear {
    #[inline]
    fn sample<M: Mapping + ?Sized, P: Probe>(&self, fp: &Footprint, _: &Pixel<'_, M>, probe: &mut P) -> Rgba {
        let rect = footprint_box(fp, self.options.min_half_width_texels);
        self.table.box_mean(&rect, probe).as_vec4()
    }
}

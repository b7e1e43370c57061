//! Prefiltered data structures (survey, "Prefiltering"): built once per texture, read by the
//! filters' access functions. Structures never name a filter; filters read them only through
//! accessors that report to the [`crate::Probe`].

mod pyramid;
mod repeated;
mod resample;
mod ripmap;
mod sat;
mod sat_table;
mod sat_wrap;

pub use self::pyramid::{Pyramid, PyramidOptions, MAX_LEVELS};
pub use self::repeated::{RepeatedIntegral, SplineBox};
pub use self::resample::PyramidKernel;
pub use self::ripmap::RipMap;
pub use self::sat::{RectOperator, SummedAreaTable, SummedSquaresTable, TexelRect};

/// Reports the fraction of a build done, `0.0..=1.0`, from any worker thread (for progress
/// bars). Builds call it a bounded number of times (about once per level or band).
pub type Progress<'a> = &'a (dyn Fn(f32) + Sync);

/// A [`Progress`] that ignores reports.
pub fn no_progress() -> Progress<'static> {
    &|_| {}
}

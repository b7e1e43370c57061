//! Prefiltered data structures (survey, "Prefiltering"): built once per texture, read by the
//! filters' access functions. Structures never name a filter; filters read them only through
//! accessors that report to the [`crate::Probe`].

/// Reports the fraction of a build done, `0.0..=1.0`, from any worker thread (for progress
/// bars). Builds call it a bounded number of times (about once per level or band).
pub type Progress<'a> = &'a (dyn Fn(f32) + Sync);

/// A [`Progress`] that ignores reports.
pub fn no_progress() -> Progress<'static> {
    &|_| {}
}

//! Scanning: the order in which pixels and texels are visited (survey, "Scanning Order").
//!
//! [`screen`] is screen order (inverse mapping): for each destination pixel, its footprint
//! from the mapping, handed to a filter.

pub mod screen;

pub use self::screen::{scan, warp, warp_counted, Target};

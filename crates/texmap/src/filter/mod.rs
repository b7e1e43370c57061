//! Filters: access functions that turn a [`Footprint`] into a filtered colour (survey,
//! "Filtering").
//!
//! A filter is built once for a texture ([`FilterKind::build`]), which is where any
//! prefiltered structure is made; [`Filter::sample`] is then the hot path: total, allocation
//! free, reading texels only through [`crate::Texture::fetch`] so that the [`Probe`] sees all
//! work. The choice of filter at run time is data: a [`FilterKind`] whose lowercase names
//! round-trip through [`FromStr`]/[`Display`](std::fmt::Display). New filters register
//! themselves in [`REGISTRY`] and in [`AnyFilter`]; the scanner and the CLI need no change.

mod bilinear;
mod point;

pub use self::bilinear::Bilinear;
pub use self::point::Point;

use std::fmt;
use std::str::FromStr;

use crate::error::{Error, Result};
use crate::mapping::{Footprint, Mapping};
use crate::probe::Probe;
use crate::texture::{Rgba, Texture};

/// The screen pixel a lookup is for, with the mapping that produced its footprint.
///
/// Filters that integrate the exact pre-image (supersampling, Catmull, Feibush) map points
/// through `mapping`; stochastic filters seed their generator from `(x, y)` so results are
/// the same for any thread count.
#[derive(Clone, Copy, Debug)]
pub struct Pixel<'a, M: ?Sized> {
    /// Column of the destination pixel (its centre is at `x + 0.5`).
    pub x: u32,
    /// Row of the destination pixel (its centre is at `y + 0.5`).
    pub y: u32,
    /// The screen → texture mapping.
    pub mapping: &'a M,
}

/// A texture filter: one filtered lookup per call.
pub trait Filter: Sync {
    /// The filtered, premultiplied linear colour over `footprint`, the pre-image of `pixel`.
    ///
    /// Total: any finite footprint gives a finite colour; never allocates or panics.
    fn sample<M: Mapping + ?Sized, P: Probe>(
        &self,
        footprint: &Footprint,
        pixel: &Pixel<'_, M>,
        probe: &mut P,
    ) -> Rgba;
}

/// Every filter texmap knows, chosen at run time by its lowercase name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum FilterKind {
    /// Nearest texel.
    Point,
    /// Bilinear interpolation of the four nearest texels.
    Bilinear,
}

/// What the registry says about one filter.
#[derive(Clone, Copy, Debug)]
pub struct FilterInfo {
    /// The filter.
    pub kind: FilterKind,
    /// Its lowercase name, as parsed and printed.
    pub name: &'static str,
    /// One line for `texmap filters`.
    pub summary: &'static str,
}

/// All registered filters, in the order the comparison shows them.
pub const REGISTRY: &[FilterInfo] = &[
    FilterInfo {
        kind: FilterKind::Point,
        name: "point",
        summary: "nearest texel; 1 read, no filtering (aliases when minifying, blocky when magnifying)",
    },
    FilterInfo {
        kind: FilterKind::Bilinear,
        name: "bilinear",
        summary:
            "bilinear interpolation of the 4 nearest texels; smooth magnification, aliases when minifying",
    },
];

impl FilterKind {
    /// All registered filters.
    pub fn all() -> impl Iterator<Item = FilterKind> {
        REGISTRY.iter().map(|info| info.kind)
    }

    /// The registry entry.
    pub fn info(self) -> &'static FilterInfo {
        REGISTRY.iter().find(|info| info.kind == self).expect("every FilterKind is registered")
    }

    /// The lowercase name.
    pub fn name(self) -> &'static str {
        self.info().name
    }

    /// Build the filter for `texture`, making any prefiltered structure it reads.
    ///
    /// # Errors
    /// Whatever building the filter's data structure reports (none for `point`, `bilinear`).
    pub fn build(self, texture: &Texture) -> Result<AnyFilter<'_>> {
        Ok(match self {
            FilterKind::Point => AnyFilter::Point(Point::new(texture)),
            FilterKind::Bilinear => AnyFilter::Bilinear(Bilinear::new(texture)),
        })
    }
}

impl fmt::Display for FilterKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for FilterKind {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        REGISTRY.iter().find(|info| info.name == s).map(|info| info.kind).ok_or_else(|| {
            let names: Vec<&str> = REGISTRY.iter().map(|info| info.name).collect();
            Error::invalid("filter", format!("unknown filter {s:?}; valid filters: {}", names.join(", ")))
        })
    }
}

/// A built filter of any kind, borrowing its texture.
#[derive(Debug)]
#[non_exhaustive]
pub enum AnyFilter<'t> {
    /// See [`Point`].
    Point(Point<'t>),
    /// See [`Bilinear`].
    Bilinear(Bilinear<'t>),
}

impl AnyFilter<'_> {
    /// Which filter this is.
    pub fn kind(&self) -> FilterKind {
        match self {
            AnyFilter::Point(_) => FilterKind::Point,
            AnyFilter::Bilinear(_) => FilterKind::Bilinear,
        }
    }

    /// Bytes of the data this filter reads: the texture itself for the direct filters, the
    /// whole prefiltered structure (which holds its own copy of level 0) for the others. Divided
    /// by the texture's bytes this is the survey's MEMORY column.
    pub fn structure_bytes(&self) -> usize {
        match self {
            AnyFilter::Point(f) => f.texture().image().memory_bytes(),
            AnyFilter::Bilinear(f) => f.texture().image().memory_bytes(),
        }
    }

    /// Run `visit` with the concrete filter, so generic code (the scanner) is compiled once per
    /// filter rather than matching on the kind at every pixel.
    pub fn visit<V: FilterVisitor>(&self, visit: V) -> V::Output {
        match self {
            AnyFilter::Point(f) => visit.visit(f),
            AnyFilter::Bilinear(f) => visit.visit(f),
        }
    }
}

/// Generic code to run with a concrete filter; see [`AnyFilter::visit`].
pub trait FilterVisitor {
    /// What the visit returns.
    type Output;
    /// Run with filter `f`.
    fn visit<F: Filter>(self, f: &F) -> Self::Output;
}

/// Split a texel coordinate into the index of the texel at or below it and the fraction.
///
/// Coordinates are clamped to ±2^30 first so the index (and index + 1) never overflow; texels
/// that far out are wrap-mode values anyway. NaN gives index 0.
#[inline(always)]
pub(crate) fn split_coordinate(x: f32) -> (i32, f32) {
    const LIMIT: f32 = (1u32 << 30) as f32;
    let x = x.clamp(-LIMIT, LIMIT);
    // floor by truncation and a correction: `f32::floor` is a libm call on baseline x86-64
    // (no SSE4.1 `roundss`), and this is the hottest arithmetic of every lookup. Exact: below
    // 2^30 the cast truncates exactly, and integers below 2^24 are exact in f32 (larger floats
    // are already integers).
    let t = x as i32;
    let i = if (t as f32) > x { t - 1 } else { t };
    (i, x - i as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_list_the_valid_ones() {
        for kind in FilterKind::all() {
            assert_eq!(kind.to_string().parse::<FilterKind>().unwrap(), kind);
        }
        let err = "bicubic-magic".parse::<FilterKind>().unwrap_err().to_string();
        assert!(err.starts_with("filter:") && err.contains("point") && err.contains("bilinear"), "{err}");
    }

    #[test]
    fn split_coordinate_is_total() {
        assert_eq!(split_coordinate(2.25), (2, 0.25));
        assert_eq!(split_coordinate(-0.5), (-1, 0.5));
        assert_eq!(split_coordinate(-3.0), (-3, 0.0));
        assert_eq!(split_coordinate(-0.0), (0, 0.0));
        for k in 0..20_000 {
            let x = (k as f32 - 10_000.0) * 0.37;
            let (i, f) = split_coordinate(x);
            assert_eq!(i as f32, x.floor(), "{x}");
            assert!((0.0..1.0).contains(&f), "{x}: {f}");
        }
        assert_eq!(split_coordinate(f32::NAN).0, 0);
        let (i, _) = split_coordinate(1e30);
        assert!(i.checked_add(1).is_some());
        let (i, _) = split_coordinate(-1e30);
        assert!(i.checked_sub(1).is_some());
    }
}

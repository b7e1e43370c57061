//! # texmap
//!
//! Alias-free texture mapping and image warping: the methods of Heckbert's *Survey of Texture
//! Mapping* (1986), measured.
//!
//! The crate keeps the survey's split visible:
//! - [`mapping`]: screen → texture maps (homography, affine, bilinear patch, triangle), each
//!   giving a [`Footprint`]: texture position plus the exact 2×2 Jacobian.
//! - [`texture`]: linear-light premultiplied RGBA storage, wrap modes, and the one texel
//!   accessor, [`Texture::fetch`], which reports to a [`Probe`].
//! - [`prefilter`]: the survey's prefiltered structures (pyramid, rip-map, summed-area and
//!   repeated-integration tables), built once and read by filters.
//! - [`filter`]: access functions that turn a footprint into a filtered colour, chosen at run
//!   time by name ([`filter::FilterKind`]).
//! - [`scan`]: screen-order scanning that hands each pixel's footprint to a filter.
//! - [`kernel`]: the filter kernels (box to Lanczos) and their lookup tables.
//! - [`metrics`]: quality against a reference (PSNR, SSIM, FLIP) and the spectral split of
//!   the error into blur and aliasing.
//! - [`io`] and [`color`]: files in and out, sRGB transfer functions.
//! - [`cv`]: OpenCV's conventions (flags, matrices, border modes, arrays) for the Python module.
//!
//! Conventions, fixed once: pixel and texel centres at `+0.5`; full pixel-to-pixel
//! derivatives; filtering in linear light with premultiplied alpha.

pub mod color;
pub mod compare;
pub mod cv;
pub mod error;
pub mod filter;
pub mod io;
pub mod kernel;
pub mod mapping;
pub mod metrics;
pub mod prefilter;
pub mod probe;
pub mod reference;
pub mod report;
pub mod scan;
pub mod scene;
pub mod texture;

pub use crate::error::{Error, Result};
pub use crate::mapping::{Footprint, Mapping};
pub use crate::probe::{CountingProbe, NoProbe, Probe};
pub use crate::texture::{Image, Rgba, Texture, Wrap, WrapMode};

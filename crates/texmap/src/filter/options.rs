//! Filter options set by name from text (`max-anisotropy=8`): what the CLI's `--option` and
//! the Python module pass through, parsed and validated here once so both faces agree.

use std::str::FromStr;

use crate::error::{Error, Result};
use crate::filter::{FilterKind, FilterOptions};

/// Parse `value` for option `key`, naming both on failure.
fn parse<T: FromStr>(key: &str, value: &str) -> Result<T>
where
    T::Err: std::fmt::Display,
{
    value.trim().parse::<T>().map_err(|e| Error::invalid(format!("option {key}"), format!("{value:?}: {e}")))
}

/// A texel budget: a positive count, or `none` for no budget.
fn budget(key: &str, value: &str) -> Result<Option<u32>> {
    if value.trim().eq_ignore_ascii_case("none") {
        return Ok(None);
    }
    let n: u32 = parse(key, value)?;
    if n < 16 {
        return Err(Error::invalid(
            format!("option {key}"),
            "must be at least 16 texels, or none for no budget",
        ));
    }
    Ok(Some(n))
}

impl FilterOptions {
    /// The option names `kind` accepts through [`FilterOptions::set`] (empty for filters
    /// without options).
    pub fn keys(kind: FilterKind) -> &'static [&'static str] {
        match kind {
            FilterKind::Point | FilterKind::Bilinear => &[],
            FilterKind::MipPoint | FilterKind::MipBilinear | FilterKind::Trilinear => {
                &["pyramid-kernel", "measure"]
            }
            FilterKind::Ripmap => &["pyramid-kernel", "extent"],
            FilterKind::Sat | FilterKind::SatBilinear => &["min-half-width"],
            FilterKind::Repeated(_) => &["width"],
            FilterKind::Glassner => &["variance-threshold", "max-depth", "max-rectangles"],
            FilterKind::Supersample => &["pattern", "n", "kernel", "threshold", "max-samples", "seed"],
            FilterKind::Catmull => &["coverage", "max-texels"],
            FilterKind::BlinnNewell | FilterKind::Gangnet => &["max-texels"],
            FilterKind::Feibush => &["kernel", "max-texels"],
            FilterKind::Ewa => &["kernel", "max-texels", "pyramid-kernel"],
            FilterKind::EwaMip => &["pyramid-kernel", "kernel", "max-anisotropy"],
            FilterKind::Feline => &["pyramid-kernel", "max-probes", "alpha"],
            FilterKind::Stochastic => &["pyramid-kernel", "kernel", "max-anisotropy", "samples", "seed"],
        }
    }

    /// Set option `key` of filter `kind` from its text form, e.g.
    /// `set(FilterKind::EwaMip, "max-anisotropy", "8")`.
    ///
    /// Values are checked for their type here and for their range when the filter is built.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming the option for an unknown key (listing the valid
    /// ones) or an unparsable value.
    pub fn set(&mut self, kind: FilterKind, key: &str, value: &str) -> Result<()> {
        let k = key.trim();
        match (kind, k) {
            (FilterKind::MipPoint | FilterKind::MipBilinear, "pyramid-kernel") => {
                self.nearest_level.pyramid.kernel = parse(k, value)?
            }
            (FilterKind::MipPoint | FilterKind::MipBilinear, "measure") => {
                self.nearest_level.measure = parse(k, value)?
            }
            (FilterKind::Trilinear, "pyramid-kernel") => self.trilinear.pyramid.kernel = parse(k, value)?,
            (FilterKind::Trilinear, "measure") => self.trilinear.measure = parse(k, value)?,
            (FilterKind::Ripmap, "pyramid-kernel") => self.ripmap.ripmap.kernel = parse(k, value)?,
            (FilterKind::Ripmap, "extent") => self.ripmap.extent = parse(k, value)?,
            (FilterKind::Sat, "min-half-width") => self.sat.min_half_width_texels = parse(k, value)?,
            (FilterKind::SatBilinear, "min-half-width") => {
                self.sat_bilinear.min_half_width_texels = parse(k, value)?
            }
            (FilterKind::Repeated(_), "width") => self.repeated.width = parse(k, value)?,
            (FilterKind::Glassner, "variance-threshold") => {
                self.glassner.variance_threshold = parse(k, value)?
            }
            (FilterKind::Glassner, "max-depth") => self.glassner.max_depth = parse(k, value)?,
            (FilterKind::Glassner, "max-rectangles") => self.glassner.max_rectangles = parse(k, value)?,
            (FilterKind::Supersample, "pattern") => self.supersample.pattern = parse(k, value)?,
            (FilterKind::Supersample, "n") => self.supersample.n = parse(k, value)?,
            (FilterKind::Supersample, "kernel") => self.supersample.kernel = parse(k, value)?,
            (FilterKind::Supersample, "threshold") => self.supersample.threshold = parse(k, value)?,
            (FilterKind::Supersample, "max-samples") => self.supersample.max_samples = parse(k, value)?,
            (FilterKind::Supersample, "seed") => self.supersample.seed = parse(k, value)?,
            (FilterKind::Catmull, "coverage") => self.catmull.coverage = parse(k, value)?,
            (FilterKind::Catmull, "max-texels") => self.catmull.max_texels = budget(k, value)?,
            (FilterKind::BlinnNewell, "max-texels") => self.blinn_newell.max_texels = budget(k, value)?,
            (FilterKind::Gangnet, "max-texels") => self.gangnet.max_texels = budget(k, value)?,
            (FilterKind::Feibush, "kernel") => self.feibush.kernel = parse(k, value)?,
            (FilterKind::Feibush, "max-texels") => self.feibush.max_texels = budget(k, value)?,
            (FilterKind::Ewa, "kernel") => self.ewa.kernel = parse(k, value)?,
            (FilterKind::Ewa, "max-texels") => self.ewa.max_texels = budget(k, value)?,
            (FilterKind::Ewa, "pyramid-kernel") => self.ewa.pyramid.kernel = parse(k, value)?,
            (FilterKind::EwaMip, "pyramid-kernel") => self.ewa_mip.pyramid.kernel = parse(k, value)?,
            (FilterKind::EwaMip, "kernel") => self.ewa_mip.kernel = parse(k, value)?,
            (FilterKind::EwaMip, "max-anisotropy") => self.ewa_mip.max_anisotropy = parse(k, value)?,
            (FilterKind::Feline, "pyramid-kernel") => self.feline.pyramid.kernel = parse(k, value)?,
            (FilterKind::Feline, "max-probes") => self.feline.max_probes = parse(k, value)?,
            (FilterKind::Feline, "alpha") => self.feline.alpha = parse(k, value)?,
            (FilterKind::Stochastic, "pyramid-kernel") => self.stochastic.pyramid.kernel = parse(k, value)?,
            (FilterKind::Stochastic, "kernel") => self.stochastic.kernel = parse(k, value)?,
            (FilterKind::Stochastic, "max-anisotropy") => self.stochastic.max_anisotropy = parse(k, value)?,
            (FilterKind::Stochastic, "samples") => self.stochastic.samples = parse(k, value)?,
            (FilterKind::Stochastic, "seed") => self.stochastic.seed = parse(k, value)?,
            _ => {
                let keys = Self::keys(kind);
                let valid = if keys.is_empty() {
                    "it has no options".to_string()
                } else {
                    format!("valid: {}", keys.join(", "))
                };
                return Err(Error::invalid("option", format!("filter {kind} has no option {k:?}; {valid}")));
            }
        }
        Ok(())
    }

    /// Set options from `KEY=VALUE` text (the CLI's `--option`).
    ///
    /// # Errors
    /// As [`FilterOptions::set`], and for text without `=`.
    pub fn set_pair(&mut self, kind: FilterKind, pair: &str) -> Result<()> {
        let (key, value) = pair
            .split_once('=')
            .ok_or_else(|| Error::invalid("option", format!("{pair:?}: expected KEY=VALUE")))?;
        self.set(kind, key, value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_listed_key_is_settable_and_unknown_keys_list_the_valid_ones() {
        let sample = |key: &str| match key {
            "pyramid-kernel" => "lanczos3",
            "measure" => "major-axis",
            "extent" => "max-derivative",
            "width" => "support",
            "pattern" => "uniform",
            "kernel" => "gaussian:3",
            "coverage" => "true",
            "max-texels" => "none",
            _ => "3",
        };
        let kinds = FilterKind::all().chain([FilterKind::Repeated(1)]);
        for kind in kinds {
            for key in FilterOptions::keys(kind) {
                let mut options = FilterOptions::default();
                let result = options.set(kind, key, sample(key));
                assert!(result.is_ok(), "{kind} {key}: {result:?}");
            }
            let err = FilterOptions::default().set(kind, "no-such-option", "1").unwrap_err().to_string();
            assert!(err.starts_with("option:") && err.contains("no-such-option"), "{err}");
        }
        let mut options = FilterOptions::default();
        options.set_pair(FilterKind::EwaMip, "max-anisotropy=8").unwrap();
        assert_eq!(options.ewa_mip.max_anisotropy, 8.0);
        options.set_pair(FilterKind::Ewa, "max-texels=none").unwrap();
        assert_eq!(options.ewa.max_texels, None);
        let err = options.set_pair(FilterKind::EwaMip, "max-anisotropy=lots").unwrap_err().to_string();
        assert!(err.starts_with("option max-anisotropy:"), "{err}");
        assert!(options.set_pair(FilterKind::EwaMip, "max-anisotropy").is_err());
        assert!(options.set(FilterKind::Ewa, "max-texels", "0").is_err());
    }
}

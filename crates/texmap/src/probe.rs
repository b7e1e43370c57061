//! Work counters: every filter reports texel reads and multiplies through a [`Probe`].
//!
//! The trait's methods default to doing nothing, so a filter run with [`NoProbe`] compiles
//! to the uncounted code (the model is ripgrep's sink callbacks). [`CountingProbe`] tallies
//! totals and per-lookup maxima; it is per thread and merged after a scan, so counts are the
//! same for any thread count.
//!
//! What counts (fixed here so that the survey's cost table can be checked):
//! - a *texel read* is one texel value obtained through [`crate::Texture::fetch`] (or the
//!   prefiltered structure's equivalent), border texels included;
//! - a *multiply* is one texel value scaled by a weight (one RGBA vector multiply), the unit of
//!   the survey's TIME column (trilinear: 8 reads, 7 multiplies when written as lerps).

/// Receives work counts from filters. Every method is a no-op by default.
pub trait Probe {
    /// `n` texels were read.
    #[inline(always)]
    fn texel_reads(&mut self, _n: u32) {}

    /// `n` texel-by-weight multiplies were done.
    #[inline(always)]
    fn multiplies(&mut self, _n: u32) {}

    /// One filtered lookup has finished (called by the scanner after each pixel's lookup).
    #[inline(always)]
    fn end_lookup(&mut self) {}

    /// Add another probe's counts into this one (per-thread probes after a scan).
    #[inline(always)]
    fn merge(&mut self, _other: &Self)
    where
        Self: Sized,
    {
    }
}

/// The probe that counts nothing and costs nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoProbe;

impl Probe for NoProbe {}

/// Tallies texel reads and multiplies, in total and per lookup.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CountingProbe {
    /// Texel reads over all finished lookups.
    pub texel_reads: u64,
    /// Multiplies over all finished lookups.
    pub multiplies: u64,
    /// Finished lookups.
    pub lookups: u64,
    /// The most texel reads any one lookup did.
    pub max_texel_reads: u64,
    /// The most multiplies any one lookup did.
    pub max_multiplies: u64,
    current_reads: u64,
    current_multiplies: u64,
}

impl CountingProbe {
    /// A probe with all counts zero.
    pub fn new() -> Self {
        Self::default()
    }

    /// Mean texel reads per finished lookup (0 when there were none).
    pub fn mean_texel_reads(&self) -> f64 {
        ratio(self.texel_reads, self.lookups)
    }

    /// Mean multiplies per finished lookup (0 when there were none).
    pub fn mean_multiplies(&self) -> f64 {
        ratio(self.multiplies, self.lookups)
    }

    /// Texel reads of the lookup in progress (not yet ended).
    pub fn pending_texel_reads(&self) -> u64 {
        self.current_reads
    }

    /// Multiplies of the lookup in progress (not yet ended).
    pub fn pending_multiplies(&self) -> u64 {
        self.current_multiplies
    }
}

fn ratio(total: u64, n: u64) -> f64 {
    if n == 0 {
        0.0
    } else {
        total as f64 / n as f64
    }
}

impl Probe for CountingProbe {
    #[inline]
    fn texel_reads(&mut self, n: u32) {
        self.current_reads += u64::from(n);
    }

    #[inline]
    fn multiplies(&mut self, n: u32) {
        self.current_multiplies += u64::from(n);
    }

    #[inline]
    fn end_lookup(&mut self) {
        self.texel_reads += self.current_reads;
        self.multiplies += self.current_multiplies;
        self.max_texel_reads = self.max_texel_reads.max(self.current_reads);
        self.max_multiplies = self.max_multiplies.max(self.current_multiplies);
        self.lookups += 1;
        self.current_reads = 0;
        self.current_multiplies = 0;
    }

    fn merge(&mut self, other: &Self) {
        self.texel_reads += other.texel_reads;
        self.multiplies += other.multiplies;
        self.lookups += other.lookups;
        self.max_texel_reads = self.max_texel_reads.max(other.max_texel_reads);
        self.max_multiplies = self.max_multiplies.max(other.max_multiplies);
        self.current_reads += other.current_reads;
        self.current_multiplies += other.current_multiplies;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counting_probe_tallies_totals_and_maxima() {
        let mut p = CountingProbe::new();
        p.texel_reads(4);
        p.multiplies(3);
        p.end_lookup();
        p.texel_reads(1);
        p.end_lookup();
        assert_eq!((p.texel_reads, p.multiplies, p.lookups), (5, 3, 2));
        assert_eq!((p.max_texel_reads, p.max_multiplies), (4, 3));
        assert_eq!(p.mean_texel_reads(), 2.5);

        let mut q = CountingProbe::new();
        q.texel_reads(9);
        q.end_lookup();
        p.merge(&q);
        assert_eq!((p.texel_reads, p.lookups, p.max_texel_reads), (14, 3, 9));
    }
}

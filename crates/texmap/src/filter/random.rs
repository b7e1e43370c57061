//! Random numbers seeded per pixel, so stochastic filters give the same image for any thread
//! count (and any order of evaluation).

/// A small counter-based generator: SplitMix64 over a state seeded from the pixel, the
/// filter's stream and a caller's seed.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PixelRng {
    state: u64,
}

/// SplitMix64's finalizer (Steele, Lea & Flood 2014): a bijective mix of all 64 bits.
#[inline(always)]
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl PixelRng {
    /// The generator of pixel `(x, y)` for stream `stream` (one per filter family, so two
    /// filters do not share their noise) and a user `seed`.
    #[inline(always)]
    pub fn new(x: u32, y: u32, stream: u32, seed: u64) -> Self {
        let key = (u64::from(y) << 32 | u64::from(x)) ^ mix(seed ^ (u64::from(stream) << 48 | 0x5eed));
        Self { state: mix(key) }
    }

    /// The next 64 random bits.
    #[inline(always)]
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        mix(self.state)
    }

    /// Uniform in `[0, 1)`, 53 bits.
    #[inline(always)]
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_distinct_and_uniform() {
        let a: Vec<u64> = (0..8)
            .map({
                let mut r = PixelRng::new(3, 4, 1, 0);
                move |_| r.next_u64()
            })
            .collect();
        let mut r = PixelRng::new(3, 4, 1, 0);
        assert!(a.iter().all(|&v| v == r.next_u64()));
        assert_ne!(PixelRng::new(3, 4, 1, 0).next_u64(), PixelRng::new(4, 3, 1, 0).next_u64());
        assert_ne!(PixelRng::new(3, 4, 1, 0).next_u64(), PixelRng::new(3, 4, 2, 0).next_u64());
        assert_ne!(PixelRng::new(3, 4, 1, 0).next_u64(), PixelRng::new(3, 4, 1, 1).next_u64());
        // Mean and variance of 1e5 uniforms: 1/2 and 1/12 within 5 standard errors.
        let mut r = PixelRng::new(0, 0, 0, 0);
        let n = 100_000;
        let xs: Vec<f64> = (0..n).map(|_| r.next_f64()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!((mean - 0.5).abs() < 5.0 * (1.0 / 12.0f64 / n as f64).sqrt(), "{mean}");
        assert!((var - 1.0 / 12.0).abs() < 0.002, "{var}");
        assert!(xs.iter().all(|&x| (0.0..1.0).contains(&x)));
    }
}

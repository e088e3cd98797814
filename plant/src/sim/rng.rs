//! Seeded pseudo-random numbers for the sensor models: xoshiro256** (Blackman and Vigna,
//! "Scrambled linear pseudorandom number generators", 2021) seeded through SplitMix64, and
//! Gaussian deviates by the Box-Muller transform. Pure integer arithmetic plus `ln`, `sqrt`,
//! `sin_cos` of the standard library: the same seed gives the same run on the same platform.

/// One SplitMix64 step: advances `state` and returns the next output.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// xoshiro256** generator.
#[derive(Debug, Clone)]
pub struct Rng {
    s: [u64; 4],
    spare_normal: Option<f64>,
}

impl Rng {
    /// A generator for `seed` and an independent `stream` (one per sensor, so adding a sensor
    /// does not change the noise of the others).
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut sm = seed ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03);
        let s = std::array::from_fn(|_| splitmix64(&mut sm));
        Self {
            s,
            spare_normal: None,
        }
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal deviate (Box-Muller; the second deviate of each pair is kept).
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare_normal.take() {
            return z;
        }
        // 1 - u lies in (0, 1]: the logarithm stays finite.
        let r = (-2.0 * (1.0 - self.uniform()).ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * self.uniform()).sin_cos();
        self.spare_normal = Some(r * s);
        r * c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xoshiro256starstar_matches_the_reference_sequence() {
        // Reference implementation (prng.di.unimi.it/xoshiro256starstar.c) from the state
        // {1, 2, 3, 4}: first outputs 11520, 0, 1509978240, 1215971899390074240.
        let mut r = Rng {
            s: [1, 2, 3, 4],
            spare_normal: None,
        };
        let out: Vec<u64> = (0..4).map(|_| r.next_u64()).collect();
        assert_eq!(out, [11520, 0, 1_509_978_240, 1_215_971_899_390_074_240]);
    }

    #[test]
    fn normal_deviates_have_unit_variance_and_repeat_with_the_seed() {
        let n = 200_000;
        let mut r = Rng::new(7, 1);
        let xs: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        // Standard errors for n = 2e5: mean 2.2e-3, variance 3.2e-3; 5 sigma bounds.
        assert!(mean.abs() < 0.011, "mean {mean}");
        assert!((var - 1.0).abs() < 0.016, "variance {var}");
        let mut again = Rng::new(7, 1);
        assert!(xs.iter().take(100).all(|&x| x == again.normal()));
        let mut other = Rng::new(7, 2);
        assert_ne!(xs[0], other.normal());
    }
}

//! The random numbers of the wave components: SplitMix64 (Steele, Lea and Flood, "Fast splittable
//! pseudorandom number generators", OOPSLA 2014), integer arithmetic only, so the same seed gives
//! the same numbers on every platform. A uniform double in [0, 1) takes the top 53 bits.

/// SplitMix64 generator.
#[derive(Clone, Debug)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator started from `seed`.
    pub fn new(seed: u64) -> SplitMix64 {
        SplitMix64 { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform double in [0, 1): `(next_u64() >> 11) * 2^-53`.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_sequence() {
        // The published first five outputs of SplitMix64 for seed 1234567 (the values listed for
        // Vigna's reference splitmix64.c, e.g. by the Rosetta Code task "Pseudo-random
        // numbers/Splitmix64"): an oracle independent of this code.
        let mut g = SplitMix64::new(1234567);
        let want = [6457827717110365317u64, 3203168211198807973, 9817491932198370423, 4593380528125082431, 16408922859458223821];
        for w in want {
            assert_eq!(g.next_u64(), w);
        }
    }

    #[test]
    fn uniform_in_unit_interval_with_the_right_mean() {
        let mut g = SplitMix64::new(42);
        let n = 100_000;
        let mut sum = 0.0;
        for _ in 0..n {
            let u = g.next_f64();
            assert!((0.0..1.0).contains(&u));
            sum += u;
        }
        // mean 1/2, standard error sqrt(1/12/n) = 9.1e-4: 4 standard errors
        assert!((sum / n as f64 - 0.5).abs() < 3.7e-3);
    }
}

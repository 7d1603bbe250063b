//! Keyed bijective permutation of `[0, N)` for Latin hypercube sampling without tables.
//!
//! Latin hypercube sampling (McKay, Beckman & Conover 1979) with `N` samples gives every
//! variable `v` `N` equal-probability strata and hits each exactly once: sample `k` uses
//! stratum `π_v(k)` for a permutation `π_v` of `[0, N)`. Storing `π_v` costs O(N) memory
//! and would tie sample `k` to a table; instead `π_v` is a balanced Feistel network on
//! `2h` bits (`2^{2h} ≥ N`, so fewer than 4N codes) keyed by (seed, v), restricted to
//! `[0, N)` by cycle walking (Black & Rogaway 2002, "Ciphers with arbitrary finite
//! domains"): apply the network until the value falls inside `[0, N)`. A Feistel network
//! is a bijection of `[0, 2^{2h})` for any round function, and cycle walking keeps a
//! bijection on the subset, so `π_v(k)` is exact for every `N`, computed in O(1) expected
//! time (fewer than 4 network evaluations on average) from (seed, v, k, N) alone.
//!
//! The round function is the SplitMix64 finaliser (Steele, Lea & Flood 2014) of the
//! right half plus a per-round key; eight rounds.

/// Number of Feistel rounds.
const ROUNDS: usize = 8;

/// SplitMix64 finaliser: a fast 64-bit mixing bijection.
#[inline]
pub(crate) fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A keyed permutation `π` of `[0, n)`.
#[derive(Debug, Clone)]
pub struct FeistelPermutation {
    n: u64,
    half_bits: u32,
    mask: u64,
    keys: [u64; ROUNDS],
}

impl FeistelPermutation {
    /// Permutation of `[0, n)` determined by `key`. `n = 0` gives the empty permutation.
    pub fn new(n: u64, key: u64) -> Self {
        // Bits needed for n − 1, rounded up to an even number (at least 2).
        let bits = if n <= 1 {
            0
        } else {
            64 - (n - 1).leading_zeros()
        };
        let half_bits = bits.div_ceil(2).max(1);
        let mask = if half_bits >= 64 {
            u64::MAX
        } else {
            (1u64 << half_bits) - 1
        };
        let mut state = key;
        let mut keys = [0u64; ROUNDS];
        for k in keys.iter_mut() {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            *k = mix64(state);
        }
        Self {
            n,
            half_bits,
            mask,
            keys,
        }
    }

    /// Domain size `n`.
    pub fn len(&self) -> u64 {
        self.n
    }

    /// `true` for the empty domain.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// One pass of the Feistel network on `[0, 2^{2h})`.
    #[inline]
    fn network(&self, x: u64) -> u64 {
        let mut left = (x >> self.half_bits) & self.mask;
        let mut right = x & self.mask;
        for &k in &self.keys {
            let f = mix64(right ^ k) & self.mask;
            let next = left ^ f;
            left = right;
            right = next;
        }
        (left << self.half_bits) | right
    }

    /// `π(i)` for `i < n` (panics otherwise: callers check ranges).
    #[inline]
    pub fn apply(&self, i: u64) -> u64 {
        assert!(i < self.n, "permutation index {i} outside [0, {})", self.n);
        let mut x = i;
        loop {
            x = self.network(x);
            if x < self.n {
                return x;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn is_a_bijection_for_many_sizes() {
        for n in [
            1u64, 2, 3, 4, 5, 7, 8, 15, 16, 17, 100, 1000, 1023, 1025, 4097,
        ] {
            for key in [0u64, 1, 0xdead_beef] {
                let p = FeistelPermutation::new(n, key);
                let mut seen = vec![false; n as usize];
                for i in 0..n {
                    let j = p.apply(i);
                    assert!(j < n);
                    assert!(!seen[j as usize], "n={n}: {j} hit twice");
                    seen[j as usize] = true;
                }
            }
        }
    }

    #[test]
    fn keys_give_different_permutations() {
        let a = FeistelPermutation::new(1000, 1);
        let b = FeistelPermutation::new(1000, 2);
        let same = (0..1000).filter(|&i| a.apply(i) == b.apply(i)).count();
        assert!(same < 20, "{same} fixed coincidences"); // ~1 expected for random pairs
        let identity = (0..1000).filter(|&i| a.apply(i) == i).count();
        assert!(identity < 20, "{identity} fixed points");
    }

    #[test]
    fn huge_domain_is_fine() {
        let n = u64::MAX - 5;
        let p = FeistelPermutation::new(n, 42);
        for i in [0, 1, n / 2, n - 1] {
            assert!(p.apply(i) < n);
        }
    }
}

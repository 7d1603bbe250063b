//! Shards: `I/N` with a **0-based** index `I ∈ [0, N)` (as Slurm array task ids and
//! Rust indices count), and the contiguous slice of `[0, total)` each shard evaluates.
//!
//! Shard `i` of `n` covers `[⌊i·T/n⌋, ⌊(i+1)·T/n⌋)` (computed in 128-bit integers): the
//! slices are contiguous, disjoint, cover `[0, T)` exactly, and their sizes differ by at
//! most one (uneven splits are fine; with `n > T` some shards are empty).

use super::error::{Result, RobustError};
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// Shard `index` of `count` (0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Shard {
    /// 0-based index, `< count`.
    pub index: u32,
    /// Number of shards, `≥ 1`.
    pub count: u32,
}

impl Shard {
    /// The whole run as a single shard, `0/1`.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Checked constructor.
    pub fn new(index: u32, count: u32) -> Result<Self> {
        let spec = format!("{index}/{count}");
        if count == 0 {
            return Err(RobustError::InvalidShard {
                spec,
                reason: "shard count must be at least 1",
            });
        }
        if index >= count {
            return Err(RobustError::InvalidShard {
                spec,
                reason: "shard index must be below the count",
            });
        }
        Ok(Self { index, count })
    }

    /// Samples of this shard out of `total`.
    pub fn range(&self, total: u64) -> Range<u64> {
        let at = |i: u32| ((i as u128 * total as u128) / self.count as u128) as u64;
        at(self.index)..at(self.index + 1)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = RobustError;
    /// Parse `I/N` (decimal digits only, surrounding spaces ignored).
    fn from_str(s: &str) -> Result<Self> {
        let err = |reason| RobustError::InvalidShard {
            spec: s.to_string(),
            reason,
        };
        let (i, n) = s.trim().split_once('/').ok_or_else(|| err("missing '/'"))?;
        let num = |t: &str| -> Result<u32> {
            if t.is_empty() || !t.bytes().all(|b| b.is_ascii_digit()) {
                return Err(err("index and count must be decimal integers"));
            }
            t.parse().map_err(|_| err("number too large"))
        };
        let (i, n) = (num(i)?, num(n)?);
        Shard::new(i, n).map_err(|e| match e {
            RobustError::InvalidShard { reason, .. } => err(reason),
            e => e,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_cover_exactly_with_uneven_splits() {
        for total in [0u64, 1, 2, 10, 1001, 10_007] {
            for count in [1u32, 2, 3, 7, 16] {
                let mut next = 0;
                let mut sizes = vec![];
                for i in 0..count {
                    let r = Shard::new(i, count).unwrap().range(total);
                    assert_eq!(r.start, next);
                    next = r.end;
                    sizes.push(r.end - r.start);
                }
                assert_eq!(next, total);
                let (mn, mx) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
                assert!(mx - mn <= 1);
            }
        }
    }

    #[test]
    fn parses_and_rejects() {
        assert_eq!(
            "2/3".parse::<Shard>().unwrap(),
            Shard { index: 2, count: 3 }
        );
        assert_eq!(" 0/1 ".parse::<Shard>().unwrap(), Shard::WHOLE);
        for bad in [
            "3/3",
            "4/3",
            "0/0",
            "garbage",
            "1/",
            "/3",
            "-1/3",
            "+1/3",
            "1/3/4",
            "a/b",
            "99999999999/3",
        ] {
            assert!(
                matches!(bad.parse::<Shard>(), Err(RobustError::InvalidShard { .. })),
                "{bad}"
            );
        }
        assert_eq!(Shard { index: 1, count: 4 }.to_string(), "1/4");
    }
}

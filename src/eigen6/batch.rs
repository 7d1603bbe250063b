//! One batch of up to [`LANES`] generalised problems `K φ = λ M φ` (or, in a nominal
//! modal basis, `A y = λ y`, `φ = W y`): fill the lanes, pad a short batch, solve, read
//! each design's results back. The batched callers (the optimizer's evaluator, the
//! robust objective, the tolerance sweep) go through this type and only differ in what
//! they put in.
//!
//! Padding: lanes `n..LANES` of a batch of `n` problems receive lane 0's packed matrix
//! before the solve. The lanes are not independent: the small-angle series and the
//! stop of the sweeps are decided for all lanes together ([`super::lanes`]), so the
//! padding takes part in the results' last bits; it is always lane 0, whatever the
//! caller. The mass data ([`MassLanes`], or the [`ModalBasis`]) stays the caller's
//! (one per run, or per lane in a sweep); its padded lanes are whatever the caller left.
//!
//! Read-back: `λ_j` in rad²/s² ascending, `f_j = √max(λ_j, 0) / 2π` in Hz, modes as the
//! columns of a `Matrix6` (`Φᵀ M Φ = I`). Nothing here allocates.

use super::basis::{solve_lanes_in_basis, ModalBasis};
use super::lanes::{pack_lane, solve_lanes, GenEigenLanes, KLanes, MassLanes, LANES};
use nalgebra::Matrix6;
use std::f64::consts::PI;

/// Stiffness input and results of one batch of [`LANES`] problems (SoA, on the stack).
#[derive(Clone, Debug)]
pub struct Batch {
    k: KLanes,
    out: GenEigenLanes,
}

impl Default for Batch {
    fn default() -> Self {
        Self::new()
    }
}

impl Batch {
    /// An empty batch (all entries zero).
    pub fn new() -> Self {
        Batch {
            k: [[0.0; LANES]; 21],
            out: GenEigenLanes::default(),
        }
    }

    /// Zeroes the stiffness input (before a batch whose lanes are accumulated into).
    pub fn clear(&mut self) {
        self.k = [[0.0; LANES]; 21];
    }

    /// Lane `lane` gets `K` (lower triangle read).
    pub fn set(&mut self, lane: usize, k: &Matrix6<f64>) {
        pack_lane(k, lane, &mut self.k);
    }

    /// Lane `lane` gets a packed upper triangle (`lanes::packed_index` order), e.g.
    /// `A = Wᵀ K W` from [`ModalBasis::project`].
    pub fn set_packed(&mut self, lane: usize, a: &[f64; 21]) {
        for (dst, &v) in self.k.iter_mut().zip(a) {
            dst[lane] = v;
        }
    }

    /// The packed input of every lane, for callers that accumulate it in place
    /// ([`super::basis::accumulate_terms`]).
    pub fn packed_mut(&mut self) -> &mut KLanes {
        &mut self.k
    }

    /// Copies lane 0's input into lanes `n..` (see the module docs).
    fn pad(&mut self, n: usize) {
        debug_assert!((1..=LANES).contains(&n), "batch of {n} problems");
        for a in self.k.iter_mut() {
            let first = a[0];
            for x in &mut a[n..] {
                *x = first;
            }
        }
    }

    /// Solves lanes `0..n` (`1 ≤ n ≤ LANES`) with the mass data `mass` (padded first).
    pub fn solve(&mut self, n: usize, mass: &MassLanes) {
        self.pad(n);
        solve_lanes(mass, &self.k, &mut self.out);
    }

    /// Solves lanes `0..n` in the modal basis `basis` (input `A = Wᵀ K W`; padded first).
    pub fn solve_in_basis(&mut self, n: usize, basis: &ModalBasis) {
        self.pad(n);
        solve_lanes_in_basis(basis, &self.k, &mut self.out);
    }

    /// `λ_j` of lane `lane` (rad²/s², ascending).
    pub fn eigenvalues(&self, lane: usize) -> [f64; 6] {
        std::array::from_fn(|j| self.out.eigenvalues[j][lane])
    }

    /// `f_j = √max(λ_j, 0) / 2π` of lane `lane` (Hz, ascending).
    pub fn frequencies_hz(&self, lane: usize) -> [f64; 6] {
        std::array::from_fn(|j| self.out.eigenvalues[j][lane].max(0.0).sqrt() / (2.0 * PI))
    }

    /// Mass-normalised modes of lane `lane` as columns.
    pub fn modes(&self, lane: usize) -> Matrix6<f64> {
        Matrix6::from_fn(|i, j| self.out.modes[j][i][lane])
    }
}

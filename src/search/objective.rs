//! The objective contract and the chunked, deterministic batch evaluator.
//!
//! Every solver of [`crate::search`] works in normalised coordinates `u ∈ [0,1]ⁿ`
//! (dimensionless). A problem maps `u` to its physical design variables itself.
//!
//! # Determinism
//! A batch of `m` points is split into fixed-size chunks of `chunk` points
//! (default [`DEFAULT_CHUNK`]); the chunks run as rayon tasks (`par_chunks`).
//! The value of a point depends only on that point, so the output is bit-identical
//! whatever the number of threads and whatever the scheduling. Chunks rather than one
//! task per point because one mount evaluation costs about 1–2 µs, the same order as
//! a rayon task.
//!
//! # Sanitising
//! Objectives may return NaN or ±∞ (a singular stiffness matrix, an invalid design).
//! [`Evaluator::eval`] replaces every non-finite value by a finite `penalty`
//! (default [`DEFAULT_PENALTY`]) before any solver sees it, so that comparisons are
//! total and Nelder–Mead's simplex statistics stay finite. A value of −∞ is also a
//! failed evaluation, not a record: it is penalised too.

use rayon::prelude::*;

use super::SearchError;

/// Default number of points per rayon task.
pub const DEFAULT_CHUNK: usize = 64;

/// Default finite cost given to a point whose objective value is NaN or ±∞.
/// Large enough to lose against any sensible design, small enough that its square
/// (used by Nelder–Mead's standard-deviation test) stays finite.
pub const DEFAULT_PENALTY: f64 = 1.0e30;

/// A cost over the unit box \[0,1\]^n, evaluated for many points at once.
pub trait BatchObjective: Sync {
    /// Number of design variables `n`.
    fn dim(&self) -> usize;
    /// Evaluate `out.len()` points stored row-major in `points` (len = out.len()*dim). Values may be non-finite;
    /// the engine must sanitise (NaN/±inf → a large finite penalty) before any solver sees them.
    fn eval_batch(&self, points: &[f64], out: &mut [f64]);
}

impl<T: BatchObjective + ?Sized> BatchObjective for &T {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn eval_batch(&self, points: &[f64], out: &mut [f64]) {
        (**self).eval_batch(points, out)
    }
}

/// Adapts a point-wise cost `f(u) -> cost` to [`BatchObjective`].
#[derive(Clone, Debug)]
pub struct PointwiseObjective<F> {
    dim: usize,
    f: F,
}

impl<F: Fn(&[f64]) -> f64 + Sync> PointwiseObjective<F> {
    /// Wraps `f`, a cost of one point `u` (slice of length `dim`).
    pub fn new(dim: usize, f: F) -> Self {
        Self { dim, f }
    }
}

impl<F: Fn(&[f64]) -> f64 + Sync> BatchObjective for PointwiseObjective<F> {
    fn dim(&self) -> usize {
        self.dim
    }
    fn eval_batch(&self, points: &[f64], out: &mut [f64]) {
        for (p, o) in points.chunks_exact(self.dim).zip(out.iter_mut()) {
            *o = (self.f)(p);
        }
    }
}

/// Replaces a non-finite cost by `penalty`.
#[inline]
pub fn sanitise(value: f64, penalty: f64) -> f64 {
    if value.is_finite() {
        value
    } else {
        penalty
    }
}

/// The engine's view of an objective: chunked parallel evaluation plus sanitising.
///
/// It is also the argmin problem type of the swarm solver ([`super::spso::Spso`]).
#[derive(Debug)]
pub struct Evaluator<'a, B: ?Sized> {
    objective: &'a B,
    chunk: usize,
    penalty: f64,
}

impl<B: ?Sized> Clone for Evaluator<'_, B> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<B: ?Sized> Copy for Evaluator<'_, B> {}

impl<'a, B: BatchObjective + ?Sized> Evaluator<'a, B> {
    /// Evaluator with `chunk` points per rayon task and a finite `penalty` for
    /// non-finite values. Errors if `dim() == 0`, `chunk == 0` or `penalty` is not finite.
    pub fn new(objective: &'a B, chunk: usize, penalty: f64) -> Result<Self, SearchError> {
        if objective.dim() == 0 {
            return Err(SearchError::InvalidConfig {
                field: "objective.dim",
                reason: "the objective must have at least one variable".into(),
            });
        }
        if chunk == 0 {
            return Err(SearchError::InvalidConfig {
                field: "chunk",
                reason: "chunk size must be at least 1".into(),
            });
        }
        if !penalty.is_finite() {
            return Err(SearchError::InvalidConfig {
                field: "penalty",
                reason: format!("penalty must be finite, got {penalty}"),
            });
        }
        Ok(Self {
            objective,
            chunk,
            penalty,
        })
    }

    /// Evaluator with [`DEFAULT_CHUNK`] and [`DEFAULT_PENALTY`].
    pub fn with_defaults(objective: &'a B) -> Result<Self, SearchError> {
        Self::new(objective, DEFAULT_CHUNK, DEFAULT_PENALTY)
    }

    /// Number of variables.
    pub fn dim(&self) -> usize {
        self.objective.dim()
    }

    /// The finite value given to failed evaluations.
    pub fn penalty(&self) -> f64 {
        self.penalty
    }

    /// Evaluates `out.len()` points (row-major in `points`) and sanitises the values.
    /// A batch of at most one chunk runs on the calling thread.
    ///
    /// # Panics
    /// If `points.len() != out.len() * dim`.
    pub fn eval(&self, points: &[f64], out: &mut [f64]) {
        let n = self.dim();
        assert_eq!(points.len(), out.len() * n, "points/out length mismatch");
        let penalty = self.penalty;
        let run = |p: &[f64], o: &mut [f64]| {
            self.objective.eval_batch(p, o);
            for v in o.iter_mut() {
                *v = sanitise(*v, penalty);
            }
        };
        if out.len() <= self.chunk {
            run(points, out);
        } else {
            points
                .par_chunks(self.chunk * n)
                .zip(out.par_chunks_mut(self.chunk))
                .for_each(|(p, o)| run(p, o));
        }
    }

    /// Evaluates one point on the calling thread, sanitised.
    pub fn eval_one(&self, point: &[f64]) -> f64 {
        let mut out = [0.0];
        self.eval(point, &mut out);
        out[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Weird;
    impl BatchObjective for Weird {
        fn dim(&self) -> usize {
            2
        }
        fn eval_batch(&self, points: &[f64], out: &mut [f64]) {
            for (p, o) in points.chunks_exact(2).zip(out.iter_mut()) {
                *o = match (p[0] * 4.0) as usize {
                    0 => f64::NAN,
                    1 => f64::INFINITY,
                    2 => f64::NEG_INFINITY,
                    _ => p[0] + p[1],
                };
            }
        }
    }

    #[test]
    fn non_finite_values_become_the_penalty() {
        let ev = Evaluator::new(&Weird, 3, 7.0).unwrap();
        let pts: Vec<f64> = (0..200).flat_map(|i| [i as f64 / 200.0, 0.25]).collect();
        let mut out = vec![0.0; 200];
        ev.eval(&pts, &mut out);
        for (i, v) in out.iter().enumerate() {
            let x = i as f64 / 200.0;
            if x < 0.75 {
                assert_eq!(*v, 7.0, "point {i}");
            } else {
                assert_eq!(*v, x + 0.25);
            }
        }
    }

    #[test]
    fn chunked_parallel_equals_serial() {
        let f = PointwiseObjective::new(3, |u: &[f64]| {
            u.iter().map(|x| (10.0 * x).sin()).sum::<f64>()
        });
        let ev = Evaluator::new(&f, 5, 1e30).unwrap();
        let pts: Vec<f64> = (0..3 * 101).map(|i| (i as f64 * 0.37) % 1.0).collect();
        let mut par = vec![0.0; 101];
        ev.eval(&pts, &mut par);
        for (k, v) in par.iter().enumerate() {
            let serial: f64 = pts[3 * k..3 * k + 3].iter().map(|x| (10.0 * x).sin()).sum();
            assert_eq!(v.to_bits(), serial.to_bits());
        }
    }

    #[test]
    fn invalid_settings_are_rejected() {
        let f = PointwiseObjective::new(0, |_: &[f64]| 0.0);
        assert!(Evaluator::new(&f, 4, 1.0).is_err());
        let g = PointwiseObjective::new(1, |_: &[f64]| 0.0);
        assert!(Evaluator::new(&g, 0, 1.0).is_err());
        assert!(Evaluator::new(&g, 4, f64::INFINITY).is_err());
    }
}

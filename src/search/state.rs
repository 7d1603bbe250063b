//! The strategy's complete state ([`SearchState`]: counters, round, best, history,
//! phases, candidates, and the running swarm or polish with its argmin state), which a
//! [`super::Checkpoint`] stores. Argmin states are serialised with their five
//! non-finite-capable cost fields as IEEE-754 bit patterns (JSON has no ±∞/NaN).

use argmin::core::PopulationState;
use serde::{Deserialize, Serialize};

use super::config::SearchConfig;
use super::nelder_mead::{BoxNelderMead, NmState};
use super::result::{HistoryRow, PhaseInfo, PhaseKind};
use super::spso::Spso;

/// A point and its cost (box coordinates).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Candidate {
    pub(crate) point: Vec<f64>,
    pub(crate) cost: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct SwarmRun {
    pub(super) solver: Spso,
    #[serde(with = "population_state_json")]
    pub(super) state: PopulationState<Vec<f64>, f64>,
    pub(super) evaluations: u64,
    pub(super) iterations: u64,
}

#[derive(Clone, Serialize, Deserialize)]
pub(crate) struct PolishRun {
    pub(super) solver: BoxNelderMead,
    #[serde(with = "nm_state_json")]
    pub(super) state: NmState,
    pub(super) evaluations: u64,
    pub(super) iterations: u64,
    /// Evaluations this polish may use.
    pub(super) allowance: u64,
}

#[derive(Clone, Serialize, Deserialize)]
pub(crate) enum Phase {
    Swarm {
        restart: u64,
        run: Option<Box<SwarmRun>>,
    },
    Polish {
        queue: Vec<Candidate>,
        index: usize,
        run: Option<Box<PolishRun>>,
    },
    Done,
}

/// Everything a checkpoint stores (see [`Checkpoint`]).
#[derive(Clone, Serialize, Deserialize)]
pub(crate) struct SearchState {
    pub(crate) config: SearchConfig,
    pub(crate) dim: usize,
    pub(crate) evaluations: u64,
    pub(crate) iterations: u64,
    pub(super) swarm_evaluations: u64,
    /// Round number (a round = swarms, then their polish); rounds repeat while the
    /// budget lasts.
    pub(super) round: u64,
    /// Evaluation count at which the current round's swarm share ends.
    pub(super) swarm_limit: u64,
    /// Restart index of the next swarm.
    pub(super) next_restart: u64,
    /// In the final refinement (Nelder–Mead restarts from the overall best).
    #[serde(default)]
    pub(super) refining: bool,
    /// Best cost when the current refinement polish started.
    #[serde(default)]
    pub(super) refine_from: f64,
    pub(super) best: Option<Candidate>,
    pub(super) history: Vec<HistoryRow>,
    pub(super) phases: Vec<PhaseInfo>,
    pub(super) candidates: Vec<Candidate>,
    pub(super) phase: Phase,
}

impl SearchState {
    pub(crate) fn is_done(&self) -> bool {
        matches!(self.phase, Phase::Done)
    }

    pub(super) fn record(&mut self, point: &[f64], cost: f64) {
        let better = match &self.best {
            None => true,
            Some(b) => cost < b.cost,
        };
        if better {
            match &mut self.best {
                Some(b) => {
                    b.point.clear();
                    b.point.extend_from_slice(point);
                    b.cost = cost;
                }
                None => {
                    self.best = Some(Candidate {
                        point: point.to_vec(),
                        cost,
                    })
                }
            }
            self.history.push(HistoryRow {
                evaluations: self.evaluations,
                best_cost: cost,
            });
        }
    }

    pub(super) fn current_kind(&self) -> Option<PhaseKind> {
        match &self.phase {
            Phase::Swarm { restart, .. } => Some(PhaseKind::Swarm { restart: *restart }),
            Phase::Polish { index, .. } => Some(PhaseKind::Polish { candidate: *index }),
            Phase::Done => None,
        }
    }
}

/// Serde adapters that store argmin states with their non-finite cost fields as bit
/// patterns (see the module docs).
macro_rules! argmin_state_json {
    ($module:ident, $ty:ty) => {
        pub(crate) mod $module {
            use serde::{Deserialize, Deserializer, Serialize, Serializer};

            #[derive(Serialize, Deserialize)]
            struct Stored {
                /// `cost, prev_cost, best_cost, prev_best_cost, target_cost` as `f64::to_bits`.
                cost_bits: [u64; 5],
                state: $ty,
            }

            pub(crate) fn serialize<S: Serializer>(s: &$ty, ser: S) -> Result<S::Ok, S::Error> {
                let mut state = s.clone();
                let cost_bits = [
                    state.cost.to_bits(),
                    state.prev_cost.to_bits(),
                    state.best_cost.to_bits(),
                    state.prev_best_cost.to_bits(),
                    state.target_cost.to_bits(),
                ];
                state.cost = 0.0;
                state.prev_cost = 0.0;
                state.best_cost = 0.0;
                state.prev_best_cost = 0.0;
                state.target_cost = 0.0;
                Stored { cost_bits, state }.serialize(ser)
            }

            pub(crate) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<$ty, D::Error> {
                let Stored {
                    cost_bits: b,
                    mut state,
                } = Stored::deserialize(d)?;
                state.cost = f64::from_bits(b[0]);
                state.prev_cost = f64::from_bits(b[1]);
                state.best_cost = f64::from_bits(b[2]);
                state.prev_best_cost = f64::from_bits(b[3]);
                state.target_cost = f64::from_bits(b[4]);
                Ok(state)
            }
        }
    };
}

argmin_state_json!(
    population_state_json,
    argmin::core::PopulationState<Vec<f64>, f64>
);
argmin_state_json!(nm_state_json, crate::search::nelder_mead::NmState);

#[cfg(test)]
mod tests {
    use super::*;
    use argmin::core::State;

    #[derive(Serialize, Deserialize)]
    struct Holder {
        #[serde(with = "population_state_json")]
        s: PopulationState<Vec<f64>, f64>,
    }

    #[test]
    fn argmin_state_with_infinities_round_trips() {
        let mut s: PopulationState<Vec<f64>, f64> = PopulationState::new();
        s = s.individual(vec![0.1, 1.0 / 3.0]).cost(2.5);
        s.update();
        s.increment_iter();
        assert!(s.prev_best_cost.is_infinite() && s.target_cost.is_infinite());
        let json = serde_json::to_string(&Holder { s: s.clone() }).unwrap();
        let back: Holder = serde_json::from_str(&json).unwrap();
        assert_eq!(back.s, s);
    }
}

//! `mountopt optimize`: the mount-design objective ([`evaluator`]), the run driver with
//! progress, checkpoints and resume ([`run`]), the outputs ([`output`]), the robust
//! objective ([`robust`]), and the full-vehicle step ([`vehicle`]) with the vehicle it
//! uses ([`vehicle_step`], held by the evaluator).

pub mod best_toml;
pub mod evaluator;
pub mod output;
pub mod robust;
pub mod run;
pub mod setup;
pub mod vehicle;
pub mod vehicle_step;

pub use evaluator::{Assessment, DesignEvaluator};

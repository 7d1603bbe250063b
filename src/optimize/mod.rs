//! `mountopt optimize`: the mount-design objective ([`evaluator`]), the run driver with
//! progress, checkpoints and resume ([`run`]), and the outputs ([`output`]).

pub mod evaluator;
pub mod output;
pub mod robust;
pub mod run;
pub mod vehicle;
pub mod vehicle_step;

pub use evaluator::{Assessment, DesignEvaluator};

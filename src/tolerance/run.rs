//! The tolerance run of `mountopt robust` and `mountopt merge`, as [`crate::optimize::run`]
//! is that of `optimize`: the settings (command line over `[tolerance]` over defaults),
//! the sweep of one shard in fixed chunks, the optional second pass that lists every
//! sample, the merge of shard results with its identity check, and the output files as
//! named [`Output`]s for [`crate::io::write_outputs`].
//!
//! Files of a run directory: `meta.json` ([`MetaFile`]: the [`SweepMeta`] — problem,
//! nominal modes, parameters; merge checks it — and the checksum of `partial.json`'s
//! content), `partial.json` (the shard's streaming statistics), and
//! for a whole, complete run (or a merge) `robust.json` ([`report`]); with
//! `--keep-samples`, `samples.csv` (one row per sample: index, parameters, outputs).
//!
//! Determinism: samples are accumulated in chunks of [`CHUNK`] samples aligned to
//! absolute sample indices, the same in every shard, so merged shards give the result of
//! one run bit for bit.

use super::sweep::{report, MissingOutput, SweepMeta, ToleranceSweep, BLOCK, DEFAULT_SAMPLES};
use crate::error::FieldError;
use crate::io::Output;
use crate::problem::LoadedProblem;
use crate::robust::{
    merge_partials, sweep_blocks, Method, Partial, RobustError, Sampler, Shard, SweepOptions,
    SweepSpec,
};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// `meta.json`: the sweep's [`SweepMeta`] and the [`Partial::checksum`] of the
/// directory's `partial.json`, which [`read_shard`] verifies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetaFile {
    /// What the report needs besides the statistics.
    #[serde(flatten)]
    pub meta: SweepMeta,
    /// Checksum of `partial.json`'s content (absent in files of older versions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub partial_checksum: Option<String>,
}

/// Samples per chunk (a unit of parallel work and of in-order accumulation). Fixed: the
/// same for every shard, so merged results equal one run.
pub const CHUNK: u64 = 4096;

/// Errors of a tolerance run or merge.
#[derive(Debug, thiserror::Error)]
pub enum ToleranceRunError {
    /// A bad setting (exit code 2 in the binary).
    #[error("{0}")]
    Input(String),
    /// A `[tolerance]` (or objective) field is invalid.
    #[error(transparent)]
    Field(#[from] FieldError),
    /// The sampling or statistics engine refused the run.
    #[error("tolerance sweep: {0}")]
    Sweep(#[from] RobustError),
    /// The statistics lack an output of the report.
    #[error(transparent)]
    Report(#[from] MissingOutput),
}

/// Settings from the command line; `None` = take `[tolerance]`, then the default.
#[derive(Debug, Clone, Copy, Default)]
pub struct Overrides {
    /// Sample count (default [`DEFAULT_SAMPLES`]).
    pub samples: Option<u64>,
    /// Root seed (default 0).
    pub seed: Option<u64>,
    /// Sampling method (default Monte Carlo).
    pub method: Option<Method>,
}

/// The resolved settings of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Sample count, ≥ 1.
    pub samples: u64,
    /// Root seed.
    pub seed: u64,
    /// Sampling method.
    pub method: Method,
}

/// Command line over `[tolerance]` over defaults; zero samples is an input error.
pub fn settings(problem: &LoadedProblem, cli: Overrides) -> Result<Settings, ToleranceRunError> {
    let tol = problem.tolerance.as_ref();
    let samples = cli
        .samples
        .or(tol.and_then(|t| t.samples))
        .unwrap_or(DEFAULT_SAMPLES);
    if samples == 0 {
        return Err(ToleranceRunError::Input(
            "--samples: expected at least 1 sample".into(),
        ));
    }
    let seed = cli.seed.or(tol.and_then(|t| t.seed)).unwrap_or(0);
    let method = cli
        .method
        .or(tol.and_then(|t| t.method))
        .unwrap_or_default();
    Ok(Settings {
        samples,
        seed,
        method,
    })
}

/// One prepared run: the sweep of a problem, its specification and the shard to do.
#[derive(Debug, Clone)]
pub struct ToleranceRun {
    /// The sweep (model, tolerances, objective).
    pub sweep: ToleranceSweep,
    /// Sampling and outputs.
    pub spec: SweepSpec,
    /// The shard of the samples this process does.
    pub shard: Shard,
}

/// A finished (or stopped) shard.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// Streaming statistics of the samples done.
    pub partial: Partial,
    /// Metadata (`meta.json`).
    pub meta: SweepMeta,
    /// `robust.json`, for a whole run that completed.
    pub report: Option<super::sweep::RobustReport>,
}

impl ToleranceRun {
    /// Validate `[tolerance]` and resolve the settings.
    pub fn new(
        problem: &LoadedProblem,
        cli: Overrides,
        shard: Shard,
    ) -> Result<Self, ToleranceRunError> {
        let sweep = ToleranceSweep::new(problem)?;
        let s = settings(problem, cli)?;
        let spec = sweep.spec(s.samples, s.seed, s.method);
        Ok(Self { sweep, spec, shard })
    }

    /// The samples of this shard.
    pub fn range(&self) -> Range<u64> {
        self.shard.range(self.spec.sampling.samples)
    }

    /// Sweep the shard in [`CHUNK`]-sample chunks; `progress(done, total)` after each wave,
    /// `stop` checked between waves.
    pub fn run(
        &self,
        progress: Option<&(dyn Fn(u64, u64) + Sync)>,
        stop: Option<&AtomicBool>,
    ) -> Result<RunOutcome, ToleranceRunError> {
        let options = SweepOptions {
            progress,
            stop,
            chunk_size: CHUNK,
        };
        let sw = &self.sweep;
        let partial = sweep_blocks(
            &self.spec,
            self.shard,
            || sw.state(),
            |s, p, out, n| sw.evaluate_block(s, p, out, n),
            BLOCK,
            &options,
        )?;
        let meta = sw.meta();
        let report = if partial.complete && self.shard == Shard::WHOLE {
            Some(report(&partial, &meta)?)
        } else {
            None
        };
        Ok(RunOutcome {
            partial,
            meta,
            report,
        })
    }

    /// `samples.csv` of this shard into `w`: a sequential second pass over the samples,
    /// so rows are in sample order whatever the thread count. Columns: `sample`, the
    /// parameters, the outputs (`{:e}`).
    pub fn write_samples(&self, w: &mut dyn Write) -> Result<(), ToleranceRunError> {
        let spec = &self.spec;
        let sampler = Sampler::new(&spec.sampling)?;
        let mut scratch = sampler.scratch();
        let mut values = vec![0.0; sampler.dimension()];
        let mut out = vec![f64::NAN; spec.outputs.len()];
        let mut state = self.sweep.state();
        let mut csv = csv::Writer::from_writer(w);
        let csv_err = |e: csv::Error| ToleranceRunError::Input(format!("samples.csv: {e}"));
        let mut header = vec!["sample".to_string()];
        header.extend(spec.sampling.parameters.iter().map(|p| p.name.clone()));
        header.extend(spec.outputs.iter().map(|o| o.name.clone()));
        csv.write_record(&header).map_err(csv_err)?;
        for k in self.range() {
            sampler.sample(k, &mut scratch, &mut values);
            out.fill(f64::NAN);
            self.sweep.evaluate(&mut state, &values, &mut out);
            let mut row = vec![k.to_string()];
            row.extend(values.iter().map(|v| format!("{v:e}")));
            // A sample that could not be solved has no outputs: empty cells, not `NaN`.
            row.extend(out.iter().map(|v| {
                if v.is_finite() {
                    format!("{v:e}")
                } else {
                    String::new()
                }
            }));
            csv.write_record(&row).map_err(csv_err)?;
        }
        csv.flush()
            .map_err(|e| ToleranceRunError::Input(format!("samples.csv: {e}")))?;
        Ok(())
    }
}

/// The files of a run (or merge) directory: `meta.json`, `partial.json`, and
/// `robust.json` when there is a report.
pub fn outputs(o: &RunOutcome) -> serde_json::Result<Vec<Output>> {
    let meta = MetaFile {
        meta: o.meta.clone(),
        partial_checksum: Some(o.partial.checksum()),
    };
    let mut files = vec![
        Output::json("meta.json", &meta)?,
        Output::new("partial.json", o.partial.to_json()),
    ];
    if let Some(r) = &o.report {
        files.push(Output::json("robust.json", r)?);
    }
    Ok(files)
}

/// Read one shard directory: `partial.json` and `meta.json`, and check them: the
/// partial's numbers agree with each other ([`Partial::check_consistency`]) and its
/// content is the one `meta.json` has the checksum of. Errors name the file.
pub fn read_shard(dir: &Path) -> Result<(Partial, SweepMeta), ToleranceRunError> {
    let file = dir.join("partial.json");
    let meta_file = dir.join("meta.json");
    let bad =
        |f: &Path, m: String| ToleranceRunError::Input(format!("merge: `{}`: {m}", f.display()));
    let p = Partial::read_json(&file).map_err(|e| bad(&file, e.to_string()))?;
    let text = std::fs::read_to_string(&meta_file)
        .map_err(|e| bad(&meta_file, format!("cannot read it: {e}")))?;
    let m: MetaFile = serde_json::from_str(&text).map_err(|e| bad(&meta_file, e.to_string()))?;
    p.check_consistency()
        .map_err(|e| bad(&file, e.to_string()))?;
    let Some(recorded) = &m.partial_checksum else {
        return Err(bad(
            &meta_file,
            "no `partial_checksum` (a shard of an older mountopt version): run the shard again"
                .into(),
        ));
    };
    let actual = p.checksum();
    if *recorded != actual {
        return Err(bad(
            &file,
            format!(
                "its content has checksum {actual}, but `{}` records {recorded}: the file was changed after the run (or comes from another run)",
                meta_file.display()
            ),
        ));
    }
    Ok((p, m.meta))
}

/// Merge shard directories into one result: every shard must come from the same problem
/// and design (equal `meta.json`; merge never mixes runs), then the partials are merged
/// ([`merge_partials`] checks the run identity and the shard cover) and reported.
pub fn merge(dirs: &[PathBuf]) -> Result<RunOutcome, ToleranceRunError> {
    if dirs.is_empty() {
        return Err(ToleranceRunError::Input(
            "merge: give the shard directories to merge".into(),
        ));
    }
    let mut parts = Vec::with_capacity(dirs.len());
    let mut meta: Option<SweepMeta> = None;
    for d in dirs {
        let (p, m) = read_shard(d)?;
        match &meta {
            Some(first) if *first != m => {
                return Err(ToleranceRunError::Input(format!(
                    "merge: `{}` comes from a different problem or design than `{}`; merge never mixes runs",
                    d.display(),
                    dirs[0].display()
                )))
            }
            Some(_) => {}
            None => meta = Some(m),
        }
        parts.push(p);
    }
    let merged =
        merge_partials(&parts).map_err(|e| ToleranceRunError::Input(format!("merge: {e}")))?;
    let meta = meta.unwrap_or_else(|| unreachable!("at least one directory"));
    let report = report(&merged, &meta)?;
    Ok(RunOutcome {
        partial: merged,
        meta,
        report: Some(report),
    })
}

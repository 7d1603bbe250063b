//! `mountopt robust FILE [--samples N] [--method mc|lhs] [--seed S] [--shard I/N] [--out DIR] [--keep-samples]`
//! and `mountopt merge DIR... --out DIR`.

use super::{check_out_dir, InputError};
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use mountopt::error::ProblemError;
use mountopt::io::write_atomic;
use mountopt::robust::{merge_partials, sweep_blocks, Method, Partial, Shard, SweepOptions};
use mountopt::tolerance::sweep::{
    report, summary_table, SweepMeta, ToleranceSweep, BLOCK, DEFAULT_SAMPLES, OUTPUTS,
};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);

/// Samples per chunk (a unit of parallel work and of in-order accumulation). Fixed: the
/// same for every shard, so merged results equal one run.
const CHUNK: u64 = 4096;

fn invalid(file: &Path, error: mountopt::error::FieldError) -> InputError {
    InputError::Problem(ProblemError::Invalid {
        path: file.to_path_buf(),
        error,
    })
}

fn write_json<T: serde::Serialize>(path: &Path, v: &T) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(v)?;
    write_atomic(path, text.as_bytes()).with_context(|| format!("writing {}", path.display()))
}

/// Options of `mountopt robust`.
pub struct RobustArgs<'a> {
    /// Problem file.
    pub file: &'a Path,
    /// Sample count.
    pub samples: Option<u64>,
    /// Method.
    pub method: Option<&'a str>,
    /// Seed.
    pub seed: Option<u64>,
    /// Shard `I/N`.
    pub shard: Option<&'a str>,
    /// Output directory.
    pub out: Option<&'a Path>,
    /// Write every sample to samples.csv.
    pub keep_samples: bool,
    /// No progress output.
    pub quiet: bool,
}

/// Run a tolerance sweep (or one shard of it). Returns whether it was interrupted.
pub fn robust(a: &RobustArgs) -> anyhow::Result<bool> {
    check_out_dir(a.out)?;
    let shard: Shard = match a.shard {
        Some(s) => s.parse().map_err(|e| {
            InputError::Argument(format!(
                "--shard {s:?}: {e}; shards count from 0, as SLURM_ARRAY_TASK_ID"
            ))
        })?,
        None => Shard::WHOLE,
    };
    let problem = mountopt::problem::load(a.file).map_err(InputError::Problem)?;
    let sw = ToleranceSweep::new(&problem).map_err(|e| invalid(a.file, e))?;
    let tol = problem.source.tolerance();
    let samples = a
        .samples
        .or(tol.and_then(|t| t.samples))
        .unwrap_or(DEFAULT_SAMPLES);
    if samples == 0 {
        return Err(InputError::Argument("--samples: expected at least 1 sample".into()).into());
    }
    let seed = a.seed.or(tol.and_then(|t| t.seed)).unwrap_or(0);
    let method = match a.method {
        Some(m) => m
            .parse::<Method>()
            .map_err(|e| InputError::Argument(format!("--method {m:?}: {e}")))?,
        None => tol.and_then(|t| t.method).unwrap_or_default(),
    };
    for w in &problem.warnings {
        eprintln!("warning: {w}");
    }
    let spec = sw.spec(samples, seed, method);
    let dir: PathBuf = match a.out {
        Some(d) => d.to_path_buf(),
        None => Path::new("results").join(format!("{}-robust", problem.name)),
    };
    let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst));
    let range = shard.range(samples);
    let bar = (!a.quiet && std::io::stderr().is_terminal()).then(|| {
        let b = ProgressBar::new(range.end - range.start);
        b.set_style(
            ProgressStyle::with_template(
                "[{elapsed_precise}] {bar:30} {pos}/{len} samples ({per_sec}, ETA {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    });
    let progress = |done: u64, _total: u64| {
        if let Some(b) = &bar {
            b.set_position(done);
        }
    };
    let options = SweepOptions {
        progress: Some(&progress),
        stop: Some(&STOP),
        chunk_size: CHUNK,
    };
    let start = std::time::Instant::now();
    let partial = sweep_blocks(
        &spec,
        shard,
        || sw.state(),
        |s, p, out, n| sw.evaluate_block(s, p, out, n),
        BLOCK,
        &options,
    )
    .map_err(|e| InputError::Argument(format!("tolerance sweep: {e}")))?;
    let secs = start.elapsed().as_secs_f64();
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let meta = sw.meta();
    write_json(&dir.join("meta.json"), &meta)?;
    write_atomic(&dir.join("partial.json"), partial.to_json().as_bytes())
        .with_context(|| format!("writing {}", dir.join("partial.json").display()))?;
    if a.keep_samples {
        write_samples(&sw, &spec, range.clone(), &dir.join("samples.csv"))?;
    }
    if !partial.complete {
        eprintln!(
            "interrupted: partial statistics of the samples done so far are in {}",
            dir.display()
        );
        return Ok(true);
    }
    if shard == Shard::WHOLE {
        let r = report(&partial, &meta);
        write_json(&dir.join("robust.json"), &r)?;
        print!("{}", summary_table(&r));
    } else {
        println!(
            "shard {}/{}: samples {}..{} of {} done; merge the shard directories with `mountopt merge`",
            shard.index, shard.count, range.start, range.end, samples
        );
    }
    let n = range.end - range.start;
    println!(
        "{n} samples in {secs:.2} s ({:.0} samples/s); outputs in {}",
        n as f64 / secs.max(1e-9),
        dir.display()
    );
    Ok(false)
}

/// Write each sample's parameters and outputs (a sequential second pass, so rows are in
/// sample order whatever the thread count).
fn write_samples(
    sw: &ToleranceSweep,
    spec: &mountopt::robust::SweepSpec,
    range: std::ops::Range<u64>,
    path: &Path,
) -> anyhow::Result<()> {
    let sampler = mountopt::robust::Sampler::new(&spec.sampling)?;
    let mut scratch = sampler.scratch();
    let mut values = vec![0.0; sampler.dimension()];
    let mut out = vec![f64::NAN; OUTPUTS];
    let mut state = sw.state();
    let tmp = tempfile::NamedTempFile::new_in(path.parent().unwrap_or(Path::new(".")))?;
    {
        let mut w = csv::Writer::from_writer(std::io::BufWriter::new(tmp.as_file()));
        let mut header = vec!["sample".to_string()];
        header.extend(spec.sampling.parameters.iter().map(|p| p.name.clone()));
        header.extend(spec.outputs.iter().map(|o| o.name.clone()));
        w.write_record(&header)?;
        for k in range {
            sampler.sample(k, &mut scratch, &mut values);
            out.fill(f64::NAN);
            sw.evaluate(&mut state, &values, &mut out);
            let mut row = vec![k.to_string()];
            row.extend(values.iter().map(|v| format!("{v:e}")));
            row.extend(out.iter().map(|v| format!("{v:e}")));
            w.write_record(&row)?;
        }
        w.flush()?;
    }
    tmp.persist(path).map_err(|e| e.error)?;
    Ok(())
}

/// Merge shard directories into one result.
pub fn merge(dirs: &[PathBuf], out: &Path) -> anyhow::Result<()> {
    check_out_dir(Some(out))?;
    if dirs.is_empty() {
        return Err(
            InputError::Argument("merge: give the shard directories to merge".into()).into(),
        );
    }
    let mut parts = Vec::new();
    let mut meta: Option<SweepMeta> = None;
    for d in dirs {
        let p = Partial::read_json(&d.join("partial.json"))
            .map_err(|e| InputError::Argument(format!("merge: `{}`: {e}", d.display())))?;
        let text = std::fs::read_to_string(d.join("meta.json")).map_err(|e| {
            InputError::Argument(format!(
                "merge: `{}`: cannot read meta.json: {e}",
                d.display()
            ))
        })?;
        let m: SweepMeta = serde_json::from_str(&text).map_err(|e| {
            InputError::Argument(format!("merge: `{}/meta.json`: {e}", d.display()))
        })?;
        if let Some(first) = &meta {
            if *first != m {
                return Err(InputError::Argument(format!(
                    "merge: `{}` comes from a different problem or design than `{}`; merge never mixes runs",
                    d.display(),
                    dirs[0].display()
                ))
                .into());
            }
        } else {
            meta = Some(m);
        }
        parts.push(p);
    }
    let merged = merge_partials(&parts).map_err(|e| InputError::Argument(format!("merge: {e}")))?;
    let meta = meta.unwrap_or_else(|| unreachable!("at least one directory"));
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let r = report(&merged, &meta);
    write_json(&out.join("meta.json"), &meta)?;
    write_atomic(&out.join("partial.json"), merged.to_json().as_bytes())?;
    write_json(&out.join("robust.json"), &r)?;
    print!("{}", summary_table(&r));
    println!("merged {} shards into {}", parts.len(), out.display());
    Ok(())
}

//! Problem files: reading (TOML or JSON), the plain-data schema, and validation.
//!
//! [`load`] reads a file, picks the format from its extension (`.json` is JSON, anything
//! else TOML), deserialises it with key paths in every error (e.g. `mount[2].stiffness`,
//! indices from 0), and validates it into a [`crate::model::Problem`] in SI units.
//!
//! The loader returns a [`LoadedProblem`]: the validated model; its optional sections,
//! each validated into its typed part ([`sections`]: the design space with its catalogues
//! read, the tolerances, the vehicle model); and beside them (never inside the model) the
//! [`ProblemSource`], the file as parsed, which only the writers of derived problem files
//! (`best.toml`, in the source's units) and the run identity (the hash that checkpoints
//! and robust partials carry) read. Nothing after the loader validates input again.

pub mod bounds;
pub mod curve_spec;
pub mod exact;
pub mod input;
pub mod rate_spec;
pub mod raw;
pub mod raw_excitation;
pub mod raw_inertia;
pub mod raw_load;
pub mod raw_optimize;
pub mod raw_rate;
pub mod raw_tolerance;
pub mod raw_vehicle;
pub mod sections;
pub mod validate;

use crate::error::ProblemError;
use crate::model::Problem;
use crate::optimize::setup::OptimizeSetup;
use crate::tolerance::setup::ToleranceSetup;
use crate::vehicle::spec::VehicleModel;
use raw::ProblemFile;
use std::ops::{Deref, DerefMut};
use std::path::Path;

/// The file as parsed (file units, no checks): what only the writers of derived problem
/// files and the run identity need. The model ([`Problem`]) never carries it.
#[derive(Debug, Clone, PartialEq)]
pub struct ProblemSource {
    file: ProblemFile,
    toml_text: Option<String>,
}

impl ProblemSource {
    /// Wrap a parsed file.
    pub fn new(file: ProblemFile) -> Self {
        Self {
            file,
            toml_text: None,
        }
    }

    /// Wrap a parsed file with its TOML text (what `best.toml` edits in place, keeping
    /// its comments and layout).
    pub fn with_toml_text(file: ProblemFile, text: String) -> Self {
        Self {
            file,
            toml_text: Some(text),
        }
    }

    /// The source's text, if it was TOML.
    pub fn toml_text(&self) -> Option<&str> {
        self.toml_text.as_deref()
    }

    /// The file as parsed.
    pub fn file(&self) -> &ProblemFile {
        &self.file
    }

    /// The canonical JSON of the parsed file: the text the run identity hashes
    /// (checkpoints, robust partials). Unchanged from the format before the split, so
    /// saved runs still resume and merge.
    pub fn identity_json(&self) -> String {
        serde_json::to_string(&self.file).unwrap_or_default()
    }
}

/// What [`load`] returns: the validated problem, its validated optional sections and,
/// separately, its source.
///
/// Dereferences to the [`Problem`], so code that only needs the model takes
/// `&Problem` and is handed a `&LoadedProblem` unchanged.
#[derive(Debug, Clone)]
pub struct LoadedProblem {
    /// The validated, SI-unit problem.
    pub problem: Problem,
    /// The validated `[optimize]` section.
    pub optimize: Option<OptimizeSetup>,
    /// The validated `[tolerance]` section.
    pub tolerance: Option<ToleranceSetup>,
    /// The validated `[vehicle]` section.
    pub vehicle: Option<VehicleModel>,
    /// The validated load cases and mount curves (`None` without a load case).
    pub load_cases: Option<crate::load_case::LoadCases>,
    /// The validated `[excitation]` section.
    pub excitation: Option<crate::excitation::Excitation>,
    /// The file as parsed (for writers and the run identity only).
    pub source: ProblemSource,
}

impl LoadedProblem {
    /// The layout's one set of frequency limits: the `[optimize.objective]`'s band and
    /// gap when the file has an `[optimize]` section (what the optimizer's feasibility
    /// uses), else `[criteria]` ([`crate::limits`]).
    pub fn frequency_limits(&self) -> crate::limits::FrequencyLimits {
        match &self.optimize {
            Some(o) => o.objective.limits(),
            None => crate::limits::FrequencyLimits::from_criteria(&self.problem),
        }
    }

    /// The model alone.
    pub fn into_problem(self) -> Problem {
        self.problem
    }
}

impl Deref for LoadedProblem {
    type Target = Problem;
    fn deref(&self) -> &Problem {
        &self.problem
    }
}

impl DerefMut for LoadedProblem {
    fn deref_mut(&mut self) -> &mut Problem {
        &mut self.problem
    }
}

/// File formats accepted for problem files.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// TOML (the default).
    Toml,
    /// JSON, with the same structure.
    Json,
}

impl Format {
    /// The format implied by a path's extension.
    pub fn from_path(path: &Path) -> Format {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("json") => Format::Json,
            _ => Format::Toml,
        }
    }
}

/// Parse the text of a problem file (no validation).
pub fn parse_str(text: &str, format: Format) -> Result<ProblemFile, String> {
    match format {
        Format::Toml => {
            let de = toml::Deserializer::parse(text).map_err(|e| {
                format!(
                    "TOML syntax error{}: {}",
                    location(e.span(), text),
                    e.message().trim()
                )
            })?;
            serde_path_to_error::deserialize(de).map_err(|e| {
                let path = e.path().to_string();
                let inner = e.into_inner();
                format_toml_error(&path, inner.message(), inner.span(), text)
            })
        }
        Format::Json => {
            let mut de = serde_json::Deserializer::from_str(text);
            let parsed: Result<ProblemFile, _> = serde_path_to_error::deserialize(&mut de);
            let parsed = parsed.map_err(|e| {
                let path = e.path().to_string();
                let inner = e.into_inner();
                if inner.is_syntax() || inner.is_eof() {
                    format!("JSON syntax error: {inner}")
                } else {
                    let msg = inner.to_string();
                    let (path, msg) = missing_field_path(&path, &msg);
                    if path.is_empty() {
                        msg
                    } else {
                        format!("`{path}`: {msg}")
                    }
                }
            })?;
            de.end().map_err(|e| format!("JSON syntax error: {e}"))?;
            Ok(parsed)
        }
    }
}

fn location(span: Option<std::ops::Range<usize>>, text: &str) -> String {
    span.map(|s| {
        let before = &text[..s.start.min(text.len())];
        let line = before.matches('\n').count() + 1;
        let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        format!(" at line {line}, column {col}")
    })
    .unwrap_or_default()
}

/// serde reports a missing key at its parent (`powertrain`: missing field `mass`); name the
/// key itself (`powertrain.mass`).
fn missing_field_path(path: &str, msg: &str) -> (String, String) {
    let path = if path == "." { "" } else { path };
    if let Some(rest) = msg.strip_prefix("missing field `") {
        if let Some(end) = rest.find('`') {
            let key = &rest[..end];
            let full = if path.is_empty() {
                key.to_string()
            } else {
                format!("{path}.{key}")
            };
            return (
                full,
                format!("missing field: this key is required{}", &rest[end + 1..]),
            );
        }
    }
    (path.to_string(), msg.to_string())
}

fn format_toml_error(
    path: &str,
    message: &str,
    span: Option<std::ops::Range<usize>>,
    text: &str,
) -> String {
    let (path, message) = missing_field_path(path, message.trim());
    let location = location(span, text);
    if path.is_empty() {
        format!("{message}{location}")
    } else {
        format!("`{path}`: {message}{location}")
    }
}

/// Read (at most [`input::max_input_bytes`], UTF-8), parse and validate a problem file.
pub fn load(path: &Path) -> Result<LoadedProblem, ProblemError> {
    let text = input::read_text(path).map_err(|e| match e {
        input::ReadError::Io(source) => ProblemError::Io {
            path: path.to_path_buf(),
            source,
        },
        input::ReadError::Utf8(message) => ProblemError::Parse {
            path: path.to_path_buf(),
            message,
        },
    })?;
    from_str(&text, Format::from_path(path), path)
}

/// Parse and validate problem text; `path` names the file in error messages, and its
/// directory resolves catalogue paths.
pub fn from_str(text: &str, format: Format, path: &Path) -> Result<LoadedProblem, ProblemError> {
    let file = parse_str(text, format).map_err(|message| ProblemError::Parse {
        path: path.to_path_buf(),
        message,
    })?;
    let base_dir = path.parent().unwrap_or(Path::new("."));
    let problem = validate::validate(&file, base_dir).map_err(|error| ProblemError::Invalid {
        path: path.to_path_buf(),
        error,
    })?;
    let s = sections::validate(&problem, &file, base_dir).map_err(|e| match e {
        sections::SectionError::Field(error) => ProblemError::Invalid {
            path: path.to_path_buf(),
            error,
        },
        sections::SectionError::Vehicle(e) => ProblemError::Section {
            path: path.to_path_buf(),
            error: Box::new(e),
        },
    })?;
    Ok(LoadedProblem {
        problem,
        optimize: s.optimize,
        tolerance: s.tolerance,
        vehicle: s.vehicle,
        load_cases: s.load_cases,
        excitation: s.excitation,
        source: match format {
            Format::Toml => ProblemSource::with_toml_text(file, text.to_string()),
            Format::Json => ProblemSource::new(file),
        },
    })
}

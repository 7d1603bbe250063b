//! Every number a command writes is finite: the last check before an output is written
//! ([`crate::io::write_outputs`], [`crate::io::Output::json`]) or printed (`--json`).
//!
//! JSON has no NaN or infinity (serde_json writes them as `null`, which reads back as
//! "absent"), TOML's `nan`/`inf` would not load as a problem file again, and a CSV cell
//! `NaN` reads as a measurement. So a non-finite number that reaches an output is a
//! failure of the run, reported with the file and where in it, never a silent `null`:
//! validation at load keeps magnitudes physical, and this check makes the rule hold for
//! whatever the physics still produces.
//!
//! - Values: serialised to a `serde_value::Value` tree (which keeps `f64` as it is,
//!   unlike `serde_json::Value`) and walked; the position is a key path such as
//!   `modes[2].frequency_hz` (indices from 0). `None` is not a number and passes.
//! - CSV text: a cell that is exactly Rust's rendering of a non-finite number (`NaN`,
//!   `inf`, `-inf`, with an optional exponent form) fails, named by row (from 1, the
//!   header is row 0) and column header.
//! - TOML text: parsed and walked like a value.

use serde::Serialize;
use serde_value::Value;

/// Where a non-finite number was found in an output, and its value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("non-finite number {value} at {at}")]
pub struct NonFinite {
    /// Key path (`modes[2].frequency_hz`) or CSV position (`row 4, column f1_hz`).
    pub at: String,
    /// The value (NaN or ±infinity).
    pub value: f64,
}

/// The first non-finite number in `value`, if any.
pub fn check_value<T: Serialize + ?Sized>(value: &T) -> Result<(), NonFinite> {
    // A value that does not serialise is not this check's business: the writer reports it.
    match serde_value::to_value(value) {
        Ok(v) => walk(&v, &mut String::new()),
        Err(_) => Ok(()),
    }
}

fn walk(v: &Value, path: &mut String) -> Result<(), NonFinite> {
    let bad = |path: &str, value: f64| NonFinite {
        at: if path.is_empty() {
            "the top level".into()
        } else {
            path.to_string()
        },
        value,
    };
    match v {
        Value::F64(x) if !x.is_finite() => Err(bad(path, *x)),
        Value::F32(x) if !x.is_finite() => Err(bad(path, f64::from(*x))),
        Value::Option(Some(b)) | Value::Newtype(b) => walk(b, path),
        Value::Seq(items) => {
            for (i, item) in items.iter().enumerate() {
                let len = path.len();
                path.push_str(&format!("[{i}]"));
                walk(item, path)?;
                path.truncate(len);
            }
            Ok(())
        }
        Value::Map(map) => {
            for (k, item) in map {
                let len = path.len();
                if !path.is_empty() {
                    path.push('.');
                }
                match k {
                    Value::String(s) => path.push_str(s),
                    other => path.push_str(&format!("{other:?}")),
                }
                walk(item, path)?;
                path.truncate(len);
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// Whether a CSV cell is Rust's rendering of a non-finite `f64` (`{}` or `{:e}`).
fn non_finite_cell(cell: &str) -> Option<f64> {
    match cell.trim() {
        "NaN" => Some(f64::NAN),
        "inf" => Some(f64::INFINITY),
        "-inf" => Some(f64::NEG_INFINITY),
        _ => None,
    }
}

/// The first non-finite cell of CSV text (a header row first).
pub fn check_csv(bytes: &[u8]) -> Result<(), NonFinite> {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .from_reader(bytes);
    let header: Vec<String> = r
        .headers()
        .map(|h| h.iter().map(str::to_string).collect())
        .unwrap_or_default();
    for (row, rec) in r.records().enumerate() {
        let Ok(rec) = rec else { return Ok(()) };
        for (col, cell) in rec.iter().enumerate() {
            if let Some(value) = non_finite_cell(cell) {
                let name = header
                    .get(col)
                    .map_or_else(|| format!("{}", col + 1), Clone::clone);
                return Err(NonFinite {
                    at: format!("row {}, column {name}", row + 1),
                    value,
                });
            }
        }
    }
    Ok(())
}

/// The first non-finite number of TOML text.
pub fn check_toml(text: &str) -> Result<(), NonFinite> {
    match toml::from_str::<toml::Value>(text) {
        Ok(v) => check_value(&v),
        Err(_) => Ok(()),
    }
}

/// Check an output by its name's extension: `.csv` and `.toml` by their text (JSON is
/// checked as a value when it is rendered, [`crate::io::Output::json`]).
pub fn check_bytes(name: &str, bytes: &[u8]) -> Result<(), NonFinite> {
    if name.ends_with(".csv") {
        check_csv(bytes)
    } else if name.ends_with(".toml") {
        check_toml(&String::from_utf8_lossy(bytes))
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Serialize;

    #[derive(Serialize)]
    struct Mode {
        frequency_hz: f64,
        limit: Option<f64>,
    }

    #[derive(Serialize)]
    struct Doc {
        name: &'static str,
        modes: Vec<Mode>,
    }

    #[test]
    fn a_nan_deep_in_a_value_is_found_with_its_key_path() {
        let mut d = Doc {
            name: "x",
            modes: vec![
                Mode {
                    frequency_hz: 5.0,
                    limit: None,
                },
                Mode {
                    frequency_hz: 6.0,
                    limit: Some(1.0),
                },
            ],
        };
        assert_eq!(check_value(&d), Ok(()), "None and finite numbers pass");
        d.modes[1].frequency_hz = f64::NAN;
        let e = check_value(&d).unwrap_err();
        assert_eq!(e.at, "modes[1].frequency_hz");
        assert!(e.value.is_nan());
        d.modes[1].frequency_hz = 6.0;
        d.modes[0].limit = Some(f64::NEG_INFINITY);
        assert_eq!(check_value(&d).unwrap_err().at, "modes[0].limit");
        assert_eq!(check_value(&[1.0, f64::INFINITY]).unwrap_err().at, "[1]");
    }

    #[test]
    fn csv_cells_rendered_non_finite_are_found_by_row_and_column() {
        let ok = b"mode,f_hz,name\n1,5.5,inf-mount\n2,1e3,\n";
        assert_eq!(check_csv(ok), Ok(()));
        for cell in ["NaN", "inf", "-inf"] {
            let text = format!("mode,f_hz,name\n1,5.5,a\n2,{cell},b\n");
            let e = check_csv(text.as_bytes()).unwrap_err();
            assert_eq!(e.at, "row 2, column f_hz", "{cell}");
        }
        assert_eq!(format!("{:e}", f64::NAN), "NaN");
        assert_eq!(format!("{:e}", f64::NEG_INFINITY), "-inf");
    }

    #[test]
    fn toml_non_finite_is_found() {
        assert_eq!(check_toml("[a]\nx = 1.0\n"), Ok(()));
        let e = check_toml("[a]\nx = [1.0, inf]\n").unwrap_err();
        assert_eq!(e.at, "a.x[1]");
        assert!(check_bytes("best.toml", b"k = nan\n").is_err());
        assert!(check_bytes("plot.svg", b"NaN").is_ok());
    }
}

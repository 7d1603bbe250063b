//! The bound check every table's validation shares, and the rate bound the mount laws
//! need (re-exported by `problem::validate` with the other physical bounds).

use crate::error::FieldError;

/// Largest accepted rate (mount, suspension, tyre, design bound, catalogue part), N/m:
/// 10¹² (a solid steel bar 1 m² × 1 m long is 2·10¹¹ N/m).
pub const MAX_RATE_N_PER_M: f64 = 1e12;

/// `values` (SI) must lie within `±max` (`unit`); `what` names the quantity.
pub fn within(
    field: &str,
    values: &[f64],
    max: f64,
    what: &str,
    unit: &str,
) -> Result<(), FieldError> {
    match values.iter().position(|v| v.is_nan() || v.abs() > max) {
        None => Ok(()),
        Some(i) => {
            let at = if values.len() > 1 {
                format!(" at index {i}")
            } else {
                String::new()
            };
            Err(FieldError::new(
                field,
                format!(
                    "{what} of {:e} {unit}{at} (after conversion to SI) is beyond the limit of {max:e} {unit}; check the value and its unit",
                    values[i]
                ),
            ))
        }
    }
}

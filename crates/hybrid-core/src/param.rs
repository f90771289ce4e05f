//! Parameter errors and the range checks every parameter type of hsim uses.
//!
//! Each parameter type validates itself (`validate() -> Result<(), ParamError>`), so that a user
//! of the library crates gets the same checks as the command line. A [`ParamError`] names the
//! offending field by its dotted path (`sensor.eta`, `obstacles[1].radius`), which the command
//! line turns into a file, line and key.

/// A parameter outside its admissible range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{field}` {reason}")]
pub struct ParamError {
    /// Dotted path of the field, e.g. `sensor.eta`.
    pub field: String,
    /// What is wrong, with the value given.
    pub reason: String,
}

impl ParamError {
    /// An error of `field`.
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// The same error seen from the enclosing parameter `prefix`: `eta` becomes `sensor.eta`.
    pub fn within(mut self, prefix: &str) -> Self {
        self.field = if self.field.is_empty() {
            prefix.to_string()
        } else if self.field.starts_with('[') {
            format!("{prefix}{}", self.field)
        } else {
            format!("{prefix}.{}", self.field)
        };
        self
    }
}

/// `v` is finite and > 0.
pub fn positive(field: &str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ParamError::new(
            field,
            format!("must be a finite number > 0 (got {v})"),
        ))
    }
}

/// `v` is finite and >= 0.
pub fn non_negative(field: &str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ParamError::new(
            field,
            format!("must be a finite number >= 0 (got {v})"),
        ))
    }
}

/// Every component of `v` is finite.
pub fn finite(field: &str, v: &[f64]) -> Result<(), ParamError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(ParamError::new(
            field,
            format!("must be finite (got {v:?})"),
        ))
    }
}

/// `lo < v < hi`.
pub fn open_interval(field: &str, v: f64, lo: f64, hi: f64) -> Result<(), ParamError> {
    if v > lo && v < hi {
        Ok(())
    } else {
        Err(ParamError::new(
            field,
            format!("must lie in ({lo}, {hi}) (got {v})"),
        ))
    }
}

/// `v` is finite and >= `lo`.
pub fn at_least(field: &str, v: f64, lo: f64) -> Result<(), ParamError> {
    if v.is_finite() && v >= lo {
        Ok(())
    } else {
        Err(ParamError::new(field, format!("must be >= {lo} (got {v})")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_and_paths() {
        assert!(positive("a", 1.0).is_ok());
        assert_eq!(positive("a", 0.0).unwrap_err().field, "a");
        assert!(positive("a", f64::NAN).is_err());
        assert!(non_negative("a", 0.0).is_ok());
        assert!(open_interval("eta", 1.0, 0.0, 1.0).is_err());
        assert!(at_least("r", 0.5, 1.0).is_err());
        let e = ParamError::new("eta", "bad").within("sensor");
        assert_eq!(e.field, "sensor.eta");
        let e = ParamError::new("[1].radius", "bad").within("obstacles");
        assert_eq!(e.field, "obstacles[1].radius");
        assert_eq!(e.to_string(), "`obstacles[1].radius` bad");
    }
}

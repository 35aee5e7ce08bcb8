//! Validation of settings: the error type every layer's `validate` returns, its helpers, and unit
//! enum variants read by their serde names.
//!
//! A leaf: every module may use it, it uses nothing. A field is named by its dotted path in
//! the config file (`mpc.dt`), so the message tells the user what to change.

/// A setting that is out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid `{field}`: {reason}")]
pub struct InvalidField {
    /// Dotted path of the field, e.g. `mpc.dt`.
    pub field: String,
    /// What is wrong with it.
    pub reason: String,
}

/// An [`InvalidField`] for `field`.
pub fn invalid(field: &str, reason: impl Into<String>) -> InvalidField {
    InvalidField {
        field: field.to_string(),
        reason: reason.into(),
    }
}

/// Checks that `value` is finite and above `min` (strictly if `strict`).
pub fn check_min(field: &str, value: f64, min: f64, strict: bool) -> Result<(), InvalidField> {
    if !value.is_finite() {
        return Err(invalid(
            field,
            format!("must be a finite number, got {value}"),
        ));
    }
    if (strict && value <= min) || (!strict && value < min) {
        let op = if strict { ">" } else { ">=" };
        return Err(invalid(field, format!("must be {op} {min}, got {value}")));
    }
    Ok(())
}

/// Parses a unit enum variant by its serde name, so the names are written once (in the
/// `rename_all` attribute) for TOML and the command line alike.
pub(crate) fn variant_from_str<T: serde::de::DeserializeOwned>(s: &str) -> Result<T, String> {
    use serde::de::IntoDeserializer;
    let de: serde::de::value::StrDeserializer<'_, serde::de::value::Error> = s.into_deserializer();
    T::deserialize(de).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_and_nan() {
        assert!(check_min("a", 1.0, 0.0, true).is_ok());
        assert_eq!(check_min("a", 0.0, 0.0, true).unwrap_err().field, "a");
        assert!(check_min("a", 0.0, 0.0, false).is_ok());
        let e = check_min("b.c", f64::NAN, 0.0, false).unwrap_err();
        assert!(
            e.to_string().contains("`b.c`") && e.reason.contains("finite"),
            "{e}"
        );
    }
}

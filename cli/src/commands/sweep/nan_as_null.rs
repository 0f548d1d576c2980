//! Serde for a table value that may be NaN: a finite number as itself, NaN (or an infinity,
//! which the tables never hold) as `null`, and `null` back as NaN. JSON has no NaN, and
//! `serde_json` refuses to read `null` into an `f64`.

use serde::{Deserialize, Deserializer, Serializer};

/// Writes `v`, or `null` when it is not finite.
pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    if v.is_finite() {
        s.serialize_f64(*v)
    } else {
        s.serialize_none()
    }
}

/// Reads a number, or `null` as NaN.
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

//! Time functions resolved: a curve name becomes the named curve's table, an inline table is
//! checked (at least one point, finite, times non-decreasing).

use super::super::error::StructureError;
use super::super::model::{CurveSpec, TimeFunction};

/// `f` as the step evaluates it: [`TimeFunction::Curve`] replaced by the curve's table (an
/// unknown name is an error suggesting the nearest known one), a constant or table checked.
/// `what` says where the function is used (`pressure load on 'top' pressure_pa`).
pub(crate) fn resolve_time_function(
    f: &TimeFunction,
    curves: &[CurveSpec],
    what: &str,
) -> Result<TimeFunction, StructureError> {
    match f {
        TimeFunction::Curve(name) if name.trim().parse::<f64>().is_ok() && !curves.iter().any(|c| c.name == *name) => {
            Err(StructureError::invalid(
                what,
                format!("\"{name}\" is text, not a number: write {} without quotes (text names a [[structure.curve]])", name.trim()),
            ))
        }
        TimeFunction::Curve(name) => curves
            .iter()
            .find(|c| c.name == *name)
            .map(CurveSpec::function)
            .ok_or_else(|| {
                StructureError::unknown_suggesting(
                    "curve",
                    name,
                    what,
                    curves.iter().map(|c| c.name.as_str()),
                )
            }),
        other => {
            other.validate(what)?;
            Ok(other.clone())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_curve_name_resolves_to_its_scaled_shifted_table() {
        let mut c = CurveSpec::new("ramp", vec![[0.0, 0.0], [1.0, 2.0]]);
        c.time_scale = 1e-3;
        c.value_scale = 0.5;
        c.time_offset_s = 2e-3;
        c.value_offset = 1.0;
        let f = resolve_time_function(&TimeFunction::Curve("ramp".into()), &[c], "x").unwrap();
        // Points (2e-3, 1.0) and (3e-3, 2.0): held before and after, linear between.
        assert_eq!(f.at(0.0), 1.0);
        assert_eq!(f.at(2.5e-3), 1.5);
        assert_eq!(f.at(1.0), 2.0);
    }

    #[test]
    fn an_unknown_curve_suggests_the_nearest_name() {
        let curves = [
            CurveSpec::new("ramp_up", vec![[0.0, 1.0]]),
            CurveSpec::new("hold", vec![[0.0, 1.0]]),
        ];
        let e = resolve_time_function(
            &TimeFunction::Curve("ramp_upp".into()),
            &curves,
            "pressure load on 'top' pressure_pa",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("unknown curve 'ramp_upp'")
                && e.ends_with(
                    "(in pressure load on 'top' pressure_pa); did you mean 'ramp_up'? known: \
                     ramp_up, hold"
                ),
            "{e}"
        );
    }

    #[test]
    fn bad_tables_are_refused() {
        let bad = [
            (TimeFunction::Table(vec![]), "at least one point"),
            (
                TimeFunction::Table(vec![[0.0, 1.0], [f64::NAN, 2.0]]),
                "point 1",
            ),
            (
                TimeFunction::Table(vec![[0.0, 1.0], [2.0, 2.0], [1.0, 0.0]]),
                "times must not decrease: point 2 at t = 1 s follows t = 2 s",
            ),
        ];
        for (f, expect) in bad {
            let e = resolve_time_function(&f, &[], "w").unwrap_err().to_string();
            assert!(e.contains(expect), "{e}");
        }
        let e = CurveSpec {
            time_scale: 0.0,
            ..CurveSpec::new("c", vec![[0.0, 1.0]])
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("time_scale must be finite and > 0"), "{e}");
    }

    #[test]
    fn bisection_matches_the_scan_at_jumps_and_ends() {
        // A jump at t = 1 (two points there): the value at t = 1 is the first's.
        let f = TimeFunction::Table(vec![[0.0, 0.0], [1.0, 1.0], [1.0, 3.0], [2.0, 5.0]]);
        for (t, v) in [
            (-1.0, 0.0),
            (0.5, 0.5),
            (1.0, 1.0),
            (1.5, 4.0),
            (2.0, 5.0),
            (9.0, 5.0),
        ] {
            assert_eq!(f.at(t), v, "t = {t}");
        }
        // A long curve: the bisection's value equals the linear interpolation everywhere.
        let pts: Vec<[f64; 2]> = (0..100_000)
            .map(|i| [i as f64 * 1e-6, (i as f64 * 1e-3).sin()])
            .collect();
        let f = TimeFunction::Table(pts.clone());
        for k in 0..1000 {
            let t = k as f64 * 9.9e-5 + 3.3e-7;
            let i = (t / 1e-6).floor() as usize;
            let s = (t - pts[i][0]) / (pts[i + 1][0] - pts[i][0]);
            let v = pts[i][1] + s * (pts[i + 1][1] - pts[i][1]);
            assert!((f.at(t) - v).abs() < 1e-12, "t = {t}");
        }
    }
}

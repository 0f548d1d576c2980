//! A two-dimensional table `f(x, y)` with bilinear interpolation, clamped to its axes: the oil-film
//! pressure `p(gap, gap_rate)` and the wear coefficient `k(p, v)` use it.

use super::error::StructureError;

/// `values[i·ny + j] = f(x[i], y[j])`; axes strictly increasing, at least one point each.
#[derive(Clone, Debug, PartialEq)]
pub struct Table2 {
    /// First axis.
    pub x: Vec<f64>,
    /// Second axis.
    pub y: Vec<f64>,
    /// Values, row-major over `x` (`x.len() · y.len()` of them).
    pub values: Vec<f64>,
}

/// Index `i` and weight `w` with `v ≈ (1−w)·a[i] + w·a[i+1]`, clamped to the axis (binary search).
#[inline]
fn locate(a: &[f64], v: f64) -> (usize, f64) {
    let n = a.len();
    if n == 1 || v <= a[0] {
        return (0, 0.0);
    }
    if v >= a[n - 1] {
        return (n - 2, 1.0);
    }
    let i = a.partition_point(|&x| x <= v) - 1;
    (i, (v - a[i]) / (a[i + 1] - a[i]))
}

impl Table2 {
    /// A table from axes and row-major values (validated).
    pub fn new(x: Vec<f64>, y: Vec<f64>, values: Vec<f64>) -> Result<Self, StructureError> {
        let t = Table2 { x, y, values };
        t.validate("table")?;
        Ok(t)
    }

    /// A table from rows `values[i][j] = f(x[i], y[j])`.
    pub fn from_rows(x: Vec<f64>, y: Vec<f64>, rows: &[Vec<f64>]) -> Result<Self, StructureError> {
        if rows.len() != x.len() || rows.iter().any(|r| r.len() != y.len()) {
            return Err(StructureError::invalid(
                "table",
                format!(
                    "need {} rows of {} values (one row per first-axis point)",
                    x.len(),
                    y.len()
                ),
            ));
        }
        Table2::new(x, y, rows.concat())
    }

    pub(crate) fn validate(&self, what: &str) -> Result<(), StructureError> {
        let inc = |a: &[f64]| !a.is_empty() && a.windows(2).all(|w| w[1] > w[0]);
        if !inc(&self.x) || !inc(&self.y) || self.x.iter().chain(&self.y).any(|v| !v.is_finite()) {
            return Err(StructureError::invalid(
                what,
                "axes must be non-empty, finite and strictly increasing",
            ));
        }
        if self.values.len() != self.x.len() * self.y.len()
            || self.values.iter().any(|v| !v.is_finite())
        {
            return Err(StructureError::invalid(
                what,
                format!("need {}×{} finite values", self.x.len(), self.y.len()),
            ));
        }
        Ok(())
    }

    /// Bilinear interpolation, clamped to the table (no allocation).
    #[inline]
    pub fn eval(&self, x: f64, y: f64) -> f64 {
        let ny = self.y.len();
        let (i, wx) = locate(&self.x, x);
        let (j, wy) = locate(&self.y, y);
        let i1 = (i + 1).min(self.x.len() - 1);
        let j1 = (j + 1).min(ny - 1);
        let f = |a: usize, b: usize| self.values[a * ny + b];
        (1.0 - wx) * ((1.0 - wy) * f(i, j) + wy * f(i, j1))
            + wx * ((1.0 - wy) * f(i1, j) + wy * f(i1, j1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_and_clamped() {
        let t = Table2::from_rows(
            vec![0.0, 1.0],
            vec![0.0, 2.0],
            &[vec![0.0, 2.0], vec![1.0, 3.0]],
        )
        .unwrap();
        // f = x + y on the grid: bilinear reproduces it inside.
        assert!((t.eval(0.25, 0.5) - 0.75).abs() < 1e-15);
        assert!((t.eval(-1.0, 5.0) - 2.0).abs() < 1e-15);
        assert!((t.eval(9.0, -9.0) - 1.0).abs() < 1e-15);
    }
}

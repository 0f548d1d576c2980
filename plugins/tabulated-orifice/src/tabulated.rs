//! `plugin.tabulated_orifice` (Q): an orifice with a user-defined flow characteristic.
//!
//! The flow from P1 to P2 is `q = f(Δp)`, `Δp = p1 − p2`, with `f` the piecewise-linear
//! interpolation of the table `(dp[k], q[k])` (extrapolated with the end segments' slopes).
//! A table whose first `dp` is ≥ 0 describes `Δp ≥ 0` only and is extended as an odd function,
//! `f(−Δp) = −f(Δp)` (a point `(0, 0)` is added when missing); a table starting at a negative
//! `dp` is used as given. `dp` must increase strictly and `q` must not decrease: a monotone law.
//!
//! TLM solution (book: theory/orifices-and-valves.md#general-monotone-laws): the port equations `p1 = c1 − Zc1·q`, `p2 = c2 + Zc2·q` give
//! `Δp = Δc − Zs·q` with `Δc = c1 − c2`, `Zs = Zc1 + Zc2`, so the pressure drop solves
//! `F(Δp) = Δp + Zs·f(Δp) − Δc = 0`. `F` is piecewise linear and strictly increasing (slope
//! `1 + Zs·f' ≥ 1`), so the root is unique and exact: a binary search over the breakpoints finds
//! the segment where `F` changes sign, and on that segment (`f = q_a + s·(Δp − dp_a)`)
//! `Δp = (Δc − Zs·q_a + Zs·s·dp_a)/(1 + Zs·s)`. No iteration, no tolerance. The pressure floor is
//! the common one of `solve_two_port` (a port that would go below 0 Pa is cut off, Hopsan-like).

use percussim_core::network::*;
use percussim_core::physics::hydraulics::solve_two_port;
use percussim_core::registry::ComponentRegistration;

static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "plugin.tabulated_orifice",
    kind: ComponentKind::Q,
    description: "Orifice with a tabulated characteristic q(Δp): linear interpolation of (dp, q) \
                  (odd extension when dp starts at ≥ 0), monotone; exact piecewise-linear solution \
                  of Δp + Zs·q(Δp) = Δc against the TLM ports (book: theory/orifices-and-valves.md#general-monotone-laws), pressure floor.",
    ports: &[
        PortSpec::power("P1", Domain::Hydraulic, "inlet (positive flow 1 → 2)"),
        PortSpec::power("P2", Domain::Hydraulic, "outlet"),
    ],
    params: &[
        ParamSpec::array(
            "dp",
            "Pa",
            -1e10,
            1e10,
            "table pressure drops p1 − p2, strictly increasing",
        ),
        ParamSpec::array(
            "q",
            "m^3/s",
            -1e3,
            1e3,
            "table flows P1 → P2 at `dp`, nondecreasing",
        ),
    ],
    variables: &[
        VariableSpec::new("q", "m^3/s", "flow from P1 to P2"),
        VariableSpec::new("dp", "Pa", "pressure drop p1 − p2"),
        VariableSpec::new("power_loss", "W", "dissipated hydraulic power (p1 − p2)·q"),
    ],
};

percussim_core::inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(TabulatedOrifice {
        p1: setup.hydraulic("P1")?,
        p2: setup.hydraulic("P2")?,
        table: Table::new(setup.array("dp")?, setup.array("q")?)
            .map_err(|e| format!("`{}`: {e}", setup.name))?,
    }))
}

/// A monotone piecewise-linear law `q = f(Δp)` over the whole real line.
struct Table {
    dp: Vec<f64>,
    q: Vec<f64>,
}

impl Table {
    fn new(dp: &[f64], q: &[f64]) -> Result<Table, String> {
        if dp.len() != q.len() {
            return Err(format!(
                "`dp` has {} entries and `q` {}; they must match",
                dp.len(),
                q.len()
            ));
        }
        if dp.len() < 2 {
            return Err("the table needs at least two points".into());
        }
        if let Some(k) = (1..dp.len()).find(|&k| dp[k] <= dp[k - 1]) {
            return Err(format!("`dp` must increase strictly (entry {k})"));
        }
        if let Some(k) = (1..q.len()).find(|&k| q[k] < q[k - 1]) {
            return Err(format!(
                "`q` must not decrease (entry {k}): the law must be monotone"
            ));
        }
        if dp[0] < 0.0 {
            return Ok(Table {
                dp: dp.to_vec(),
                q: q.to_vec(),
            });
        }
        // Odd extension of a table for Δp ≥ 0.
        if dp[0] == 0.0 && q[0] != 0.0 {
            return Err("a table starting at dp = 0 must have q = 0 there (odd extension)".into());
        }
        if q[0] < 0.0 {
            return Err("a table for dp ≥ 0 must have q ≥ 0 (odd extension)".into());
        }
        let (mut half_dp, mut half_q) = (dp.to_vec(), q.to_vec());
        if dp[0] > 0.0 {
            half_dp.insert(0, 0.0);
            half_q.insert(0, 0.0);
        }
        let mut full_dp: Vec<f64> = half_dp[1..].iter().rev().map(|x| -x).collect();
        let mut full_q: Vec<f64> = half_q[1..].iter().rev().map(|x| -x).collect();
        full_dp.extend_from_slice(&half_dp);
        full_q.extend_from_slice(&half_q);
        Ok(Table {
            dp: full_dp,
            q: full_q,
        })
    }

    /// Index `a` of the segment `[a, a+1]` used for a point whose breakpoint search gave `k`
    /// (the first breakpoint at or beyond it); the end segments extend outward.
    #[inline]
    fn segment(&self, k: usize) -> usize {
        k.clamp(1, self.dp.len() - 1) - 1
    }

    /// Flow from port 1 to port 2 for `Δc = c1 − c2`, `Zs = Zc1 + Zc2`: the exact root of
    /// `Δp + Zs·f(Δp) = Δc`.
    #[inline]
    fn solve(&self, dc: f64, zs: f64) -> f64 {
        if !(dc.is_finite() && zs.is_finite()) {
            return f64::NAN;
        }
        // First breakpoint where F(dp_k) = dp_k + Zs·q_k − Δc ≥ 0 (F increases with k).
        let (mut lo, mut hi) = (0usize, self.dp.len());
        while lo < hi {
            let mid = (lo + hi) / 2;
            if self.dp[mid] + zs * self.q[mid] - dc < 0.0 {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        let k = lo;
        let a = self.segment(k);
        let (dp_a, q_a) = (self.dp[a], self.q[a]);
        let s = (self.q[a + 1] - q_a) / (self.dp[a + 1] - dp_a);
        let dp = (dc - zs * q_a + zs * s * dp_a) / (1.0 + zs * s);
        q_a + s * (dp - dp_a)
    }
}

struct TabulatedOrifice {
    p1: HydraulicPort,
    p2: HydraulicPort,
    table: Table,
}

impl Component for TabulatedOrifice {
    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let table = &self.table;
        solve_two_port(ctx.nodes, self.p1, self.p2, |c1, zc1, c2, zc2| {
            table.solve(c1 - c2, zc1 + zc2)
        });
    }
    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "q" => 0,
            "dp" => 1,
            "power_loss" => 2,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        let (n1, n2) = (nodes[self.p1], nodes[self.p2]);
        match id.0 {
            0 => n2.q,
            1 => n1.p - n2.p,
            _ => (n1.p - n2.p) * n2.q,
        }
    }
}

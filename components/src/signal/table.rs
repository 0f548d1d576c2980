//! `signal.table` (S): 1D table lookup with linear interpolation, clamped outside the table
//! (as Hopsan Signal1DLookupTable, ends held):
//! `out = y[i] + (y[i+1] − y[i])·(in − x[i])/(x[i+1] − x[i])` for `x[i] ≤ in ≤ x[i+1]`,
//! `y[0]` below `x[0]`, `y[n−1]` above `x[n−1]`. `x` must be strictly increasing (checked at creation).

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "signal.table",
    kind: ComponentKind::S,
    description:
        "1D lookup table, linear interpolation, clamped to the end values outside [x₀, xₙ] \
                  (as Hopsan Signal1DLookupTable); x strictly increasing.",
    ports: &[
        PortSpec::signal_in("in", "lookup argument"),
        PortSpec::signal_out("out", "interpolated value"),
    ],
    params: &[
        ParamSpec::array(
            "x",
            "",
            -1e30,
            1e30,
            "breakpoints, strictly increasing (at least two)",
        ),
        ParamSpec::array(
            "y",
            "",
            -1e30,
            1e30,
            "values at the breakpoints (as many as x)",
        ),
    ],
    variables: &[],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    let (x, y) = (setup.array("x")?, setup.array("y")?);
    if x.len() != y.len() {
        return Err(format!(
            "x has {} values but y has {}; they must have as many",
            x.len(),
            y.len()
        ));
    }
    if x.len() < 2 {
        return Err(format!(
            "the table needs at least two points, got {}",
            x.len()
        ));
    }
    if let Some(i) = (1..x.len()).find(|&i| x[i] <= x[i - 1]) {
        return Err(format!(
            "x must be strictly increasing, but x[{i}] = {} is not above x[{}] = {}",
            x[i],
            i - 1,
            x[i - 1]
        ));
    }
    Ok(Box::new(Table {
        input: setup.signal_required("in")?,
        out: setup.signal_required("out")?,
        x: x.to_vec(),
        y: y.to_vec(),
    }))
}

struct Table {
    input: SignalPort,
    out: SignalPort,
    x: Vec<f64>,
    y: Vec<f64>,
}

impl Table {
    fn lookup(&self, u: f64) -> f64 {
        let n = self.x.len();
        if u <= self.x[0] {
            return self.y[0];
        }
        if u >= self.x[n - 1] {
            return self.y[n - 1];
        }
        // First breakpoint above u; 1 ≤ j ≤ n − 1 here.
        let j = self.x.partition_point(|&xi| xi <= u);
        let (x0, x1, y0, y1) = (self.x[j - 1], self.x[j], self.y[j - 1], self.y[j]);
        y0 + (y1 - y0) * (u - x0) / (x1 - x0)
    }
}

impl Component for Table {
    /// Nothing changes while stepping: nothing to save (book: model-files.md#restart-files).
    fn checkpoint(&mut self, _: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        ctx.nodes[self.out] = self.lookup(ctx.nodes[self.input]);
    }
}

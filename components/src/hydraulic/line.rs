//! `hydraulic.line` (C): a lossless transmission line (pipe).
//!
//! Method of characteristics on a lossless line (Hopsan HydraulicTLMlossless; book: theory/tlm.md#lossless-line):
//! wave speed `a = sqrt(β/ρ)`, characteristic impedance `Zc = ρ·a/A`, `A = π·d²/4`, delay
//! `T = L/a`, and
//!
//! ```text
//! c1(t) = p2(t−T) + Zc·q2(t−T),    c2(t) = p1(t−T) + Zc·q1(t−T).
//! ```
//!
//! `T` is rounded to a whole number `k ≥ 1` of steps (reported by [`Component::notes`] with the
//! exact value and the resulting wave-speed error). The C/Q step order already delays by one
//! step, so the ring buffers hold `k − 1` values each; they are allocated at creation.

use std::f64::consts::PI;

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// The longest delay in steps a line may have (its two ring buffers hold one value per step).
pub const MAX_DELAY_STEPS: usize = 1 << 24;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "hydraulic.line",
    kind: ComponentKind::C,
    description:
        "Lossless TLM line: a = sqrt(β/ρ), Zc = ρa/A, T = L/a rounded to whole steps (≥ 1); \
                  c1(t) = p2(t−T) + Zc·q2(t−T), c2(t) = p1(t−T) + Zc·q1(t−T) (Hopsan \
                  HydraulicTLMlossless; book: theory/tlm.md#lossless-line).",
    ports: &[
        PortSpec::power("P1", Domain::Hydraulic, "end 1"),
        PortSpec::power("P2", Domain::Hydraulic, "end 2"),
    ],
    params: &[
        ParamSpec::real("L", "m", 1.0, 1e-6, 1e5, "length"),
        ParamSpec::real("d", "m", 0.01, 1e-6, 10.0, "inner diameter"),
        ParamSpec::real("beta", "Pa", 1.4e9, 1e3, 1e12, "effective bulk modulus"),
        ParamSpec::real("rho", "kg/m^3", 870.0, 1.0, 2e4, "oil density"),
        ParamSpec::real(
            "p0",
            "Pa",
            1e5,
            0.0,
            1e10,
            "start pressure (the line starts at rest)",
        ),
    ],
    variables: &[
        VariableSpec::new("Zc", "Pa s/m^3", "characteristic impedance"),
        VariableSpec::new("T", "s", "delay used (whole steps)"),
        VariableSpec::new(
            "energy",
            "J",
            "acoustic energy of the waves in the line relative to rest at p0, Σ Δt·f'²/Zc",
        ),
    ],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    let (l, d, beta, rho) = (
        setup.real("L")?,
        setup.real("d")?,
        setup.real("beta")?,
        setup.real("rho")?,
    );
    let a = (beta / rho).sqrt();
    let area = 0.25 * PI * d * d;
    let t_exact = l / a;
    let steps = ((t_exact / setup.dt).round() as usize).max(1);
    if steps > MAX_DELAY_STEPS {
        // The ring buffers hold a value per step of the delay: refuse before allocating them.
        return Err(format!(
            "the delay T = L/a = {t_exact:.4e} s is {steps} steps of {:.4e} s, more than the \
             {MAX_DELAY_STEPS} a line may hold (shorten L or raise beta/rho)",
            setup.dt
        ));
    }
    let p0 = setup.real("p0")?;
    Ok(Box::new(Line {
        p1: setup.hydraulic("P1")?,
        p2: setup.hydraulic("P2")?,
        zc: rho * a / area,
        p0,
        dt: setup.dt,
        steps,
        t_exact,
        // Preallocated ring buffers of the outgoing waves `p + Zc·q` at each end.
        buf1: vec![p0; steps - 1],
        buf2: vec![p0; steps - 1],
        head: 0,
    }))
}

struct Line {
    p1: HydraulicPort,
    p2: HydraulicPort,
    zc: f64,
    p0: f64,
    dt: f64,
    steps: usize,
    t_exact: f64,
    /// Waves leaving end 1 (`p1 + Zc·q1`), oldest at `head`.
    buf1: Vec<f64>,
    /// Waves leaving end 2 (`p2 + Zc·q2`), oldest at `head`.
    buf2: Vec<f64>,
    head: usize,
}

impl Component for Line {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        state.f64s(&mut self.buf1);
        state.f64s(&mut self.buf2);
        state.usize(&mut self.head);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        for port in [self.p1, self.p2] {
            let n = &mut ctx.nodes[port];
            n.p = self.p0;
            n.q = 0.0;
            n.c = self.p0;
            n.zc = self.zc;
        }
        Ok(())
    }

    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let nodes = &mut *ctx.nodes;
        let w1 = nodes[self.p1].p + self.zc * nodes[self.p1].q;
        let w2 = nodes[self.p2].p + self.zc * nodes[self.p2].q;
        // Delay by k − 1 further steps (the C/Q order adds one).
        let (d1, d2) = if self.buf1.is_empty() {
            (w1, w2)
        } else {
            let h = self.head;
            let out = (self.buf1[h], self.buf2[h]);
            self.buf1[h] = w1;
            self.buf2[h] = w2;
            self.head = if h + 1 == self.buf1.len() { 0 } else { h + 1 };
            out
        };
        let n1 = &mut nodes[self.p1];
        n1.c = d2;
        n1.zc = self.zc;
        let n2 = &mut nodes[self.p2];
        n2.c = d1;
        n2.zc = self.zc;
    }

    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "Zc" => 0,
            "T" => 1,
            "energy" => 2,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        match id.0 {
            0 => self.zc,
            1 => self.steps as f64 * self.dt,
            _ => {
                // A wave w = p + Zc·q leaving an end carries the pressure component f = w/2;
                // relative to rest, f' = (w − p0)/2 carries the power f'²/Zc (linear
                // acoustics: p'²/(2β) + ρv²/2 = f'²/β per unit volume). The line holds the
                // waves of the last k steps in each direction: the buffers, and the newest
                // ones that the nodes carry as the ends' present p, q.
                let w = |x: f64| {
                    let f = 0.5 * (x - self.p0);
                    f * f
                };
                let mut sum: f64 = self
                    .buf1
                    .iter()
                    .chain(self.buf2.iter())
                    .map(|&x| w(x))
                    .sum();
                let (n1, n2) = (nodes[self.p1], nodes[self.p2]);
                sum += w(n1.p + self.zc * n1.q) + w(n2.p + self.zc * n2.q);
                sum * self.dt / self.zc
            }
        }
    }

    fn notes(&self) -> Vec<String> {
        let t = self.steps as f64 * self.dt;
        vec![format!(
            "delay L/a = {:.6e} s rounded to {} step(s) = {:.6e} s; wave speed error {:+.3} %",
            self.t_exact,
            self.steps,
            t,
            (self.t_exact / t - 1.0) * 100.0
        )]
    }
}

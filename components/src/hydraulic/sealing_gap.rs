//! `hydraulic.sealing_gap` (Q): laminar leakage through the annular gap between piston and
//! liner, P1 → P2, with the drag (Couette) flow of the moving wall.
//!
//! Pressure-driven flow `q_p = K·Δp` with, by `formula`:
//!
//! - 0 (default): Andersson (2022) Eq. 15 × Eq. 14 (book: theory/sealing-gaps.md#eccentric-factor): `K = π·D·h³/(12·μ·l)·(1 + 1.5·(e/h)²)`;
//! - 1: the exact eccentric annulus of White, Andersson (2022) Eq. 12–13
//!   (book: theory/sealing-gaps.md#exact-eccentric-annulus), with liner radius
//!   `rc = (D + h)/2` and piston radius `rp = (D − h)/2`.
//!
//! `D` is the mean diameter of the gap (the narrow-gap formula is then exact to O((h/D)²) for the
//! concentric annulus). Drag flow (book: theory/sealing-gaps.md#couette-term): `q_c = π·D·h·U/2`, `U` the axial speed of the
//! inner wall relative to the outer one, positive from P1 towards P2. `h`, `e`, `l`, `U` are
//! parameters or the optional signals `h_in`, `e_in`, `l_in`, `U_in`; `e` is limited to `[0, h]`.
//! `q = K·Δp + q_c` is linear in Δp, so it is solved against the TLM ports in closed form:
//! `q = (K·(c1 − c2) + q_c)/(1 + K·(Zc1 + Zc2))`, with the pressure floor. `power_loss`
//! `(p1 − p2)·q` is the hydraulic power absorbed; the drag part can make it negative (the
//! moving wall pumps oil against the pressure).

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::physics::hydraulics::solve_two_port;
use percussim_core::physics::sealing_gap::{
    couette_flow, narrow_annulus_conductance, white_annulus_conductance,
};
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "hydraulic.sealing_gap",
    kind: ComponentKind::Q,
    description: "Annular sealing gap P1 → P2: q = K·Δp + π·D·h·U/2, K = π·D·h³/(12μl)·(1 + 1.5(e/h)²) \
                  (Eq. 15 × 14) or White's exact eccentric annulus (Eq. 12–13, formula = 1); closed-form \
                  TLM solution, pressure floor (book: theory/sealing-gaps.md).",
    ports: &[
        PortSpec::power("P1", Domain::Hydraulic, "port 1 (positive flow 1 → 2)"),
        PortSpec::power("P2", Domain::Hydraulic, "port 2"),
        PortSpec::optional_signal_in("h_in", "radial clearance [m]; overrides `h`"),
        PortSpec::optional_signal_in("e_in", "eccentricity [m]; overrides `e`"),
        PortSpec::optional_signal_in("l_in", "gap length [m]; overrides `l`"),
        PortSpec::optional_signal_in("U_in", "wall speed [m/s] (inner relative to outer, P1 → P2); overrides `U`"),
    ],
    params: &[
        ParamSpec::real("D", "m", 65e-3, 1e-6, 10.0, "mean gap diameter"),
        ParamSpec::real("h", "m", 20e-6, 0.0, 1e-2, "radial clearance"),
        ParamSpec::real("e", "m", 0.0, 0.0, 1e-2, "eccentricity (limited to h)"),
        ParamSpec::real("l", "m", 40e-3, 1e-9, 10.0, "gap length"),
        ParamSpec::real("mu", "Pa s", 0.04, 1e-6, 1e3, "dynamic viscosity"),
        ParamSpec::real("U", "m/s", 0.0, -1e3, 1e3, "axial speed of the inner wall relative to the outer, P1 → P2"),
        ParamSpec::real("formula", "-", 0.0, 0.0, 1.0, "0: Eq. 15 × Eq. 14; 1: exact White (Eq. 12–13)"),
    ],
    variables: &[
        VariableSpec::new("q", "m^3/s", "flow from P1 to P2"),
        VariableSpec::new("q_couette", "m^3/s", "drag part π·D·h·U/2"),
        VariableSpec::new("K", "m^3/(s Pa)", "pressure-flow conductance"),
        VariableSpec::new("dp", "Pa", "pressure drop p1 − p2"),
        VariableSpec::new("power_loss", "W", "hydraulic power absorbed (p1 − p2)·q"),
    ],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    let mut gap = SealingGap {
        p1: setup.hydraulic("P1")?,
        p2: setup.hydraulic("P2")?,
        h_in: setup.signal("h_in")?,
        e_in: setup.signal("e_in")?,
        l_in: setup.signal("l_in")?,
        u_in: setup.signal("U_in")?,
        d: setup.real("D")?,
        h: setup.real("h")?,
        e: setup.real("e")?,
        l: setup.real("l")?,
        mu: setup.real("mu")?,
        u: setup.real("U")?,
        white: setup.real("formula")? >= 0.5,
        k: 0.0,
        q_c: 0.0,
        key: [f64::NAN; 3],
    };
    if gap.h >= gap.d {
        return Err(format!(
            "clearance h = {} must be smaller than the diameter D = {}",
            gap.h, gap.d
        ));
    }
    gap.update();
    Ok(Box::new(gap))
}

struct SealingGap {
    p1: HydraulicPort,
    p2: HydraulicPort,
    h_in: Option<SignalPort>,
    e_in: Option<SignalPort>,
    l_in: Option<SignalPort>,
    u_in: Option<SignalPort>,
    d: f64,
    h: f64,
    e: f64,
    l: f64,
    mu: f64,
    u: f64,
    white: bool,
    k: f64,
    q_c: f64,
    /// (h, e, l) of the last conductance evaluation, so White's series runs only on change.
    key: [f64; 3],
}

impl SealingGap {
    fn update(&mut self) {
        let h = self.h.clamp(0.0, 0.999 * self.d);
        let e = self.e.abs().min(h);
        let l = self.l.max(1e-12);
        if [h, e, l] != self.key {
            self.key = [h, e, l];
            self.k = if h <= 0.0 {
                0.0
            } else if self.white {
                // Eq. 12–13 with rc = (D + h)/2, rp = (D − h)/2
                white_annulus_conductance(0.5 * (self.d + h), 0.5 * (self.d - h), e, l, self.mu)
            } else {
                // Eq. 15 × Eq. 14
                narrow_annulus_conductance(self.d, h, l, self.mu, e)
            };
        }
        self.q_c = couette_flow(self.d, h, self.u);
    }
}

impl Component for SealingGap {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        state.f64(&mut self.h);
        state.f64(&mut self.e);
        state.f64(&mut self.l);
        state.f64(&mut self.u);
        state.f64(&mut self.k);
        state.f64(&mut self.q_c);
        state.f64s(&mut self.key);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }

    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let read = |s: Option<SignalPort>, v: f64| {
            s.map(|s| ctx.nodes[s])
                .filter(|x| x.is_finite())
                .unwrap_or(v)
        };
        self.h = read(self.h_in, self.h);
        self.e = read(self.e_in, self.e);
        self.l = read(self.l_in, self.l);
        self.u = read(self.u_in, self.u);
        self.update();
        let (k, q_c) = (self.k, self.q_c);
        solve_two_port(ctx.nodes, self.p1, self.p2, |c1, zc1, c2, zc2| {
            (k * (c1 - c2) + q_c) / (1.0 + k * (zc1 + zc2))
        });
    }

    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "q" => 0,
            "q_couette" => 1,
            "K" => 2,
            "dp" => 3,
            "power_loss" => 4,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        let (n1, n2) = (nodes[self.p1], nodes[self.p2]);
        match id.0 {
            0 => n2.q,
            1 => self.q_c,
            2 => self.k,
            3 => n1.p - n2.p,
            _ => (n1.p - n2.p) * n2.q,
        }
    }
}

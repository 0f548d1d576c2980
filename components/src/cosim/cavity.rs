//! `cosim.cavity` (C): a fluid chamber whose walls are the surfaces of a structure cavity.
//!
//! The chamber is the [`Chamber`] law (book: theory/tlm.md#volume; Hopsan
//! HydraulicVolumeMultiPort) over the ports `P1` (any number, to orifices, gaps and lines) and
//! the wall port `W`, which a cavity coupling (`[[coupling]] kind = "cavity"`) binds to a
//! structure cavity. The structure is the Q-type side of `W`: after the C stage it reads the wall
//! wave `c_W` and `Zc`, loads the cavity's segments with `p = c_W + Zc·q`, advances, and returns
//! the step-averaged wall flow `q_W = −ΔV̄/Δt` (book: theory/coupling.md#cavity). With `N` ports
//! (`W` included):
//!
//! ```text
//! V   = V_dead + V_wall(t),   V_wall(t) = V_wall0 − Σ q_W·Δt      (the wall flow is −dV/dt)
//! Zc  = N·β·Δt / (2·V·(1 − α))
//! p̄   = Σ (cᵢ + 2·Zc·qᵢ) / N,   cᵢ ← α·cᵢ + (1 − α)·(2·p̄ − cᵢ − 2·Zc·qᵢ)
//! ```
//!
//! With an exchange lag of `L` network steps (`[cosim] exchange_lag_steps`, which the coupling
//! fills into `wall_lag_steps`) the structure's answer reaches `W` as over a lossless line whose
//! round trip is `L` steps; such a line of the chamber's impedance holds the capacitance
//! `L·Δt/(2·Zc)` besides the chamber's. So the impedance is taken larger,
//! `Zc = (N/(1 − α) + L)·β·Δt/(2·V)`, and the two add up to the chamber's `V/β` (book:
//! theory/coupling.md#exchange-lag): the lag delays the wall's flow but leaves the oil's
//! stiffness as it is.
//!
//! The volume follows the structure: integrating the wall flow gives back the structure cavity's
//! volume change exactly (to round-off; the flow is centred on the structure's loads, so `V` is
//! the mean of the cavity's volumes at the structure's last two steps), so rigid motion and the elastic breathing of the walls
//! both enter `V` and `Zc`. `V_wall0` is the structure cavity's volume at the start; the coupling
//! fills it in when the model is built. Unlike `hydraulic.piston`'s chambers, the displacement
//! flow is not computed here from a velocity but comes through `W` from the structure. An
//! unbound `W` keeps `q_W = 0` (a closed rigid chamber of volume `V_dead + V_wall0`).

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::physics::chamber::Chamber;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "cosim.cavity",
    kind: ComponentKind::C,
    description: "Fluid chamber whose wall port W a cavity coupling binds to a structure cavity: \
                  V = V_dead + V_wall0 − ∫q_W dt, Zc = N·β·Δt/(2V(1−α)), p̄ = Σ(cᵢ+2Zc·qᵢ)/N, \
                  cᵢ ← αcᵢ + (1−α)(2p̄ − cᵢ − 2Zc·qᵢ) (book: theory/coupling.md#cavity).",
    ports: &[
        PortSpec::multi_power(
            "P1",
            Domain::Hydraulic,
            "ports (multiport: connect any number)",
        ),
        PortSpec::optional_power(
            "W",
            Domain::Hydraulic,
            "wall port, bound by a cavity coupling (leave it unconnected in [network])",
        ),
    ],
    params: &[
        ParamSpec::real(
            "V_dead",
            "m^3",
            0.0,
            0.0,
            1e3,
            "volume beyond the structure cavity (drillings, ports)",
        ),
        ParamSpec::real(
            "V_wall0",
            "m^3",
            0.0,
            0.0,
            1e3,
            "the structure cavity's start volume (filled in by the coupling)",
        ),
        ParamSpec::real(
            "beta",
            "Pa",
            1.4e9,
            1e3,
            1e12,
            "effective bulk modulus of the oil",
        ),
        ParamSpec::real("alpha", "-", 0.1, 0.0, 0.99, "numerical damping factor"),
        ParamSpec::real(
            "wall_lag_steps",
            "-",
            0.0,
            0.0,
            1e4,
            "network steps by which the structure's answer reaches W late (filled in by the coupling from [cosim] exchange_lag_steps)",
        ),
        ParamSpec::real("p0", "Pa", 1e5, 0.0, 1e10, "start pressure"),
        ParamSpec::real(
            "V_min",
            "m^3",
            1e-9,
            1e-15,
            1e3,
            "smallest volume (a guard against a closing cavity)",
        ),
    ],
    variables: &[
        VariableSpec::new("p", "Pa", "mean pressure p̄"),
        VariableSpec::new("V", "m^3", "chamber volume"),
        VariableSpec::new(
            "q_wall",
            "m^3/s",
            "flow from the structure into the chamber",
        ),
        VariableSpec::new("q_in", "m^3/s", "net flow into the chamber through P1"),
        VariableSpec::new(
            "power_coupled",
            "W",
            "power leaving the network into the structure, −p_W·q_W (energy audit)",
        ),
    ],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    let ports = setup.hydraulic_multi("P1")?;
    let wall = setup.hydraulic("W")?;
    let v0 = setup.real("V_dead")? + setup.real("V_wall0")?;
    let v_min = setup.real("V_min")?;
    if v0.is_nan() || v0 <= 0.0 {
        return Err(
            "V_dead + V_wall0 must be positive (is the structure cavity empty at the start?)"
                .into(),
        );
    }
    let n_external = ports.len();
    let mut all = ports;
    all.push(wall);
    let alpha = setup.real("alpha")?;
    // Zc = (N/(1−α) + L)·β·Δt/(2V) is N·β·Δt/(2·V_z·(1−α)) for the volume V_z = V·N/(N + L(1−α)).
    let n = all.len() as f64;
    let lag = setup.real("wall_lag_steps")?.round();
    Ok(Box::new(Cavity {
        impedance_volume: n / (n + lag * (1.0 - alpha)),
        chamber: Chamber::new(all, alpha),
        n_external,
        wall,
        v: v0,
        v_min,
        beta: setup.real("beta")?,
        dt: setup.dt,
        p0: setup.real("p0")?,
    }))
}

/// A chamber whose wall flow comes from the structure.
struct Cavity {
    /// Ports `P1…` then `W`.
    chamber: Chamber,
    n_external: usize,
    wall: HydraulicPort,
    /// Volume of the step [m³].
    v: f64,
    /// The fraction of `v` the chamber's impedance is computed from: 1 without a lag; with a lag
    /// of `L` steps, `N/(N + L·(1 − α))`, so the lagged wall line's capacitance and the
    /// chamber's add up to `V/β` (book: theory/coupling.md#exchange-lag).
    impedance_volume: f64,
    v_min: f64,
    beta: f64,
    dt: f64,
    p0: f64,
}

impl Component for Cavity {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        self.chamber.checkpoint(state);
        state.f64(&mut self.v);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.chamber.set_volume(
            self.impedance_volume * self.v.max(self.v_min),
            self.beta,
            self.dt,
        );
        self.chamber.initialize(ctx.nodes, self.p0);
        Ok(())
    }

    fn step(&mut self, ctx: &mut StepContext<'_>) {
        // The wall flow of the last step is −dV/dt of the structure cavity.
        self.v -= ctx.nodes[self.wall].q * self.dt;
        self.chamber.set_volume(
            self.impedance_volume * self.v.max(self.v_min),
            self.beta,
            self.dt,
        );
        self.chamber.step(ctx.nodes);
    }

    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "p" => 0,
            "V" => 1,
            "q_wall" => 2,
            "q_in" => 3,
            "power_coupled" => 4,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        match id.0 {
            0 => self.chamber.pressure(),
            1 => self.v,
            2 => nodes[self.wall].q,
            4 => -nodes[self.wall].p * nodes[self.wall].q,
            _ => self.chamber.ports()[..self.n_external]
                .iter()
                .map(|&p| nodes[p].q)
                .sum(),
        }
    }
}

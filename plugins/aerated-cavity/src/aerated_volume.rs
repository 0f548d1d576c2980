//! `plugin.aerated_volume` (C): a fluid volume with entrained air.
//!
//! **Effective bulk modulus.** Oil (bulk modulus `β`) carrying free air of volume fraction
//! `x_air` at pressure `p_ref`, the air compressed polytropically (index `n`, `p·V_air^n` const).
//! With `r(p) = x_air/(1 − x_air)·(p_ref/p)^(1/n)` the air-to-oil volume ratio at `p` (oil volume
//! change neglected beside the air's), `β_eff = −V·dp/dV` of the mixture is
//!
//! `β_eff(p) = (1 + r) / (1/β + r/(n·p))`
//!
//! i.e. `1/β_eff = (V_oil/V)/β + (V_air/V)/(n·p)`, the mixture law of Merritt, *Hydraulic
//! Control Systems* (1967), §2.5 (rigid container, gas modulus `n·p`). It tends to `β` at high
//! pressure and to `n·p` (the gas alone) at low pressure; `x_air = 0` gives `β` exactly. It is evaluated at
//! `max(p̄, p_min)` so it stays positive near vacuum.
//!
//! **TLM scheme.** The core's chamber law ([`Chamber`], its re-paired formulation; book:
//! theory/tlm.md; Hopsan HydraulicVolumeMultiPort) with `Zc = N·β_eff·Δt/(2·V·(1−α))`
//! re-evaluated every step from the volume pressure:
//!
//! 1. `p̄ = Σ(cᵢ + 2·Zc·qᵢ)/N` with the `Zc` the Q-side components used this step (the old one);
//! 2. `Zc' = N·β_eff(p̄)·Δt/(2·V·(1−α))`;
//! 3. `cᵢ ← α·cᵢ + (1−α)·(2·p̄ − cᵢ − 2·Zc·qᵢ) + (Zc' − Zc)·qᵢ`, then `Zc ← Zc'` at every port.
//!
//! The last term re-pairs the outgoing wave with the new impedance: for one port and `α = 0` it
//! makes `c' = p + Zc'·q` (the node pressure `p = c + Zc·q` plus the new impedance's share), so
//! `p(t+Δt) − p(t) = β_eff(p̄)·Δt/V · (q(t) + q(t+Δt))/2`, the trapezoidal rule of
//! `dp/dt = β_eff(p)·q/V` with the modulus frozen over the step. The impedance stays positive
//! and bounded by the oil's (`β_eff ≤ β` for `n·p < β`), so the scheme is as stable as the
//! built-in volume. With `x_air = 0`, `Zc' = Zc` and the arithmetic is the built-in's, bit for bit.

use percussim_core::network::*;
use percussim_core::physics::chamber::Chamber;
use percussim_core::registry::ComponentRegistration;

static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "plugin.aerated_volume",
    kind: ComponentKind::C,
    description: "Fluid volume with entrained air: β_eff(p) = (1+r)/(1/β + r/(n·p)), \
                  r = x_air/(1−x_air)·(p_ref/p)^(1/n) (Merritt §2.5); TLM volume (book: theory/tlm.md#volume) \
                  with Zc = N·β_eff(p̄)·Δt/(2V(1−α)) updated each step, waves re-paired with the new Zc.",
    ports: &[PortSpec::multi_power(
        "P1",
        Domain::Hydraulic,
        "ports (multiport: connect any number)",
    )],
    params: &[
        ParamSpec::real("V", "m^3", 1e-3, 1e-15, 1e3, "volume"),
        ParamSpec::real("beta", "Pa", 1.4e9, 1e3, 1e12, "bulk modulus of the oil alone"),
        ParamSpec::real("x_air", "-", 0.0, 0.0, 0.99, "free-air volume fraction at p_ref"),
        ParamSpec::real("p_ref", "Pa", 1e5, 1.0, 1e9, "pressure at which x_air is given"),
        ParamSpec::real("n", "-", 1.4, 1.0, 2.0, "polytropic index of the air (1 isothermal)"),
        ParamSpec::real("p_min", "Pa", 1e3, 1.0, 1e9, "lowest pressure β_eff is evaluated at"),
        ParamSpec::real("alpha", "-", 0.1, 0.0, 0.99, "numerical damping factor"),
        ParamSpec::real("p0", "Pa", 1e5, 0.0, 1e10, "start pressure"),
    ],
    variables: &[
        VariableSpec::new("p", "Pa", "mean pressure p̄"),
        VariableSpec::new("q_in", "m^3/s", "net flow into the volume"),
        VariableSpec::new("beta_eff", "Pa", "effective bulk modulus at p̄"),
    ],
};

percussim_core::inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    let ports = setup.hydraulic_multi("P1")?;
    let n = ports.len() as f64;
    let (v, alpha) = (setup.real("V")?, setup.real("alpha")?);
    let p0 = setup.real("p0")?;
    let law = AirLaw {
        beta: setup.real("beta")?,
        x_air: setup.real("x_air")?,
        p_ref: setup.real("p_ref")?,
        n: setup.real("n")?,
        p_min: setup.real("p_min")?,
    };
    let mut volume = AeratedVolume {
        chamber: Chamber::new(ports, alpha),
        law,
        n_ports: n,
        dt: setup.dt,
        v,
        alpha,
        p0,
        beta_eff: 0.0,
    };
    volume.beta_eff = volume.law.beta_eff(p0);
    volume
        .chamber
        .set_impedance(volume.impedance(volume.beta_eff));
    Ok(Box::new(volume))
}

/// The entrained-air law.
struct AirLaw {
    beta: f64,
    x_air: f64,
    p_ref: f64,
    n: f64,
    p_min: f64,
}

impl AirLaw {
    /// `β_eff(p) = (1 + r)/(1/β + r/(n·p))`, `r = x/(1−x)·(p_ref/p)^(1/n)` (Merritt §2.5).
    #[inline]
    fn beta_eff(&self, p: f64) -> f64 {
        if self.x_air == 0.0 {
            return self.beta;
        }
        let p = p.max(self.p_min);
        let r = self.x_air / (1.0 - self.x_air) * (self.p_ref / p).powf(1.0 / self.n);
        (1.0 + r) / (1.0 / self.beta + r / (self.n * p))
    }
}

struct AeratedVolume {
    /// The chamber law; its impedance is the one the Q-side components see this step.
    chamber: Chamber,
    law: AirLaw,
    n_ports: f64,
    dt: f64,
    v: f64,
    alpha: f64,
    p0: f64,
    beta_eff: f64,
}

impl AeratedVolume {
    /// `Zc = N·β_eff·Δt/(2·V·(1−α))`, the chamber law's impedance with the effective modulus.
    #[inline]
    fn impedance(&self, beta_eff: f64) -> f64 {
        Chamber::impedance(self.n_ports, beta_eff, self.dt, self.v, self.alpha)
    }
}

impl Component for AeratedVolume {
    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.beta_eff = self.law.beta_eff(self.p0);
        self.chamber.set_impedance(self.impedance(self.beta_eff));
        self.chamber.initialize(ctx.nodes, self.p0);
        Ok(())
    }

    fn step(&mut self, ctx: &mut StepContext<'_>) {
        // 1. Volume pressure with the impedance of this step.
        let p_mean = self.chamber.mean_pressure(ctx.nodes);
        // 2. New impedance from β_eff(p̄).
        self.beta_eff = self.law.beta_eff(p_mean);
        let zc_new = self.impedance(self.beta_eff);
        // 3. Outgoing waves, re-paired with the new impedance.
        self.chamber
            .update_waves_repaired(ctx.nodes, p_mean, zc_new);
    }

    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "p" => 0,
            "q_in" => 1,
            "beta_eff" => 2,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        match id.0 {
            0 => self.chamber.pressure(),
            1 => self.chamber.ports().iter().map(|&p| nodes[p].q).sum(),
            _ => self.beta_eff,
        }
    }
}

//! `hydraulic.volume` (C): a fluid volume with any number of ports.
//!
//! A volume is a one-step TLM line (DOMAIN.md §2; Hopsan HydraulicVolumeMultiPort):
//! `Zc = N·β·Δt/(2·V·(1−α))`, `p̄ = Σ(cᵢ + 2·Zc·qᵢ)/N`,
//! `cᵢ ← α·cᵢ + (1−α)·(2·p̄ − cᵢ − 2·Zc·qᵢ)`. α is numerical damping only.

use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "hydraulic.volume",
    kind: ComponentKind::C,
    description: "Fluid volume, one-step TLM line with N ports: Zc = N·β·Δt/(2V(1−α)), \
                  p̄ = Σ(cᵢ+2Zc·qᵢ)/N, cᵢ ← αcᵢ + (1−α)(2p̄ − cᵢ − 2Zc·qᵢ) (DOMAIN.md §2, Hopsan).",
    ports: &[PortSpec::multi_power(
        "P1",
        Domain::Hydraulic,
        "ports (multiport: connect any number)",
    )],
    params: &[
        ParamSpec::real("V", "m^3", 1e-3, 1e-15, 1e3, "volume"),
        ParamSpec::real("beta", "Pa", 1.4e9, 1e3, 1e12, "effective bulk modulus"),
        ParamSpec::real("alpha", "-", 0.1, 0.0, 0.99, "numerical damping factor"),
        ParamSpec::real("p0", "Pa", 1e5, 0.0, 1e10, "start pressure"),
    ],
    variables: &[
        VariableSpec::new("p", "Pa", "mean pressure p̄"),
        VariableSpec::new("q_in", "m^3/s", "net flow into the volume"),
    ],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    let ports = setup.hydraulic_multi("P1")?;
    let (v, beta, alpha) = (setup.real("V")?, setup.real("beta")?, setup.real("alpha")?);
    let n = ports.len() as f64;
    Ok(Box::new(Volume {
        zc: n * beta * setup.dt / (2.0 * v * (1.0 - alpha)),
        ports,
        alpha,
        p0: setup.real("p0")?,
        p_mean: setup.real("p0")?,
    }))
}

struct Volume {
    ports: Vec<HydraulicPort>,
    zc: f64,
    alpha: f64,
    p0: f64,
    p_mean: f64,
}

impl Component for Volume {
    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        for &port in &self.ports {
            let n = &mut ctx.nodes[port];
            n.c = self.p0;
            n.zc = self.zc;
            n.p = self.p0;
            n.q = 0.0;
        }
        self.p_mean = self.p0;
        Ok(())
    }

    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let nodes = &mut *ctx.nodes;
        let zc2 = 2.0 * self.zc;
        if let [port] = self.ports[..] {
            // One port: p̄ = c + 2Zc·q, c ← αc + (1−α)(2p̄ − c − 2Zc·q) = αc + (1−α)(c + 2Zc·q).
            let n = &mut nodes[port];
            let p = n.c + zc2 * n.q;
            self.p_mean = p;
            n.c = self.alpha * n.c + (1.0 - self.alpha) * p;
            n.zc = self.zc;
            return;
        }
        let mut sum = 0.0;
        for &port in &self.ports {
            let n = &nodes[port];
            sum += n.c + zc2 * n.q;
        }
        let p_mean = sum / self.ports.len() as f64;
        self.p_mean = p_mean;
        for &port in &self.ports {
            let n = &mut nodes[port];
            let c_new = 2.0 * p_mean - n.c - zc2 * n.q;
            n.c = self.alpha * n.c + (1.0 - self.alpha) * c_new;
            n.zc = self.zc;
        }
    }

    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "p" => 0,

            "q_in" => 1,

            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        match id.0 {
            0 => self.p_mean,
            _ => self.ports.iter().map(|&p| nodes[p].q).sum(),
        }
    }
}

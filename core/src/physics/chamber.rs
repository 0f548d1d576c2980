//! The chamber law: a fluid volume with any number of hydraulic ports, an optional internal port
//! for a displacement flow, and a volume that may change every step.
//!
//! Every capacitive fluid volume of percussim — `hydraulic.volume`, the two chambers of
//! `hydraulic.piston`, `hydraulic.accumulator`, the aerated-cavity plugin and the structure's
//! cavities — is a [`Chamber`]. It is the one-step TLM multiport volume of Hopsan's
//! `HydraulicVolumeMultiPort` (and, with the internal port, of the chambers of
//! `HydraulicCylinderC`), derived in the SDK book (book: theory/tlm.md). For `N` ports (the
//! internal port counts as one), bulk modulus `β`, volume `V`, time step `Δt` and numerical
//! damping `α`:
//!
//! ```text
//! Zc = N·β·Δt / (2·V·(1 − α))                         characteristic impedance
//! p̄  = Σᵢ (cᵢ + 2·Zc·qᵢ) / N                          mean (chamber) pressure
//! cᵢ ← α·cᵢ + (1 − α)·(2·p̄ − cᵢ − 2·Zc·qᵢ)            outgoing wave of port i
//! ```
//!
//! `qᵢ` is the flow into the chamber at port `i` (the Q-side component computed it from
//! `p = c + Zc·q` at the end of the previous step). For `α = 0` this is the trapezoidal rule of
//! the continuity equation `dp/dt = β·Σqᵢ/V`; α only damps the ringing between ports, the
//! `1/(1 − α)` in `Zc` keeps the compliance `V/β` right in the mean.
//!
//! **Time-varying volume and internal flows.** A chamber whose walls move (a piston chamber, an
//! FE cavity) gets an *internal port* ([`Chamber::with_internal_port`]) whose flow `qᵢ` the owner
//! imposes each step, usually the displacement flow `qᵢ = −dV/dt` (`A·v` for a piston). The owner
//! sets the volume of the step with [`Chamber::set_volume`] (which re-evaluates `Zc`) and steps
//! with [`Chamber::step_with_flow`]; [`Chamber::displacement_flow`] turns two volumes into that
//! flow. The internal port's wave and impedance ([`Chamber::internal_port`]) are what a moving
//! wall sees: its pressure is `p = cᵢ + Zc·qᵢ`.
//!
//! **Three formulations.** The built-in components compute in three ways that are not the same
//! floating-point operations, so each is an explicit method (results stay bit for bit what they
//! were before the law moved here):
//!
//! 1. [`Chamber::step`] / [`Chamber::step_with_flow`]: the impedance of the step (after
//!    [`Chamber::set_volume`]) is used both for `p̄` and for the waves (Hopsan). With a single
//!    port and no internal port, `2·p̄ − c − 2·Zc·q = p̄` exactly, and it is evaluated that way:
//!    `p̄ = c + 2·Zc·q`, `c ← α·c + (1 − α)·p̄`.
//! 2. [`Chamber::mean_pressure`] + [`Chamber::update_waves_repaired`]: `p̄` with the impedance
//!    the Q side used this step, then a new impedance `Zc'` (e.g. from a pressure-dependent bulk
//!    modulus) and the waves re-paired with it, `cᵢ += (Zc' − Zc)·qᵢ`, so the node pressure
//!    `p = c + Zc'·q` is continuous through the change (the aerated-cavity plugin).
//! 3. [`Chamber::state_deviations`] + [`Chamber::set_state`]: the pressure comes from a state
//!    equation the owner integrates exactly (`W ← W + Δt·Σq`, `p = W⁻¹(W)`); the waves carry
//!    only the port deviations `dᵢ` from it, `cᵢ = p + dᵢ`, with `dᵢ` from the update above
//!    (α-filtered, mean removed), and `Zc = N·Δt/(2·C(p))` from the compliance `C = dW/dp`
//!    ([`Chamber::impedance_of_compliance`]). For constant `C = V/β` and `α = 0` it is
//!    formulation 1 (`hydraulic.accumulator`).
//!
//! No method allocates; all are meant to be called once per step.

use crate::network::{HydraulicPort, Nodes};

/// Hopsan's safety factor of the mechanical volume floor ([`Chamber::mechanical_volume_floor`]).
pub const VOLUME_FLOOR_SAFETY: f64 = 0.1;

/// The smallest volume [m³] [`Chamber::set_volume`] accepts (a guard against division by zero).
pub const MIN_VOLUME: f64 = 1e-300;

/// One fluid chamber: its ports, its internal port's wave, its impedance and pressure.
#[derive(Clone, Debug)]
pub struct Chamber {
    ports: Vec<HydraulicPort>,
    internal: bool,
    /// Wave of the internal port [Pa].
    ci: f64,
    alpha: f64,
    /// Characteristic impedance of every port [Pa·s/m³].
    zc: f64,
    /// Chamber pressure p̄ [Pa].
    p: f64,
    /// Volume of the step [m³] (as last given to `set_volume`; 0 when never set).
    v: f64,
    /// Port wave deviations from the state pressure (formulation 3), one per port.
    dev: Vec<f64>,
}

impl Chamber {
    /// Saves or restores the chamber's state (waves, impedance, pressure, volume) for a
    /// restart file (book: model-files.md#restart-files).
    pub fn checkpoint(&mut self, state: &mut crate::checkpoint::StateVisitor<'_>) {
        state.f64(&mut self.ci);
        state.f64(&mut self.zc);
        state.f64(&mut self.p);
        state.f64(&mut self.v);
        state.f64s(&mut self.dev);
    }

    /// A chamber on `ports` (one node each) with numerical damping `alpha` and no internal port.
    pub fn new(ports: Vec<HydraulicPort>, alpha: f64) -> Self {
        let dev = vec![0.0; ports.len()];
        Chamber {
            ports,
            internal: false,
            ci: 0.0,
            alpha,
            zc: 0.0,
            p: 0.0,
            v: 0.0,
            dev,
        }
    }

    /// A chamber with, besides `ports`, an internal port whose flow the owner imposes each step
    /// ([`Chamber::step_with_flow`]): a moving wall's displacement flow `−dV/dt`.
    pub fn with_internal_port(ports: Vec<HydraulicPort>, alpha: f64) -> Self {
        Chamber {
            internal: true,
            ..Chamber::new(ports, alpha)
        }
    }

    /// `Zc = n·β·Δt/(2·V·(1 − α))` for `n` ports (book: theory/tlm.md; Hopsan
    /// HydraulicVolumeMultiPort).
    #[inline]
    pub fn impedance(n: f64, beta: f64, dt: f64, v: f64, alpha: f64) -> f64 {
        n * beta * dt / (2.0 * v * (1.0 - alpha))
    }

    /// `Zc = n·Δt/(2·C)` for `n` ports and the compliance `C = dV_stored/dp` [m³/Pa]
    /// (formulation 3; `C = V/β` gives [`Chamber::impedance`] with α = 0).
    #[inline]
    pub fn impedance_of_compliance(n: f64, dt: f64, compliance: f64) -> f64 {
        n * dt / (2.0 * compliance)
    }

    /// Hopsan's volume floor of a chamber driving a mass through a wall of area `area`:
    /// `V_min = β·Δt²·A²/(0.1·me)`, so that the oil stiffness `A²·β/V` keeps
    /// `A²·Zc·Δt/me ≤ 0.1`, inside the explicit limit of the mass (Hopsan HydraulicCylinderC).
    #[inline]
    pub fn mechanical_volume_floor(beta: f64, dt: f64, area: f64, me: f64) -> f64 {
        beta * dt * dt * area * area / (VOLUME_FLOOR_SAFETY * me)
    }

    /// The displacement flow into the chamber of a volume change from `v_old` to `v_new` over
    /// one step: `qᵢ = −(V_new − V_old)/Δt` (backward difference).
    #[inline]
    pub fn displacement_flow(v_old: f64, v_new: f64, dt: f64) -> f64 {
        -(v_new - v_old) / dt
    }

    /// The external ports.
    pub fn ports(&self) -> &[HydraulicPort] {
        &self.ports
    }
    /// True when the chamber has an internal port.
    pub fn has_internal_port(&self) -> bool {
        self.internal
    }
    /// Number of ports `N` in the impedance: the external ones, plus one for the internal port.
    #[inline]
    pub fn port_count(&self) -> f64 {
        if self.internal {
            self.ports.len() as f64 + 1.0
        } else {
            self.ports.len() as f64
        }
    }
    /// Numerical damping α.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }
    /// Characteristic impedance of the ports [Pa·s/m³].
    #[inline]
    pub fn zc(&self) -> f64 {
        self.zc
    }
    /// Chamber pressure p̄ of the last step [Pa].
    #[inline]
    pub fn pressure(&self) -> f64 {
        self.p
    }
    /// Volume of the last [`Chamber::set_volume`] [m³] (0 when never set).
    #[inline]
    pub fn volume(&self) -> f64 {
        self.v
    }
    /// Wave of the internal port [Pa].
    #[inline]
    pub fn internal_wave(&self) -> f64 {
        self.ci
    }

    /// Sets the volume of this step, `V ≥` [`MIN_VOLUME`], and the impedance
    /// `Zc = N·β·Δt/(2·V·(1 − α))` with `N` = [`Chamber::port_count`]; returns `Zc`.
    #[inline]
    pub fn set_volume(&mut self, v: f64, beta: f64, dt: f64) -> f64 {
        self.v = v.max(MIN_VOLUME);
        self.zc = Self::impedance(self.port_count(), beta, dt, self.v, self.alpha);
        self.zc
    }

    /// Sets the impedance directly (formulations 2 and 3).
    #[inline]
    pub fn set_impedance(&mut self, zc: f64) {
        self.zc = zc;
    }

    /// Start state: every port at `p0` with no flow (`c = p = p0`, `q = 0`, `Zc` as set), the
    /// internal wave at `p0`, no deviations.
    pub fn initialize(&mut self, nodes: &mut Nodes<'_>, p0: f64) {
        for &port in &self.ports {
            let n = &mut nodes[port];
            n.c = p0;
            n.zc = self.zc;
            n.p = p0;
            n.q = 0.0;
        }
        self.ci = p0;
        self.p = p0;
        self.dev.iter_mut().for_each(|d| *d = 0.0);
    }

    /// Formulation 1 without internal flow: `p̄ = Σ(cᵢ + 2·Zc·qᵢ)/N`,
    /// `cᵢ ← α·cᵢ + (1 − α)·(2·p̄ − cᵢ − 2·Zc·qᵢ)`, `Zc` written to every port; returns `p̄`.
    /// A chamber with an internal port steps it with `qᵢ = 0`.
    #[inline]
    pub fn step(&mut self, nodes: &mut Nodes<'_>) -> f64 {
        if self.internal {
            self.step_internal(nodes, 0.0)
        } else {
            self.step_external(nodes)
        }
    }

    /// Formulation 1 with the internal flow `qi` into the chamber [m³/s] (the internal port
    /// counts in the mean and gets its own wave); returns `p̄`. A chamber without an internal
    /// port ignores `qi` (build it with [`Chamber::with_internal_port`]).
    #[inline]
    pub fn step_with_flow(&mut self, nodes: &mut Nodes<'_>, qi: f64) -> f64 {
        if self.internal {
            self.step_internal(nodes, qi)
        } else {
            debug_assert!(
                qi == 0.0,
                "internal flow on a chamber without an internal port"
            );
            self.step_external(nodes)
        }
    }

    /// Formulation 1, external ports only.
    #[inline(always)]
    fn step_external(&mut self, nodes: &mut Nodes<'_>) -> f64 {
        let zc = self.zc;
        let zc2 = 2.0 * zc;
        let alpha = self.alpha;
        if let [port] = self.ports[..] {
            // One port: p̄ = c + 2Zc·q, c ← αc + (1−α)(2p̄ − c − 2Zc·q) = αc + (1−α)(c + 2Zc·q).
            let n = &mut nodes[port];
            let p = n.c + zc2 * n.q;
            self.p = p;
            n.c = alpha * n.c + (1.0 - alpha) * p;
            n.zc = zc;
            return p;
        }
        if let [a, b] = self.ports[..] {
            // Two ports (a volume in a line), the loop below unrolled: the same operations, and
            // `sum·0.5` is `sum/2` exactly (halving is exact up to the rounding both share).
            let (na, nb) = (nodes[a], nodes[b]);
            let sum = 0.0 + (na.c + zc2 * na.q) + (nb.c + zc2 * nb.q);
            let p_mean = sum * 0.5;
            self.p = p_mean;
            for (port, n) in [(a, na), (b, nb)] {
                let c_new = 2.0 * p_mean - n.c - zc2 * n.q;
                let node = &mut nodes[port];
                node.c = alpha * n.c + (1.0 - alpha) * c_new;
                node.zc = zc;
            }
            return p_mean;
        }
        let mut sum = 0.0;
        for &port in &self.ports {
            let n = &nodes[port];
            sum += n.c + zc2 * n.q;
        }
        let p_mean = sum / self.ports.len() as f64;
        self.p = p_mean;
        for &port in &self.ports {
            let n = &mut nodes[port];
            let c_new = 2.0 * p_mean - n.c - zc2 * n.q;
            n.c = alpha * n.c + (1.0 - alpha) * c_new;
            n.zc = zc;
        }
        p_mean
    }

    /// Formulation 1 with the internal port (Hopsan HydraulicCylinderC's chambers).
    #[inline(always)]
    fn step_internal(&mut self, nodes: &mut Nodes<'_>, qi: f64) -> f64 {
        let zc = self.zc;
        let alpha = self.alpha;
        let mut sum = self.ci + 2.0 * zc * qi;
        for &port in &self.ports {
            let n = &nodes[port];
            sum += n.c + 2.0 * zc * n.q;
        }
        let p_bar = sum / (self.ports.len() as f64 + 1.0);
        self.p = p_bar;
        self.ci = alpha * self.ci + (1.0 - alpha) * (2.0 * p_bar - self.ci - 2.0 * zc * qi);
        for &port in &self.ports {
            let n = &mut nodes[port];
            n.c = alpha * n.c + (1.0 - alpha) * (2.0 * p_bar - n.c - 2.0 * zc * n.q);
            n.zc = zc;
        }
        p_bar
    }

    /// True when an external port is at or below 0 Pa (Hopsan's cavitation test of
    /// HydraulicCylinderC).
    #[inline]
    pub fn cavitating(&self, nodes: &Nodes<'_>) -> bool {
        let mut cavitating = false;
        for &port in &self.ports {
            cavitating |= nodes[port].p <= 0.0;
        }
        cavitating
    }

    /// What the wall behind the internal port sees: its wave and impedance, `p = cᵢ + Zc·qᵢ`.
    /// Cavitation rule (Hopsan HydraulicCylinderC): while [`Chamber::cavitating`], the wall sees
    /// `(max(cᵢ, 0), 0)` — the chamber cannot pull.
    #[inline]
    pub fn internal_port(&self, nodes: &Nodes<'_>) -> (f64, f64) {
        if self.cavitating(nodes) {
            (self.ci.max(0.0), 0.0)
        } else {
            (self.ci, self.zc)
        }
    }

    /// Formulation 2, part 1: `p̄ = Σ(cᵢ + 2·Zc·qᵢ)/N` with the current impedance (the one the
    /// Q side used this step), external ports only. Changes nothing.
    #[inline]
    pub fn mean_pressure(&self, nodes: &Nodes<'_>) -> f64 {
        let zc2 = 2.0 * self.zc;
        if let [port] = self.ports[..] {
            let n = &nodes[port];
            n.c + zc2 * n.q
        } else {
            let mut sum = 0.0;
            for &port in &self.ports {
                let n = &nodes[port];
                sum += n.c + zc2 * n.q;
            }
            sum / self.ports.len() as f64
        }
    }

    /// Formulation 2, part 2: the waves of formulation 1 from `p_mean` (of
    /// [`Chamber::mean_pressure`]) with the current impedance `Zc`, re-paired with the new
    /// impedance `zc_new`: `cᵢ += (Zc' − Zc)·qᵢ` (skipped when `Zc' = Zc`, so that case is
    /// formulation 1 bit for bit); then `Zc ← Zc'` at every port. Records `p̄ = p_mean`.
    #[inline]
    pub fn update_waves_repaired(&mut self, nodes: &mut Nodes<'_>, p_mean: f64, zc_new: f64) {
        let zc = self.zc;
        let zc2 = 2.0 * zc;
        let alpha = self.alpha;
        let dz = zc_new - zc;
        self.p = p_mean;
        if let [port] = self.ports[..] {
            // One port: 2p̄ − c − 2Zc·q = p̄.
            let n = &mut nodes[port];
            let mut c = alpha * n.c + (1.0 - alpha) * p_mean;
            if dz != 0.0 {
                c += dz * n.q;
            }
            n.c = c;
            n.zc = zc_new;
        } else {
            for &port in &self.ports {
                let n = &mut nodes[port];
                let c_new = 2.0 * p_mean - n.c - zc2 * n.q;
                let mut c = alpha * n.c + (1.0 - alpha) * c_new;
                if dz != 0.0 {
                    c += dz * n.q;
                }
                n.c = c;
                n.zc = zc_new;
            }
        }
        self.zc = zc_new;
    }

    /// Formulation 3, part 1: the port deviations of this step and the net inflow `Σqᵢ`.
    ///
    /// With the impedance each node holds (the one the Q side used), `p̄ = Σ(cᵢ + 2·Zc·qᵢ)/N`,
    /// `dᵢ = α·(cᵢ − p) + (1 − α)·(2·p̄ − cᵢ − 2·Zc·qᵢ)` about the state pressure `p` of the last
    /// step, minus their mean (one port: no deviation). Returns `Σqᵢ` [m³/s] for the owner's
    /// state integration.
    #[inline]
    pub fn state_deviations(&mut self, nodes: &Nodes<'_>) -> f64 {
        let n_ports = self.ports.len() as f64;
        let (mut q_sum, mut sum) = (0.0, 0.0);
        for &port in &self.ports {
            let n = &nodes[port];
            q_sum += n.q;
            sum += n.c + 2.0 * n.zc * n.q;
        }
        let p_bar = sum / n_ports;
        if self.ports.len() > 1 {
            let mut mean = 0.0;
            for (d, &port) in self.dev.iter_mut().zip(&self.ports) {
                let n = &nodes[port];
                let c_lin = 2.0 * p_bar - n.c - 2.0 * n.zc * n.q;
                *d = self.alpha * (n.c - self.p) + (1.0 - self.alpha) * c_lin;
                mean += *d;
            }
            mean /= n_ports;
            self.dev.iter_mut().for_each(|d| *d -= mean);
        }
        q_sum
    }

    /// Formulation 3, part 2: the state pressure `p` and impedance `zc` of this step; every
    /// port's wave becomes `cᵢ = p + dᵢ`.
    #[inline]
    pub fn set_state(&mut self, nodes: &mut Nodes<'_>, p: f64, zc: f64) {
        self.p = p;
        self.zc = zc;
        for (d, &port) in self.dev.iter().zip(&self.ports) {
            let n = &mut nodes[port];
            n.c = p + d;
            n.zc = zc;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::NodeStore;

    const BETA: f64 = 1.4e9;
    const DT: f64 = 1e-6;
    const V: f64 = 1e-4;

    fn store(n: usize) -> (NodeStore, Vec<HydraulicPort>) {
        let mut s = NodeStore::default();
        let ports = (0..n).map(|_| s.add_hydraulic()).collect();
        (s, ports)
    }

    /// A Q side imposing the flow `q` into the chamber at `port` (a flow source):
    /// `p = c + Zc·q`.
    fn impose(nodes: &mut Nodes<'_>, port: HydraulicPort, q: f64) {
        let n = &mut nodes[port];
        n.q = q;
        n.p = n.c + n.zc * q;
    }

    /// A Q side that is a laminar resistance `R` to a pressure `ps`: `q = (ps − p)/R` with
    /// `p = c + Zc·q`, so `q = (ps − c)/(R + Zc)`.
    fn resistance(nodes: &mut Nodes<'_>, port: HydraulicPort, ps: f64, r: f64) {
        let n = &mut nodes[port];
        n.q = (ps - n.c) / (r + n.zc);
        n.p = n.c + n.zc * n.q;
    }

    /// Constant flow into a closed one-port chamber: `dp/dt = β·q/V`, exactly (to rounding)
    /// every step and for any α: `c ← c + 2·Zc·(1−α)·q = c + β·q·Δt/V`.
    #[test]
    fn constant_flow_fills_a_closed_chamber() {
        let q = 1e-5;
        for alpha in [0.0, 0.1, 0.5] {
            let (mut s, ports) = store(1);
            let mut ch = Chamber::new(ports.clone(), alpha);
            ch.set_volume(V, BETA, DT);
            let mut nodes = s.view();
            ch.initialize(&mut nodes, 1e5);
            let mut last = ch.pressure();
            for k in 0..1000 {
                impose(&mut nodes, ports[0], q);
                let p = ch.step(&mut nodes);
                let slope = (p - last) / DT;
                let expected = if k == 0 {
                    // The first step also moves from c = p0 to p̄ = c + 2Zc·q.
                    2.0 * ch.zc() * q / DT
                } else {
                    BETA * q / V
                };
                assert!(
                    (slope - expected).abs() <= 1e-6 * expected,
                    "α = {alpha}, step {k}: dp/dt = {slope}, expected {expected}"
                );
                last = p;
            }
        }
    }

    /// The same law through the internal port: a chamber with its external port closed
    /// (`q = 0`) filled by a constant internal flow settles on `dp/dt = β·qᵢ/V` (the port
    /// waves ring at first, α damps them).
    #[test]
    fn constant_internal_flow_fills_a_closed_chamber() {
        let qi = 2e-5;
        let (mut s, ports) = store(1);
        let mut ch = Chamber::with_internal_port(ports.clone(), 0.1);
        assert_eq!(ch.port_count(), 2.0);
        ch.set_volume(V, BETA, DT);
        let mut nodes = s.view();
        ch.initialize(&mut nodes, 1e5);
        let mut last = ch.pressure();
        let mut slope = 0.0;
        for _ in 0..2000 {
            impose(&mut nodes, ports[0], 0.0);
            let p = ch.step_with_flow(&mut nodes, qi);
            slope = (p - last) / DT;
            last = p;
        }
        let expected = BETA * qi / V;
        assert!(
            (slope - expected).abs() <= 1e-9 * expected,
            "dp/dt = {slope}, expected {expected}"
        );
    }

    /// Two ports through laminar resistances to two pressures: the chamber settles at the
    /// resistance-weighted mean `p̄ = (p1/R1 + p2/R2)/(1/R1 + 1/R2)`, one pressure at both
    /// nodes, and the flow in equals the flow out.
    #[test]
    fn two_port_chamber_steady_state() {
        let (p1, r1, p2, r2) = (100e5, 2e11, 20e5, 6e11);
        let (mut s, ports) = store(2);
        let mut ch = Chamber::new(ports.clone(), 0.1);
        ch.set_volume(1e-6, BETA, DT);
        let mut nodes = s.view();
        ch.initialize(&mut nodes, 1e5);
        for _ in 0..20_000 {
            resistance(&mut nodes, ports[0], p1, r1);
            resistance(&mut nodes, ports[1], p2, r2);
            ch.step(&mut nodes);
        }
        resistance(&mut nodes, ports[0], p1, r1);
        resistance(&mut nodes, ports[1], p2, r2);
        let expected = (p1 / r1 + p2 / r2) / (1.0 / r1 + 1.0 / r2);
        let p = ch.step(&mut nodes);
        let (n1, n2) = (nodes[ports[0]], nodes[ports[1]]);
        assert!(
            (p - expected).abs() < 1e-9 * expected,
            "p̄ = {p}, expected {expected}"
        );
        assert!((n1.p - p).abs() < 1e-9 * p && (n2.p - p).abs() < 1e-9 * p);
        let q = (p1 - expected) / r1;
        assert!((n1.q - q).abs() < 1e-9 * q && (n2.q + q).abs() < 1e-9 * q);
    }

    /// Mass balance: the mean wave `c̄ = Σcᵢ/N` (internal port included) moves by exactly
    /// `β·Δt·Σqᵢ/V` per step, for any α and any flows, so the stored volume
    /// `V·(c̄ − p0)/β` is the integrated net inflow.
    #[test]
    fn mass_is_conserved() {
        let (mut s, ports) = store(3);
        let mut ch = Chamber::with_internal_port(ports.clone(), 0.2);
        ch.set_volume(V, BETA, DT);
        let mut nodes = s.view();
        let p0 = 50e5;
        ch.initialize(&mut nodes, p0);
        let mut inflow = 0.0;
        for k in 0..5000 {
            resistance(&mut nodes, ports[0], 150e5, 1e11);
            resistance(&mut nodes, ports[1], 1e5, 3e11);
            impose(&mut nodes, ports[2], -1e-5 * (k as f64 * 1e-3).sin());
            let qi = 3e-5 * (k as f64 * 7e-3).cos();
            inflow += DT * (ports.iter().map(|&p| nodes[p].q).sum::<f64>() + qi);
            ch.step_with_flow(&mut nodes, qi);
            let c_mean = (ports.iter().map(|&p| nodes[p].c).sum::<f64>() + ch.internal_wave())
                / ch.port_count();
            let stored = V * (c_mean - p0) / BETA;
            assert!(
                (stored - inflow).abs() <= 1e-12 * V,
                "step {k}: stored {stored:e} m³, inflow {inflow:e} m³"
            );
        }
    }

    /// Energy: without damping, `E = V·Σcᵢ²/(2·N·β)` changes by exactly `Δt·Σpᵢ·qᵢ` (the power
    /// at the node pressures, internal port included), so the chamber is lossless; with
    /// damping it only loses energy.
    #[test]
    fn energy_is_conserved_without_damping_and_dissipated_with_it() {
        for alpha in [0.0, 0.3] {
            let (mut s, ports) = store(2);
            let mut ch = Chamber::with_internal_port(ports.clone(), alpha);
            ch.set_volume(V, BETA, DT);
            let mut nodes = s.view();
            ch.initialize(&mut nodes, 10e5);
            let energy = |nodes: &Nodes<'_>, ch: &Chamber| {
                let sum = ports.iter().map(|&p| nodes[p].c.powi(2)).sum::<f64>()
                    + ch.internal_wave().powi(2);
                V * sum / (2.0 * ch.port_count() * BETA)
            };
            let e0 = energy(&nodes, &ch);
            let mut work = 0.0;
            for k in 0..3000 {
                resistance(&mut nodes, ports[0], 200e5, 1e11);
                impose(&mut nodes, ports[1], -2e-5);
                let qi = 1e-5 * (k as f64 * 1e-2).sin();
                let pi = ch.internal_wave() + ch.zc() * qi;
                work +=
                    DT * (ports.iter().map(|&p| nodes[p].p * nodes[p].q).sum::<f64>() + pi * qi);
                ch.step_with_flow(&mut nodes, qi);
                let de = energy(&nodes, &ch) - e0;
                if alpha == 0.0 {
                    assert!(
                        (de - work).abs() <= 1e-9 * work.abs().max(e0),
                        "step {k}: ΔE = {de}, work = {work}"
                    );
                } else {
                    assert!(de <= work + 1e-12 * e0, "step {k}: ΔE = {de} > work {work}");
                }
            }
        }
    }

    /// A closed chamber whose volume is driven down by 1 %: `p = p0 + β·ln(V0/V)` (mass
    /// conservation with a constant bulk modulus). The mean wave takes `−β·ΔV/V` each step,
    /// which errs against the logarithm by `β·(ΔV/V)²/2` a step (in all `β·0.01·(ΔV/V)/2`), and
    /// while V moves p̄ holds an extra `α/(1−α)` share of the step's increment: the bound is the
    /// sum of the two (here 7 Pa + 156 Pa of a 14 MPa rise), with 10 % margin.
    #[test]
    fn time_varying_volume_follows_the_logarithmic_law() {
        let (mut s, ports) = store(1);
        let mut ch = Chamber::with_internal_port(ports.clone(), 0.1);
        let (v0, p0, steps) = (V, 1e5, 10_000);
        ch.set_volume(v0, BETA, DT);
        let mut nodes = s.view();
        ch.initialize(&mut nodes, p0);
        let mut v_last = v0;
        for k in 1..=steps {
            let v = v0 * (1.0 - 0.01 * k as f64 / steps as f64);
            impose(&mut nodes, ports[0], 0.0);
            ch.set_volume(v, BETA, DT);
            ch.step_with_flow(&mut nodes, Chamber::displacement_flow(v_last, v, DT));
            v_last = v;
        }
        let expected = p0 + BETA * (v0 / v_last).ln();
        let rise = expected - p0;
        let err = (ch.pressure() - expected).abs();
        let step = 0.01 / steps as f64; // ΔV/V of one step
        let bound = 1.1 * BETA * step * (0.1 / 0.9 + 0.01 / 2.0);
        assert!(
            err < bound,
            "p = {}, expected {expected} (error {err:.3e} Pa, rise {rise:.3e} Pa)",
            ch.pressure()
        );
    }

    /// Formulation 2 with an unchanged impedance is formulation 1, bit for bit.
    #[test]
    fn repaired_waves_with_unchanged_impedance_are_the_plain_step() {
        for n in [1, 3] {
            let (mut s1, ports) = store(n);
            let mut s2 = s1.clone();
            let mut a = Chamber::new(ports.clone(), 0.1);
            let mut b = Chamber::new(ports.clone(), 0.1);
            a.set_volume(V, BETA, DT);
            b.set_volume(V, BETA, DT);
            let (mut na, mut nb) = (s1.view(), s2.view());
            a.initialize(&mut na, 3e5);
            b.initialize(&mut nb, 3e5);
            for k in 0..500 {
                for (i, &p) in ports.iter().enumerate() {
                    let ps = 1e5 * (1.0 + (i + k) as f64 % 7.0);
                    resistance(&mut na, p, ps, 1e11);
                    resistance(&mut nb, p, ps, 1e11);
                }
                a.step(&mut na);
                let p = b.mean_pressure(&nb);
                let zc = b.zc();
                b.update_waves_repaired(&mut nb, p, zc);
                assert_eq!(a.pressure().to_bits(), b.pressure().to_bits());
                for &p in &ports {
                    assert_eq!(na[p], nb[p]);
                }
            }
        }
    }

    /// Formulation 3 with the constant compliance `V/β` (α = 0) tracks formulation 1.
    #[test]
    fn state_formulation_with_constant_compliance_is_the_wave_law() {
        let (mut s1, ports) = store(2);
        let mut s2 = s1.clone();
        let mut a = Chamber::new(ports.clone(), 0.0);
        a.set_volume(V, BETA, DT);
        let mut b = Chamber::new(ports.clone(), 0.0);
        let zc = Chamber::impedance_of_compliance(2.0, DT, V / BETA);
        assert!((zc - a.zc()).abs() <= 1e-15 * zc);
        b.set_impedance(zc);
        let (mut na, mut nb) = (s1.view(), s2.view());
        a.initialize(&mut na, 1e5);
        b.initialize(&mut nb, 1e5);
        let mut w = 0.0;
        for _ in 0..2000 {
            for (nodes, _) in [(&mut na, 0), (&mut nb, 1)] {
                resistance(nodes, ports[0], 100e5, 1e11);
                resistance(nodes, ports[1], 1e5, 4e11);
            }
            a.step(&mut na);
            w += DT * b.state_deviations(&nb);
            let p = 1e5 + w * BETA / V;
            b.set_state(&mut nb, p, zc);
            assert!((a.pressure() - b.pressure()).abs() <= 1e-6 * a.pressure());
        }
    }

    #[test]
    fn floors_and_flows() {
        let me = 2.0;
        let floor = Chamber::mechanical_volume_floor(BETA, DT, 1e-3, me);
        // A²·Zc·Δt/me with Zc = β·Δt/V_min (one-port form) is the safety factor.
        assert!((1e-6 * BETA * DT / floor * DT / me - VOLUME_FLOOR_SAFETY).abs() < 1e-12);
        assert_eq!(Chamber::displacement_flow(2e-6, 1e-6, 1e-3), 1e-3);
        let (_, ports) = store(1);
        let mut ch = Chamber::new(ports, 0.0);
        ch.set_volume(0.0, BETA, DT);
        assert_eq!(ch.volume(), MIN_VOLUME);
        assert!(ch.zc().is_finite());
    }
}

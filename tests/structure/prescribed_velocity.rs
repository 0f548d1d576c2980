//! Prescribed-velocity nodes: a bar end driven at constant velocity v launches the compression
//! `σ = ρ c0 v` (elementary 1D wave theory) and the driving reaction does the work
//! `W = ρ c0 A v² t`, whether the velocity comes from a [`ConstraintSpec::Velocity`] or from
//! [`Structure::add_prescribed_velocity`] (the mechanical coupling hook).

use percussim_core::structure::{
    ConstraintSpec, IntegrationParameters, PartOptions, Structure, StructureBuilder, TimeFunction,
};

use super::common::{bar, rel, steel_nu0};

const SIDE: f64 = 0.01;
const L: f64 = 0.1;
const V: f64 = 2.0;

/// A resting bar (ν = 0, 1 × 1 × 100 hexes, z ∈ [0, L]) whose end z = 0 moves at +V along z from
/// t = 0: through a constraint, or through the coupling hook node by node.
fn driven_bar(through_hook: bool) -> Structure {
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(steel_nu0()).unwrap();
    b.add_part(
        "bar",
        "steel",
        bar(SIDE, L, 100, 0.0),
        PartOptions::default(),
    )
    .unwrap();
    if !through_hook {
        b.add_constraint(ConstraintSpec::Velocity {
            node_set: "bar.zmin".into(),
            dofs: 0b100,
            velocity_m_s: [0.0, 0.0, V],
            scale: TimeFunction::Constant(1.0),
        });
    }
    let mut s = b.build().unwrap();
    if through_hook {
        let nodes = s.node_set("bar.zmin").unwrap().to_vec();
        for (i, n) in nodes.into_iter().enumerate() {
            let id = s
                .add_prescribed_velocity(
                    n as usize,
                    0b100,
                    [0.0, 0.0, V],
                    TimeFunction::Constant(1.0),
                )
                .unwrap();
            assert_eq!(id.index(), i, "handles in call order");
        }
    }
    s
}

#[test]
fn driven_bar_end_launches_rho_c0_v() {
    let mat = steel_nu0();
    let (rho, c0) = (mat.density_kg_m3, mat.bar_wave_speed_m_s());
    let sigma = -rho * c0 * V;
    let mut runs = Vec::new();
    for hook in [false, true] {
        let mut s = driven_bar(hook);
        let secs: Vec<_> = [0.25, 0.5]
            .iter()
            .map(|f| {
                s.select_section("bar", [0.0, 0.0, f * L + 0.0005], [0.0, 0.0, 1.0])
                    .unwrap()
            })
            .collect();
        let mut hist = Vec::new();
        let mut work = Vec::new();
        // The reflection from the free end z = L returns to z = L/2 at 1.5 L/c0.
        while s.time_s() < 1.45 * L / c0 {
            s.step().unwrap();
            let r = s.energy_report();
            hist.push((
                s.time_s(),
                s.section_mean_normal_stress_pa(&secs[0]),
                s.section_mean_normal_stress_pa(&secs[1]),
            ));
            work.push((s.time_s(), r.external_work_j, r.balance_error_j));
        }
        // Plateau at z = f·L: between the front's arrival f·L/c0 and the reflection's (2 − f)·L/c0;
        // average the middle half of the window that lies inside the run.
        let mean = |f: f64, col: usize| {
            let (t0, t1) = (f * L / c0, ((2.0 - f) * L / c0).min(1.45 * L / c0));
            let (a, b) = (t0 + 0.25 * (t1 - t0), t1 - 0.25 * (t1 - t0));
            let w: Vec<f64> = hist
                .iter()
                .filter(|h| h.0 > a && h.0 < b)
                .map(|h| if col == 0 { h.1 } else { h.2 })
                .collect();
            w.iter().sum::<f64>() / w.len() as f64
        };
        let (s_quarter, s_mid) = (mean(0.25, 0), mean(0.5, 1));
        let (t, w, bal) = *work.last().unwrap();
        let w_exact = rho * c0 * SIDE * SIDE * V * V * t;
        let balance = work.iter().map(|x| x.2.abs()).fold(0.0, f64::max) / w;
        eprintln!(
            "prescribed velocity ({}): σ(L/4) {s_quarter:.5e} ({:.3} %), σ(L/2) {s_mid:.5e} \
             ({:.3} %) vs {sigma:.5e} Pa; reaction work {w:.5e} vs {w_exact:.5e} J ({:.3} %); \
             max energy balance error {balance:.2e} of the work (last {bal:.2e} J)",
            if hook { "coupling hook" } else { "constraint" },
            100.0 * rel(s_quarter, sigma),
            100.0 * rel(s_mid, sigma),
            100.0 * rel(w, w_exact)
        );
        assert!(rel(s_quarter, sigma) < 0.02);
        assert!(rel(s_mid, sigma) < 0.02);
        assert!(rel(w, w_exact) < 0.02);
        assert!(balance < 0.01);
        // The driven nodes move at exactly V.
        for &n in s.node_set("bar.zmin").unwrap() {
            assert_eq!(s.velocities()[n as usize][2], V);
        }
        runs.push((hist, work));
    }
    // Both ways of prescribing give the same run, stresses and energy bookkeeping alike.
    let dev = runs[0]
        .0
        .iter()
        .zip(&runs[1].0)
        .map(|(a, b)| (a.2 - b.2).abs())
        .fold(0.0, f64::max);
    let w_end = runs[0].1.last().unwrap().1;
    let dev_energy = runs[0]
        .1
        .iter()
        .zip(&runs[1].1)
        .map(|(a, b)| (a.1 - b.1).abs().max((a.2 - b.2).abs()))
        .fold(0.0, f64::max);
    eprintln!(
        "prescribed velocity: constraint vs hook: max |Δσ| {dev:.2e} Pa, max |Δ work|, |Δ balance| \
         {dev_energy:.2e} J"
    );
    assert!(dev <= 1e-9 * sigma.abs(), "constraint vs hook: {dev:e} Pa");
    assert!(
        dev_energy <= 1e-9 * w_end,
        "constraint vs hook energy bookkeeping: {dev_energy:e} J"
    );
}

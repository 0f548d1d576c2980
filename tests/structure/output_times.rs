//! Output at one time: the stress written at `time_s` is the stress at that time (not the one of
//! the step before), and a run ends at its end time exactly.

use percussim_core::structure::{
    ConstraintSpec, IntegrationParameters, PartOptions, RunSettings, Structure, StructureBuilder,
    DOF_XYZ,
};

use super::common::{bar, rel, steel_nu0};

/// A bar (ν = 0, 100 elements of h = 1 mm) moving at −v0 whose end z = 0 is held from t = 0: the
/// fixed-end impact of elementary wave theory. `bulk_viscosity: false` switches the bulk
/// viscosity off, whose pressure resists the first compression and so changes the first step.
fn fixed_end_bar(v0: f64, bulk_viscosity: bool) -> Structure {
    let mut params = IntegrationParameters::default();
    if !bulk_viscosity {
        params.bulk_q1 = 0.0;
        params.bulk_q2 = 0.0;
    }
    let mut b = StructureBuilder::new(params);
    b.add_material(steel_nu0()).unwrap();
    let opts = PartOptions {
        initial_velocity_m_s: [0.0, 0.0, -v0],
        unscalable: true,
        ..Default::default()
    };
    b.add_part("bar", "steel", bar(0.01, 0.1, 100, 0.0), opts)
        .unwrap();
    b.add_constraint(ConstraintSpec::Fixed {
        node_set: "bar.zmin".into(),
        dofs: DOF_XYZ,
    });
    b.build().unwrap()
}

/// After the first step the nodes next to the held end have moved by `v0·Δt` and the held ones
/// have not, so the first element is compressed by the strain `v0·Δt/h` and its stress at
/// `t = Δt` is `−E·v0·Δt/h` (`= −ρ c0 v0 · c0Δt/h`; no bulk viscosity, which would slow the first
/// step). The kept state (evaluated before the nodes moved) still reads 0 there; the stress at
/// the current time must not.
#[test]
fn stress_at_the_first_steps_of_a_fixed_end_impact_is_current() {
    let v0 = 1.0;
    let mat = steel_nu0();
    let (e, h) = (mat.youngs_modulus_pa, 1e-3);
    let mut s = fixed_end_bar(v0, false);
    let wall = s
        .select_section("bar", [0.005, 0.005, 0.5 * h], [0.0, 0.0, 1.0])
        .unwrap();
    assert_eq!(
        s.section_mean_normal_stress_pa(&wall),
        0.0,
        "at rest at t = 0"
    );
    s.step().unwrap();
    let dt = s.time_step_s();
    assert_eq!(s.time_s(), dt);
    let expect = -e * v0 * dt / h;
    let got = s.section_mean_normal_stress_pa(&wall);
    // The kernel's strain increment uses the current element length h − v0Δt: a relative
    // difference of v0Δt/h (1.7e-4 here) from the small-strain value.
    let tol = 2.0 * v0 * dt / h;
    eprintln!(
        "fixed-end bar at t = Δt = {dt:.4e} s: σ = {got:.6e} Pa vs −E·v0·Δt/h = {expect:.6e} ({:.2e} rel, tol {tol:.1e}); ρ c0 v0 = {:.4e} Pa",
        rel(got, expect),
        mat.density_kg_m3 * mat.bar_wave_speed_m_s() * v0
    );
    assert!(rel(got, expect) < tol, "{got} vs {expect}");
    let kept = s.element_states()[0].stress[2];
    assert_eq!(kept, 0.0, "the kept state belongs to t = 0");
}

/// The stress written at the time `t` is the one the solver then uses from `t` on: the current
/// state after step n equals the kept state after step n + 1, element by element, over the first
/// steps of the impact (to the round-off of the fused kernel against the reference kernel).
#[test]
fn current_stress_is_the_stress_the_next_step_uses() {
    let mut s = fixed_end_bar(10.0, true);
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for _ in 0..40 {
        s.step().unwrap();
        let now = s.current_element_states();
        s.step().unwrap();
        for (a, b) in now.iter().zip(s.element_states()) {
            for k in 0..6 {
                worst = worst.max((a.stress[k] - b.stress[k]).abs());
                scale = scale.max(b.stress[k].abs());
            }
        }
    }
    eprintln!(
        "current vs next step's stress: worst {worst:.3e} Pa of {scale:.3e} Pa ({:.1e} rel)",
        worst / scale
    );
    assert!(scale > 1e7, "the impact loads the bar: {scale}");
    assert!(worst <= 1e-12 * scale, "{worst} of {scale}");
}

/// A run to 3e-4 s at a step that does not divide it ends at 3e-4 s exactly (its last step is
/// shortened), the history's last row is at that time, and the step in use is restored.
#[test]
fn a_run_ends_at_its_end_time_exactly() {
    let mut s = fixed_end_bar(1.0, true);
    let dt = 0.7 * s.stable_time_step_s();
    s.set_time_step_s(dt).unwrap();
    let end = 3e-5;
    let frac = (end / dt).fract();
    assert!(
        frac > 0.01 && frac < 0.99,
        "the step must not divide the end time ({frac})"
    );
    let out = tempfile::tempdir().unwrap();
    let settings = RunSettings {
        end_time_s: end,
        output_interval_s: None,
        history_interval_s: None,
        history: Vec::new(),
        vtu: Default::default(),
    };
    let summary = s.run_with(&settings, out.path(), &mut |_| {}).unwrap();
    assert_eq!(s.time_s(), end);
    assert_eq!(summary.end_time_s, end);
    assert_eq!(summary.steps, (end / dt).ceil() as u64);
    assert_eq!(
        s.time_step_s(),
        dt,
        "the step is restored after the last one"
    );
    let history = std::fs::read_to_string(out.path().join("structure/history.csv")).unwrap();
    let last: f64 = history
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(last, end, "the last history row");
    // A step that divides the end time (to round-off) takes no extra sliver of a step.
    let mut s = fixed_end_bar(1.0, true);
    s.set_time_step_s(1e-7).unwrap();
    let settings = RunSettings {
        end_time_s: 1e-5,
        ..settings
    };
    let summary = s.run_with(&settings, out.path(), &mut |_| {}).unwrap();
    assert_eq!(summary.steps, 100);
    assert_eq!(s.time_s(), 1e-5);
}

//! The fluid–structure REF-200 (`models/ref200-fsi.toml`; issue: the seed's studies, item 1):
//! elastic piston, tool, liner and front guide, three sealing gaps fitted from the deformed bores
//! and fed to the network, oil films stacked with wearing metal contacts. Its first 0.3 ms, with
//! chamber B at the supply pressure from the start:
//!
//! - the fitted gaps start at the clearance h_p = 20 µm (the bores' nodes sit h_p outside the
//!   piston's, at the same angles) with no eccentricity, and the chamber volumes at the
//!   description's `V_A0 + A_A·x_geo` and `V_B0` (the clearance annulus taken off the dead
//!   volumes);
//! - the bore in chamber B breathes about the Lamé displacement of an open thick tube,
//!   `u(a) = p·a/E·((b² + a²)/(b² − a²) + ν)` (10.4 µm at 150 bar), within 5 %;
//! - the fitted clearance of the collar's lower land grows by the mean radial displacement of
//!   the bore's nodes less that of the land's nodes: the least-squares cylinders of an
//!   axisymmetric deformation are on the axis with the mean radii, so the fit (started from the
//!   algebraic circles, refined by Levenberg–Marquardt on a bore that bulges over half its
//!   length) must land there, to 1e-4.

use super::common::{column, couple, parse, replace_once};
use percussim_core::cosim::Coupler;

const MODEL: &str = include_str!("../../models/ref200-fsi.toml");
const H_P: f64 = 20e-6;
/// The bore radius of the liner (the collar's node radius + h_p) and its outer radius [m].
const A: f64 = 0.034_664_653_223_954;
const B: f64 = 0.045;
const E: f64 = 2.1e11;
const NU: f64 = 0.3;
/// The liner's node ring nearest the middle of chamber B's interval (0.12 + 7·0.255/26) [m].
const Z_RING: f64 = 0.12 + 7.0 * 0.255 / 26.0;

/// Mean radial displacement of `nodes` (axis z through the origin), optionally only those at
/// height `z` in the initial mesh.
fn mean_radial_displacement(
    s: &percussim_core::structure::Structure,
    nodes: &[u32],
    z: Option<f64>,
) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for &i in nodes {
        let (x0, x) = (s.initial_positions()[i as usize], s.positions()[i as usize]);
        if z.is_some_and(|z| (x0[2] - z).abs() > 1e-9) {
            continue;
        }
        sum += x[0].hypot(x[1]) - x0[0].hypot(x0[1]);
        n += 1;
    }
    assert!(n > 0, "no nodes selected");
    sum / n as f64
}

#[test]
fn fsi_model_gaps_start_at_the_clearance_and_open_as_lame_predicts() {
    let source = replace_once(MODEL, "stop_time_s = 0.4\n", "stop_time_s = 3e-4\n");
    let model = parse(&source);
    let mut built = couple(&model).expect("ref200-fsi couples");
    built
        .simulation
        .run(3e-4, &mut |_| {})
        .expect("the slice runs");
    let sim = &built.simulation;
    let at0 = |name: &str| column(sim, name)[0];
    let last = |name: &str| *column(sim, name).last().unwrap();

    for gap in ["front", "land_b", "land_a"] {
        let (h, e) = (
            at0(&format!("h_{gap}.value")),
            at0(&format!("e_{gap}.value")),
        );
        eprintln!("gap {gap}: h(0) = {h:.12e} m, e(0) = {e:.2e} m");
        assert!((h - H_P).abs() < 1e-9 * H_P, "{gap}: h(0) = {h:e}");
        assert!(e < 1e-12, "{gap}: e(0) = {e:e}");
    }
    let (va, vb) = (at0("cavity_a.V"), at0("cavity_b.V"));
    let (va_exact, vb_exact) = (40e-6 + 6.90e-4 * 0.110, 40e-6);
    eprintln!(
        "chambers at t = 0: V_A {va:.6e} m³ vs {va_exact:.6e}, V_B {vb:.6e} m³ vs {vb_exact:.6e}"
    );
    assert!((va / va_exact - 1.0).abs() < 1e-4);
    assert!((vb / vb_exact - 1.0).abs() < 1e-4);

    let coupler = built.simulation.hook::<Coupler>().unwrap();
    let s = coupler.structure();
    let p_b = last("cavity_b.p");
    let lame = p_b * A / E * ((B * B + A * A) / (B * B - A * A) + NU);
    let bore = s.node_set("liner.inner").unwrap();
    let u_ring = mean_radial_displacement(s, bore, Some(Z_RING));
    eprintln!(
        "bore in chamber B (z = {Z_RING:.5} m) at p_B = {:.2} bar: u = {u_ring:.5e} m vs Lamé \
         {lame:.5e} m ({:+.2} %)",
        p_b * 1e-5,
        100.0 * (u_ring / lame - 1.0)
    );
    assert!((u_ring / lame - 1.0).abs() < 0.05);

    let land = s.node_set("collar_lower_surface").unwrap();
    let expected_growth =
        mean_radial_displacement(s, bore, None) - mean_radial_displacement(s, land, None);
    let growth = last("h_land_b.value") - H_P;
    eprintln!(
        "land B: fitted clearance grew {growth:.5e} m, bore − land mean radial displacement \
         {expected_growth:.5e} m ({:+.2} %)",
        100.0 * (growth / expected_growth - 1.0)
    );
    assert!((growth / expected_growth - 1.0).abs() < 1e-4);
}

/// One blow of the fluid–structure model (issue: the seed's studies, verification 2): the piston
/// started 0.5 mm above the tool at 8.7 m/s, 0.4 ms. The Eq. 19 energy at the tool's gauge,
/// `W = A·c0/E·∫σ² dt` over the compressive pulse, is within 5 % of `½·m·v²` of the piston just
/// before contact (measured 2.7 % below: the stepped piston keeps some energy as rebound and
/// ringing, as in `ref200-elastic.toml`), and the front gap closes during the pulse as the
/// front stem swells by its Poisson strain, `ν·|σ|/E·r` (about 9 µm at the blow's 190 MPa),
/// then reopens.
#[test]
fn fsi_model_blow_carries_the_impact_energy_to_the_gauge() {
    use percussim_core::analysis::hammer::impact_energy_from_stress;
    let rear = "  { radius_m = 0.031222906424080, length_m = 0.128381778097453, axial_divisions = 13 },  # rear stem Ø61.6\n] }\n";
    let source = replace_once(MODEL, "stop_time_s = 0.4\n", "stop_time_s = 4e-4\n");
    let source = replace_once(
        &source,
        rear,
        &format!("{rear}offset_m = [0.0, 0.0, 0.0005]\ninitial_velocity_m_s = [0.0, 0.0, -8.7]\n"),
    );
    let model = parse(&source);
    let mut built = couple(&model).expect("ref200-fsi couples");
    built
        .simulation
        .run(4e-4, &mut |_| {})
        .expect("the blow runs");
    let sim = &built.simulation;
    let (t, x, v) = (
        column(sim, "time_s"),
        column(sim, "x_piston.value"),
        column(sim, "v_piston.value"),
    );
    let sigma = column(sim, "gauge.value");
    let hit = x
        .iter()
        .position(|&x| x <= 1e-6)
        .expect("the piston reaches the tool");
    let kinetic = 0.5 * 10.0 * v[hit - 1] * v[hit - 1];
    let (a, e, rho) = (3.318_532_431_344_766e-3, 2.1e11, 7850.0);
    let energy = impact_energy_from_stress(&t, &sigma, &[t[hit]], a, e, rho)[0];
    let peak = sigma.iter().fold(0.0f64, |m, &s| m.min(s));
    let h_front = column(sim, "h_front.value");
    let h_min = h_front.iter().copied().fold(f64::INFINITY, f64::min);
    let swell = NU * peak.abs() / E * 0.032_923_667_674_396;
    eprintln!(
        "fsi blow: contact at {:.1} µs, v = {:.4} m/s, ½mv² = {kinetic:.2} J, Eq. 19 W = \
         {energy:.2} J ({:+.2} %), peak gauge stress {:.1} MPa; front gap {:.2} µm at its \
         narrowest (Poisson swell of the stem {:.2} µm), {:.2} µm at the end",
        t[hit] * 1e6,
        v[hit - 1],
        100.0 * (energy / kinetic - 1.0),
        peak * 1e-6,
        h_min * 1e6,
        swell * 1e6,
        h_front.last().unwrap() * 1e6,
    );
    assert!((energy / kinetic - 1.0).abs() < 0.05);
    // The gap narrows by about the swell (the guide's bore moves too) and reopens.
    assert!(H_P - h_min > 0.5 * swell && H_P - h_min < 1.5 * swell);
    assert!((h_front.last().unwrap() - H_P).abs() < 0.25 * swell);
}

/// Case IV of the sealing-gap study (issue "the seed's studies", verification: "in case IV the
/// eccentricity rises at impact and decays afterwards: the oil film recentres the piston"). The
/// tool tilted 0.5° about y through the edge of its top face (the study's default
/// misalignment), the piston started 0.5 mm above it at 8.7 m/s, the half model (the tilt keeps
/// y = 0 a plane of symmetry), 6 ms. Every gap is thrown fully eccentric (e/h ≥ 0.9, e taken
/// at most h as the network's components take it) in the first millisecond, and over the sixth
/// its mean e/h is below 0.7 of the first's.
#[test]
fn misaligned_blow_throws_the_piston_off_centre_and_the_oil_films_recentre_it() {
    let rear = "  { radius_m = 0.031222906424080, length_m = 0.128381778097453, axial_divisions = 13 },  # rear stem Ø61.6\n] }\n";
    let source = replace_once(MODEL, "stop_time_s = 0.4\n", "stop_time_s = 6e-3\n");
    let source = replace_once(&source, "[structure]\n", "[structure]\nhalf_model = true\n");
    let source = replace_once(
        &source,
        rear,
        &format!("{rear}offset_m = [0.0, 0.0, 0.0005]\ninitial_velocity_m_s = [0.0, 0.0, -8.7]\n"),
    );
    let source = replace_once(
        &source,
        "offset_m = [0.0, 0.0, -0.6]\n",
        "offset_m = [0.0, 0.0, -0.6]\nrotation_deg = [0.0, 0.5, 0.0]\n\
         rotation_point_m = [-0.032923667674396, 0.0, 0.0]\n",
    );
    let mut built = couple(&parse(&source)).expect("ref200-fsi couples");
    built
        .simulation
        .run(6e-3, &mut |_| {})
        .expect("the misaligned blow runs");
    let sim = &built.simulation;
    let t = column(sim, "time_s");
    let window = |a: f64, b: f64, ratio: &[f64]| -> (f64, f64) {
        let v: Vec<f64> = t
            .iter()
            .zip(ratio)
            .filter(|(&t, _)| t > a && t <= b)
            .map(|(_, &r)| r)
            .collect();
        let max = v.iter().copied().fold(0.0, f64::max);
        (max, v.iter().sum::<f64>() / v.len() as f64)
    };
    for gap in ["front", "land_b", "land_a"] {
        let (h, e) = (
            column(sim, &format!("h_{gap}.value")),
            column(sim, &format!("e_{gap}.value")),
        );
        // As the network uses it (and the study writes it): e at most h.
        let ratio: Vec<f64> = e.iter().zip(&h).map(|(e, h)| (e / h).min(1.0)).collect();
        let (first_max, first_mean) = window(0.0, 1e-3, &ratio);
        let (last_max, last_mean) = window(5e-3, 6e-3, &ratio);
        eprintln!(
            "misaligned blow, gap {gap}: e/h in the 1st ms largest {first_max:.3}, mean \
             {first_mean:.3}; in the 6th ms largest {last_max:.3}, mean {last_mean:.3}"
        );
        assert!(first_max >= 0.9, "{gap}: e/h reaches only {first_max}");
        assert!(
            last_mean < 0.7 * first_mean,
            "{gap}: mean e/h {first_mean} in the 1st ms, {last_mean} in the 6th"
        );
    }
}

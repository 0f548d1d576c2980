//! A stepped shaft's two ring layouts (`rings = "through"` and `"graded"`, book:
//! structure.md#stepped-shafts) mesh the same body; the graded one has no thin rings along its
//! sections, so its stable step is larger, and it must carry the same waves.
//!
//! REF-200's piston (front stem Ø65, collar Ø68.4, rear stem Ø61.6; ν = 0 so the bar is 1D up to
//! its shoulders) strikes a resting rod of the front stem's section at v0. Reference: the 1D
//! bar theory of the same stepped piston and rod, solved by a fine 1D chain (1 mm cells): the
//! first stress plateau `E·v0/(2c0)` (equal impedance) and the energy the wave carries into the
//! rod (Eq. 19 at a gauge, Andersson (2022)); the stepped piston keeps part of its energy, so it
//! is not `½·m·v0²`.

use percussim_core::structure::Structure;

use super::common::{rel, structure_from_toml};

const E: f64 = 2.1e11;
const RHO: f64 = 7850.0;
const V0: f64 = 8.0;
/// The piston's sections from its impact end up: (radius [m], length [m]); the radii make
/// the 16-gons' areas those of the circles of Ø65, Ø68.4 and Ø61.6.
const PISTON: [(f64, f64); 3] = [
    (0.032923667674396, 0.13),
    (0.034644653223954, 0.125),
    (0.031222906424080, 0.128),
];
const ROD_LENGTH: f64 = 0.6;
/// The gauge: 50 mm below the impact face.
const GAUGE_Z: f64 = -0.05;
/// Time the histories run past the pulse's nominal end (the contact's rise: with
/// `penalty_scale = 1` its springs load the rod in about 3 µs).
const SLACK_S: f64 = 15e-6;

fn model(rings: &str, core_fraction: f64) -> String {
    let sections: Vec<String> = PISTON
        .iter()
        .map(|(r, l)| {
            format!(
                "{{ radius_m = {r}, length_m = {l}, axial_divisions = {} }}",
                (l / 0.01f64).round() as usize
            )
        })
        .collect();
    format!(
        r#"
[structure]
end_time_s = 1.0

[[structure.material]]
name = "steel"
youngs_modulus_pa = {E}
poisson_ratio = 0.0
density_kg_m3 = {RHO}

[[structure.part]]
name = "piston"
material = "steel"
unscalable = true
hourglass = "stiffness"
initial_velocity_m_s = [0.0, 0.0, -{V0}]
mesh = {{ kind = "shaft", core_divisions = 4, radial_divisions = 2, rings = "{rings}", core_fraction = {core_fraction}, sections = [ {} ] }}
offset_m = [0.0, 0.0, 1e-5]

[[structure.part]]
name = "rod"
material = "steel"
unscalable = true
hourglass = "stiffness"
mesh = {{ kind = "shaft", core_divisions = 4, radial_divisions = 2, core_fraction = {core_fraction}, sections = [ {{ radius_m = {}, length_m = {ROD_LENGTH}, axial_divisions = 60 }} ] }}
offset_m = [0.0, 0.0, -{ROD_LENGTH}]

[[structure.contact]]
name = "impact"
surface_a = "piston.zmin"
surface_b = "rod.zmax"
penalty_scale = 1.0
"#,
        sections.join(", "),
        PISTON[0].0
    )
}

/// Gauge stress history `(t, σ_zz)` until the piston's pulse (2·L/c0) has passed the gauge.
/// The contact is ten times stiffer than the default penalty (`penalty_scale = 1`): with
/// 10 mm hexes the default's springs would take about 30 µs to load the rod, rounding the
/// plateau away.
fn strike(rings: &str, core_fraction: f64) -> Vec<(f64, f64)> {
    let mut s = structure_from_toml(&model(rings, core_fraction), std::path::Path::new("."));
    let sec = s
        .select_section("rod", [0.0, 0.0, GAUGE_Z], [0.0, 0.0, 1.0])
        .unwrap();
    let c0 = (E / RHO).sqrt();
    let length: f64 = PISTON.iter().map(|p| p.1).sum();
    // The pulse ends 2L/c0 after it reaches the gauge; the rod's far end reflects back to
    // the gauge only after (2·ROD_LENGTH − |GAUGE_Z|)/c0.
    let t_end = (2.0 * length + GAUGE_Z.abs()) / c0 + SLACK_S;
    assert!(t_end < (2.0 * ROD_LENGTH + GAUGE_Z) / c0);
    let mut hist = Vec::new();
    while s.time_s() < t_end {
        s.step().unwrap();
        hist.push((s.time_s(), s.section_mean_normal_stress_pa(&sec)));
    }
    hist
}

/// The piston alone (its elements' stable step, no contact springs).
fn piston_alone(rings: &str, core_fraction: f64) -> Structure {
    let text = model(rings, core_fraction);
    let piston_only = text[..text.find("[[structure.part]]\nname = \"rod\"").unwrap()].to_string();
    structure_from_toml(&piston_only, std::path::Path::new("."))
}

/// Eq. 19: `W = A·c0/E·∫σ² dt` of the compressive part of a gauge history.
fn wave_energy(hist: &[(f64, f64)], area: f64) -> f64 {
    let c0 = (E / RHO).sqrt();
    hist.windows(2)
        .map(|w| {
            let s = w[1].1.min(0.0);
            s * s * (w[1].0 - w[0].0)
        })
        .sum::<f64>()
        * area
        * c0
        / E
}

/// 1D bar theory of the stepped piston striking the rod: a chain of 1 mm cells (lumped
/// masses `ρ·A·Δ`, springs `E·A/Δ` between them, the contact a spring that only pushes),
/// stepped by central differences at a quarter of the cell's transit time. Returns the
/// Eq. 19 energy passing the gauge and the first plateau's mean stress there.
fn bar_theory(area: &[f64; 3], rod_area: f64) -> (f64, f64) {
    let c0 = (E / RHO).sqrt();
    let dx = 1e-3;
    let mut cells: Vec<f64> = Vec::new(); // area per cell, piston from its impact end up
    for (k, (_, l)) in PISTON.iter().enumerate() {
        let n = (l / dx).round() as usize;
        cells.extend(std::iter::repeat_n(area[k], n));
    }
    let np = cells.len();
    let nr = (ROD_LENGTH / dx).round() as usize;
    // Piston nodes 0..np (node 0 the impact face, going up), rod nodes 0..nr (node 0 the
    // impact face, going down); one mass per cell's end, half a cell at each free end.
    let mass = |a: &[f64], n: usize| -> Vec<f64> {
        (0..=n)
            .map(|i| {
                let left = if i > 0 { a[i - 1] } else { 0.0 };
                let right = if i < n { a[i] } else { 0.0 };
                0.5 * RHO * dx * (left + right)
            })
            .collect()
    };
    let rod_cells = vec![rod_area; nr];
    let (mp, mr) = (mass(&cells, np), mass(&rod_cells, nr));
    // Displacements positive downwards (towards the rod) for both.
    let (mut up, mut vp) = (vec![0.0; np + 1], vec![V0; np + 1]);
    let (mut ur, mut vr) = (vec![0.0; nr + 1], vec![0.0; nr + 1]);
    let dt = 0.25 * dx / c0;
    let k_contact = E * rod_area / dx;
    let gauge = (GAUGE_Z.abs() / dx).round() as usize;
    let length: f64 = PISTON.iter().map(|p| p.1).sum();
    let t_end = (2.0 * length + GAUGE_Z.abs()) / c0 + SLACK_S;
    let mut hist = Vec::new();
    let mut t = 0.0;
    let (mut fp, mut fr) = (vec![0.0; np + 1], vec![0.0; nr + 1]);
    while t < t_end {
        fp.fill(0.0);
        fr.fill(0.0);
        for i in 0..np {
            // Tension positive: the cell's stretch (node i below node i+1 in the piston).
            let f = E * cells[i] / dx * (up[i] - up[i + 1]);
            fp[i] -= f;
            fp[i + 1] += f;
        }
        for i in 0..nr {
            let f = E * rod_area / dx * (ur[i + 1] - ur[i]);
            fr[i] += f;
            fr[i + 1] -= f;
        }
        let overlap = up[0] - ur[0];
        if overlap > 0.0 {
            fp[0] -= k_contact * overlap;
            fr[0] += k_contact * overlap;
        }
        for i in 0..=np {
            vp[i] += dt * fp[i] / mp[i];
            up[i] += dt * vp[i];
        }
        for i in 0..=nr {
            vr[i] += dt * fr[i] / mr[i];
            ur[i] += dt * vr[i];
        }
        t += dt;
        // The rod cell below the gauge: σ = E·strain, compression negative.
        let sigma = E * (ur[gauge + 1] - ur[gauge]) / dx;
        hist.push((t, sigma));
    }
    (wave_energy(&hist, rod_area), first_plateau(&hist))
}

/// Mean stress over the middle of the first plateau at the gauge: from a quarter to three
/// quarters of the front stem's round trip `2·L_front/c0` after the wave arrives.
fn first_plateau(hist: &[(f64, f64)]) -> f64 {
    let c0 = (E / RHO).sqrt();
    let arrive = GAUGE_Z.abs() / c0;
    let trip = 2.0 * PISTON[0].1 / c0;
    let v: Vec<f64> = hist
        .iter()
        .filter(|(t, _)| *t > arrive + 0.25 * trip && *t < arrive + 0.75 * trip)
        .map(|(_, s)| *s)
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

/// The graded layout (core 0.45 of the radius, as ref200-fsi) steps 2.5× larger than the
/// through layout and carries the same wave: the first plateau `E·v0/(2c0)` within 2 % and the
/// energy into the rod within 1 % of 1D bar theory and 0.2 % of the through layout.
#[test]
fn graded_piston_steps_larger_and_carries_the_same_wave() {
    let (s_through, s_graded) = (piston_alone("through", 0.55), piston_alone("graded", 0.45));
    let (through, graded) = (strike("through", 0.55), strike("graded", 0.45));
    let ratio = s_graded.stable_time_step_s() / s_through.stable_time_step_s();
    let area = |r: f64| 0.5 * 16.0 * r * r * (2.0 * std::f64::consts::PI / 16.0).sin();
    let rod_area = area(PISTON[0].0);
    let (w_1d, plateau_1d) = bar_theory(&PISTON.map(|p| area(p.0)), rod_area);
    let c0 = (E / RHO).sqrt();
    let plateau = -E * V0 / (2.0 * c0);
    let (w_t, w_g) = (
        wave_energy(&through, rod_area),
        wave_energy(&graded, rod_area),
    );
    let (p_t, p_g) = (first_plateau(&through), first_plateau(&graded));
    let mass: f64 = PISTON.iter().map(|p| RHO * area(p.0) * p.1).sum();
    eprintln!(
        "stable step: through {:.4e} s, graded {:.4e} s ({ratio:.2}×)\n\
         plateau: E·v0/(2c0) {plateau:.4e} Pa, 1D {plateau_1d:.4e}, through {p_t:.4e} ({:+.3} %), graded {p_g:.4e} ({:+.3} %)\n\
         energy into the rod: ½mv² {:.2} J, 1D {w_1d:.3} J, through {w_t:.3} J ({:+.3} %), graded {w_g:.3} J ({:+.3} %)",
        s_through.stable_time_step_s(),
        s_graded.stable_time_step_s(),
        100.0 * (p_t / plateau - 1.0),
        100.0 * (p_g / plateau - 1.0),
        0.5 * mass * V0 * V0,
        100.0 * (w_t / w_1d - 1.0),
        100.0 * (w_g / w_1d - 1.0),
    );
    assert!(ratio > 2.3, "graded/through stable step {ratio}");
    assert!(rel(plateau_1d, plateau) < 0.005, "1D chain plateau");
    assert!(rel(p_t, plateau) < 0.02 && rel(p_g, plateau) < 0.02);
    assert!(rel(w_t, w_1d) < 0.01 && rel(w_g, w_1d) < 0.01);
    assert!(rel(w_g, w_t) < 0.002);
}

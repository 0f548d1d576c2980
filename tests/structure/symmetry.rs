//! Symmetry planes (half and quarter models, as the LS-DYNA models of Andersson (2022) used): a symmetry-plane
//! constraint must give the full model's result on the modelled part, and the analytical one.

use percussim_core::structure::{
    mesher, ConstraintSpec, ContactSpec, IntegrationParameters, LoadSpec, PartOptions, Structure,
    StructureBuilder, TimeFunction,
};

use super::common::{bar, rel, steel, steel_nu0};

/// Index of the node of `s` whose initial position is `x` (within 1 nm).
fn node_at(s: &Structure, x: [f64; 3]) -> usize {
    s.initial_positions()
        .iter()
        .position(|p| (0..3).all(|k| (p[k] - x[k]).abs() < 1e-9))
        .unwrap_or_else(|| panic!("no node at {x:?}"))
}

/// Initial centroid of element `e`.
fn centroid(s: &Structure, e: usize) -> [f64; 3] {
    let p0 = s.initial_positions();
    let mut c = [0.0; 3];
    for &n in &s.elements()[e] {
        for k in 0..3 {
            c[k] += 0.125 * p0[n as usize][k];
        }
    }
    c
}

/// A 10 × 10 × 20 mm block (ν = 0.3) on rollers at z = 0 (symmetry plane normal to z), loaded by
/// a pressure ramped to `p` on its top face, with mass damping so it settles. Full model:
/// 4 × 4 × 8 hexes centred on the z axis. Quarter model: the 2 × 2 × 8 hexes of x, y ≥ 0 with
/// symmetry planes x = 0 and y = 0.
fn axial_block(quarter: bool, p: f64) -> Structure {
    let (a, l) = (0.01, 0.02);
    let mat = steel();
    // Mass damping at 0.7 of critical for the fixed-free axial mode ω1 = π c0/(2L).
    let omega1 = std::f64::consts::PI * mat.bar_wave_speed_m_s() / (2.0 * l);
    let opts = PartOptions {
        damping_per_s: 1.4 * omega1,
        ..Default::default()
    };
    let mesh = if quarter {
        mesher::block([0.5 * a, 0.5 * a, l], [2, 2, 8]).unwrap()
    } else {
        let mut m = mesher::block([a, a, l], [4, 4, 8]).unwrap();
        m.translate([-0.5 * a, -0.5 * a, 0.0]);
        m
    };
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(mat).unwrap();
    b.add_part("blk", "steel", mesh, opts).unwrap();
    b.add_constraint(ConstraintSpec::Symmetry {
        node_set: "blk.zmin".into(),
        axis: 2,
    });
    if quarter {
        for (set, axis) in [("blk.xmin", 0), ("blk.ymin", 1)] {
            b.add_constraint(ConstraintSpec::Symmetry {
                node_set: set.into(),
                axis,
            });
        }
    }
    b.add_load(LoadSpec::Pressure {
        segment_set: "blk.zmax".into(),
        pressure_pa: TimeFunction::Table(vec![[0.0, 0.0], [5e-5, p], [1.0, p]]),
    });
    b.build().unwrap()
}

/// Quarter model = full model (node displacements and element stresses to 1e-9 relative at every
/// compared instant), and the settled state is the homogeneous uniaxial one: `σ_zz = −p`,
/// `u_z(L) = −p L/E`, `u_x(a/2) = ν p (a/2)/E`.
#[test]
fn quarter_block_under_axial_pressure_matches_full_model_and_uniaxial_stress() {
    let p = 1e8;
    let (a, l) = (0.01, 0.02);
    let mut full = axial_block(false, p);
    let mut quarter = axial_block(true, p);
    // One step for both (the quarter's symmetric modes are a subset of the full model's, so its
    // stable step is at least the full one's, up to round-off).
    let dt = full.time_step_s().min(quarter.time_step_s());
    eprintln!(
        "symmetry (quarter block): stable steps full {:.6e} s, quarter {:.6e} s",
        full.time_step_s(),
        quarter.time_step_s()
    );
    assert!(quarter.time_step_s() >= full.time_step_s() * (1.0 - 1e-9));
    full.set_time_step_s(dt).unwrap();
    quarter.set_time_step_s(dt).unwrap();
    assert_eq!(quarter.element_count() * 4, full.element_count());
    // Matching nodes and elements (by initial position).
    let qn: Vec<usize> = (0..quarter.node_count()).collect();
    let fnodes: Vec<usize> = qn
        .iter()
        .map(|&i| node_at(&full, quarter.initial_positions()[i]))
        .collect();
    let fc: Vec<[f64; 3]> = (0..full.element_count())
        .map(|e| centroid(&full, e))
        .collect();
    let felems: Vec<usize> = (0..quarter.element_count())
        .map(|e| {
            let c = centroid(&quarter, e);
            fc.iter()
                .position(|x| (0..3).all(|k| (x[k] - c[k]).abs() < 1e-9))
                .unwrap()
        })
        .collect();
    let (mut du_max, mut ds_max) = (0.0f64, 0.0f64);
    let mut steps = 0;
    while full.time_s() < 1.5e-4 {
        full.step().unwrap();
        quarter.step().unwrap();
        steps += 1;
        if steps % 20 != 0 {
            continue;
        }
        let (pf, pq) = (full.positions(), quarter.positions());
        let (p0f, p0q) = (full.initial_positions(), quarter.initial_positions());
        let u_scale = (0..full.node_count())
            .map(|i| {
                (0..3)
                    .map(|k| (pf[i][k] - p0f[i][k]).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        for (&i, &j) in qn.iter().zip(&fnodes) {
            for k in 0..3 {
                let d = (pq[i][k] - p0q[i][k]) - (pf[j][k] - p0f[j][k]);
                du_max = du_max.max(d.abs() / u_scale);
            }
        }
        let (sf, sq) = (full.element_states(), quarter.element_states());
        let s_scale = sf
            .iter()
            .flat_map(|e| e.stress.iter())
            .fold(0.0f64, |m, x| m.max(x.abs()));
        for (e, &ef) in felems.iter().enumerate() {
            for k in 0..6 {
                ds_max = ds_max.max((sq[e].stress[k] - sf[ef].stress[k]).abs() / s_scale);
            }
        }
    }
    // Settled state against the homogeneous uniaxial solution.
    let mat = steel();
    let (e_mod, nu) = (mat.youngs_modulus_pa, mat.poisson_ratio);
    let st = quarter.element_states();
    let szz = st.iter().map(|e| e.stress[2]).sum::<f64>() / st.len() as f64;
    let lateral = st
        .iter()
        .flat_map(|e| {
            [
                e.stress[0],
                e.stress[1],
                e.stress[3],
                e.stress[4],
                e.stress[5],
            ]
        })
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let top = node_at(&quarter, [0.5 * a, 0.5 * a, l]);
    let u = |k: usize| quarter.positions()[top][k] - quarter.initial_positions()[top][k];
    let (uz, ux) = (u(2), u(0));
    let (uz_exact, ux_exact) = (-p * l / e_mod, nu * p * 0.5 * a / e_mod);
    eprintln!(
        "symmetry (quarter block): max |Δu|/u = {du_max:.2e}, max |Δσ|/σ = {ds_max:.2e} vs full; \
         σzz {szz:.5e} vs {:.5e} ({:.3} %), max |other σ| {lateral:.2e} Pa, uz {uz:.5e} vs \
         {uz_exact:.5e} ({:.3} %), ux {ux:.5e} vs {ux_exact:.5e} ({:.3} %)",
        -p,
        100.0 * rel(szz, -p),
        100.0 * rel(uz, uz_exact),
        100.0 * rel(ux, ux_exact)
    );
    assert!(du_max < 1e-9, "quarter vs full displacement {du_max:e}");
    assert!(ds_max < 1e-9, "quarter vs full stress {ds_max:e}");
    assert!(rel(szz, -p) < 5e-3);
    assert!(lateral < 5e-3 * p);
    assert!(rel(uz, uz_exact) < 5e-3);
    assert!(rel(ux, ux_exact) < 5e-3);
}

/// Mean axial stress at the section z = −L/2 of the bar in `[−L, 0]` (ν = 0, 1 × 1 × 100 hexes)
/// moving at +v towards z = 0, between `t0` and `t1`, sampled every step.
fn plateau(s: &mut Structure, t0: f64, t1: f64) -> (f64, Vec<(f64, f64)>) {
    let l = 0.1;
    let sec = s
        .select_section("a", [0.0, 0.0, -0.5 * l + 0.0005], [0.0, 0.0, 1.0])
        .unwrap();
    let mut hist = Vec::new();
    while s.time_s() < t1 {
        s.step().unwrap();
        hist.push((s.time_s(), s.section_mean_normal_stress_pa(&sec)));
    }
    let win: Vec<f64> = hist
        .iter()
        .filter(|(t, _)| *t > t0 && *t < t1)
        .map(|(_, x)| *x)
        .collect();
    (win.iter().sum::<f64>() / win.len() as f64, hist)
}

/// Equal-impedance bar impact in the centre-of-momentum frame: two equal bars (L = 0.1 m) meet at
/// ±v0/2, so z = 0 is a symmetry plane. The half model (one bar, its impact face on a symmetry
/// plane) gives the full model's (two bars, penalty contact) stress plateau and the elementary
/// theory's `σ = E v0/(2 c0)`.
#[test]
fn half_model_bar_impact_matches_full_model_and_plateau() {
    let mat = steel_nu0();
    let (e_mod, c0) = (mat.youngs_modulus_pa, mat.bar_wave_speed_m_s());
    let (side, l, v0) = (0.01, 0.1, 10.0);
    let towards = |v: f64| PartOptions {
        initial_velocity_m_s: [0.0, 0.0, v],
        unscalable: true,
        ..Default::default()
    };
    let build = |half: bool| {
        let mut b = StructureBuilder::new(IntegrationParameters::default());
        b.add_material(steel_nu0()).unwrap();
        b.add_part("a", "steel", bar(side, l, 100, -l), towards(0.5 * v0))
            .unwrap();
        if half {
            b.add_constraint(ConstraintSpec::Symmetry {
                node_set: "a.zmax".into(),
                axis: 2,
            });
        } else {
            b.add_part("b", "steel", bar(side, l, 100, 0.0), towards(-0.5 * v0))
                .unwrap();
            b.add_contact(ContactSpec::penalty("impact", "a.zmax", "b.zmin"));
        }
        b.build().unwrap()
    };
    let (mut full, mut half) = (build(false), build(true));
    // Compression at mid-length from L/(2c0) to 3L/(2c0) (the unloading from the free end at
    // z = −L arrives then); average its middle half.
    let (t0, t1) = (0.75 * l / c0, 1.25 * l / c0);
    let (sf, hf) = plateau(&mut full, t0, t1);
    let (sh, hh) = plateau(&mut half, t0, t1);
    let sigma = -e_mod * v0 / (2.0 * c0);
    // Front arrival at mid-length: first sample beyond half the plateau.
    let arrival = |h: &[(f64, f64)]| h.iter().find(|(_, x)| *x < 0.5 * sigma).unwrap().0;
    let (af, ah) = (arrival(&hf), arrival(&hh));
    eprintln!(
        "symmetry (half bar impact): plateau half {sh:.5e} Pa, full {sf:.5e} Pa ({:.3} % apart), \
         analytical {sigma:.5e} (half {:.3} %, full {:.3} %); front at L/2 at {ah:.4e} s (half), \
         {af:.4e} s (full), L/(2c0) = {:.4e} s",
        100.0 * rel(sh, sf),
        100.0 * rel(sh, sigma),
        100.0 * rel(sf, sigma),
        0.5 * l / c0
    );
    assert!(rel(sh, sf) < 0.01, "half {sh} vs full {sf}");
    assert!(rel(sh, sigma) < 0.02);
    assert!(rel(sf, sigma) < 0.02);
}

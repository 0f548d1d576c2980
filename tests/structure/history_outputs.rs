//! History outputs an FE analyst reads: reaction force and moment on a constrained set, the
//! stress tensor of one element, and a contact's force, each against elementary wave theory.

use percussim_core::structure::{
    ConstraintSpec, ContactSpec, IntegrationParameters, PartOptions, StructureBuilder,
    StructureSection, DOF_XYZ,
};

use super::common::{bar, rel, steel_nu0};

/// A bar (ν = 0, A = 1 cm², 100 elements) moving at −v0 onto its held end z = 0: while the
/// compression front runs up the bar (t < L/c0) the support holds it with `R_z = ρ c0 v0 A`, and
/// the element at the support carries `σ_zz = −ρ c0 v0`. The reaction's moment about a point
/// offset by `d` across the axis is `d × R`.
#[test]
fn reaction_and_element_stress_of_a_fixed_end_impact() {
    let mat = steel_nu0();
    let (rho, c0) = (mat.density_kg_m3, mat.bar_wave_speed_m_s());
    let (side, l, v0) = (0.01, 0.1, 2.0);
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(mat).unwrap();
    let opts = PartOptions {
        initial_velocity_m_s: [0.0, 0.0, -v0],
        unscalable: true,
        ..Default::default()
    };
    b.add_part("bar", "steel", bar(side, l, 100, 0.0), opts)
        .unwrap();
    b.add_constraint(ConstraintSpec::Fixed {
        node_set: "bar.zmin".into(),
        dofs: DOF_XYZ,
    });
    let mut s = b.build().unwrap();
    let support = s.node_set("bar.zmin").unwrap().to_vec();
    let axis = [0.5 * side, 0.5 * side, 0.0];
    let offset = [0.5 * side + 0.02, 0.5 * side, 0.0];
    let (mut rz, mut sz, mut my, mut n) = (0.0, 0.0, 0.0, 0);
    let mut worst_axis_moment: f64 = 0.0;
    while s.time_s() < 0.8 * l / c0 {
        s.step().unwrap();
        if s.time_s() > 0.2 * l / c0 {
            let (f, m_axis) = s.reaction_on(&support, axis);
            let (_, m_off) = s.reaction_on(&support, offset);
            rz += f[2];
            my += m_off[1];
            sz += s.current_element_state(0).stress[2];
            worst_axis_moment = worst_axis_moment.max(m_axis[0].abs()).max(m_axis[1].abs());
            n += 1;
        }
    }
    let (rz, sz, my) = (rz / n as f64, sz / n as f64, my / n as f64);
    let r_expect = rho * c0 * v0 * side * side;
    eprintln!(
        "fixed-end impact: R_z {rz:.5e} N vs ρc0v0A {r_expect:.5e} ({:.3} %), σ_zz {sz:.5e} Pa vs {:.5e} ({:.3} %), M_y about x+20 mm {my:.5e} N·m vs {:.5e}",
        100.0 * rel(rz, r_expect),
        -rho * c0 * v0,
        100.0 * rel(sz, -rho * c0 * v0),
        0.02 * r_expect
    );
    assert!(rel(rz, r_expect) < 0.02, "{rz} vs {r_expect}");
    assert!(rel(sz, -rho * c0 * v0) < 0.02, "{sz}");
    // M = Σ d × R_node with d = x_node − x_ref; the support's nodes lie at d_x = −0.02 ∓ side/2,
    // d_z = 0, and share R_z alike (symmetry), so M_y = −Σ d_x R_z,node = 0.02·R_z.
    assert!(rel(my, 0.02 * rz) < 1e-9, "{my} vs {}", 0.02 * rz);
    assert!(
        worst_axis_moment < 1e-9 * r_expect * side,
        "{worst_axis_moment}"
    );
}

/// Striker on rod, equal impedance: the contact carries `σ A = E v0/(2 c0) · A` on the
/// striker's face (its `surface_a`), pushing it back (−z); the force is all normal.
#[test]
fn contact_force_of_an_equal_impedance_impact() {
    let mat = steel_nu0();
    let (e, c0) = (mat.youngs_modulus_pa, mat.bar_wave_speed_m_s());
    let (side, l1, v0) = (0.01, 0.05, 5.0);
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(mat).unwrap();
    let striker = PartOptions {
        initial_velocity_m_s: [0.0, 0.0, v0],
        unscalable: true,
        ..Default::default()
    };
    b.add_part("striker", "steel", bar(side, l1, 50, -l1), striker)
        .unwrap();
    let rod = PartOptions {
        unscalable: true,
        ..Default::default()
    };
    b.add_part("rod", "steel", bar(side, 3.0 * l1, 150, 0.0), rod)
        .unwrap();
    b.add_contact(ContactSpec::penalty("impact", "striker.zmax", "rod.zmin"));
    let mut s = b.build().unwrap();
    let (mut fz, mut normal, mut friction, mut n) = (0.0, 0.0, 0.0f64, 0);
    while s.time_s() < 1.6 * l1 / c0 {
        s.step().unwrap();
        if s.time_s() > 0.4 * l1 / c0 {
            let (f, nf, fr) = s.contact_force(0);
            fz += f[2];
            normal += nf;
            friction = friction.max(fr);
            n += 1;
        }
    }
    let (fz, normal) = (fz / n as f64, normal / n as f64);
    let expect = e * v0 / (2.0 * c0) * side * side;
    eprintln!(
        "contact: F_z {fz:.5e} N vs −E v0 A/(2 c0) {:.5e} ({:.3} %), normal {normal:.5e} N, friction ≤ {friction:.3e} N",
        -expect,
        100.0 * rel(-fz, expect)
    );
    assert!(rel(-fz, expect) < 0.02, "{fz} vs {expect}");
    assert!(rel(normal, expect) < 0.02, "{normal}");
    assert!(
        friction < 1e-3 * expect,
        "no friction coefficient: {friction}"
    );
}

/// The new channels in a model file write their named columns.
#[test]
fn history_channels_in_a_model_file_write_their_columns() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/bar_impact.toml"
    ))
    .unwrap();
    let table: toml::Table = toml::from_str(&text).unwrap();
    let mut section = table["structure"].as_table().unwrap().clone();
    section.insert("end_time_s".into(), toml::Value::Float(2e-6));
    let extra: toml::Table = toml::from_str(
        r#"
history = [
  { kind = "element", name = "e", part = "rod", point_m = [0.005, 0.005, 0.0005] },
  { kind = "reaction", name = "r", node_set = "rod.zmax" },
  { kind = "contact", name = "c", contact = "impact" },
]
constraint = [{ kind = "fixed", node_set = "rod.zmax", dofs = "xyz" }]
"#,
    )
    .unwrap();
    for (k, v) in extra {
        section.insert(k, v);
    }
    let section: StructureSection = toml::Value::Table(section).try_into().unwrap();
    let mut s = section.build(std::path::Path::new(".")).unwrap();
    let out = tempfile::tempdir().unwrap();
    s.run_with(&section.run_settings(), out.path(), &mut |_| {})
        .unwrap();
    let csv = std::fs::read_to_string(out.path().join("structure/history.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        "time_s,e.sxx_pa,e.syy_pa,e.szz_pa,e.sxy_pa,e.syz_pa,e.szx_pa,e.von_mises_pa,\
         r.fx_n,r.fy_n,r.fz_n,r.mx_n_m,r.my_n_m,r.mz_n_m,\
         c.fx_n,c.fy_n,c.fz_n,c.normal_n,c.friction_n"
    );
    let last: Vec<f64> = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(last.len(), 19);
    assert!(
        last[3] < 0.0,
        "the rod's first element is compressed: {}",
        last[3]
    );
    assert!(last[17] > 0.0, "the contact carries a normal force");
    let bad = StructureSection {
        history: vec![percussim_core::structure::input::HistoryToml::Contact {
            name: "c".into(),
            contact: "impakt".into(),
        }],
        ..section
    };
    let e = bad
        .build(std::path::Path::new("."))
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("unknown contact 'impakt'") && e.contains("impact"),
        "{e}"
    );
}

//! Mass scaling to a target step: ρ' = ρ·(Δt_target/Δt_e)² (book: theory/fe.md#mass-scaling), the added mass
//! reported per part, and refused for a part marked unscalable.

use percussim_core::structure::{
    mesher, IntegrationParameters, PartOptions, Structure, StructureBuilder, StructureError,
};

use super::common::{rel, steel};

fn model(time_step_s: Option<f64>, fine_unscalable: bool) -> Result<Structure, StructureError> {
    let fine = mesher::block([0.01, 0.01, 0.01], [4, 4, 4]).unwrap(); // 2.5 mm hexes
    let mut coarse = mesher::block([0.04, 0.04, 0.04], [2, 2, 2]).unwrap(); // 20 mm hexes
    coarse.translate([0.1, 0.0, 0.0]);
    let mut b = StructureBuilder::new(IntegrationParameters {
        time_step_s,
        mass_scaling: time_step_s.is_some(),
        ..Default::default()
    });
    b.add_material(steel()).unwrap();
    let fine_options = PartOptions {
        unscalable: fine_unscalable,
        ..PartOptions::default()
    };
    b.add_part("fine", "steel", fine, fine_options).unwrap();
    b.add_part("coarse", "steel", coarse, PartOptions::default())
        .unwrap();
    b.build()
}

#[test]
fn mass_scaling_adds_the_expected_mass_only_where_needed_and_is_refused_when_unscalable() {
    let plain = model(None, false).unwrap();
    let dt_fine = plain.stable_time_step_s();
    let fine_mass = plain.parts()[plain.part_index("fine").unwrap()].mass_kg;
    assert!(plain.parts().iter().all(|p| p.added_mass_kg == 0.0));

    // Target twice the fine part's stable step: every fine element (all alike) needs
    // (2)² − 1 = 3 times its mass added; the coarse elements (8× larger) need none.
    let target = 2.0 * dt_fine;
    let mut scaled = model(Some(target), false).unwrap();
    let parts = scaled.parts().to_vec();
    let fine = &parts[scaled.part_index("fine").unwrap()];
    let coarse = &parts[scaled.part_index("coarse").unwrap()];
    assert!(
        rel(fine.added_mass_kg, 3.0 * fine_mass) < 1e-9,
        "added {} kg to {} kg",
        fine.added_mass_kg,
        fine_mass
    );
    assert_eq!(coarse.added_mass_kg, 0.0);
    assert!((scaled.time_step_s() - target).abs() <= 1e-15 * target);
    assert!(
        scaled
            .warnings()
            .iter()
            .any(|w| w.contains("mass scaling added") && w.contains("'fine'")),
        "{:?}",
        scaled.warnings()
    );
    // Total nodal mass = element masses + added mass.
    let total: f64 = scaled.masses().iter().sum();
    let expected: f64 = parts.iter().map(|p| p.mass_kg + p.added_mass_kg).sum();
    assert!(rel(total, expected) < 1e-12, "{total} vs {expected}");
    // The scaled model runs stably at the doubled step (with too little added mass the explicit
    // scheme would blow up at twice the fine part's stable step): a non-uniform start velocity
    // in the fine part, 300 steps, energy stays bounded.
    let fine_nodes = fine.nodes.clone();
    let start: Vec<[f64; 3]> = scaled.positions()[fine_nodes.clone()].to_vec();
    for (k, p) in fine_nodes.zip(start) {
        scaled.set_node_velocity(k, [(400.0 * p[1]).sin(), 0.5 * (300.0 * p[2]).cos(), 0.0]);
    }
    for _ in 0..300 {
        scaled.step().unwrap();
    }

    // Without the added mass the same step is refused or goes unstable.
    let mut b = StructureBuilder::new(IntegrationParameters {
        time_step_s: Some(target),
        ..Default::default()
    });
    b.add_material(steel()).unwrap();
    b.add_part(
        "fine",
        "steel",
        mesher::block([0.01, 0.01, 0.01], [4, 4, 4]).unwrap(),
        PartOptions::default(),
    )
    .unwrap();
    if let Ok(mut unscaled) = b.build() {
        for (k, p) in unscaled.positions().to_vec().into_iter().enumerate() {
            unscaled.set_node_velocity(k, [(400.0 * p[1]).sin(), 0.5 * (300.0 * p[2]).cos(), 0.0]);
        }
        assert!(
            (0..300).any(|_| unscaled.step().is_err()),
            "twice the stable step without mass scaling must blow up"
        );
    }

    // A part marked unscalable refuses.
    match model(Some(target), true) {
        Err(StructureError::MassScalingRefused { part, .. }) => assert_eq!(part, "fine"),
        Err(other) => panic!("expected a mass-scaling refusal, got {other}"),
        Ok(_) => panic!("an unscalable part must refuse mass scaling"),
    }
}

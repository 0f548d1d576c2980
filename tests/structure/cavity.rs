//! The cavity rule of Andersson (2022) (Section 4.2.1): a segment is loaded only while its centroid lies inside
//! the cavity's axial interval; the pressure is removed when it leaves and restored when it
//! returns. A free bar slides axially through a cavity that wets one side face.

use percussim_core::structure::{
    mesher, CavitySpec, IntegrationParameters, PartOptions, StructureBuilder,
};

use super::common::steel_nu0;

#[test]
fn cavity_loads_only_segments_inside_its_interval_and_momentum_follows() {
    // 10 mm × 10 mm × 100 mm bar, ten 1 cm segments on its +x face, moving up at 100 m/s.
    let (side, length, n) = (0.01, 0.1, 10);
    let mesh = mesher::block([side, side, length], [1, 1, n]).unwrap();
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(steel_nu0()).unwrap();
    let options = PartOptions {
        initial_velocity_m_s: [0.0, 0.0, 100.0],
        ..PartOptions::default()
    };
    b.add_part("bar", "steel", mesh, options).unwrap();
    let (s_min, s_max, p) = (0.032, 0.071, 2e6);
    b.add_cavity(CavitySpec {
        name: "chamber".into(),
        segment_sets: vec!["bar.xmax".into()],
        axis_origin_m: [0.0; 3],
        axis_direction: [0.0, 0.0, 1.0],
        interval_m: [s_min, s_max],
        initial_pressure_pa: p,
    });
    let mut s = b.build().unwrap();
    let cavity = s.cavity_id("chamber").unwrap();
    let segments: Vec<[u32; 4]> = s.segment_set("bar.xmax").unwrap().to_vec();
    assert_eq!(segments.len(), n);
    let seg_area = side * length / n as f64;

    let dt = s.time_step_s();
    let mut impulse_x = 0.0;
    let mut counts_seen = std::collections::BTreeSet::new();
    let mut entered_and_left = (false, false);
    let mut previous_inside: Option<Vec<bool>> = None;
    while s.time_s() < 3.0e-4 {
        // Which segments have their centroid inside, from the positions the step starts from.
        let pos = s.positions();
        // x-component of the segment area vector ½·d1 × d2 (diagonals) at the same positions:
        // the side load bends the bar, so the faces tilt slightly.
        let quad_area = |seg: &[u32; 4]| {
            let x = |k: usize| pos[seg[k] as usize];
            let d1 = [x(2)[0] - x(0)[0], x(2)[1] - x(0)[1], x(2)[2] - x(0)[2]];
            let d2 = [x(3)[0] - x(1)[0], x(3)[1] - x(1)[1], x(3)[2] - x(1)[2]];
            0.5 * (d1[1] * d2[2] - d1[2] * d2[1]).abs()
        };
        let inside: Vec<bool> = segments
            .iter()
            .map(|seg| {
                let z = seg.iter().map(|&k| pos[k as usize][2]).sum::<f64>() / 4.0;
                z >= s_min && z <= s_max
            })
            .collect();
        let loaded_area: f64 = segments
            .iter()
            .zip(&inside)
            .filter(|(_, i)| **i)
            .map(|(seg, _)| quad_area(seg))
            .sum();
        s.step().unwrap();
        // The solver's count of loaded segments is ours (the side load bends the bar, so areas differ from 1 cm² by < 1 %).
        let expected_count = inside.iter().filter(|i| **i).count() as f64;
        let count = s.cavity_loaded_area_m2(cavity) / seg_area;
        assert!(
            (count - expected_count).abs() < 0.05,
            "t = {}: {count} segments loaded, expected {expected_count}",
            s.time_s()
        );
        // The pressure on the +x face pushes the bar towards −x.
        impulse_x -= p * loaded_area * dt;
        counts_seen.insert(inside.iter().filter(|i| **i).count());
        if let Some(prev) = &previous_inside {
            for (a, b) in prev.iter().zip(&inside) {
                entered_and_left.0 |= !a && *b;
                entered_and_left.1 |= *a && !b;
            }
        }
        previous_inside = Some(inside);
    }
    assert!(
        entered_and_left.0 && entered_and_left.1,
        "segments must enter and leave the interval"
    );
    assert!(
        counts_seen.len() >= 2,
        "the loaded area changes as the bar moves: {counts_seen:?}"
    );
    // Central difference: the momentum change is exactly the sum of the external impulses.
    let momentum_x = s.momentum()[0];
    eprintln!("cavity rule: momentum {momentum_x:.9e} vs impulse {impulse_x:.9e}, loaded counts {counts_seen:?}");
    assert!(
        (momentum_x / impulse_x - 1.0).abs() < 1e-9,
        "momentum {momentum_x} N·s vs impulse {impulse_x} N·s"
    );
}

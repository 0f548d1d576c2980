//! Patch test: on a distorted mesh a linear velocity field gives uniform stress exactly.

use percussim_core::structure::{
    mesher, IntegrationParameters, PartOptions, StructureBuilder, TimeFunction, DOF_XYZ,
};

use super::common::steel;

#[test]
fn patch_test_distorted_mesh() {
    let mut mesh = mesher::block([0.03, 0.03, 0.03], [3, 3, 3]).unwrap();
    // Distort every node by a deterministic pseudo-random offset of up to 18 % of the spacing.
    let h = 0.01;
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 33) as f64 / (1u64 << 31) as f64) - 0.5
    };
    for p in &mut mesh.nodes {
        for c in p.iter_mut() {
            *c += 0.36 * h * rnd();
        }
    }
    let boundary: Vec<u32> = {
        let mut v: Vec<u32> = ["xmin", "xmax", "ymin", "ymax", "zmin", "zmax"]
            .iter()
            .flat_map(|n| mesh.node_set(n).unwrap().nodes.clone())
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    // Velocity gradient A [1/s] with stretch, shear and spin (exercises the Jaumann term).
    let a = [[20.0, 8.0, -3.0], [-4.0, -10.0, 6.0], [5.0, 2.0, 7.0]];
    let nodes = mesh.nodes.clone();
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(steel()).unwrap();
    b.add_part("cube", "steel", mesh, PartOptions::default())
        .unwrap();
    let mut s = b.build().unwrap();
    let field = |x: [f64; 3]| -> [f64; 3] {
        std::array::from_fn(|i| a[i][0] * x[0] + a[i][1] * x[1] + a[i][2] * x[2])
    };
    for (i, x) in nodes.iter().enumerate() {
        s.set_node_velocity(i, field(*x));
    }
    for &n in &boundary {
        s.add_prescribed_velocity(
            n as usize,
            DOF_XYZ,
            field(nodes[n as usize]),
            TimeFunction::Constant(1.0),
        )
        .unwrap();
    }
    assert!(
        boundary.len() < nodes.len(),
        "the test needs free interior nodes"
    );
    for _ in 0..50 {
        s.step().unwrap();
    }
    let st = s.element_states();
    let mean: Vec<f64> = (0..6)
        .map(|k| st.iter().map(|e| e.stress[k]).sum::<f64>() / st.len() as f64)
        .collect();
    let scale = mean.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let mean = &mean;
    let dev = st
        .iter()
        .flat_map(|e| (0..6).map(move |k| (e.stress[k] - mean[k]).abs()))
        .fold(0.0f64, f64::max);
    eprintln!(
        "patch test: max stress deviation {:.3e} relative (scale {:.3e} Pa)",
        dev / scale,
        scale
    );
    assert!(scale > 1e5, "the field must load the patch");
    assert!(dev / scale < 1e-6);
}

//! Cantilever first bending frequency against Euler–Bernoulli, β1·L = 1.8751.

use percussim_core::structure::{
    mesher, ConstraintSpec, IntegrationParameters, PartOptions, StructureBuilder, DOF_XYZ,
};

use super::common::{rel, steel};

#[test]
fn cantilever_first_bending_frequency() {
    let mat = steel();
    let (e, rho) = (mat.youngs_modulus_pa, mat.density_kg_m3);
    let (l, w, h) = (0.15, 0.01, 0.01);
    let mesh = mesher::block([l, w, h], [30, 2, 6]).unwrap();
    let nodes = mesh.nodes.clone();
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(mat).unwrap();
    b.add_part("beam", "steel", mesh, PartOptions::default())
        .unwrap();
    b.add_constraint(ConstraintSpec::Fixed {
        node_set: "beam.xmin".into(),
        dofs: DOF_XYZ,
    });
    let mut s = b.build().unwrap();
    // Euler–Bernoulli: f1 = (β1 L)²/(2π L²)·sqrt(EI/(ρA)), I/A = h²/12.
    let bl: f64 = 1.8751;
    let f1 = bl * bl / (2.0 * std::f64::consts::PI * l * l) * (e * h * h / 12.0 / rho).sqrt();
    // Initial velocity in the shape of the first mode, so the response is (nearly) mode 1.
    let sig = (bl.cosh() + bl.cos()) / (bl.sinh() + bl.sin());
    let phi = |x: f64| {
        let b = bl * x / l;
        (b.cosh() - b.cos()) - sig * (b.sinh() - b.sin())
    };
    for (i, p) in nodes.iter().enumerate() {
        if p[0] > 0.0 {
            s.set_node_velocity(i, [0.0, 0.0, 0.05 * phi(p[0]) / phi(l)]);
        }
    }
    let tip: Vec<u32> = s.node_set("beam.xmax").unwrap().to_vec();
    let tip_w = |s: &percussim_core::structure::Structure| {
        tip.iter()
            .map(|&n| s.positions()[n as usize][2] - s.initial_positions()[n as usize][2])
            .sum::<f64>()
            / tip.len() as f64
    };
    // Upward zero crossings of the tip velocity sign → period; start from w = 0 rising.
    let mut crossings = Vec::new();
    let mut prev = (0.0, tip_w(&s));
    let mut last_dir_down = false;
    while s.time_s() < 2.3 / f1 {
        s.step().unwrap();
        let w_now = tip_w(&s);
        let t = s.time_s();
        if prev.1 > 0.0 && w_now <= 0.0 {
            last_dir_down = true;
            crossings.push(prev.0 + (t - prev.0) * prev.1 / (prev.1 - w_now));
        }
        prev = (t, w_now);
    }
    assert!(
        last_dir_down && crossings.len() >= 2,
        "need two downward zero crossings, got {crossings:?}"
    );
    let period = crossings[1] - crossings[0];
    let f = 1.0 / period;
    eprintln!(
        "cantilever: f1 = {:.2} Hz vs Euler–Bernoulli {:.2} Hz ({:.3} %)",
        f,
        f1,
        100.0 * rel(f, f1)
    );
    assert!(rel(f, f1) < 0.03);
}

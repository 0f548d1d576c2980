//! Shared helpers for the structure verification tests.

use percussim_core::structure::{
    mesher, ContactSpec, IntegrationParameters, Material, Mesh, PartOptions, RigidConstraint,
    Structure, StructureBuilder,
};

/// The `[structure]` table of a model's TOML text, built (`dir`: where its files are found).
pub fn structure_from_toml(text: &str, dir: &std::path::Path) -> Structure {
    #[derive(serde::Deserialize)]
    struct Wrapper {
        structure: percussim_core::structure::StructureSection,
    }
    let w: Wrapper = toml::from_str(text).expect("the model parses");
    w.structure.build(dir).expect("the structure builds")
}

/// Steel with ν = 0 (1D bar behaviour).
pub fn steel_nu0() -> Material {
    Material::new("steel", 2.1e11, 0.0, 7850.0)
}

/// Steel with ν = 0.3.
pub fn steel() -> Material {
    Material::new("steel", 2.1e11, 0.3, 7850.0)
}

/// A square bar `side × side × length` along z with `n` elements along and one across,
/// starting at `z0`.
pub fn bar(side: f64, length: f64, n: usize, z0: f64) -> Mesh {
    let mut m = mesher::block([side, side, length], [1, 1, n]).expect("bar mesh");
    m.translate([0.0, 0.0, z0]);
    m
}

/// Relative error |a − b| / |b|.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Mass-weighted mean displacement of part `part` in direction `k` [m].
pub fn mean_displacement(s: &Structure, part: &str, k: usize) -> f64 {
    let nodes = s.parts()[s.part_index(part).unwrap()].nodes.clone();
    let (m, x, x0) = (s.masses(), s.positions(), s.initial_positions());
    let mt: f64 = nodes.clone().map(|i| m[i]).sum();
    nodes.map(|i| m[i] * (x[i][k] - x0[i][k])).sum::<f64>() / mt
}

/// Times at which the sampled signal `(t, x)` crosses zero upwards (linear interpolation).
pub fn upward_zero_crossings(hist: &[(f64, f64)]) -> Vec<f64> {
    hist.windows(2)
        .filter(|w| w[0].1 < 0.0 && w[1].1 >= 0.0)
        .map(|w| w[0].0 + (w[1].0 - w[0].0) * (-w[0].1) / (w[1].1 - w[0].1))
        .collect()
}

/// Mean period between the first and last of the upward zero crossings (at least two) [s].
pub fn mean_period(hist: &[(f64, f64)]) -> f64 {
    let z = upward_zero_crossings(hist);
    assert!(
        z.len() >= 2,
        "need two upward zero crossings, got {}",
        z.len()
    );
    (z[z.len() - 1] - z[0]) / (z.len() - 1) as f64
}

/// A steel block (0.04 × 0.04 × 0.02 m, 2 × 2 × 1 hexes, part `block`) on a fixed rigid steel
/// plate (0.2 × 0.2 × 0.01 m, part `plate`, top face at z = 0) under gravity `g` along −z, joined
/// by the one-way penalty contact `floor` (block's bottom face against the plate's top) with
/// friction `mu`; the block starts at velocity `v0` [m/s].
pub fn block_on_plate(g: f64, mu: f64, v0: [f64; 3]) -> StructureBuilder {
    let mut plate = mesher::block([0.2, 0.2, 0.01], [4, 4, 1]).unwrap();
    plate.translate([-0.05, -0.05, -0.01]);
    let block = mesher::block([0.04, 0.04, 0.02], [2, 2, 1]).unwrap();
    let mut b = StructureBuilder::new(IntegrationParameters {
        gravity_m_s2: [0.0, 0.0, -g],
        ..Default::default()
    });
    b.add_material(steel()).unwrap();
    let fixed = PartOptions {
        rigid: true,
        rigid_constraint: RigidConstraint::Fixed,
        ..PartOptions::default()
    };
    b.add_part("plate", "steel", plate, fixed).unwrap();
    let moving = PartOptions {
        initial_velocity_m_s: v0,
        ..PartOptions::default()
    };
    b.add_part("block", "steel", block, moving).unwrap();
    let mut contact = ContactSpec::penalty("floor", "block.zmin", "plate.zmax");
    contact.friction = mu;
    contact.two_way = false;
    b.add_contact(contact);
    b
}

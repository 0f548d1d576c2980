//! Shared helpers for the structure verification tests.

use percussim_core::structure::{mesher, Material, Mesh};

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

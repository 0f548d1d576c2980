//! Results do not depend on the thread count: `models/piston_oil_film.toml` (a piston sliding in
//! an elastic liner under a stacked oil film and a wearing metal contact) on one and on two
//! threads gives the same positions, contact pressures and wear, bit for bit. The elements run
//! in coloured chunks in one order on any count, and the contacts' searches run concurrently
//! but add their forces in the contacts' order (book: structure.md#threads).

use percussim_core::structure::Structure;

use super::common::structure_from_toml;

fn build(threads: usize) -> Structure {
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models");
    let text = std::fs::read_to_string(dir.join("piston_oil_film.toml")).unwrap();
    let text = text.replacen(
        "[structure]\n",
        &format!("[structure]\nthreads = {threads}\n"),
        1,
    );
    structure_from_toml(&text, &dir)
}

#[test]
fn one_and_two_threads_give_the_same_run() {
    let (mut one, mut two) = (build(1), build(2));
    assert!(one.contacts().len() >= 2, "the model stacks two contacts");
    for _ in 0..400 {
        one.step().unwrap();
        two.step().unwrap();
    }
    assert_eq!(one.positions(), two.positions());
    assert_eq!(one.velocities(), two.velocities());
    let mut touched = 0;
    for (a, b) in one.contacts().iter().zip(two.contacts()) {
        for (sa, sb) in a.sides.iter().zip(&b.sides) {
            assert_eq!(sa.pressure_pa, sb.pressure_pa, "contact '{}'", a.name);
            touched += sa.pressure_pa.iter().filter(|&&p| p > 0.0).count();
        }
        assert_eq!(
            a.wear_summary().map(|w| w.max_depth_m),
            b.wear_summary().map(|w| w.max_depth_m)
        );
    }
    assert!(
        touched > 0,
        "no contact pressure: the test would not test the contacts"
    );
}

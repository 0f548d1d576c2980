//! The built-in batches (book: concepts.md#batches): a run of consecutive turbulent
//! orifices or constant volumes in a stage steps in one call, and gives what stepping the
//! members one by one gives, bit for bit, through every case of the orifice's law (no flow,
//! closed forms, Newton, the pressure floor), with a driven volume left out of its batch.

use percussim_components::bench_models::tlm_chain;
use percussim_core::model::Model;
use percussim_core::network::{assemble, Recorder, Simulation, Stepper};

/// The network of `source` built batched or not, initialised.
fn simulation(source: &str, unbatched: bool) -> Simulation {
    let model = Model::parse(source, "batches.toml").unwrap_or_else(|e| panic!("{e}"));
    let mut spec = model.network_spec();
    spec.unbatched = unbatched;
    let network = assemble(&spec, &percussim_components::builtin_registry())
        .unwrap_or_else(|e| panic!("{e}"));
    let mut sim = Simulation::new(network, Recorder::new(vec![], vec![], u64::MAX, 0));
    sim.initialize().unwrap();
    sim
}

/// Members of batches in the network, per stage (S, C, Q).
fn batched_members(sim: &Simulation) -> [usize; 3] {
    std::array::from_fn(|k| {
        sim.network.stages[k]
            .steppers
            .iter()
            .filter(|s| matches!(s, Stepper::Batch(_)))
            .map(Stepper::len)
            .sum()
    })
}

/// Every node value of both runs, compared bit for bit after every step.
fn assert_same_steps(source: &str, steps: usize, what: &str) -> [usize; 3] {
    let (mut a, mut b) = (simulation(source, false), simulation(source, true));
    assert_eq!(batched_members(&b), [0, 0, 0], "{what}: unbatched");
    for step in 0..=steps {
        let (na, nb) = (&a.network.nodes, &b.network.nodes);
        for (i, (x, y)) in na.hydraulic.iter().zip(&nb.hydraulic).enumerate() {
            let bits = |n: &percussim_core::network::HydraulicNode| {
                [n.p, n.q, n.c, n.zc].map(f64::to_bits)
            };
            assert_eq!(
                bits(x),
                bits(y),
                "{what}: hydraulic node {i} after step {step}: {x:?} against {y:?}"
            );
        }
        for (i, (x, y)) in na.signal.iter().zip(&nb.signal).enumerate() {
            assert_eq!(
                x.to_bits(),
                y.to_bits(),
                "{what}: signal {i} after step {step}"
            );
        }
        if step < steps {
            a.step().unwrap();
            b.step().unwrap();
        }
    }
    batched_members(&a)
}

#[test]
fn batched_orifices_and_volumes_step_as_their_members_one_by_one() {
    // N = 37: nine batches of four orifices and two left over; from rest, the chain's front
    // gives every case of the law (histogram of a 1000-chain: a third no flow, a third closed
    // form, Newton mostly in two iterations, some deep laminar).
    let members = assert_same_steps(&tlm_chain(37, 1.0), 3000, "chain of 37");
    assert_eq!(members, [0, 37, 38], "the volumes and orifices are batched");

    // Draining a chain at 200 bar into a tank at 0 through wide orifices and small volumes: the
    // pressure floor.
    let drain = tlm_chain(9, 1.0)
        .replace("p = 2e7", "p = 0.0")
        .replace("A = 1e-5", "A = 1e-3")
        .replace("V = 1e-4", "V = 1e-7")
        .replace("p0 = 1e5", "p0 = 2e7")
        .replace(
            "type = \"hydraulic.tank\"\nparameters = { p = 1e5 }",
            "type = \"hydraulic.tank\"\nparameters = { p = 0.0 }",
        );
    assert_same_steps(&drain, 400, "draining chain");

    // A laminar transition region that matters (p_cr = 1e4 Pa, REF-200's): Newton throughout.
    let laminar = tlm_chain(11, 1.0).replace("p_cr = 1e-3", "p_cr = 1e4");
    assert_same_steps(&laminar, 2000, "chain with p_cr = 1e4");

    // REF-200 (its orifices and volumes are not consecutive: what batches, batches).
    let ref200 = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/ref200.toml"
    ))
    .unwrap();
    assert_same_steps(&ref200, 20_000, "ref200.toml");
}

#[test]
fn a_driven_volume_steps_on_its_own_between_batches() {
    // vol4 of the chain driven by a sine: the volumes before and after it form two batches.
    let source = tlm_chain(9, 1.0)
        .replace(
            "[[component]]\nname = \"vol4\"\ntype = \"hydraulic.volume\"\nparameters = { V = 1e-4, beta = 1e9, alpha = 0.1, p0 = 1e5 }\n",
            "[[component]]\nname = \"vol4\"\ntype = \"hydraulic.volume\"\nparameters = { beta = 1e9, alpha = 0.1, p0 = 1e5 }\n\
             drive = { V = \"wave.out\" }\n\n\
             [[component]]\nname = \"wave\"\ntype = \"signal.sine\"\nparameters = { amplitude = 2e-5, frequency = 500.0, offset = 1e-4 }\n",
        );
    assert!(
        source.contains("wave.out"),
        "the chain's text changed: edit the test"
    );
    let sim = simulation(&source, false);
    let c = &sim.network.stages[1].steppers;
    let kinds: Vec<(bool, usize)> = c
        .iter()
        .map(|s| (matches!(s, Stepper::Batch(_)), s.len()))
        .collect();
    // src, [vol0..vol3], vol4 alone, [vol5..vol8], tank.
    assert_eq!(
        kinds,
        [(false, 1), (true, 4), (false, 1), (true, 4), (false, 1)],
        "C stage"
    );
    assert_same_steps(&source, 2000, "chain with a driven volume");
}

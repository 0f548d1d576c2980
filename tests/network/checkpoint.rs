//! Restart support of every built-in component (book: model-files.md#restart): a component
//! restored from a checkpoint taken part way steps on exactly as the original does.

use percussim_core::checkpoint::StateVisitor;
use percussim_core::network::*;

use super::coupling::{one_node_per_port, sample_value};

/// The step: long enough that a line of the sample length (a delay of about 8 steps) passes
/// its waves through within the 20 steps compared.
const DT: f64 = 1e-4;

/// Node values that change every step (as a running network's would: the C side's `c, Zc`
/// and the Q side's `p, q`), the same for both runs.
fn drive(nodes: &mut NodeStore, step: usize) {
    let s = step as f64;
    for (i, h) in nodes.hydraulic.iter_mut().enumerate() {
        h.c = 5e6 + 1e6 * (0.3 * s + i as f64).sin();
        h.zc = 1e9 * (1.0 + 0.1 * (0.2 * s).cos());
        h.p = 4e6 + 1e6 * (0.35 * s + i as f64).cos();
        h.q = 1e-4 * (0.4 * s + i as f64).sin();
    }
    for (i, m) in nodes.mechanical.iter_mut().enumerate() {
        m.c = 1e3 * (0.25 * s + i as f64).sin();
        m.zc = 1e4;
        m.f = 2e3 * (0.3 * s + i as f64).cos();
        m.v = 0.5 * (0.1 * s).cos();
        m.x = 1e-3 * (0.1 * s).sin();
    }
    for (i, v) in nodes.signal.iter_mut().enumerate() {
        *v = 0.5 + 0.1 * (0.15 * s + i as f64).sin();
    }
}

fn bits(nodes: &NodeStore) -> Vec<u64> {
    let h = nodes.hydraulic.iter().flat_map(|n| [n.p, n.q, n.c, n.zc]);
    let m = nodes
        .mechanical
        .iter()
        .flat_map(|n| [n.f, n.v, n.x, n.c, n.zc, n.me]);
    h.chain(m)
        .chain(nodes.signal.iter().copied())
        .map(f64::to_bits)
        .collect()
}

/// Every built-in type that can be created with sample parameters saves its state, and an
/// instance restored from it after 20 steps gives the original's node values bit for bit over
/// the next 20 steps (its recorded variables too). A field the checkpoint forgets fails here.
#[test]
fn every_builtin_component_continues_bit_for_bit_from_its_checkpoint() {
    let registry = percussim_components::builtin_registry();
    let mut checked = Vec::new();
    for reg in registry.iter() {
        let info = &reg.info;
        let params: Vec<ParamValue> = info.params.iter().map(sample_value).collect();
        let mut nodes = NodeStore::default();
        let ports = one_node_per_port(info, &mut nodes);
        let setup = ComponentSetup {
            name: "probe",
            info,
            params: &params,
            ports: &ports,
            dt: DT,
            drives: &[],
        };
        let (Ok(mut a), Ok(mut b)) = (reg.factory.create(&setup), reg.factory.create(&setup))
        else {
            continue;
        };
        let step = |c: &mut Box<dyn Component>, nodes: &mut NodeStore, k: usize| {
            drive(nodes, k);
            let mut view = nodes.view();
            let mut ctx = StepContext::new(k as f64 * DT, DT, &mut view);
            c.step(&mut ctx);
        };
        let variables: Vec<VariableId> = info
            .variables
            .iter()
            .filter_map(|v| a.bind_variable(&v.name))
            .collect();
        let start = nodes.clone();
        {
            let mut view = nodes.view();
            let mut ctx = StepContext::new(0.0, DT, &mut view);
            a.initialize(&mut ctx)
                .unwrap_or_else(|e| panic!("{}: {e}", info.type_name));
        }
        for k in 1..=20 {
            step(&mut a, &mut nodes, k);
        }
        let mut saved = Vec::new();
        let mut v = StateVisitor::saving(&mut saved);
        a.checkpoint(&mut v)
            .unwrap_or_else(|_| panic!("{} has no restart support", info.type_name));
        v.finish().unwrap();
        let at_checkpoint = nodes.clone();
        let mut expected = Vec::new();
        for k in 21..=40 {
            step(&mut a, &mut nodes, k);
            expected.push(bits(&nodes));
            expected.push(
                variables
                    .iter()
                    .map(|&id| a.read_variable(id, &nodes.view_ref()).to_bits())
                    .collect(),
            );
        }

        // A fresh instance, initialised as at a run's start, then restored.
        let mut nodes_b = start;
        {
            let mut view = nodes_b.view();
            let mut ctx = StepContext::new(0.0, DT, &mut view);
            b.initialize(&mut ctx).unwrap();
        }
        let mut r = StateVisitor::restoring(&saved);
        b.checkpoint(&mut r).unwrap();
        r.finish()
            .unwrap_or_else(|e| panic!("{}: {e}", info.type_name));
        let mut nodes_b = at_checkpoint;
        let mut got = Vec::new();
        for k in 21..=40 {
            step(&mut b, &mut nodes_b, k);
            got.push(bits(&nodes_b));
            got.push(
                variables
                    .iter()
                    .map(|&id| b.read_variable(id, &nodes_b.view_ref()).to_bits())
                    .collect(),
            );
        }
        assert!(
            got == expected,
            "{}: the restored instance departs from the original",
            info.type_name
        );
        checked.push(info.type_name.to_string());
    }
    eprintln!("checked {} types: {checked:?}", checked.len());
    assert!(
        checked.len() + 2 >= registry.len(),
        "too few types checked: {checked:?}"
    );
}

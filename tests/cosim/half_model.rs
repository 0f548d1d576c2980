//! A co-simulated half model hands the network the whole machine: the oil column of
//! `two_way_compliance.toml` (a rod driven into a closed chamber in an elastic tube) run on the
//! half of its structure at y ≥ 0 (`half_model = true`) gives the whole model's chamber volume
//! and pressure to round-off, and the same work through the coupling: the cavity's volume, flow
//! and the structure-side work are the half's times two.

use super::common::{column, replace_once, run};

const MODEL: &str = include_str!("two_way_compliance.toml");

#[test]
fn a_half_model_gives_the_network_the_whole_chamber() {
    let (whole, whole_report) = run(MODEL);
    let half_model = replace_once(MODEL, "[structure]\n", "[structure]\nhalf_model = true\n");
    let (half, half_report) = run(&half_model);
    let (sw, sh) = (&whole.simulation, &half.simulation);
    for name in ["column.V", "column.p"] {
        let (a, b) = (column(sw, name), column(sh, name));
        assert_eq!(a.len(), b.len());
        let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let worst = a
            .iter()
            .zip(&b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        eprintln!("half model, {name}: largest difference {worst:.3e} of {scale:.3e}");
        assert!(
            worst <= 1e-9 * scale,
            "{name}: half model {worst:e} from the whole (values up to {scale:e})"
        );
    }
    let audit = |r: &percussim_core::cosim::CouplerReport| {
        let a = r.audits.iter().find(|a| a.name == "column").expect("audit");
        (a.network_out_j, a.structure_in_j)
    };
    let ((nw, sw_j), (nh, sh_j)) = (audit(&whole_report), audit(&half_report));
    eprintln!("half model, work through the wall: network {nw:.6e} / {nh:.6e} J, structure {sw_j:.6e} / {sh_j:.6e} J");
    assert!(
        (nh / nw - 1.0).abs() < 1e-9,
        "network work {nh:e} vs {nw:e} J"
    );
    assert!(
        (sh_j / sw_j - 1.0).abs() < 1e-9,
        "structure work {sh_j:e} vs {sw_j:e} J"
    );
    // The half's own energies are half the whole's.
    let energy = |b: &percussim_core::model::BuiltModel| {
        b.simulation
            .hook::<percussim_core::cosim::Coupler>()
            .unwrap()
            .structure()
            .energy_report()
            .internal_j
    };
    let (ew, eh) = (energy(&whole), energy(&half));
    assert!(
        (2.0 * eh / ew - 1.0).abs() < 1e-8,
        "internal {eh:e} vs {ew:e} J"
    );
}

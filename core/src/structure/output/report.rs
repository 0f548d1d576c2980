//! The energy CSV row and the human-readable energy report.

use std::fmt::Write as _;

use super::super::energy::EnergyReport;

pub(crate) fn energy_row(r: &EnergyReport) -> String {
    let mut s = format!("{:e}", r.time_s);
    for p in &r.parts {
        let _ = write!(
            s,
            ",{:e},{:e},{:e}",
            p.kinetic_j, p.internal_j, p.hourglass_j
        );
    }
    let _ = writeln!(
        s,
        ",{:e},{:e},{:e},{:e},{:e},{:e}",
        r.contact_j, r.discrete_j, r.damping_j, r.external_work_j, r.total_j, r.balance_error_j
    );
    s
}

/// A human-readable energy report.
pub fn format_energy_report(r: &EnergyReport) -> String {
    let mut s = format!("Energy report at t = {:.6e} s\n\n", r.time_s);
    let _ = writeln!(
        s,
        "{:<20} {:>14} {:>14} {:>14} {:>14}",
        "part", "kinetic [J]", "internal [J]", "hourglass [J]", "damping [J]"
    );
    for p in &r.parts {
        let _ = writeln!(
            s,
            "{:<20} {:>14.6e} {:>14.6e} {:>14.6e} {:>14.6e}",
            p.name, p.kinetic_j, p.internal_j, p.hourglass_j, p.damping_j
        );
    }
    let _ = writeln!(
        s,
        "{:<20} {:>14.6e} {:>14.6e} {:>14.6e} {:>14.6e}\n",
        "total", r.kinetic_j, r.internal_j, r.hourglass_j, r.damping_j
    );
    let _ = writeln!(s, "contact energy      {:>14.6e} J", r.contact_j);
    let _ = writeln!(s, "discrete elements   {:>14.6e} J", r.discrete_j);
    let _ = writeln!(s, "external work       {:>14.6e} J", r.external_work_j);
    let _ = writeln!(s, "total energy        {:>14.6e} J", r.total_j);
    let _ = writeln!(s, "balance error       {:>14.6e} J", r.balance_error_j);
    for w in &r.hourglass_warnings {
        let _ = writeln!(s, "WARNING: {w}");
    }
    s
}

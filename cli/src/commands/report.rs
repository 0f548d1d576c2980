//! Readable tables of analysis results.

use percussim_core::analysis::{EnergyAudit, HammerSummary};

/// The hammer summary and energy audit as a text table.
pub fn hammer_table(s: &HammerSummary, a: &EnergyAudit) -> String {
    let mut t = String::new();
    let mut row = |name: &str, value: String, unit: &str| {
        t.push_str(&format!("  {name:<28} {value:>12} {unit}\n"))
    };
    row("impacts after start-up", format!("{}", s.n_impacts), "");
    row(
        "impact frequency",
        format!("{:.3}", s.impact_frequency_Hz),
        "Hz",
    );
    row("impact energy", format!("{:.2}", s.impact_energy_J), "J");
    row(
        "impact velocity",
        format!("{:.3}", s.impact_velocity_m_s),
        "m/s",
    );
    row("stroke", format!("{:.2}", s.stroke_m * 1e3), "mm");
    row("supply flow", format!("{:.2}", s.supply_flow_lpm), "l/min");
    row(
        "supply pressure (mean)",
        format!("{:.2}", s.supply_pressure_mean_Pa / 1e5),
        "bar",
    );
    row(
        "HP pressure mean",
        format!("{:.2}", s.hp_pressure_mean_Pa / 1e5),
        "bar",
    );
    row(
        "HP pressure min / max",
        format!(
            "{:.1} / {:.1}",
            s.hp_pressure_min_Pa / 1e5,
            s.hp_pressure_max_Pa / 1e5
        ),
        "bar",
    );
    row(
        "input power (Eq. 21)",
        format!("{:.2}", s.power_in_W / 1e3),
        "kW",
    );
    row(
        "output power (Eq. 22)",
        format!("{:.2}", s.power_out_W / 1e3),
        "kW",
    );
    row("efficiency", format!("{:.1}", s.efficiency * 100.0), "%");
    row(
        "interval spread",
        format!("{:.2}", s.impact_interval_spread * 100.0),
        "%",
    );
    t.push_str("  energy audit (whole run):\n");
    let mut row = |name: &str, value: f64| t.push_str(&format!("    {name:<26} {value:>12.2} J\n"));
    row("supplied", a.supply_J);
    row("returned to tank", a.returned_to_tank_J);
    row("impacts", a.impacts_J);
    if a.to_structure_J != 0.0 {
        row("to the structure", a.to_structure_J);
    }
    row("losses", a.losses_total_J);
    row("stored (change)", a.stored_change_J);
    row("residual", a.residual_J);
    if a.supply_J.abs() > a.residual_J.abs() {
        t.push_str(&format!(
            "    {:<26} {:>12.3} %\n",
            "residual / supplied",
            a.residual_relative * 100.0
        ));
    } else {
        // A run too short for the supply to pass the start's stored energy: no ratio to tell.
        t.push_str(&format!(
            "    {:<26} {:>12} (less supplied than the residual: too short a run)\n",
            "residual / supplied", "—"
        ));
    }
    t
}

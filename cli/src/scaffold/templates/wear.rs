//! `@TYPE@` (wear law): Archard wear of a coated surface.
//!
//! Archard's law `ẇ = k·p·ḋ/H` (Andersson (2022) Eq. 18) with the wear constant of the coating,
//! `k_coating`, until the coating of thickness `coating_m` is worn through, and that of the
//! substrate, `k_substrate`, after. How much coating is left is the law's own history: a
//! per-node history variable `coating_left_m`, declared by `history_variables`, starting at
//! `coating_m` and updated by `wear_rate` on the nodes in contact. The host keeps it from step
//! to step and writes it to the VTU frames as `wear_coating_left_m`.

use percussim_core::structure::law::*;

/// Metadata: type name, kind, description and parameters (unit, default, range). The host
/// checks a model's `parameters = { ... }` against them before `create` runs.
pub static INFO: LawInfo = LawInfo {
    type_name: "@TYPE@",
    kind: LawKind::Wear,
    description: "Archard wear ẇ = k·p·ḋ/H (Andersson (2022) Eq. 18) with k = k_coating until \
                  the coating (coating_m thick) is worn through, k_substrate after.",
    params: &[
        ParamSpec::required(
            "k_coating",
            "-",
            0.0,
            f64::INFINITY,
            "wear constant of the coating",
        ),
        ParamSpec::required(
            "k_substrate",
            "-",
            0.0,
            f64::INFINITY,
            "wear constant below it",
        ),
        ParamSpec::required("coating_m", "m", 0.0, 1.0, "coating thickness"),
    ],
};

percussim_core::inventory::submit! {
    LawRegistration { info: &INFO, constructor: LawConstructor::Wear(create) }
}

fn create(setup: &LawSetup<'_>) -> Result<Box<dyn WearLaw>, String> {
    Ok(Box::new(CoatedArchard {
        k_coating: setup.param("k_coating")?,
        k_substrate: setup.param("k_substrate")?,
        coating_m: setup.param("coating_m")?,
    }))
}

/// The law: see the module docs.
pub struct CoatedArchard {
    /// Wear constant of the coating.
    pub k_coating: f64,
    /// Wear constant of the substrate.
    pub k_substrate: f64,
    /// Coating thickness [m].
    pub coating_m: f64,
}

impl WearLaw for CoatedArchard {
    fn name(&self) -> &str {
        INFO.type_name
    }

    fn parameters(&self) -> Vec<(String, f64)> {
        vec![
            ("k_coating".into(), self.k_coating),
            ("k_substrate".into(), self.k_substrate),
            ("coating_m".into(), self.coating_m),
        ]
    }

    /// One history variable per node: the coating left [m], at first the whole coating.
    fn history_variables(&self) -> Vec<WearHistoryVariable> {
        vec![WearHistoryVariable::new(
            "coating_left_m",
            "m",
            self.coating_m,
        )]
    }

    /// Called every step with every slave node of the contact side; must not allocate.
    fn wear_rate(
        &self,
        batch: &WearBatch<'_>,
        history: &mut WearHistory<'_>,
        rate: &mut [f64],
    ) -> Result<(), String> {
        let dt = batch.time_step_s;
        for (i, rate) in rate.iter_mut().enumerate() {
            let left = history.get(i, 0);
            let p = batch.pressure_pa[i].max(0.0);
            let v = batch.sliding_speed_m_s[i].abs();
            let wear = p * v / batch.hardness_pa[i]; // ẇ per unit k
            *rate = if left > 0.0 {
                // The step that wears through the coating wears the rest at the substrate's k.
                let through = self.k_coating * wear * dt;
                if through <= left {
                    self.k_coating * wear
                } else {
                    (left + self.k_substrate * wear * dt * (1.0 - left / through)) / dt
                }
            } else {
                self.k_substrate * wear
            };
            if batch.in_contact[i] {
                // The host adds rate·Δt to the depth of the nodes in contact; so does the law.
                history.set(i, 0, (left - *rate * dt).max(0.0));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One node under constant p and ḋ, stepped by hand as the host steps it: the coating goes
    /// at k_coating, then the substrate at k_substrate; the depth is the hand calculation
    /// `w(t) = c + k_s·(p·ḋ/H)·(t − c/(k_c·p·ḋ/H))` once the coating c is gone.
    #[test]
    fn the_coating_wears_through_then_the_substrate() {
        let law = CoatedArchard {
            k_coating: 1e-4,
            k_substrate: 1e-3,
            coating_m: 1e-9,
        };
        let (p, v, h, dt) = (20e6, 2.0, 2e9, 1e-6);
        let mut history = vec![law.history_variables()[0].initial];
        let (mut depth, mut time) = (0.0, 0.0);
        let mut rate = [0.0];
        for _ in 0..2000 {
            let batch = WearBatch {
                pressure_pa: &[p],
                sliding_speed_m_s: &[v],
                hardness_pa: &[h],
                in_contact: &[true],
                depth_m: &[depth],
                sliding_distance_m: &[v * time],
                node: &[0],
                time_step_s: dt,
                time_s: time + dt,
            };
            law.wear_rate(&batch, &mut WearHistory::new(&mut history, 1), &mut rate)
                .unwrap();
            depth += rate[0] * dt;
            time += dt;
        }
        let unit = p * v / h; // ẇ per unit k [m/s]
        let t_through = 1e-9 / (1e-4 * unit);
        let exact = 1e-9 + 1e-3 * unit * (time - t_through);
        assert!(((depth - exact) / exact).abs() < 1e-9, "{depth} vs {exact}");
        assert_eq!(history[0], 0.0);
    }
}

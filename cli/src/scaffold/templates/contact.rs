//! `@TYPE@` (contact law): a linear elastic contact of given stiffness per unit area.
//!
//! `p = k·max(0, −g)`: the pressure grows with the penetration `−g` at the stiffness `k`
//! [Pa/m] a model gives, whatever the mesh (the built-in `penalty` law takes its stiffness from
//! the elements instead: `ContactBatch::penalty_pa_per_m`). A block pressed by `p` settles at the
//! penetration `p/k`. Keep `k` at or below the penalty the host reports, or the explicit step,
//! which is chosen for the penalty, may not be stable.

use percussim_core::structure::law::*;

/// Metadata: type name, kind, description and parameters (unit, default, range).
pub static INFO: LawInfo = LawInfo {
    type_name: "@TYPE@",
    kind: LawKind::Contact,
    description: "Linear elastic contact p = k·max(0, −g) with the stiffness k per unit area.",
    params: &[ParamSpec::required(
        "stiffness_pa_m",
        "Pa/m",
        0.0,
        1e20,
        "contact stiffness per unit area k",
    )],
};

percussim_core::inventory::submit! {
    LawRegistration { info: &INFO, constructor: LawConstructor::Contact(create) }
}

fn create(setup: &LawSetup<'_>) -> Result<Box<dyn ContactLaw>, String> {
    Ok(Box::new(LinearContact {
        stiffness_pa_m: setup.param("stiffness_pa_m")?,
    }))
}

/// The law: see the module docs.
pub struct LinearContact {
    /// Stiffness per unit area [Pa/m].
    pub stiffness_pa_m: f64,
}

impl ContactLaw for LinearContact {
    fn name(&self) -> &str {
        INFO.type_name
    }

    fn parameters(&self) -> Vec<(String, f64)> {
        vec![("stiffness_pa_m".into(), self.stiffness_pa_m)]
    }

    /// One entry per slave node (or Gauss point); must not allocate.
    fn pressure(&self, batch: &ContactBatch<'_>, pressure_pa: &mut [f64]) -> Result<(), String> {
        for (p, &gap) in pressure_pa.iter_mut().zip(batch.gap_m) {
            *p = self.stiffness_pa_m * (-gap).max(0.0);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pressure_is_stiffness_times_penetration() {
        let law = LinearContact {
            stiffness_pa_m: 1e13,
        };
        let gaps = [-1e-6, 0.0, 2e-6, f64::INFINITY];
        let zeros = [0.0; 4];
        let batch = ContactBatch {
            gap_m: &gaps,
            gap_rate_m_s: &zeros,
            penalty_pa_per_m: &zeros,
            time_s: 0.0,
            area_m2: &[1e-6; 4],
            mass_kg: &[1.0; 4],
            time_step_s: 1e-7,
        };
        let mut p = [0.0; 4];
        law.pressure(&batch, &mut p).unwrap();
        assert_eq!(p, [1e7, 0.0, 0.0, 0.0]);
    }
}

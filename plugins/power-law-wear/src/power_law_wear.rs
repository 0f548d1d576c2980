//! `plugin.power_law_wear`: `ẇ = k·p^a·ḋ^b / H`.
//!
//! A power-law variant of Archard's law (Andersson (2022) Eq. 18, `ẇ = k·p·ḋ/H`; book: theory/wear.md#archards-law): wear data of hydraulic
//! sliding pairs often grow faster than linearly with contact pressure (mild-to-severe
//! transition), which exponents fit. The pressure `p` [Pa] and sliding speed `ḋ` [m/s] enter
//! through reference values `p_ref`, `v_ref` so that `k` keeps Archard's meaning and units:
//!
//! `ẇ = k · p_ref·(p/p_ref)^a · v_ref·(ḋ/v_ref)^b / H`
//!
//! With `a = b = 1` this is Archard's law exactly, for any reference values.

use percussim_core::structure::law::*;

static INFO: LawInfo = LawInfo {
    type_name: "plugin.power_law_wear",
    kind: LawKind::Wear,
    description: "Power-law Archard wear ẇ = k·p_ref·(p/p_ref)^a·v_ref·(ḋ/v_ref)^b/H \
                  (a = b = 1: Archard, Andersson (2022) Eq. 18).",
    params: &[
        ParamSpec::required("k", "-", 0.0, f64::INFINITY, "dimensionless wear constant"),
        ParamSpec::real("a", "-", 1.0, 0.0, 10.0, "pressure exponent"),
        ParamSpec::real("b", "-", 1.0, 0.0, 10.0, "sliding-speed exponent"),
        ParamSpec::real("p_ref", "Pa", 1e6, 1e-6, 1e12, "reference pressure"),
        ParamSpec::real("v_ref", "m/s", 1.0, 1e-9, 1e6, "reference sliding speed"),
    ],
};

percussim_core::inventory::submit! {
    LawRegistration { info: &INFO, constructor: LawConstructor::Wear(create) }
}

fn create(setup: &LawSetup<'_>) -> Result<Box<dyn WearLaw>, String> {
    Ok(Box::new(PowerLawWear {
        k: setup.param("k")?,
        a: setup.param("a")?,
        b: setup.param("b")?,
        p_ref_pa: setup.param("p_ref")?,
        v_ref_m_s: setup.param("v_ref")?,
    }))
}

/// The law: see the module docs.
pub struct PowerLawWear {
    /// Wear constant.
    pub k: f64,
    /// Pressure exponent.
    pub a: f64,
    /// Sliding-speed exponent.
    pub b: f64,
    /// Reference pressure [Pa].
    pub p_ref_pa: f64,
    /// Reference sliding speed [m/s].
    pub v_ref_m_s: f64,
}

impl WearLaw for PowerLawWear {
    fn name(&self) -> &str {
        INFO.type_name
    }
    fn parameters(&self) -> Vec<(String, f64)> {
        vec![
            ("k".into(), self.k),
            ("a".into(), self.a),
            ("b".into(), self.b),
            ("p_ref".into(), self.p_ref_pa),
            ("v_ref".into(), self.v_ref_m_s),
        ]
    }
    fn wear_rate(
        &self,
        batch: &WearBatch<'_>,
        _history: &mut WearHistory<'_>,
        rate: &mut [f64],
    ) -> Result<(), String> {
        for (i, rate) in rate.iter_mut().enumerate() {
            let p = batch.pressure_pa[i].max(0.0);
            let v = batch.sliding_speed_m_s[i].abs();
            let p_term = self.p_ref_pa * (p / self.p_ref_pa).powf(self.a);
            let v_term = self.v_ref_m_s * (v / self.v_ref_m_s).powf(self.b);
            *rate = self.k * p_term * v_term / batch.hardness_pa[i];
        }
        Ok(())
    }
}

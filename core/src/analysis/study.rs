//! Parameter studies: each case's powers, frequency and impact energy normalised to a reference
//! case, as Andersson (2022) Eq. 23–24 normalise the running conditions to Case 11
//! (`Norm P = P_n / P_reference`; book: theory/hammer-analysis.md#normalised-parameter-study).

use super::hammer::HammerSummary;

/// The quantities of one case of a parameter study that are normalised.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StudyCase {
    /// Input power [W] (Eq. 21).
    pub power_in_w: f64,
    /// Output power [W] (Eq. 22).
    pub power_out_w: f64,
    /// Impact frequency [Hz] (Eq. 1).
    pub frequency_hz: f64,
    /// Mean impact energy [J].
    pub impact_energy_j: f64,
}

impl From<&HammerSummary> for StudyCase {
    fn from(s: &HammerSummary) -> Self {
        StudyCase {
            power_in_w: s.power_in_W,
            power_out_w: s.power_out_W,
            frequency_hz: s.impact_frequency_Hz,
            impact_energy_j: s.impact_energy_J,
        }
    }
}

/// A case's values over the reference case's (Eq. 23–24, and frequency and energy likewise).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Normalised {
    /// `P_in / P_in,ref` (Eq. 23).
    pub power_in: f64,
    /// `P_out / P_out,ref` (Eq. 24).
    pub power_out: f64,
    /// `f / f_ref`.
    pub frequency: f64,
    /// `W / W_ref`.
    pub impact_energy: f64,
}

impl Normalised {
    /// `case` over `reference`, quantity by quantity.
    pub fn relative_to(case: &StudyCase, reference: &StudyCase) -> Self {
        Normalised {
            power_in: case.power_in_w / reference.power_in_w,
            power_out: case.power_out_w / reference.power_out_w,
            frequency: case.frequency_hz / reference.frequency_hz,
            impact_energy: case.impact_energy_j / reference.impact_energy_j,
        }
    }
}

/// The reference of a study: the first case that has values (`None` for a case that failed or
/// has no hammer analysis).
pub fn reference_case(cases: &[Option<StudyCase>]) -> Option<usize> {
    cases.iter().position(Option::is_some)
}

/// Eq. 23–24: every case with values over the case `reference`; `None` where a case has no
/// values, and everywhere when `reference` is `None` or has no values.
pub fn normalise(cases: &[Option<StudyCase>], reference: Option<usize>) -> Vec<Option<Normalised>> {
    let Some(r) = reference.and_then(|r| cases.get(r).copied().flatten()) else {
        return vec![None; cases.len()];
    };
    cases
        .iter()
        .map(|c| c.as_ref().map(|c| Normalised::relative_to(c, &r)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(p_in: f64, p_out: f64) -> Option<StudyCase> {
        Some(StudyCase {
            power_in_w: p_in,
            power_out_w: p_out,
            frequency_hz: 21.3,
            impact_energy_j: 380.1,
        })
    }

    #[test]
    fn the_reference_normalises_to_exactly_one_and_others_to_their_ratio() {
        let cases = [None, case(14680.3, 8123.7), case(9000.0, 4000.0), None];
        let r = reference_case(&cases);
        assert_eq!(r, Some(1));
        let n = normalise(&cases, r);
        assert_eq!(n.len(), 4);
        assert!(n[0].is_none() && n[3].is_none());
        let n1 = n[1].unwrap();
        assert_eq!(
            (n1.power_in, n1.power_out, n1.frequency, n1.impact_energy),
            (1.0, 1.0, 1.0, 1.0)
        );
        let n2 = n[2].unwrap();
        assert_eq!(n2.power_in, 9000.0 / 14680.3);
        assert_eq!(n2.power_out, 4000.0 / 8123.7);
        assert_eq!((n2.frequency, n2.impact_energy), (1.0, 1.0));
    }

    #[test]
    fn no_reference_means_no_normalisation() {
        let cases = [None, None];
        assert_eq!(reference_case(&cases), None);
        assert!(normalise(&cases, None).iter().all(Option::is_none));
        // A reference without values normalises nothing.
        let cases = [case(1.0, 1.0), None];
        assert!(normalise(&cases, Some(1)).iter().all(Option::is_none));
        assert!(normalise(&cases, Some(5)).iter().all(Option::is_none));
    }

    #[test]
    fn a_summary_gives_its_powers_frequency_and_energy() {
        let s = HammerSummary {
            power_in_W: 1.5e4,
            power_out_W: 8e3,
            impact_frequency_Hz: 21.0,
            impact_energy_J: 380.0,
            ..HammerSummary::default()
        };
        assert_eq!(
            StudyCase::from(&s),
            StudyCase {
                power_in_w: 1.5e4,
                power_out_w: 8e3,
                frequency_hz: 21.0,
                impact_energy_j: 380.0
            }
        );
    }
}

//! Errors of the structural solver: values with context, never panics.

use std::path::PathBuf;

/// Everything that can go wrong while building or running a [`super::Structure`].
#[derive(Debug, thiserror::Error)]
pub enum StructureError {
    /// A name used in the model does not exist.
    #[error("unknown {kind} '{name}'{hint}")]
    UnknownName {
        /// What was looked up ("material", "part", "segment set", ...).
        kind: &'static str,
        /// The name as written.
        name: String,
        /// ", known: a, b, c" or empty.
        hint: String,
    },
    /// A value or combination of values is not acceptable.
    #[error("invalid {what}: {reason}")]
    Invalid {
        /// Where the bad value is ("part 'tool' mesh", ...).
        what: String,
        /// What is wrong and what was expected.
        reason: String,
    },
    /// An element turned inside out: the run stops, files written so far are kept.
    #[error(
        "negative volume in element {part_element} of part '{part}' (global index {element}) at \
         t = {time_s:.6e} s (V = {volume_m3:.3e} m³); the time step is too large or the mesh too \
         distorted"
    )]
    NegativeVolume {
        /// Global element index (0-based).
        element: usize,
        /// The element's index within its part (0-based, in the order of the part's mesh).
        part_element: usize,
        /// Name of the element's part.
        part: String,
        /// Simulation time [s].
        time_s: f64,
        /// The offending volume [m³].
        volume_m3: f64,
    },
    /// Kinetic or internal energy grew without bound (or became NaN).
    #[error(
        "energy blow-up at t = {time_s:.6e} s: kinetic energy {kinetic_j:.4e} J against a reference \
         of {reference_j:.4e} J; largest kinetic energy in part '{part}', largest von Mises stress in \
         element {part_element} of part '{element_part}' (global index {element})"
    )]
    EnergyBlowUp {
        /// Simulation time [s].
        time_s: f64,
        /// Total kinetic energy [J].
        kinetic_j: f64,
        /// Reference energy (initial energy plus absolute external work) [J].
        reference_j: f64,
        /// Part with the largest kinetic energy.
        part: String,
        /// Element with the largest von Mises stress (global index).
        element: usize,
        /// Its index within its part.
        part_element: usize,
        /// Its part.
        element_part: String,
    },
    /// A contact law, wear law or gap parametriser returned an error (a plugin law's panic comes
    /// this way): the run stops, files written so far are kept.
    #[error("{kind} '{law}' of {owner} failed at t = {time_s:.6e} s: {message}")]
    LawFailed {
        /// `"contact law"`, `"wear law"` or `"gap parametriser"`.
        kind: &'static str,
        /// The law's type name.
        law: String,
        /// What uses it, e.g. `contact 'film'` or `gap 'seal'`.
        owner: String,
        /// Simulation time [s].
        time_s: f64,
        /// The law's message.
        message: String,
    },
    /// A requested time step exceeds the stable step.
    #[error(
        "time step {requested_s:.4e} s exceeds the stable step {stable_s:.4e} s (limited by {limit}); \
         lower time_step_s or enable mass scaling"
    )]
    UnstableTimeStep {
        /// The requested step [s].
        requested_s: f64,
        /// The stable step [s].
        stable_s: f64,
        /// What limits it (element and part, or a spring).
        limit: String,
    },
    /// Mass scaling would add mass to a part marked unscalable.
    #[error(
        "mass scaling to Δt = {target_s:.4e} s refused for part '{part}' (unscalable): it would add \
         {added_kg:.4e} kg ({percent:.2} %); its own stable step is {part_step_s:.4e} s"
    )]
    MassScalingRefused {
        /// The part.
        part: String,
        /// Target step [s].
        target_s: f64,
        /// Mass that would be added [kg].
        added_kg: f64,
        /// Added mass relative to the part mass [%].
        percent: f64,
        /// The part's own stable step [s].
        part_step_s: f64,
    },
    /// A Gmsh file could not be read.
    #[error("{path}: line {line}: {reason}")]
    Gmsh {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What was expected.
        reason: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

impl StructureError {
    /// An [`StructureError::Invalid`] from two displayable parts.
    pub fn invalid(what: impl Into<String>, reason: impl Into<String>) -> Self {
        StructureError::Invalid {
            what: what.into(),
            reason: reason.into(),
        }
    }

    /// An [`StructureError::UnknownName`] listing the known names.
    pub fn unknown<'a>(
        kind: &'static str,
        name: &str,
        known: impl Iterator<Item = &'a str>,
    ) -> Self {
        let list: Vec<&str> = known.collect();
        StructureError::UnknownName {
            kind,
            name: name.to_string(),
            hint: known_names(&list),
        }
    }

    /// An [`StructureError::UnknownName`] used in `used_in`, suggesting the known name nearest
    /// to `name` (edit distance, at least 60 % alike) and listing the known names.
    pub fn unknown_suggesting<'a>(
        kind: &'static str,
        name: &str,
        used_in: &str,
        known: impl Iterator<Item = &'a str>,
    ) -> Self {
        let list: Vec<&str> = known.collect();
        let mut best: Option<(f64, &str)> = None;
        for &c in &list {
            let score = strsim::normalized_damerau_levenshtein(name, c);
            if score >= 0.6 && best.is_none_or(|(b, _)| score > b) {
                best = Some((score, c));
            }
        }
        let mut hint = format!(" (in {used_in})");
        let known = known_names(&list);
        match best {
            Some((_, near)) => hint.push_str(&format!(
                "; did you mean '{near}'?{}",
                known.replacen(",", "", 1)
            )),
            None if known.is_empty() => hint.push_str(&format!("; no {kind} is defined")),
            None => hint.push_str(&known.replacen(",", ";", 1)),
        }
        StructureError::UnknownName {
            kind,
            name: name.to_string(),
            hint,
        }
    }

    /// An [`StructureError::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        StructureError::Io {
            path: path.into(),
            source,
        }
    }
}

/// ", known: a, b, c" (at most 12, then the count), or empty.
fn known_names(list: &[&str]) -> String {
    if list.is_empty() {
        String::new()
    } else if list.len() <= 12 {
        format!(", known: {}", list.join(", "))
    } else {
        format!(
            ", known: {}, ... ({} in all)",
            list[..12].join(", "),
            list.len()
        )
    }
}

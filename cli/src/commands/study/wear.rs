//! `percussim study wear MODEL`: the wear study of Andersson (2022) Paper V on a coupled model
//! (book: studies.md#wear-study).
//!
//! The seed's experiment raised the operating pressure of a hammer in five steps (its Table 3:
//! mean pressure 0.69, 0.78, 0.89, 0.92 and 1.0 of the last) until the pressure-induced
//! deformation of the liner closed the piston–liner clearance: no wear at the first two, a
//! polished liner at the next two, seizure at the last. The outside of the liner sees the
//! housing's high-pressure oil; where the chamber inside is at tank (the upper chamber during the
//! return stroke) the difference squeezes the bore, by Lamé's open tube
//! `u(a) = 2·Δp·b²·a/(E·(b² − a²))` (book: studies.md#wear-study).
//!
//! The study runs, from the model's start (the first return stroke: chamber A at tank, B and
//! the housing at supply pressure), one case per condition at `fraction × top pressure`, each
//! with the `--setup` edits (default: the housing's channel on the liner switched on and the
//! piston–liner metal contact made two-way, so that the liner's bore wears too), and one
//! misaligned impact (a blow slice with the tool tilted, at the model's own pressure). Per case:
//! the mean and top supply-side pressure, the largest outside-minus-inside pressure of the liner
//! (`Max Δp`, Table 3), the smallest piston–liner gap of every `kind = "clearance"` history, and
//! per wear contact and side the worn area, the deepest wear and where it is (axial position
//! and angle), also scaled to an operating time: `depth × cycles per hour × hours`, taking each
//! cycle to wear as much as the simulated window (the window is a part of one cycle, so the
//! scaled figure is a lower bound of the cycle-by-cycle wear, and the study says so).
//!
//! Outputs: `wear_study.csv` (one row per case, contact and side), `wear_study.md`,
//! `wear_study.json`, `plots/wear_study.png` (minimum gap and deepest wear against `Max Δp`)
//! and per case a results folder with the wear maps (`plots/wear_map_<contact>[_b].png`,
//! unrolled surfaces; the VTU frames carry `wear_depth`).

use std::path::{Path, PathBuf};

use miette::miette;
use percussim_core::model::Model;
use percussim_core::results::{read_timeseries_csv_thinned, write_json};
use percussim_core::structure::input::MeshToml;

use crate::diagnostics::model_report;
use crate::plots::{draw_figure, Figure, Panel, Series, Stroke};

/// The mean operating pressures of Andersson (2022) Paper V, Table 3, relative to the last.
pub const TABLE_3_FRACTIONS: [f64; 5] = [0.69, 0.78, 0.89, 0.92, 1.0];

/// The top supply pressure when `--top-pressure` is not given [Pa]: REF-200's liner (bore
/// Ø69.3 mm, outer Ø90 mm, steel) closes its 20 µm clearance at `Δp ≈ 246 bar` by Lamé, which
/// at 300 bar falls between the second condition (234 bar) and the third (267 bar), as the
/// closure fell between the second and third conditions of the experiment.
pub const DEFAULT_TOP_PRESSURE_PA: f64 = 300e5;

/// Stop time of a pressure condition when `--stop-time` is not given [s]: the first 6 ms of
/// the return stroke, in which the collar's upper end moves about 15 mm into the squeezed bore
/// (on REF-200 at 267 bar, the third condition, the film between them is squeezed out after
/// about 5 ms).
pub const DEFAULT_STOP_TIME_S: f64 = 6e-3;

/// Edits every case of the study gets when `--setup` is not given (for `ref200-fsi.toml`).
pub const DEFAULT_SETUP: [&str; 2] = [
    "coupling.liner_housing.scale=1",
    "structure.contact.metal_collar.one_way=false",
];

/// Edits that set a condition's supply pressure when `--condition-set` is not given:
/// `{p}` is the pressure, `{p*K}` the pressure times `K` (the relief valve keeps REF-200's
/// ratio, 200 bar at 150 bar).
pub const DEFAULT_CONDITION_EDITS: [&str; 7] = [
    "supply.p={p}",
    "hp.p_start={p}",
    "cavity_b.p0={p}",
    "pilot_chamber.p0={p}",
    "structure.cavity.b.initial_pressure_pa={p}",
    "structure.cavity.pilot.initial_pressure_pa={p}",
    "relief.p_crack={p*1.3333333333}",
];

/// The misaligned impact when `--misaligned` is not given: the tool tilted as in the gap study
/// and the blow slice the gap study's book section uses (the piston 0.5 mm above the tool at
/// 8.7 m/s, REF-200's impact velocity).
pub const DEFAULT_MISALIGNED: [&str; 4] = [
    super::gaps::DEFAULT_MISALIGNMENT[0],
    super::gaps::DEFAULT_MISALIGNMENT[1],
    "structure.part.piston.offset_m=[0.0, 0.0, 0.0005]",
    "structure.part.piston.initial_velocity_m_s=[0.0, 0.0, -8.7]",
];

/// Stop time of the misaligned impact when `--misaligned-stop-time` is not given [s].
pub const DEFAULT_MISALIGNED_STOP_TIME_S: f64 = 1.5e-3;

/// Cycles per hour when `--cycles-per-hour` is not given: REF-200 at 150 bar, 21.4 Hz.
pub const DEFAULT_CYCLES_PER_HOUR: f64 = 21.4 * 3600.0;

/// `percussim study wear` arguments.
pub struct WearStudyArgs {
    /// The coupled model file.
    pub model: PathBuf,
    /// `--set` edits applied to every case (before the study's own).
    pub set: Vec<String>,
    /// Study folder (default `results/<model stem>-wear-study`).
    pub out: Option<PathBuf>,
    /// The top supply pressure [Pa] (default [`DEFAULT_TOP_PRESSURE_PA`]).
    pub top_pressure: Option<f64>,
    /// The conditions' supply pressures [Pa], replacing `fractions × top pressure`.
    pub pressures: Vec<f64>,
    /// Stop time of the pressure conditions [s] (default [`DEFAULT_STOP_TIME_S`]).
    pub stop_time: Option<f64>,
    /// Edits of every case (default [`DEFAULT_SETUP`]).
    pub setup: Vec<String>,
    /// Templates that set a condition's pressure (default [`DEFAULT_CONDITION_EDITS`]).
    pub condition_set: Vec<String>,
    /// Edits of the misaligned impact (default [`DEFAULT_MISALIGNED`]).
    pub misaligned: Vec<String>,
    /// Stop time of the misaligned impact [s].
    pub misaligned_stop_time: Option<f64>,
    /// Leave the misaligned impact out.
    pub no_misaligned: bool,
    /// The probe of the pressure outside the liner (default `hp.p`).
    pub outside: String,
    /// The probes of the pressures inside it (default `cavity_a.p`, `cavity_b.p`).
    pub inside: Vec<String>,
    /// Cycles per hour of operation, for the scaled wear.
    pub cycles_per_hour: f64,
    /// Hours of operation, for the scaled wear.
    pub hours: f64,
    /// Print nothing but errors.
    pub quiet: bool,
    /// Do not draw the plots.
    pub no_plots: bool,
}

/// One run of the study.
#[derive(Clone, Debug, PartialEq)]
pub struct WearCase {
    /// `1` … `5` for the pressure conditions, `misaligned` for the impact.
    pub label: String,
    /// Its folder in the study folder.
    pub dir_name: String,
    /// The supply pressure set [Pa] (`None`: the model's).
    pub pressure_pa: Option<f64>,
    /// The pressure relative to the top one.
    pub fraction: Option<f64>,
    /// The edits that make it, after `--set` and the setup.
    pub edits: Vec<String>,
    /// Its stop time [s].
    pub stop_time_s: f64,
}

/// `template` with `{p}` and `{p*K}` replaced by the pressure (and its multiple).
pub fn fill_template(template: &str, p: f64) -> Result<String, String> {
    let mut out = String::new();
    let mut rest = template;
    while let Some(start) = rest.find("{p") {
        out.push_str(&rest[..start]);
        let after = &rest[start..];
        let end = after
            .find('}')
            .ok_or_else(|| format!("`{template}`: `{{p` without its `}}`"))?;
        let inner = &after[2..end];
        let value = if inner.is_empty() {
            p
        } else if let Some(k) = inner.strip_prefix('*') {
            let k: f64 = k
                .trim()
                .parse()
                .map_err(|_| format!("`{template}`: `{{p*{k}}}` needs a number after `*`"))?;
            p * k
        } else {
            return Err(format!(
                "`{template}`: write the pressure as `{{p}}` or `{{p*K}}`"
            ));
        };
        out.push_str(&format!("{value:e}"));
        rest = &after[end + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

/// The study's cases, in order: the pressure conditions, then the misaligned impact.
pub fn wear_cases(args: &WearStudyArgs) -> Result<Vec<WearCase>, String> {
    let templates: Vec<String> = if args.condition_set.is_empty() {
        DEFAULT_CONDITION_EDITS
            .iter()
            .map(|s| s.to_string())
            .collect()
    } else {
        args.condition_set.clone()
    };
    let top = args.top_pressure.unwrap_or(DEFAULT_TOP_PRESSURE_PA);
    let pressures: Vec<(f64, f64)> = if args.pressures.is_empty() {
        TABLE_3_FRACTIONS.iter().map(|f| (f * top, *f)).collect()
    } else {
        let last = *args.pressures.last().expect("not empty");
        args.pressures.iter().map(|p| (*p, p / last)).collect()
    };
    for (p, _) in &pressures {
        if !(p.is_finite() && *p > 0.0) {
            return Err(format!(
                "the condition pressure {p:e} Pa is not a positive number"
            ));
        }
    }
    let stop = args.stop_time.unwrap_or(DEFAULT_STOP_TIME_S);
    let mut cases = Vec::new();
    for (i, (p, f)) in pressures.iter().enumerate() {
        let edits = templates
            .iter()
            .map(|t| fill_template(t, *p))
            .collect::<Result<Vec<_>, _>>()?;
        cases.push(WearCase {
            label: format!("{}", i + 1),
            dir_name: format!("condition_{}_{:.0}bar", i + 1, p / 1e5),
            pressure_pa: Some(*p),
            fraction: Some(*f),
            edits,
            stop_time_s: stop,
        });
    }
    if !args.no_misaligned {
        let edits = if args.misaligned.is_empty() {
            DEFAULT_MISALIGNED.iter().map(|s| s.to_string()).collect()
        } else {
            args.misaligned.clone()
        };
        cases.push(WearCase {
            label: "misaligned".into(),
            dir_name: "misaligned_impact".into(),
            pressure_pa: None,
            fraction: None,
            edits,
            stop_time_s: args
                .misaligned_stop_time
                .unwrap_or(DEFAULT_MISALIGNED_STOP_TIME_S),
        });
    }
    Ok(cases)
}

/// The wear of one contact side at the end of a case.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct SideWear {
    /// The contact.
    pub contact: String,
    /// `a` (its `surface_a`) or `b`.
    pub side: String,
    /// Worn area [m²] (nodal areas where the depth is above 0).
    pub worn_area_m2: f64,
    /// Deepest wear [m].
    pub max_depth_m: f64,
    /// Where: axial position [m] and angle [°] of the deepest node.
    pub max_at_z_m: f64,
    /// See `max_at_z_m`.
    pub max_at_angle_deg: f64,
    /// The axial extent of the worn nodes `[z_min, z_max]` [m].
    pub worn_z_m: [f64; 2],
    /// Worn nodes / nodes of the side.
    pub worn_nodes: usize,
    /// Nodes of the side.
    pub nodes: usize,
}

/// What one case gave.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct WearOutcome {
    /// The case's label.
    pub label: String,
    /// Its folder.
    pub folder: String,
    /// The supply pressure set [Pa].
    pub pressure_pa: Option<f64>,
    /// Relative to the top one.
    pub fraction: Option<f64>,
    /// Mean of the outside pressure over the run [Pa] (Table 3's p̄).
    pub mean_outside_pa: f64,
    /// Largest outside-minus-inside pressure of the liner [Pa] (Table 3's Max Δp).
    pub max_dp_pa: f64,
    /// Lamé's bore squeeze at `max_dp_pa` [m] (when the model has the liner as a tube).
    pub lame_squeeze_m: Option<f64>,
    /// The smallest gap of each clearance history over the run (after t = 0) [m].
    pub min_gap_m: Vec<(String, f64)>,
    /// The wear per contact and side.
    pub wear: Vec<SideWear>,
    /// Simulated time [s].
    pub simulated_s: f64,
    /// Wall time [s].
    pub wall_time_s: f64,
    /// Why the case did not complete.
    pub error: Option<String>,
}

impl WearOutcome {
    /// The deepest wear over all contacts and sides [m] (0 without wear, NaN without data).
    pub fn max_depth_m(&self) -> f64 {
        if self.wear.is_empty() {
            return f64::NAN;
        }
        self.wear.iter().map(|w| w.max_depth_m).fold(0.0, f64::max)
    }

    /// The smallest of the clearance histories' gaps [m].
    pub fn min_gap(&self) -> f64 {
        self.min_gap_m
            .iter()
            .map(|(_, g)| *g)
            .fold(f64::INFINITY, f64::min)
    }

    /// `no wear` or `wear`, as the seed's Table 3 reports a condition (NaN data: `not run`).
    pub fn result(&self) -> &'static str {
        let d = self.max_depth_m();
        if d.is_nan() {
            "not run"
        } else if d > 0.0 {
            "wear"
        } else {
            "no wear"
        }
    }
}

/// Lamé's bore displacement of an open-ended tube under an outside-minus-inside pressure `dp`:
/// `u(a) = 2·dp·b²·a/(E·(b² − a²))` inwards [m] (the difference of the outside and inside
/// pressures loads the bore as an outside pressure of `dp` plus a uniform hydrostatic one, whose
/// `(1 − 2ν)·p·a/E` the formula leaves out: 1 µm at 150 bar, book: studies.md#wear-study).
pub fn lame_bore_squeeze(dp: f64, a: f64, b: f64, e: f64) -> f64 {
    2.0 * dp * b * b * a / (e * (b * b - a * a))
}

/// The liner's `(inner radius, outer radius, Young's modulus)` when the model has a part
/// `liner` meshed as a tube.
fn liner_tube(model: &Model) -> Option<(f64, f64, f64)> {
    let s = model.file.structure.as_ref()?.get_ref();
    let part = s.part.iter().find(|p| p.name == "liner")?;
    let MeshToml::Tube {
        inner_radius_m,
        outer_radius_m,
        ..
    } = &part.mesh
    else {
        return None;
    };
    let e = s
        .material
        .iter()
        .find(|m| m.name == part.material)?
        .youngs_modulus_pa;
    Some((*inner_radius_m, *outer_radius_m, e))
}

/// Reads what a case wrote into its folder.
fn read_case(
    dir: &Path,
    outside: &str,
    inside: &[String],
    outcome: &mut WearOutcome,
) -> Result<(), String> {
    let (rec, _) = read_timeseries_csv_thinned(&dir.join("timeseries.csv"), 0.0, 1_000_000)?;
    let column = |name: &str| {
        rec.column_by_name(name).ok_or_else(|| {
            format!(
                "{} records no `{name}`",
                dir.join("timeseries.csv").display()
            )
        })
    };
    let time = column("time_s")?;
    let p_out = column(outside)?;
    let p_in = inside
        .iter()
        .map(|n| column(n))
        .collect::<Result<Vec<_>, _>>()?;
    outcome.simulated_s = time.last().copied().unwrap_or(0.0);
    outcome.mean_outside_pa = p_out.iter().sum::<f64>() / p_out.len().max(1) as f64;
    // A chamber cannot pull on its walls (the cavity load is max(p, 0)): a chamber's pressure
    // below zero in the network (a cavitating start) loads the liner as zero.
    outcome.max_dp_pa = (0..p_out.len())
        .map(|i| {
            let lowest = p_in
                .iter()
                .map(|c| c[i].max(0.0))
                .fold(f64::INFINITY, f64::min);
            p_out[i] - lowest
        })
        .fold(f64::NEG_INFINITY, f64::max);

    let history = dir.join("structure").join("history.csv");
    if history.is_file() {
        let (h, _) = read_timeseries_csv_thinned(&history, f64::NEG_INFINITY, 1_000_000)?;
        for (j, name) in h.names.iter().enumerate() {
            if let Some(contact) = name.strip_suffix(".min_gap_m") {
                let min = h
                    .column(j)
                    .iter()
                    .skip(1)
                    .copied()
                    .fold(f64::INFINITY, f64::min);
                outcome.min_gap_m.push((contact.to_string(), min));
            }
        }
    }

    let structure = dir.join("structure");
    let mut maps: Vec<PathBuf> = std::fs::read_dir(&structure)
        .map_err(|e| format!("cannot read {}: {e}", structure.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("wear_map_") && n.ends_with(".csv"))
        })
        .collect();
    maps.sort();
    for map in maps {
        let contact = map
            .file_stem()
            .and_then(|s| s.to_str())
            .and_then(|s| s.strip_prefix("wear_map_"))
            .unwrap_or_default()
            .to_string();
        outcome.wear.extend(read_wear_map(&map, &contact)?);
    }
    Ok(())
}

/// A contact's wear map (`side,node,x_m,y_m,z_m,angle_deg,wear_depth_m,sliding_distance_m`),
/// summarised per side; the worn area from the per-contact wear file when there is one.
fn read_wear_map(path: &Path, contact: &str) -> Result<Vec<SideWear>, String> {
    let bad = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let mut reader = csv::Reader::from_path(path).map_err(|e| bad(&e))?;
    let headers = reader.headers().map_err(|e| bad(&e))?.clone();
    let index = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| bad(&format!("no column `{name}`")))
    };
    let (side_i, z_i, angle_i, depth_i) = (
        index("side")?,
        index("z_m")?,
        index("angle_deg")?,
        index("wear_depth_m")?,
    );
    let mut sides: Vec<SideWear> = Vec::new();
    for row in reader.records() {
        let row = row.map_err(|e| bad(&e))?;
        let num = |i: usize| -> Result<f64, String> {
            row.get(i)
                .and_then(|s| s.trim().parse().ok())
                .ok_or_else(|| {
                    bad(&format!(
                        "row {:?}: not a number in column {i}",
                        row.position().map(|p| p.line())
                    ))
                })
        };
        let side = row.get(side_i).unwrap_or_default().to_string();
        let (z, angle, depth) = (num(z_i)?, num(angle_i)?, num(depth_i)?);
        let s = match sides.iter_mut().position(|s| s.side == side) {
            Some(k) => &mut sides[k],
            None => {
                sides.push(SideWear {
                    contact: contact.to_string(),
                    side,
                    worn_z_m: [f64::INFINITY, f64::NEG_INFINITY],
                    ..Default::default()
                });
                sides.last_mut().expect("pushed")
            }
        };
        s.nodes += 1;
        if depth > 0.0 {
            s.worn_nodes += 1;
            s.worn_z_m = [s.worn_z_m[0].min(z), s.worn_z_m[1].max(z)];
        }
        if depth > s.max_depth_m {
            s.max_depth_m = depth;
            s.max_at_z_m = z;
            s.max_at_angle_deg = angle;
        }
    }
    // The worn area: the per-contact file's (nodal tributary areas), shared out to the sides by
    // their worn nodes (the map has no areas).
    let summary = path.with_file_name(format!("wear_{contact}.csv"));
    if let Ok((rec, _)) = read_timeseries_csv_thinned(&summary, f64::NEG_INFINITY, 1_000_000) {
        if let Some(area) = rec
            .column_by_name("worn_area_m2")
            .and_then(|c| c.last().copied())
        {
            let worn: usize = sides.iter().map(|s| s.worn_nodes).sum();
            for s in &mut sides {
                s.worn_area_m2 = if worn == 0 {
                    0.0
                } else {
                    area * s.worn_nodes as f64 / worn as f64
                };
            }
        }
    }
    Ok(sides)
}

/// Runs the study.
pub fn wear_study(args: WearStudyArgs) -> miette::Result<()> {
    let mut base = super::super::load_model(Some(&args.model))?;
    for s in &args.set {
        base.set_parameter(s).map_err(model_report)?;
    }
    if base.file.structure.is_none() {
        return Err(miette!(
            "{}: the wear study needs a coupled model with a [structure] whose contacts carry \
             a wear law (models/ref200-fsi.toml is one)",
            base.path
        ));
    }
    let positive = |x: f64| x.is_finite() && x > 0.0;
    if !positive(args.cycles_per_hour) || !positive(args.hours) {
        return Err(miette!(
            "--cycles-per-hour and --hours must be positive numbers (got {} and {})",
            args.cycles_per_hour,
            args.hours
        ));
    }
    let setup: Vec<String> = if args.setup.is_empty() {
        DEFAULT_SETUP.iter().map(|s| s.to_string()).collect()
    } else {
        args.setup.clone()
    };
    for s in &setup {
        base.set_parameter(s)
            .map_err(|e| model_report(e).wrap_err("wear study, --setup"))?;
    }
    let cases = wear_cases(&args).map_err(|e| miette!("{e}"))?;
    // Every case's model is made (and its edits checked) before the first one runs.
    let models: Vec<(WearCase, Model)> = cases
        .into_iter()
        .map(|c| {
            let mut m = base.clone();
            for e in &c.edits {
                m.set_parameter(e).map_err(|x| {
                    model_report(x).wrap_err(format!("wear study, case {}", c.label))
                })?;
            }
            m.set_stop_time(c.stop_time_s).map_err(model_report)?;
            Ok((c, m))
        })
        .collect::<miette::Result<_>>()?;
    let registry = crate::plugins::registry(Some(&base))?;
    let out = super::study_folder(&args.model, args.out.as_deref(), "wear")?;
    let model_name = args.model.display().to_string();
    let inside: Vec<String> = if args.inside.is_empty() {
        vec!["cavity_a.p".into(), "cavity_b.p".into()]
    } else {
        args.inside.clone()
    };
    if !args.quiet {
        println!(
            "wear study of {model_name}: {} case(s) → {}",
            models.len(),
            out.display()
        );
    }
    let mut outcomes = Vec::new();
    for (case, model) in &models {
        if crate::interrupt::requested() {
            break;
        }
        let dir = out.join(&case.dir_name);
        if !args.quiet {
            match case.pressure_pa {
                Some(p) => println!(
                    "case {}: supply {:.1} bar ({:.2} of the top), {} s …",
                    case.label,
                    p / 1e5,
                    case.fraction.unwrap_or(f64::NAN),
                    case.stop_time_s
                ),
                None => println!("case {}: {} s …", case.label, case.stop_time_s),
            }
        }
        let (mut error, wall_time_s) = super::run_case(
            model,
            &model_name,
            &registry,
            &dir,
            &case.label,
            args.quiet,
            !args.no_plots,
        );
        let mut outcome = WearOutcome {
            label: case.label.clone(),
            folder: case.dir_name.clone(),
            pressure_pa: case.pressure_pa,
            fraction: case.fraction,
            wall_time_s,
            ..Default::default()
        };
        if let Err(e) = read_case(&dir, &args.outside, &inside, &mut outcome) {
            error.get_or_insert(e);
        }
        outcome.lame_squeeze_m =
            liner_tube(model).map(|(a, b, e)| lame_bore_squeeze(outcome.max_dp_pa, a, b, e));
        outcome.error = error;
        if !args.quiet {
            match &outcome.error {
                None => println!(
                    "case {}: {} (deepest {:.3e} m, smallest gap {:.3e} m), {wall_time_s:.1} s",
                    case.label,
                    outcome.result(),
                    outcome.max_depth_m(),
                    outcome.min_gap()
                ),
                Some(e) => println!("case {}: {e}", case.label),
            }
        }
        outcomes.push(outcome);
    }
    let scale = args.cycles_per_hour * args.hours;
    write_outputs(&out, &model_name, &outcomes, &args, scale, !args.no_plots)?;
    if !args.quiet {
        print!("{}", summary_table(&outcomes, scale));
        println!("{}", scaling_note(&args));
        println!("study: {}", out.display());
    }
    super::study_result(
        "wear",
        outcomes
            .iter()
            .filter_map(|o| o.error.as_ref().map(|e| (o.label.clone(), e.clone()))),
        &out,
    )
}

fn scaling_note(args: &WearStudyArgs) -> String {
    format!(
        "scaled wear: the deepest wear of each case × {:.0} cycles per hour × {} h, taking every \
         cycle to wear as much as the simulated window; the window is a part of one cycle, so \
         the scaled depth is a lower bound",
        args.cycles_per_hour, args.hours
    )
}

fn bar(p: Option<f64>) -> String {
    p.map(|p| format!("{:.1}", p / 1e5))
        .unwrap_or_else(|| "model".into())
}

/// The markdown table, one row per case.
fn summary_table(outcomes: &[WearOutcome], scale: f64) -> String {
    let mut s = String::from(
        "| case | supply [bar] | p̄ [bar] | Max Δp [bar] | Lamé squeeze [µm] | smallest gap [µm] | result | \
         worn area [mm²] | deepest [m] | where (side, z [mm], angle [°]) | scaled deepest [µm] |\n\
         |---|---:|---:|---:|---:|---:|---|---:|---:|---|---:|\n",
    );
    for o in outcomes {
        let deepest = o
            .wear
            .iter()
            .filter(|w| w.max_depth_m > 0.0)
            .max_by(|a, b| a.max_depth_m.total_cmp(&b.max_depth_m));
        let area: f64 = o.wear.iter().map(|w| w.worn_area_m2).sum();
        let place = deepest
            .map(|w| {
                format!(
                    "{} {}, {:.1}, {:.1}",
                    w.contact,
                    w.side,
                    w.max_at_z_m * 1e3,
                    w.max_at_angle_deg
                )
            })
            .unwrap_or_else(|| "–".into());
        s += &format!(
            "| {} | {} | {:.1} | {:.1} | {} | {:.2} | {} | {:.1} | {:.3e} | {} | {:.3} |\n",
            o.label,
            bar(o.pressure_pa),
            o.mean_outside_pa / 1e5,
            o.max_dp_pa / 1e5,
            o.lame_squeeze_m
                .map(|u| format!("{:.2}", u * 1e6))
                .unwrap_or_else(|| "–".into()),
            o.min_gap() * 1e6,
            o.error.as_ref().map(|_| "failed").unwrap_or(o.result()),
            area * 1e6,
            o.max_depth_m(),
            place,
            o.max_depth_m() * scale * 1e6,
        );
    }
    s
}

fn write_outputs(
    out: &Path,
    model_name: &str,
    outcomes: &[WearOutcome],
    args: &WearStudyArgs,
    scale: f64,
    plots: bool,
) -> miette::Result<()> {
    let io =
        |what: &Path, e: &dyn std::fmt::Display| miette!("cannot write {}: {e}", what.display());
    let csv_path = out.join("wear_study.csv");
    let mut w = csv::Writer::from_path(&csv_path).map_err(|e| io(&csv_path, &e))?;
    w.write_record([
        "case",
        "supply_pa",
        "mean_outside_pa",
        "max_dp_pa",
        "lame_squeeze_m",
        "min_gap_m",
        "contact",
        "side",
        "worn_area_m2",
        "max_depth_m",
        "max_at_z_m",
        "max_at_angle_deg",
        "worn_z_min_m",
        "worn_z_max_m",
        "scaled_max_depth_m",
        "status",
    ])
    .map_err(|e| io(&csv_path, &e))?;
    let num = |v: f64| format!("{v:e}");
    for o in outcomes {
        let status = o.error.as_deref().unwrap_or("completed").to_string();
        let common = [
            o.label.clone(),
            o.pressure_pa.map(num).unwrap_or_default(),
            num(o.mean_outside_pa),
            num(o.max_dp_pa),
            o.lame_squeeze_m.map(num).unwrap_or_default(),
            num(o.min_gap()),
        ];
        if o.wear.is_empty() {
            let mut row: Vec<String> = common.to_vec();
            row.extend(std::iter::repeat_n(String::new(), 9));
            row.push(status.clone());
            w.write_record(&row).map_err(|e| io(&csv_path, &e))?;
        }
        for s in &o.wear {
            let mut row: Vec<String> = common.to_vec();
            let worn = s.worn_nodes > 0;
            row.extend([
                s.contact.clone(),
                s.side.clone(),
                num(s.worn_area_m2),
                num(s.max_depth_m),
                if worn {
                    num(s.max_at_z_m)
                } else {
                    String::new()
                },
                if worn {
                    num(s.max_at_angle_deg)
                } else {
                    String::new()
                },
                if worn {
                    num(s.worn_z_m[0])
                } else {
                    String::new()
                },
                if worn {
                    num(s.worn_z_m[1])
                } else {
                    String::new()
                },
                num(s.max_depth_m * scale),
                status.clone(),
            ]);
            w.write_record(&row).map_err(|e| io(&csv_path, &e))?;
        }
    }
    w.flush().map_err(|e| io(&csv_path, &e))?;

    let mut md = format!(
        "# Wear study of {model_name}\n\n\
         Andersson (2022) Paper V, Table 3: the supply pressure raised in steps (fractions \
         0.69, 0.78, 0.89, 0.92, 1.0 of the top) with the housing's high-pressure oil on the \
         liner's outside, from the start of the first return stroke; and a misaligned impact. \
         Max Δp is the largest outside-minus-inside pressure of the liner; the Lamé squeeze is \
         the open tube's bore displacement at it; the smallest gap is the smallest piston–liner \
         gap the contacts saw.\n\n{}\n\n",
        scaling_note(args)
    );
    for o in outcomes {
        md += &format!(
            "- case {}: {}, {:.4} s simulated in {:.1} s, folder `{}`\n",
            o.label,
            o.error.as_deref().unwrap_or("completed"),
            o.simulated_s,
            o.wall_time_s,
            o.folder
        );
    }
    md += "\n";
    md += &summary_table(outcomes, scale);
    let md_path = out.join("wear_study.md");
    std::fs::write(&md_path, md).map_err(|e| io(&md_path, &e))?;
    let json_path = out.join("wear_study.json");
    let json = serde_json::json!({
        "model": model_name,
        "cycles_per_hour": args.cycles_per_hour,
        "hours": args.hours,
        "scaling": scaling_note(args),
        "cases": outcomes.iter().map(|o| serde_json::json!({
            "case": o.label,
            "folder": o.folder,
            "supply_pa": o.pressure_pa,
            "fraction": o.fraction,
            "mean_outside_pa": o.mean_outside_pa,
            "max_dp_pa": o.max_dp_pa,
            "lame_squeeze_m": o.lame_squeeze_m,
            "min_gap_m": o.min_gap_m.iter().map(|(n, g)| (n.clone(), serde_json::json!(g))).collect::<serde_json::Map<_, _>>(),
            "result": o.result(),
            "max_depth_m": o.max_depth_m(),
            "scaled_max_depth_m": o.max_depth_m() * scale,
            "wear": o.wear,
            "simulated_s": o.simulated_s,
            "wall_time_s": o.wall_time_s,
            "status": if o.error.is_none() { "completed" } else { "failed" },
            "error": o.error,
        })).collect::<Vec<_>>(),
    });
    write_json(&json_path, &json).map_err(|e| io(&json_path, &e))?;

    let conditions: Vec<&WearOutcome> = outcomes
        .iter()
        .filter(|o| o.pressure_pa.is_some() && o.error.is_none())
        .collect();
    if plots && !conditions.is_empty() {
        let dir = out.join("plots");
        std::fs::create_dir_all(&dir).map_err(|e| io(&dir, &e))?;
        let x: Vec<f64> = conditions.iter().map(|o| o.max_dp_pa / 1e5).collect();
        let series = |label: &str, y: Vec<f64>, color: usize, stroke: Stroke| Series {
            label: label.into(),
            x: x.clone(),
            y,
            color,
            stroke,
        };
        let mut gap_series = vec![series(
            "smallest piston–liner gap",
            conditions.iter().map(|o| o.min_gap() * 1e6).collect(),
            0,
            Stroke::Plain,
        )];
        if conditions.iter().all(|o| o.lame_squeeze_m.is_some()) {
            gap_series.push(series(
                "Lamé bore squeeze at Max Δp",
                conditions
                    .iter()
                    .map(|o| o.lame_squeeze_m.unwrap_or(f64::NAN) * 1e6)
                    .collect(),
                1,
                Stroke::Raw,
            ));
        }
        let figure = Figure {
            title: format!("Wear study of {model_name}"),
            x_label: "Max Δp, outside − inside of the liner [bar]".into(),
            panels: vec![
                Panel {
                    y_label: "gap, squeeze [µm]".into(),
                    series: gap_series,
                },
                Panel {
                    y_label: "deepest wear [nm]".into(),
                    series: vec![series(
                        "deepest wear in the window",
                        conditions.iter().map(|o| o.max_depth_m() * 1e9).collect(),
                        2,
                        Stroke::Plain,
                    )],
                },
            ],
        };
        draw_figure(&dir.join("wear_study.png"), &figure).map_err(|e| miette!("{e}"))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args() -> WearStudyArgs {
        WearStudyArgs {
            model: "m.toml".into(),
            set: vec![],
            out: None,
            top_pressure: None,
            pressures: vec![],
            stop_time: None,
            setup: vec![],
            condition_set: vec![],
            misaligned: vec![],
            misaligned_stop_time: None,
            no_misaligned: false,
            outside: "hp.p".into(),
            inside: vec![],
            cycles_per_hour: DEFAULT_CYCLES_PER_HOUR,
            hours: 1.0,
            quiet: true,
            no_plots: true,
        }
    }

    #[test]
    fn templates_take_the_pressure_and_its_multiples() {
        assert_eq!(fill_template("supply.p={p}", 2e7).unwrap(), "supply.p=2e7");
        assert_eq!(
            fill_template("relief.p_crack={p*1.5}", 2e7).unwrap(),
            "relief.p_crack=3e7"
        );
        assert_eq!(
            fill_template("x=[{p}, {p*2}]", 1.0).unwrap(),
            "x=[1e0, 2e0]"
        );
        assert!(fill_template("x={p+1}", 1.0).unwrap_err().contains("{p*K}"));
        assert!(fill_template("x={p", 1.0).unwrap_err().contains("without"));
    }

    /// Table 3's five fractions of the top pressure, then the misaligned impact.
    #[test]
    fn the_cases_are_table_3s_conditions_and_the_misaligned_impact() {
        let cases = wear_cases(&args()).unwrap();
        assert_eq!(cases.len(), 6);
        let p: Vec<f64> = cases.iter().filter_map(|c| c.pressure_pa).collect();
        assert_eq!(p.len(), 5);
        for (p, f) in p.iter().zip(TABLE_3_FRACTIONS) {
            assert!((p - f * 300e5).abs() < 1e-6);
        }
        assert_eq!(cases[2].dir_name, "condition_3_267bar");
        assert!(cases[0].edits.contains(&"supply.p=2.07e7".to_string()));
        assert_eq!(cases[5].label, "misaligned");
        assert_eq!(cases[5].stop_time_s, DEFAULT_MISALIGNED_STOP_TIME_S);
        let mut a = args();
        a.pressures = vec![100e5, 200e5];
        a.no_misaligned = true;
        let cases = wear_cases(&a).unwrap();
        assert_eq!(cases.len(), 2);
        assert_eq!(cases[0].fraction, Some(0.5));
        a.pressures = vec![-1.0];
        assert!(wear_cases(&a).is_err());
    }

    /// REF-200's liner closes its 20 µm clearance at about 246 bar (the default top pressure's
    /// reasoning).
    #[test]
    fn lame_squeeze_of_the_ref200_liner() {
        let (a, b, e) = (0.034664653223954, 0.045, 2.1e11);
        let u = lame_bore_squeeze(246e5, a, b, e);
        assert!((u - 20e-6).abs() < 0.1e-6, "{u:e}");
    }
}

//! `percussim study gaps MODEL`: the sealing-gap study of Andersson (2022) Paper IV, Table 5 —
//! four runs of one coupled model whose sealing gaps are fitted from the deformed FE surfaces
//! and fed to the network (book: studies.md#sealing-gap-study):
//!
//! | case | the network's gaps | the structure |
//! |---|---|---|
//! | I   | constant, concentric: `h = h₀`, `e = 0` | as the model |
//! | II  | constant, fully eccentric: `h = h₀`, `e = h₀` | as the model |
//! | III | dynamic: fitted every network step | as the model (straight impact) |
//! | IV  | dynamic | misaligned impact: the `--misaligned` edits (default: the tool tilted 0.5°) |
//!
//! A gap is *fed* when a `[[coupling]] kind = "signal"` with `quantity = "gap_h"` or `"gap_e"`
//! and a `gap` drives a signal component whose output is connected to a component's input. For
//! cases I and II those connections are taken out of `[network] connections` and the fed
//! components' parameters `h` (kept as written: `h₀`) and `e` set; the structure still fits the
//! gaps, so `structure/gaps.csv` of every case shows the geometry.
//!
//! Per gap and case, over time: `h/h₀` (h₀ the fitted clearance at t = 0), `e/h` and the
//! normalised leakage `q/q₀ = (h/h₀)³·(1 + 1.5·(e/h)²)` — the flow at a given pressure drop
//! relative to the concentric gap's, Andersson (2022) Eq. 15 × Eq. 14 (book:
//! theory/sealing-gaps.md#eccentric-factor), the law `hydraulic.sealing_gap` and
//! `hydraulic.control_edge` use. Written to `gap_study.csv` (long format: one row per case, gap
//! and time), `gap_study.md` and `gap_study.json` (per case and gap: ranges and means), and
//! `plots/gaps_<gap>.png` (the three quantities of the four cases).

use std::path::{Path, PathBuf};

use miette::miette;
use percussim_core::model::{Model, ParamToml};
use percussim_core::results::write_json;

use crate::diagnostics::model_report;
use crate::plots::{draw_figure, Figure, Panel, Series, Stroke};

/// The misaligned impact of case IV when `--misaligned` is not given: the tool (the REF-200
/// models' part `tool`, Ø65 mm with its 16-gon's corner at x = −32.92 mm, its top face at the
/// impact point z = 0) tilted by 0.5° about y through that corner, so its top face stays at or
/// below z = 0 and the piston meets its edge first.
pub const DEFAULT_MISALIGNMENT: [&str; 2] = [
    "structure.part.tool.rotation_deg=[0.0, 0.5, 0.0]",
    "structure.part.tool.rotation_point_m=[-0.032923667674396, 0.0, 0.0]",
];

/// `percussim study gaps` arguments.
pub struct GapStudyArgs {
    /// The coupled model file.
    pub model: PathBuf,
    /// `--set` edits applied to every case.
    pub set: Vec<String>,
    /// Study folder (default `results/<model stem>-gap-study`).
    pub out: Option<PathBuf>,
    /// Stop time of every case [s].
    pub stop_time: Option<f64>,
    /// The cases to run (default all four).
    pub cases: Vec<GapCase>,
    /// `--set`-style edits that make case IV's misalignment (default [`DEFAULT_MISALIGNMENT`]).
    pub misaligned: Vec<String>,
    /// Print nothing but errors.
    pub quiet: bool,
    /// Do not draw the plots.
    pub no_plots: bool,
}

/// One case of the study (Andersson (2022) Paper IV, Table 5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum GapCase {
    /// I: constant concentric gaps.
    ConstantConcentric,
    /// II: constant, fully eccentric gaps (`e = h`).
    ConstantEccentric,
    /// III: dynamic gaps, straight impact.
    Dynamic,
    /// IV: dynamic gaps, misaligned impact.
    Misaligned,
}

impl GapCase {
    /// All four, in the table's order.
    pub const ALL: [GapCase; 4] = [
        GapCase::ConstantConcentric,
        GapCase::ConstantEccentric,
        GapCase::Dynamic,
        GapCase::Misaligned,
    ];

    /// Roman numeral of the seed's table.
    pub fn label(self) -> &'static str {
        match self {
            GapCase::ConstantConcentric => "I",
            GapCase::ConstantEccentric => "II",
            GapCase::Dynamic => "III",
            GapCase::Misaligned => "IV",
        }
    }

    /// The case's folder in the study folder.
    pub fn dir_name(self) -> &'static str {
        match self {
            GapCase::ConstantConcentric => "I_constant_concentric",
            GapCase::ConstantEccentric => "II_constant_eccentric",
            GapCase::Dynamic => "III_dynamic_straight",
            GapCase::Misaligned => "IV_dynamic_misaligned",
        }
    }

    /// A short legend text.
    pub fn legend(self) -> &'static str {
        match self {
            GapCase::ConstantConcentric => "I: constant, concentric",
            GapCase::ConstantEccentric => "II: constant, e = h",
            GapCase::Dynamic => "III: dynamic, straight impact",
            GapCase::Misaligned => "IV: dynamic, misaligned impact",
        }
    }

    /// One line saying what the case is.
    pub fn description(self) -> &'static str {
        match self {
            GapCase::ConstantConcentric => "constant concentric gaps (h = h0, e = 0)",
            GapCase::ConstantEccentric => "constant fully eccentric gaps (h = h0, e = h0)",
            GapCase::Dynamic => "dynamic gaps fitted from the FE surfaces, straight impact",
            GapCase::Misaligned => "dynamic gaps fitted from the FE surfaces, misaligned impact",
        }
    }
}

impl std::str::FromStr for GapCase {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        GapCase::ALL
            .into_iter()
            .find(|c| c.label().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| format!("`{s}` is no case of the gap study: I, II, III or IV"))
    }
}

/// A sealing gap of the structure that drives network components.
#[derive(Clone, Debug, PartialEq)]
pub struct FedGap {
    /// The `[[structure.gap]]` name.
    pub gap: String,
    /// The connections that carry its fitted values: (signal output, component input).
    pub connections: Vec<(String, String)>,
    /// The fed components (each once, in the model's order).
    pub components: Vec<String>,
    /// The clearance the fed components are given as `h` [m] (the first one's).
    pub h_constant_m: f64,
}

/// The model's `[network] connections` as port-name pairs.
fn connections(model: &Model) -> impl Iterator<Item = (&String, &String)> {
    model.file.network.connections.iter().map(|pair| {
        let [a, b] = &pair.get_ref().0;
        (a.get_ref(), b.get_ref())
    })
}

/// The fed gaps of `model` (module documentation), in the order of their couplings.
pub fn fed_gaps(model: &Model) -> Result<Vec<FedGap>, String> {
    let mut gaps: Vec<FedGap> = Vec::new();
    for c in &model.file.coupling {
        let quantity = c.quantity.as_ref().map(|q| q.get_ref().as_str());
        if c.kind.get_ref() != "signal" || !matches!(quantity, Some("gap_h" | "gap_e")) {
            continue;
        }
        let (Some(gap), Some(signal)) = (c.gap.as_ref(), c.component.as_ref()) else {
            continue;
        };
        let output = format!("{}.out", signal.get_ref());
        let fed: Vec<(String, String)> = connections(model)
            .filter_map(|(a, b)| {
                if *a == output {
                    Some((a.clone(), b.clone()))
                } else if *b == output {
                    Some((b.clone(), a.clone()))
                } else {
                    None
                }
            })
            .collect();
        if fed.is_empty() {
            continue;
        }
        let index = match gaps.iter().position(|g| g.gap == *gap.get_ref()) {
            Some(i) => i,
            None => {
                gaps.push(FedGap {
                    gap: gap.get_ref().clone(),
                    connections: Vec::new(),
                    components: Vec::new(),
                    h_constant_m: f64::NAN,
                });
                gaps.len() - 1
            }
        };
        let entry = &mut gaps[index];
        for (from, to) in fed {
            let component = to.split('.').next().unwrap_or_default().to_string();
            if !entry.components.contains(&component) {
                entry.components.push(component);
            }
            entry.connections.push((from, to));
        }
    }
    for g in &mut gaps {
        let h = g.components.iter().find_map(|name| {
            let c = model
                .file
                .component
                .iter()
                .find(|c| c.name.get_ref() == name)?;
            let (_, value) = c.parameters.iter().find(|(k, _)| k.get_ref() == "h")?;
            match value.get_ref() {
                ParamToml::Real(h) if *h > 0.0 => Some(*h),
                _ => None,
            }
        });
        g.h_constant_m = h.ok_or_else(|| {
            format!(
                "the components fed by gap '{}' ({}) give no clearance `h` in their parameters: \
                 cases I and II need it as the constant gap",
                g.gap,
                g.components.join(", ")
            )
        })?;
    }
    Ok(gaps)
}

/// TOML text of a string: a JSON string is a TOML basic string (the same escapes: `\"`, `\\`,
/// `\uXXXX`).
fn toml_string(s: &str) -> String {
    serde_json::Value::from(s).to_string()
}

/// The model of one case.
pub fn case_model(
    base: &Model,
    case: GapCase,
    fed: &[FedGap],
    misaligned: &[String],
) -> miette::Result<Model> {
    let mut model = base.clone();
    let set = |model: &mut Model, assignment: String| {
        model
            .set_parameter(&assignment)
            .map_err(|e| model_report(e).wrap_err(format!("gap study, case {}", case.label())))
    };
    match case {
        GapCase::ConstantConcentric | GapCase::ConstantEccentric => {
            let removed: Vec<&(String, String)> = fed.iter().flat_map(|g| &g.connections).collect();
            let kept: Vec<String> = connections(base)
                .filter_map(|(a, b)| {
                    let is_removed = removed
                        .iter()
                        .any(|(f, t)| (f == a && t == b) || (f == b && t == a));
                    (!is_removed).then(|| format!("[{}, {}]", toml_string(a), toml_string(b)))
                })
                .collect();
            set(
                &mut model,
                format!("network.connections=[{}]", kept.join(", ")),
            )?;
            for g in fed {
                let e = match case {
                    GapCase::ConstantEccentric => g.h_constant_m,
                    _ => 0.0,
                };
                for c in &g.components {
                    set(&mut model, format!("{c}.h={:e}", g.h_constant_m))?;
                    set(&mut model, format!("{c}.e={e:e}"))?;
                }
            }
        }
        GapCase::Dynamic => {}
        GapCase::Misaligned => {
            for m in misaligned {
                set(&mut model, m.clone())?;
            }
        }
    }
    Ok(model)
}

/// One gap's normalised quantities over time in one case.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GapSeries {
    /// The fitted clearance at t = 0, `h₀` [m].
    pub h0_m: f64,
    /// Times [s].
    pub time_s: Vec<f64>,
    /// Clearance the network used [m].
    pub h_m: Vec<f64>,
    /// Eccentricity the network used [m].
    pub e_m: Vec<f64>,
    /// `h/h₀`.
    pub h_over_h0: Vec<f64>,
    /// `e/h`, limited to [0, 1] as the components limit it.
    pub e_over_h: Vec<f64>,
    /// `(h/h₀)³·(1 + 1.5·(e/h)²)`.
    pub leakage_ratio: Vec<f64>,
}

/// Normalised leakage `q/q₀ = (h/h₀)³·(1 + 1.5·ε²)` at equal pressure drop (Andersson (2022)
/// Eq. 15 × Eq. 14).
pub fn leakage_ratio(h_over_h0: f64, eccentricity_ratio: f64) -> f64 {
    h_over_h0.powi(3) * (1.0 + 1.5 * eccentricity_ratio * eccentricity_ratio)
}

/// One gap's fitted `(time [s], h [m], e [m])` rows.
type Fitted = (Vec<f64>, Vec<f64>, Vec<f64>);

/// The most rows of a case's `gaps.csv` the study holds (a longer file is read evenly thinned).
const MAX_GAP_ROWS: usize = 200_000;

/// Reads `structure/gaps.csv` of a case (all numbers, time first, as the time series are):
/// per gap, the fitted `(time, h, e)`.
fn read_fitted(path: &Path, gaps: &[FedGap]) -> Result<Vec<Fitted>, String> {
    let (rec, _) = percussim_core::results::read_timeseries_csv_thinned(
        path,
        f64::NEG_INFINITY,
        MAX_GAP_ROWS,
    )?;
    let column = |name: &str| {
        rec.column_by_name(name)
            .ok_or_else(|| format!("{} has no column {name}", path.display()))
    };
    let time = column("time_s")?;
    if time.is_empty() {
        return Err(format!("{} has no rows", path.display()));
    }
    gaps.iter()
        .map(|g| {
            Ok((
                time.clone(),
                column(&format!("{}.h_m", g.gap))?,
                column(&format!("{}.e_m", g.gap))?,
            ))
        })
        .collect()
}

/// The series of every fed gap in one case from its `structure/gaps.csv`.
pub fn case_series(
    case: GapCase,
    case_dir: &Path,
    gaps: &[FedGap],
) -> Result<Vec<GapSeries>, String> {
    let fitted = read_fitted(&case_dir.join("structure").join("gaps.csv"), gaps)?;
    Ok(gaps
        .iter()
        .zip(fitted)
        .map(|(g, (time_s, h_fit, e_fit))| {
            let h0 = h_fit[0];
            let (h_m, e_m): (Vec<f64>, Vec<f64>) = match case {
                GapCase::ConstantConcentric => {
                    (vec![g.h_constant_m; time_s.len()], vec![0.0; time_s.len()])
                }
                GapCase::ConstantEccentric => (
                    vec![g.h_constant_m; time_s.len()],
                    vec![g.h_constant_m; time_s.len()],
                ),
                GapCase::Dynamic | GapCase::Misaligned => (h_fit, e_fit),
            };
            let h_over_h0: Vec<f64> = h_m.iter().map(|h| h / h0).collect();
            let e_over_h: Vec<f64> = h_m
                .iter()
                .zip(&e_m)
                .map(|(h, e)| {
                    if *h > 0.0 {
                        (e / h).clamp(0.0, 1.0)
                    } else {
                        f64::NAN
                    }
                })
                .collect();
            let leakage_ratio = h_over_h0
                .iter()
                .zip(&e_over_h)
                .map(|(r, eps)| leakage_ratio(*r, *eps))
                .collect();
            GapSeries {
                h0_m: h0,
                time_s,
                h_m,
                e_m,
                h_over_h0,
                e_over_h,
                leakage_ratio,
            }
        })
        .collect())
}

/// Range and mean of a series' finite values.
fn stats(v: &[f64]) -> (f64, f64, f64) {
    let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if finite.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let min = finite.iter().copied().fold(f64::INFINITY, f64::min);
    let max = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (min, max, finite.iter().sum::<f64>() / finite.len() as f64)
}

/// What one case gave.
struct CaseOutcome {
    case: GapCase,
    /// The gaps' series (empty when the case failed before writing gaps.csv).
    series: Vec<GapSeries>,
    /// Why the case did not complete.
    error: Option<String>,
    wall_time_s: f64,
}

/// Runs the study.
pub fn gap_study(args: GapStudyArgs) -> miette::Result<()> {
    let mut base = super::super::load_model(Some(&args.model))?;
    for s in &args.set {
        base.set_parameter(s).map_err(model_report)?;
    }
    if let Some(t) = args.stop_time {
        base.set_stop_time(t).map_err(model_report)?;
    }
    if base.file.structure.is_none() {
        return Err(miette!(
            "{}: the gap study needs a coupled model with a [structure] and sealing gaps fed to \
             the network (models/ref200-fsi.toml is one)",
            base.path
        ));
    }
    let fed = fed_gaps(&base).map_err(|e| miette!("{}: {e}", base.path))?;
    if fed.is_empty() {
        return Err(miette!(
            "{}: no sealing gap drives the network: the study needs a [[coupling]] kind = \
             \"signal\" with quantity = \"gap_h\" or \"gap_e\" and a gap, whose signal component \
             is connected to a component's input (h_in, e_in)",
            base.path
        ));
    }
    let misaligned: Vec<String> = if args.misaligned.is_empty() {
        DEFAULT_MISALIGNMENT.iter().map(|s| s.to_string()).collect()
    } else {
        args.misaligned.clone()
    };
    let mut cases = if args.cases.is_empty() {
        GapCase::ALL.to_vec()
    } else {
        args.cases.clone()
    };
    cases.sort();
    cases.dedup();
    // Every case's model is made (and its edits checked) before the first one runs.
    let models: Vec<(GapCase, Model)> = cases
        .iter()
        .map(|&c| Ok((c, case_model(&base, c, &fed, &misaligned)?)))
        .collect::<miette::Result<_>>()?;
    let registry = crate::plugins::registry(Some(&base))?;
    let out = super::study_folder(&args.model, args.out.as_deref(), "gap")?;
    let model_name = args.model.display().to_string();
    if !args.quiet {
        println!(
            "gap study of {model_name}: {} case(s), gaps {} → {}",
            models.len(),
            fed.iter()
                .map(|g| g.gap.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            out.display()
        );
    }
    let mut outcomes = Vec::new();
    for (case, model) in &models {
        if crate::interrupt::requested() {
            break;
        }
        let dir = out.join(case.dir_name());
        if !args.quiet {
            println!("case {}: {} …", case.label(), case.description());
        }
        let (mut error, wall_time_s) = super::run_case(
            model,
            &model_name,
            &registry,
            &dir,
            case.label(),
            args.quiet,
            !args.no_plots,
        );
        let series = match case_series(*case, &dir, &fed) {
            Ok(s) => s,
            Err(e) => {
                error.get_or_insert(e);
                Vec::new()
            }
        };
        if !args.quiet {
            match &error {
                None => println!("case {}: done in {wall_time_s:.1} s", case.label()),
                Some(e) => println!("case {}: {e}", case.label()),
            }
        }
        outcomes.push(CaseOutcome {
            case: *case,
            series,
            error,
            wall_time_s,
        });
    }
    write_outputs(&out, &model_name, &fed, &outcomes, !args.no_plots)?;
    if !args.quiet {
        print!("{}", summary_table(&fed, &outcomes));
        println!("study: {}", out.display());
    }
    super::study_result(
        "gap",
        outcomes.iter().filter_map(|o| {
            o.error
                .as_ref()
                .map(|e| (o.case.label().to_string(), e.clone()))
        }),
        &out,
    )
}

/// The markdown table of ranges per case and gap.
fn summary_table(fed: &[FedGap], outcomes: &[CaseOutcome]) -> String {
    let mut s = String::from(
        "| case | gap | h/h0 min | h/h0 max | e/h max | e/h at end | q/q0 mean | q/q0 max |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for o in outcomes {
        for (g, series) in fed.iter().zip(&o.series) {
            let (hmin, hmax, _) = stats(&series.h_over_h0);
            let (_, emax, _) = stats(&series.e_over_h);
            let eend = series.e_over_h.last().copied().unwrap_or(f64::NAN);
            let (_, qmax, qmean) = stats(&series.leakage_ratio);
            s += &format!(
                "| {} | {} | {hmin:.4} | {hmax:.4} | {emax:.4} | {eend:.4} | {qmean:.4} | {qmax:.4} |\n",
                o.case.label(),
                g.gap
            );
        }
        if o.series.is_empty() {
            s += &format!(
                "| {} | – | not run to its end | | | | | |\n",
                o.case.label()
            );
        }
    }
    s
}

fn write_outputs(
    out: &Path,
    model_name: &str,
    fed: &[FedGap],
    outcomes: &[CaseOutcome],
    plots: bool,
) -> miette::Result<()> {
    let io =
        |what: &Path, e: &dyn std::fmt::Display| miette!("cannot write {}: {e}", what.display());
    // gap_study.csv: one row per case, gap and time.
    let csv_path = out.join("gap_study.csv");
    let mut w = csv::Writer::from_path(&csv_path).map_err(|e| io(&csv_path, &e))?;
    w.write_record([
        "case",
        "gap",
        "time_s",
        "h_m",
        "e_m",
        "h_over_h0",
        "e_over_h",
        "leakage_ratio",
    ])
    .map_err(|e| io(&csv_path, &e))?;
    for o in outcomes {
        for (g, s) in fed.iter().zip(&o.series) {
            for i in 0..s.time_s.len() {
                let num = |v: f64| format!("{v:e}");
                w.write_record([
                    o.case.label().to_string(),
                    g.gap.clone(),
                    num(s.time_s[i]),
                    num(s.h_m[i]),
                    num(s.e_m[i]),
                    num(s.h_over_h0[i]),
                    num(s.e_over_h[i]),
                    num(s.leakage_ratio[i]),
                ])
                .map_err(|e| io(&csv_path, &e))?;
            }
        }
    }
    w.flush().map_err(|e| io(&csv_path, &e))?;

    // gap_study.md and gap_study.json.
    let mut md = format!(
        "# Sealing-gap study of {model_name}\n\n\
         Andersson (2022) Paper IV, Table 5: the network's gaps constant (I concentric, II fully \
         eccentric) or fitted from the deformed FE surfaces every network step (III straight, IV \
         misaligned impact). h0 is the fitted clearance at t = 0; q/q0 = (h/h0)^3·(1 + 1.5·(e/h)^2) \
         is the leakage at a given pressure drop relative to the concentric gap's.\n\n"
    );
    for o in outcomes {
        md += &format!(
            "- case {} ({}): {}, {:.1} s wall, folder `{}`\n",
            o.case.label(),
            o.case.description(),
            o.error.as_deref().unwrap_or("completed"),
            o.wall_time_s,
            o.case.dir_name()
        );
    }
    md += "\n";
    md += &summary_table(fed, outcomes);
    let md_path = out.join("gap_study.md");
    std::fs::write(&md_path, md).map_err(|e| io(&md_path, &e))?;
    let mut cases_json = serde_json::Map::new();
    for o in outcomes {
        let mut gaps_json = serde_json::Map::new();
        for (g, s) in fed.iter().zip(&o.series) {
            let (hmin, hmax, hmean) = stats(&s.h_over_h0);
            let (_, emax, emean) = stats(&s.e_over_h);
            let (qmin, qmax, qmean) = stats(&s.leakage_ratio);
            gaps_json.insert(
                g.gap.clone(),
                serde_json::json!({
                    "h0_m": s.h0_m,
                    "h_over_h0": { "min": hmin, "max": hmax, "mean": hmean },
                    "e_over_h": { "max": emax, "mean": emean, "end": s.e_over_h.last() },
                    "leakage_ratio": { "min": qmin, "max": qmax, "mean": qmean },
                    "feeds": g.components,
                }),
            );
        }
        cases_json.insert(
            o.case.label().into(),
            serde_json::json!({
                "description": o.case.description(),
                "folder": o.case.dir_name(),
                "status": if o.error.is_none() { "completed" } else { "failed" },
                "error": o.error,
                "wall_time_s": o.wall_time_s,
                "gaps": gaps_json,
            }),
        );
    }
    let json_path = out.join("gap_study.json");
    let json = serde_json::json!({ "model": model_name, "cases": cases_json });
    write_json(&json_path, &json).map_err(|e| io(&json_path, &e))?;

    if plots {
        let dir = out.join("plots");
        std::fs::create_dir_all(&dir).map_err(|e| io(&dir, &e))?;
        for (k, g) in fed.iter().enumerate() {
            // The legend once, in the top panel.
            let panel = |label: &str, legend: bool, pick: &dyn Fn(&GapSeries) -> &Vec<f64>| Panel {
                y_label: label.into(),
                series: outcomes
                    .iter()
                    .filter_map(|o| {
                        let s = o.series.get(k)?;
                        Some(Series {
                            label: if legend {
                                o.case.legend().to_string()
                            } else {
                                String::new()
                            },
                            x: s.time_s.iter().map(|t| t * 1e3).collect(),
                            y: pick(s).clone(),
                            color: o.case as usize,
                            stroke: Stroke::Plain,
                        })
                    })
                    .collect(),
            };
            let figure = Figure {
                title: format!(
                    "Sealing gap '{}' (feeds {})",
                    g.gap,
                    g.components.join(", ")
                ),
                x_label: "time t [ms]".into(),
                panels: vec![
                    panel("clearance h/h0 [-]", true, &|s| &s.h_over_h0),
                    panel("eccentricity e/h [-]", false, &|s| &s.e_over_h),
                    panel("leakage q/q0 [-]", false, &|s| &s.leakage_ratio),
                ],
            };
            let png = dir.join(format!("gaps_{}.png", g.gap));
            draw_figure(&png, &figure).map_err(|e| miette!("{e}"))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const MODEL: &str = include_str!("../../../../models/ref200-fsi.toml");

    fn model() -> Model {
        Model::parse(MODEL, "ref200-fsi.toml").unwrap()
    }

    /// The fed gaps of ref200-fsi: three, each with its connections and components, and the
    /// clearance the components are given.
    #[test]
    fn fsi_model_has_three_fed_gaps() {
        let fed = fed_gaps(&model()).unwrap();
        let names: Vec<&str> = fed.iter().map(|g| g.gap.as_str()).collect();
        assert_eq!(names, ["front", "land_b", "land_a"]);
        assert_eq!(fed[0].components, ["seal_b_tank"]);
        assert_eq!(fed[1].components, ["edge_bc", "edge_ct"]);
        assert_eq!(fed[2].components, ["seal_b_a"]);
        assert_eq!(fed[1].connections.len(), 4);
        assert!(fed.iter().all(|g| g.h_constant_m == 20e-6));
    }

    /// Cases I and II take the gap connections out and give the components constants; III is
    /// the model; IV adds the misalignment.
    #[test]
    fn case_models_differ_in_what_the_table_says() {
        let base = model();
        let fed = fed_gaps(&base).unwrap();
        let n = base.file.network.connections.len();
        let param = |m: &Model, c: &str, p: &str| {
            let entry = m
                .file
                .component
                .iter()
                .find(|e| e.name.get_ref() == c)
                .unwrap();
            match entry
                .parameters
                .iter()
                .find(|(k, _)| k.get_ref() == p)
                .unwrap()
                .1
                .get_ref()
            {
                ParamToml::Real(v) => *v,
                other => panic!("{other:?}"),
            }
        };
        let misaligned: Vec<String> = DEFAULT_MISALIGNMENT.iter().map(|s| s.to_string()).collect();
        let one = case_model(&base, GapCase::ConstantConcentric, &fed, &misaligned).unwrap();
        assert_eq!(one.file.network.connections.len(), n - 8);
        assert!(!one.source.contains("\"h_land_b.out\", \"edge_bc.h_in\""));
        assert_eq!(param(&one, "edge_ct", "e"), 0.0);
        assert_eq!(param(&one, "seal_b_a", "h"), 20e-6);
        let two = case_model(&base, GapCase::ConstantEccentric, &fed, &misaligned).unwrap();
        assert_eq!(param(&two, "seal_b_tank", "e"), 20e-6);
        let three = case_model(&base, GapCase::Dynamic, &fed, &misaligned).unwrap();
        assert_eq!(three.source, base.source);
        let four = case_model(&base, GapCase::Misaligned, &fed, &misaligned).unwrap();
        assert!(
            four.source.contains("rotation_deg = [0.0, 0.5, 0.0]"),
            "{}",
            four.source
        );
        // A misalignment naming a part the model lacks is refused with the case.
        let bad = vec!["structure.part.chisel.rotation_deg=[0.0, 1.0, 0.0]".to_string()];
        let err = case_model(&base, GapCase::Misaligned, &fed, &bad).unwrap_err();
        assert!(format!("{err:?}").contains("chisel"), "{err:?}");
    }

    /// The leakage law: concentric 1, fully eccentric 2.5, cubic in the clearance.
    #[test]
    fn leakage_ratio_follows_eq_15_times_eq_14() {
        assert_eq!(leakage_ratio(1.0, 0.0), 1.0);
        assert_eq!(leakage_ratio(1.0, 1.0), 2.5);
        assert!((leakage_ratio(1.3, 0.5) - 1.3f64.powi(3) * 1.375).abs() < 1e-15);
    }

    #[test]
    fn cases_parse_by_their_numerals() {
        assert_eq!("iv".parse::<GapCase>().unwrap(), GapCase::Misaligned);
        assert!("V"
            .parse::<GapCase>()
            .unwrap_err()
            .contains("I, II, III or IV"));
    }
}

//! `percussim plot DIR`: draws `DIR/plots/*.png` from `DIR/timeseries.csv` and `DIR/summary.json`.
//!
//! A hammer run (its `summary.json` holds the `analysis` table) gets the set of figures of Andersson (2022)
//! over the last impact cycles: piston position and velocity, spool position, the pressures p_A,
//! p_B, p_HP, p_C and the supply flow — pressures and flow raw (thin, light) and zero-phase
//! low-pass filtered (bold) at `analysis.filter_cutoff_hz` (500 Hz by default, as Andersson (2022) Section 4.3).
//! Any other run gets one figure, `timeseries.png`, with a panel per recorded column over the
//! whole run, in SI units. Only the rows drawn are read, thinned to evenly spaced ones when there
//! are more than a figure can show, so a file of any length is plotted in bounded memory.

use std::path::{Path, PathBuf};

use percussim_core::analysis::filter::zero_phase_low_pass;
use percussim_core::network::Recording;
use percussim_core::results::read_timeseries_csv_thinned;

use crate::plots::{draw_figure, Figure, Panel, Series, Stroke};

/// What a plot pass wrote and what it skipped.
#[derive(Debug, Default)]
pub struct PlotReport {
    /// PNG files written.
    pub files: Vec<PathBuf>,
    /// Plots skipped, and why.
    pub notes: Vec<String>,
}

/// Every file a plot pass may write into `plots/` (a re-run removes the ones it did not write).
pub const PLOT_FILES: &[&str] = &[
    "piston.png",
    "spool.png",
    "pressures.png",
    "supply_flow.png",
    "timeseries.png",
];

/// Without impacts, the plots show this much of the end of the run [s].
const TAIL_S: f64 = 0.15;
/// Impact intervals shown.
const CYCLES: usize = 3;
/// Rows a figure draws at most, per half: [`read_timeseries_csv_thinned`] keeps between this
/// many and twice as many (a figure is 1600 pixels wide; REF-200's last three cycles recorded
/// every step fit unthinned).
const MAX_PLOT_ROWS: usize = 200_000;
/// Panels of a generic (non-hammer) figure.
const MAX_GENERIC_PANELS: usize = 12;

/// `percussim plot DIR`.
pub fn plot(dir: &Path) -> miette::Result<()> {
    // Not while a run writes into the folder (a missing folder is reported below).
    let _lock = if dir.is_dir() {
        Some(crate::outdir::lock(dir)?)
    } else {
        None
    };
    let report = write_plots(dir).map_err(|e| miette::miette!("{e}"))?;
    for note in &report.notes {
        eprintln!("note: {note}");
    }
    for f in &report.files {
        println!("{}", f.display());
    }
    Ok(())
}

/// Reads a results folder and writes its plots into `dir/plots/`.
pub fn write_plots(dir: &Path) -> Result<PlotReport, String> {
    let summary_path = dir.join("summary.json");
    let text = std::fs::read_to_string(&summary_path).map_err(|e| {
        format!(
            "cannot read {}: {e} (is {} a results folder of `percussim run`?)",
            summary_path.display(),
            dir.display()
        )
    })?;
    let summary: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| format!("{} is not valid JSON: {e}", summary_path.display()))?;
    // Only the rows the figures show are read: a hammer run's last cycles (with a lead-in for
    // the zero-phase filter), or the whole run thinned to at most 2·MAX_PLOT_ROWS rows, so a
    // long run's file of any length is plotted in bounded memory.
    let hammer = summary.get("analysis").filter(|a| a.is_object());
    if !dir.join("timeseries.csv").exists() && dir.join("structure").is_dir() {
        // A structure-only run: its plots are the structure's, the ERP spectra and wear maps.
        let mut report = PlotReport::default();
        for (files, notes) in [radiation_plots(dir), wear_map_plots(dir)] {
            report.files.extend(files);
            report.notes.extend(notes);
        }
        return Ok(report);
    }
    let end_s = summary["end_time_s"].as_f64().filter(|t| t.is_finite());
    let from_s = match (hammer, end_s) {
        (Some(analysis), Some(end)) => {
            let (start, stop, _) = window(0.0, end, &impact_times(&summary));
            start - (0.25 * (stop - start)).max(5.0 / cutoff_hz(analysis))
        }
        _ => f64::NEG_INFINITY,
    };
    let (rec, stride) =
        read_timeseries_csv_thinned(&dir.join("timeseries.csv"), from_s, MAX_PLOT_ROWS)?;
    if rec.rows() < 2 {
        return Err(format!(
            "{} holds fewer than two rows: nothing to plot",
            dir.join("timeseries.csv").display()
        ));
    }
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots)
        .map_err(|e| format!("cannot create {}: {e}", plots.display()))?;
    let model = summary["model"].as_str().unwrap_or("model").to_string();
    let mut report = match hammer {
        Some(analysis) => hammer_plots(&plots, &model, &summary, analysis, &rec),
        None => generic_plots(&plots, &model, &rec),
    }?;
    if stride > 1 {
        report.notes.push(format!(
            "timeseries.csv is long: one row in {stride} of the part shown is drawn"
        ));
    }
    let (erp, notes) = radiation_plots(dir);
    report.files.extend(erp);
    report.notes.extend(notes);
    let (wear, notes) = wear_map_plots(dir);
    report.files.extend(wear);
    report.notes.extend(notes);
    // Plots of ours this pass did not draw are an earlier run's: they would mislead.
    for name in PLOT_FILES {
        let path = plots.join(name);
        if !report.files.contains(&path) && path.is_file() {
            std::fs::remove_file(&path)
                .map_err(|e| format!("cannot remove the stale {}: {e}", path.display()))?;
        }
    }
    Ok(report)
}

/// The low-pass cut-off of the filtered hammer signals: `analysis.filter_cutoff_hz`, 500 Hz by
/// default.
fn cutoff_hz(analysis: &serde_json::Value) -> f64 {
    analysis["filter_cutoff_hz"]
        .as_f64()
        .filter(|f| f.is_finite() && *f > 0.0)
        .unwrap_or(500.0)
}

/// The impact times of a hammer run's `summary.json`.
fn impact_times(summary: &serde_json::Value) -> Vec<f64> {
    summary["impacts"]
        .as_array()
        .map(|a| a.iter().filter_map(|i| i["time_s"].as_f64()).collect())
        .unwrap_or_default()
}

/// The time window shown: the last [`CYCLES`] impact intervals (with a small margin), or the last
/// [`TAIL_S`] seconds without enough impacts. Returns (start, end, description).
pub fn window(t_first: f64, t_last: f64, impacts: &[f64]) -> (f64, f64, String) {
    let n = impacts.len();
    if n >= 2 {
        let k = CYCLES.min(n - 1);
        let start = impacts[n - 1 - k];
        let end = impacts[n - 1];
        let margin = 0.08 * (end - start) / k as f64;
        let cycles = if k == 1 { "cycle" } else { "cycles" };
        return (
            (start - margin).max(t_first),
            (end + margin).min(t_last),
            format!("last {k} impact {cycles}"),
        );
    }
    let start = (t_last - TAIL_S).max(t_first);
    (
        start,
        t_last,
        format!("last {:.0} ms", (t_last - start) * 1e3),
    )
}

/// Columns of a recording, filtered on demand, cut to a window.
struct Columns<'a> {
    rec: &'a Recording,
    time: Vec<f64>,
    range: std::ops::Range<usize>,
    sample_rate_hz: f64,
}

impl<'a> Columns<'a> {
    fn new(rec: &'a Recording, start: f64, end: f64) -> Self {
        let time = rec.column(0);
        let i0 = time.partition_point(|&t| t < start);
        let i1 = time.partition_point(|&t| t <= end).max(i0);
        let n = time.len();
        let sample_rate_hz = (n - 1) as f64 / (time[n - 1] - time[0]).max(1e-300);
        Columns {
            rec,
            time,
            range: i0..i1,
            sample_rate_hz,
        }
    }

    fn t_ms(&self) -> Vec<f64> {
        self.time[self.range.clone()]
            .iter()
            .map(|t| t * 1e3)
            .collect()
    }

    /// Raw and (optionally) filtered values of a column, scaled, in the window.
    fn get(&self, name: &str, scale: f64, cutoff_hz: Option<f64>) -> Option<(Vec<f64>, Vec<f64>)> {
        let col = self.rec.column_by_name(name)?;
        let filtered = match cutoff_hz {
            Some(fc) => zero_phase_low_pass(&col, self.sample_rate_hz, fc),
            None => Vec::new(),
        };
        let cut = |v: &[f64]| -> Vec<f64> {
            v.get(self.range.clone())
                .unwrap_or(&[])
                .iter()
                .map(|x| x * scale)
                .collect()
        };
        Some((cut(&col), cut(&filtered)))
    }
}

/// One signal of the hammer plots.
struct Signal {
    /// Key in `summary.json`'s `analysis`.
    key: &'static str,
    /// Symbol on the axis.
    symbol: &'static str,
    unit: &'static str,
    scale: f64,
    /// Raw + filtered (true) or raw only.
    filtered: bool,
    color: usize,
}

const fn sig(
    key: &'static str,
    symbol: &'static str,
    unit: &'static str,
    scale: f64,
    filtered: bool,
    color: usize,
) -> Signal {
    Signal {
        key,
        symbol,
        unit,
        scale,
        filtered,
        color,
    }
}

/// The hammer figures: file, title, signals (one panel each).
fn hammer_figures() -> Vec<(&'static str, &'static str, Vec<Signal>)> {
    vec![
        (
            "piston.png",
            "piston",
            vec![
                sig("piston_position", "piston position x", "mm", 1e3, false, 0),
                sig("piston_velocity", "piston velocity v", "m/s", 1.0, false, 1),
            ],
        ),
        (
            "spool.png",
            "control valve",
            vec![sig(
                "spool_position",
                "spool position y",
                "mm",
                1e3,
                false,
                3,
            )],
        ),
        (
            "pressures.png",
            "pressures",
            vec![
                sig("pressure_a", "p_A", "bar", 1e-5, true, 0),
                sig("pressure_b", "p_B", "bar", 1e-5, true, 1),
                sig("hp_pressure", "p_HP", "bar", 1e-5, true, 2),
                sig("pressure_c", "p_C", "bar", 1e-5, true, 3),
            ],
        ),
        (
            "supply_flow.png",
            "supply flow",
            vec![sig("supply_flow", "supply flow Q", "l/min", 6e4, true, 4)],
        ),
    ]
}

fn hammer_plots(
    plots: &Path,
    model: &str,
    summary: &serde_json::Value,
    analysis: &serde_json::Value,
    rec: &Recording,
) -> Result<PlotReport, String> {
    let mut report = PlotReport::default();
    let cutoff = cutoff_hz(analysis);
    let impacts = impact_times(summary);
    let time = rec.column(0);
    let (start, end, what) = window(time[0], time[time.len() - 1], &impacts);
    let cols = Columns::new(rec, start, end);
    let t = cols.t_ms();
    for (file, title, signals) in hammer_figures() {
        let mut panels = Vec::new();
        for s in signals {
            let Some(name) = analysis[s.key].as_str() else {
                report.notes.push(format!(
                    "{file}: no `{}` in summary.json's analysis, {} not plotted",
                    s.key, s.symbol
                ));
                continue;
            };
            let Some((raw, filtered)) = cols.get(name, s.scale, s.filtered.then_some(cutoff))
            else {
                report.notes.push(format!(
                    "{file}: `{name}` is not in timeseries.csv (add it to [record]), {} not plotted",
                    s.symbol
                ));
                continue;
            };
            let series = if s.filtered {
                vec![
                    Series {
                        label: format!("{} raw ({name})", s.symbol),
                        x: t.clone(),
                        y: raw,
                        color: s.color,
                        stroke: Stroke::Raw,
                    },
                    Series {
                        label: format!("{} {cutoff:.0} Hz low-pass, zero-phase", s.symbol),
                        x: t.clone(),
                        y: filtered,
                        color: s.color,
                        stroke: Stroke::Filtered,
                    },
                ]
            } else {
                vec![Series {
                    label: String::new(),
                    x: t.clone(),
                    y: raw,
                    color: s.color,
                    stroke: Stroke::Plain,
                }]
            };
            panels.push(Panel {
                y_label: format!("{} [{}]", s.symbol, s.unit),
                series,
            });
        }
        if panels.is_empty() {
            continue;
        }
        let path = plots.join(file);
        draw_figure(
            &path,
            &Figure {
                title: format!(
                    "{model}: {title}, {what} (t = {:.1} – {:.1} ms)",
                    start * 1e3,
                    end * 1e3
                ),
                x_label: "time t [ms]".into(),
                panels,
            },
        )?;
        report.files.push(path);
    }
    Ok(report)
}

fn generic_plots(plots: &Path, model: &str, rec: &Recording) -> Result<PlotReport, String> {
    let mut report = PlotReport::default();
    let time = rec.column(0);
    let cols = Columns::new(rec, time[0], time[time.len() - 1]);
    let t = cols.t_ms();
    let names: Vec<&String> = rec.names.iter().skip(1).collect();
    if names.is_empty() {
        report
            .notes
            .push("timeseries.csv records no variable: no plot".into());
        return Ok(report);
    }
    if names.len() > MAX_GENERIC_PANELS {
        report.notes.push(format!(
            "timeseries.png shows the first {MAX_GENERIC_PANELS} of {} recorded variables",
            names.len()
        ));
    }
    let panels = names
        .iter()
        .take(MAX_GENERIC_PANELS)
        .enumerate()
        .filter_map(|(i, name)| {
            let (y, _) = cols.get(name, 1.0, None)?;
            Some(Panel {
                y_label: format!("{name} [SI]"),
                series: vec![Series {
                    label: String::new(),
                    x: t.clone(),
                    y,
                    color: i,
                    stroke: Stroke::Plain,
                }],
            })
        })
        .collect();
    let path = plots.join("timeseries.png");
    draw_figure(
        &path,
        &Figure {
            title: format!("{model}: recorded variables"),
            x_label: "time t [ms]".into(),
            panels,
        },
    )?;
    report.files.push(path);
    Ok(report)
}

/// The `<name>` of every `structure/<prefix><name><suffix>` of a results folder.
fn structure_file_names(dir: &Path, prefix: &str, suffix: &str) -> Vec<String> {
    std::fs::read_dir(dir.join("structure"))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.strip_prefix(prefix)?
                .strip_suffix(suffix)
                .map(String::from)
        })
        .collect()
}

/// Removes the plots in `plots` that `ours` names and this pass did not draw (an earlier run's:
/// they would mislead).
fn remove_stale_plots(plots: &Path, drawn: &[std::path::PathBuf], ours: fn(&str) -> bool) {
    for entry in std::fs::read_dir(plots).into_iter().flatten().flatten() {
        let path = entry.path();
        if ours(&entry.file_name().to_string_lossy()) && !drawn.contains(&path) {
            let _ = std::fs::remove_file(&path);
        }
    }
}

/// Draws `plots/erp_<name>.png` — the band levels of `structure/erp_<name>_bands.csv`, the ERP
/// spectrum of each `"radiation"` history — and removes earlier ones this run did not write.
/// Returns the files drawn and notes on the ones that could not be.
pub fn radiation_plots(dir: &Path) -> (Vec<std::path::PathBuf>, Vec<String>) {
    let (mut files, mut notes) = (Vec::new(), Vec::new());
    let plots = dir.join("plots");
    let names = structure_file_names(dir, "erp_", "_bands.csv");
    for name in names {
        let csv = dir.join("structure").join(format!("erp_{name}_bands.csv"));
        let bands = match read_band_levels(&csv) {
            Ok(b) => b,
            Err(e) => {
                notes.push(e);
                continue;
            }
        };
        if let Err(e) = std::fs::create_dir_all(&plots) {
            notes.push(format!("cannot create {}: {e}", plots.display()));
            break;
        }
        let png = plots.join(format!("erp_{name}.png"));
        let title = format!("Equivalent radiated power of {name}, one-third-octave bands");
        match crate::plots::draw_band_levels(&png, &title, "ERP level [dB re 1 pW]", &bands) {
            Ok(()) => files.push(png),
            Err(e) => notes.push(e),
        }
    }
    remove_stale_plots(&plots, &files, crate::outdir::is_radiation_plot);
    (files, notes)
}

/// Draws `plots/wear_map_<contact>.png` (and `wear_map_<contact>_b.png` for a two-way
/// contact's second side) — the wear depth of `structure/wear_map_<contact>.csv` over the
/// unrolled surface, angle × axial position — for every worn surface, and removes earlier ones
/// this run did not write. Returns the files drawn and notes on the ones that could not be.
pub fn wear_map_plots(dir: &Path) -> (Vec<std::path::PathBuf>, Vec<String>) {
    let (mut files, mut notes) = (Vec::new(), Vec::new());
    let plots = dir.join("plots");
    let names = structure_file_names(dir, "wear_map_", ".csv");
    for name in names {
        let csv = dir.join("structure").join(format!("wear_map_{name}.csv"));
        let sides = match read_wear_map(&csv) {
            Ok(s) => s,
            Err(e) => {
                notes.push(e);
                continue;
            }
        };
        for (side, points) in sides {
            if !points.iter().any(|p| p.2 > 0.0) {
                continue; // nothing worn: a blank map says less than the summary
            }
            if let Err(e) = std::fs::create_dir_all(&plots) {
                notes.push(format!("cannot create {}: {e}", plots.display()));
                return (files, notes);
            }
            let file = match side.as_str() {
                "a" => format!("wear_map_{name}.png"),
                s => format!("wear_map_{name}_{s}.png"),
            };
            let png = plots.join(file);
            let distinct = |k: usize| {
                let mut v: Vec<i64> = points
                    .iter()
                    .map(|p| ((if k == 0 { p.0 } else { p.1 }) * 1e6).round() as i64)
                    .collect();
                v.sort_unstable();
                v.dedup();
                v
            };
            let n_angle = distinct(0).len().max(1);
            let z = distinct(1);
            let dz = if z.len() > 1 {
                (z[z.len() - 1] - z[0]) as f64 * 1e-6 / (z.len() - 1) as f64
            } else {
                1.0
            };
            let title = format!(
                "Wear depth of contact {name} (surface {side}), unrolled (max {:.3e} m)",
                points.iter().map(|p| p.2).fold(0.0, f64::max)
            );
            let map = crate::plots::HeatMap {
                title: &title,
                x_label: "angle about the axis [°]",
                y_label: "axial position z [mm]",
                value_label: "wear depth [m]",
                points: &points,
                cell: (360.0 / n_angle as f64, dz),
            };
            match crate::plots::draw_heat_map(&png, &map) {
                Ok(()) => files.push(png),
                Err(e) => notes.push(e),
            }
        }
    }
    remove_stale_plots(&plots, &files, crate::outdir::is_wear_map_plot);
    (files, notes)
}

/// One side of a wear map: its label and `(angle [°], z [mm], wear depth [m])` per node.
type WearMapSide = (String, Vec<(f64, f64, f64)>);

/// Per side of a `wear_map_<contact>.csv`: `(angle [°], z [mm], wear depth [m])` per node.
fn read_wear_map(path: &Path) -> Result<Vec<WearMapSide>, String> {
    let mut reader =
        csv::Reader::from_path(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let headers = reader
        .headers()
        .map_err(|e| format!("{}: {e}", path.display()))?
        .clone();
    let col = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("{} has no column {name}", path.display()))
    };
    let (side, z, angle, depth) = (
        col("side")?,
        col("z_m")?,
        col("angle_deg")?,
        col("wear_depth_m")?,
    );
    let mut sides: Vec<WearMapSide> = Vec::new();
    for (line, record) in reader.records().enumerate() {
        let record = record.map_err(|e| format!("{}: {e}", path.display()))?;
        let num = |i: usize| -> Result<f64, String> {
            record
                .get(i)
                .and_then(|v| v.trim().parse::<f64>().ok())
                .ok_or_else(|| format!("{} row {}: not a number", path.display(), line + 2))
        };
        let s = record.get(side).unwrap_or("a").to_string();
        let point = (num(angle)?, num(z)? * 1e3, num(depth)?);
        match sides.iter_mut().find(|(n, _)| *n == s) {
            Some((_, v)) => v.push(point),
            None => sides.push((s, vec![point])),
        }
    }
    Ok(sides)
}

/// (band centre [Hz], ERP level [dB]) per row of an `erp_<name>_bands.csv`.
fn read_band_levels(path: &Path) -> Result<Vec<(f64, f64)>, String> {
    let mut reader =
        csv::Reader::from_path(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut bands = Vec::new();
    for (i, row) in reader.records().enumerate() {
        let row = row.map_err(|e| format!("{}: {e}", path.display()))?;
        let number = |k: usize| row.get(k).and_then(|v| v.trim().parse::<f64>().ok());
        match (number(0), number(4)) {
            (Some(f), Some(level)) => bands.push((f, level)),
            _ => {
                return Err(format!(
                    "{}:{}: expected a band centre and a level",
                    path.display(),
                    i + 2
                ))
            }
        }
    }
    Ok(bands)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plot_files_lists_every_figure() {
        for (file, _, _) in hammer_figures() {
            assert!(PLOT_FILES.contains(&file), "{file}");
        }
        assert_eq!(PLOT_FILES.len(), hammer_figures().len() + 1);
    }

    #[test]
    fn window_takes_the_last_three_intervals_or_the_tail() {
        let impacts = [0.10, 0.15, 0.20, 0.25, 0.30];
        let (a, b, what) = window(0.0, 0.4, &impacts);
        assert!((a - (0.15 - 0.004)).abs() < 1e-12 && (b - 0.304).abs() < 1e-12);
        assert_eq!(what, "last 3 impact cycles");
        let (a, b, what) = window(0.0, 0.4, &[0.2, 0.25]);
        assert!(a < 0.2 && b > 0.25);
        assert_eq!(what, "last 1 impact cycle");
        let (a, b, _) = window(0.0, 0.4, &[0.3]);
        assert!((a - 0.25).abs() < 1e-12 && b == 0.4);
        let (a, b, what) = window(0.0, 0.05, &[]);
        assert_eq!((a, b), (0.0, 0.05));
        assert_eq!(what, "last 50 ms");
    }
}

//! PNG plots (plotters, bitmap backend) with a bundled font, so no system fonts are needed.
//!
//! Two kinds of figure: stacked time-series panels sharing a time axis ([`Figure`]), and grouped
//! bars ([`BarChart`], the normalised powers of a parameter study as Andersson (2022), Fig. 24).

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

/// DejaVu Sans, bundled (see `cli/assets/LICENSE-DejaVu.txt`).
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
/// The family name the bundled font is registered under.
const FAMILY: &str = "sans-serif";

/// Registers the bundled font once per process.
fn ensure_font() -> Result<(), String> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    if *REGISTERED.get_or_init(|| register_font(FAMILY, FontStyle::Normal, FONT).is_ok()) {
        Ok(())
    } else {
        Err("the bundled font (cli/assets/DejaVuSans.ttf) is not a valid font".into())
    }
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stroke {
    /// A plain line of medium weight.
    Plain,
    /// Raw signal under a filtered one: thin and light.
    Raw,
    /// Filtered signal over the raw one: bold.
    Filtered,
}

/// One line of a panel.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text (empty: no legend entry).
    pub label: String,
    /// x values (time [ms]).
    pub x: Vec<f64>,
    /// y values, in the panel's unit.
    pub y: Vec<f64>,
    /// Colour index into the palette.
    pub color: usize,
    /// Line weight and lightness.
    pub stroke: Stroke,
}

/// One panel of a figure: a y axis and its lines.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Y axis description with unit, e.g. `p_A [bar]`.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
}

/// A figure of stacked panels sharing the x axis.
#[derive(Clone, Debug)]
pub struct Figure {
    /// Title over all panels.
    pub title: String,
    /// X axis description with unit (drawn on every panel).
    pub x_label: String,
    /// Panels, top to bottom.
    pub panels: Vec<Panel>,
}

/// Tableau-like palette, readable on white.
const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Finite min and max of some slices, padded for a readable axis.
fn padded_range<'a>(values: impl Iterator<Item = &'a f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-12 * lo.abs().max(hi.abs()) || span == 0.0 {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - pad, hi + pad);
    }
    (lo - 0.06 * span, hi + 0.06 * span)
}

/// At most about `2·buckets` points: the first, the min and max of each bucket (in x order) and
/// the last, so spikes survive and thick lines are not drawn from thousands of tiny segments.
fn decimate(x: &[f64], y: &[f64], buckets: usize) -> Vec<(f64, f64)> {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(x, y)| (*x, *y))
        .collect();
    if pts.len() <= 2 * buckets.max(1) {
        return pts;
    }
    let per = pts.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    for chunk in pts.chunks(per) {
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = i;
            }
            if p.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    if let (Some(first), Some(last)) = (pts.first(), pts.last()) {
        out.insert(0, *first);
        out.push(*last);
    }
    out
}

/// A tick label with the decimals a "nice" step (1, 2, 5 × 10^k) of about `span / n` needs
/// (`240`, `1.5`, `0.004`).
fn tick(v: f64, span: f64, n: usize) -> String {
    let raw = span / n.max(1) as f64;
    let decimals = if raw.is_finite() && raw > 0.0 {
        let mag = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0]
            .into_iter()
            .map(|k| k * mag)
            .find(|s| *s >= raw * 0.999)
            .unwrap_or(10.0 * mag);
        (-step.log10().floor()).max(0.0) as usize
    } else {
        0
    };
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

fn plot_err(path: &Path, e: impl std::fmt::Display) -> String {
    format!("cannot draw {}: {e}", path.display())
}

/// Draws into a temporary PNG beside `path` and renames it to `path` once complete: a reader
/// never sees half a picture, and a picture that fails leaves the old one.
fn draw_atomically(
    path: &Path,
    draw: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), String> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    // The extension stays: the bitmap backend picks the format by it.
    let tmp = tempfile::Builder::new()
        .prefix(percussim_core::results::TEMP_PREFIX)
        .suffix(".png")
        .tempfile_in(dir)
        .map_err(|e| plot_err(path, e))?;
    draw(tmp.path())?;
    tmp.persist(path).map_err(|e| plot_err(path, e.error))?;
    Ok(())
}

/// Draws a figure of stacked panels into a PNG (atomically: a temporary file renamed into place).
pub fn draw_figure(path: &Path, fig: &Figure) -> Result<(), String> {
    ensure_font()?;
    draw_atomically(path, |tmp| draw_figure_into(tmp, path, fig))
}

/// [`draw_figure`] into the file `tmp`; errors name `path`.
fn draw_figure_into(tmp: &Path, path: &Path, fig: &Figure) -> Result<(), String> {
    let n = fig.panels.len().max(1);
    let height = (60 + 260 * n).max(480) as u32;
    let root = BitMapBackend::new(tmp, (1200, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let root = root
        .titled(&fig.title, (FAMILY, 26).into_font())
        .map_err(|e| plot_err(path, e))?;
    let areas = root.split_evenly((n, 1));
    for (i, (panel, area)) in fig.panels.iter().zip(areas.iter()).enumerate() {
        // The time axis is described under the bottom panel only.
        let x_label = if i + 1 == n { fig.x_label.as_str() } else { "" };
        draw_panel(area, panel, x_label).map_err(|e| plot_err(path, e))?;
    }
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}

fn draw_panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    panel: &Panel,
    x_label: &str,
) -> Result<(), Box<dyn std::error::Error>> {
    let (x0, x1) = {
        let (lo, hi) = panel
            .series
            .iter()
            .flat_map(|s| s.x.iter())
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        if lo.is_finite() && hi > lo {
            (lo, hi)
        } else {
            (0.0, 1.0)
        }
    };
    let (y0, mut y1) = padded_range(panel.series.iter().flat_map(|s| s.y.iter()));
    let legend = panel.series.iter().any(|s| !s.label.is_empty());
    if legend {
        // Head room so the legend (upper right) does not hide the data.
        y1 += 0.35 * (y1 - y0);
    }
    let mut chart = ChartBuilder::on(area)
        .margin_left(10)
        .margin_right(25)
        .margin_top(8)
        .margin_bottom(4)
        .x_label_area_size(if x_label.is_empty() { 28 } else { 48 })
        .y_label_area_size(85)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(panel.y_label.as_str())
        .label_style((FAMILY, 16))
        .axis_desc_style((FAMILY, 18))
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(210, 210, 210))
        .x_labels(12)
        .y_labels(6)
        .x_label_formatter(&|v| tick(*v, x1 - x0, 12))
        .y_label_formatter(&|v| tick(*v, y1 - y0, 6))
        .draw()?;
    for s in &panel.series {
        let c = color(s.color);
        let (line_color, width) = match s.stroke {
            Stroke::Plain => (c.to_rgba(), 2),
            Stroke::Raw => (c.mix(0.35), 1),
            Stroke::Filtered => (c.to_rgba(), 3),
        };
        let points = decimate(&s.x, &s.y, 1200);
        // A line `width` pixels wide as width-1 lines shifted by whole pixels: plotters' own
        // thick polylines leave gaps and ragged joints where steep and flat segments meet.
        let offsets: &[(f64, f64)] = match width {
            1 => &[(0.0, 0.0)],
            2 => &[(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)],
            _ => &[(0.0, 0.0), (-1.0, 0.0), (1.0, 0.0), (0.0, -1.0), (0.0, 1.0)],
        };
        let (w_px, h_px) = chart.plotting_area().dim_in_pixel();
        let (dx, dy) = (
            (x1 - x0) / w_px.max(1) as f64,
            (y1 - y0) / h_px.max(1) as f64,
        );
        for (k, (ox, oy)) in offsets.iter().enumerate() {
            let shifted = points.iter().map(|(x, y)| (x + ox * dx, y + oy * dy));
            let drawn = chart.draw_series(LineSeries::new(shifted, line_color.stroke_width(1)))?;
            if k == 0 && !s.label.is_empty() {
                let legend_style = line_color.stroke_width(width);
                drawn.label(s.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 22, y)], legend_style)
                });
            }
        }
    }
    if legend {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font((FAMILY, 16))
            .draw()?;
    }
    Ok(())
}

/// Grouped bars: one group per category, one bar per series.
#[derive(Clone, Debug)]
pub struct BarChart {
    /// Title.
    pub title: String,
    /// Y axis description.
    pub y_label: String,
    /// Category labels (lines separated by `\n`), one per group.
    pub categories: Vec<String>,
    /// (legend text, one value per category; `None` draws no bar).
    pub series: Vec<(String, Vec<Option<f64>>)>,
}

/// Draws grouped bars into a PNG, each bar labelled with its value (atomically).
pub fn draw_bars(path: &Path, chart_spec: &BarChart) -> Result<(), String> {
    ensure_font()?;
    draw_atomically(path, |tmp| {
        draw_bars_inner(tmp, chart_spec).map_err(|e| plot_err(path, e))
    })
}

fn draw_bars_inner(path: &Path, spec: &BarChart) -> Result<(), Box<dyn std::error::Error>> {
    let n = spec.categories.len().max(1);
    let lines = spec
        .categories
        .iter()
        .map(|c| c.lines().count())
        .max()
        .unwrap_or(1)
        .max(1);
    let width = (260 + 190 * n as u32).max(800);
    let label_area = 30 + 20 * lines as u32;
    let root = BitMapBackend::new(path, (width, 560 + label_area)).into_drawing_area();
    root.fill(&WHITE)?;
    let y_max = spec
        .series
        .iter()
        .flat_map(|(_, v)| v.iter().flatten())
        .filter(|v| v.is_finite())
        .fold(1.0_f64, |m, &v| m.max(v))
        * 1.18;
    let mut chart = ChartBuilder::on(&root)
        .caption(&spec.title, (FAMILY, 24))
        .margin(15)
        .x_label_area_size(label_area)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..n as f64, 0.0..y_max)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .y_desc(spec.y_label.as_str())
        .label_style((FAMILY, 15))
        .axis_desc_style((FAMILY, 17))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(205, 205, 205))
        .draw()?;
    let k = spec.series.len().max(1) as f64;
    let group = 0.72; // share of a category's width the bars take
    let bar = group / k;
    for (j, (label, values)) in spec.series.iter().enumerate() {
        let c = color(j);
        let rects: Vec<_> = values
            .iter()
            .enumerate()
            .filter_map(|(i, v)| v.filter(|v| v.is_finite()).map(|v| (i, v)))
            .map(|(i, v)| {
                let x = i as f64 + (1.0 - group) / 2.0 + j as f64 * bar;
                Rectangle::new([(x, 0.0), (x + bar * 0.92, v)], c.filled())
            })
            .collect();
        chart
            .draw_series(rects)?
            .label(label.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], c.filled()));
        let texts: Vec<_> = values
            .iter()
            .enumerate()
            .filter_map(|(i, v)| v.filter(|v| v.is_finite()).map(|v| (i, v)))
            .map(|(i, v)| {
                let x = i as f64 + (1.0 - group) / 2.0 + (j as f64 + 0.46) * bar;
                Text::new(
                    format!("{v:.2}"),
                    (x, v + 0.012 * y_max),
                    (FAMILY, 15).into_font().color(&BLACK).pos(
                        plotters::style::text_anchor::Pos::new(
                            plotters::style::text_anchor::HPos::Center,
                            plotters::style::text_anchor::VPos::Bottom,
                        ),
                    ),
                )
            })
            .collect();
        chart.draw_series(texts)?;
    }
    // Category labels under the axis, centred on each group (drawn on the root area in pixels).
    for (i, cat) in spec.categories.iter().enumerate() {
        let (px, py) = chart.backend_coord(&(i as f64 + 0.5, 0.0));
        for (l, line) in cat.lines().enumerate() {
            root.draw(&Text::new(
                line.to_string(),
                (px, py + 10 + 20 * l as i32),
                (FAMILY, if l == 0 { 16 } else { 14 })
                    .into_font()
                    .color(&BLACK)
                    .pos(plotters::style::text_anchor::Pos::new(
                        plotters::style::text_anchor::HPos::Center,
                        plotters::style::text_anchor::VPos::Top,
                    )),
            ))?;
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .label_font((FAMILY, 15))
        .draw()?;
    root.present()?;
    Ok(())
}

/// Draws a band spectrum — one level [dB] per band centre frequency [Hz], on a logarithmic
/// frequency axis — into a PNG (atomically): the ERP of a `"radiation"` history.
pub fn draw_band_levels(
    path: &Path,
    title: &str,
    y_label: &str,
    bands: &[(f64, f64)],
) -> Result<(), String> {
    ensure_font()?;
    draw_atomically(path, |tmp| {
        draw_band_levels_inner(tmp, title, y_label, bands).map_err(|e| plot_err(path, e))
    })
}

fn draw_band_levels_inner(
    path: &Path,
    title: &str,
    y_label: &str,
    bands: &[(f64, f64)],
) -> Result<(), Box<dyn std::error::Error>> {
    let finite: Vec<(f64, f64)> = bands
        .iter()
        .copied()
        .filter(|(f, l)| f.is_finite() && *f > 0.0 && l.is_finite())
        .collect();
    let f_lo = bands.iter().map(|b| b.0).fold(f64::INFINITY, f64::min) / 1.3;
    let f_hi = bands.iter().map(|b| b.0).fold(0.0, f64::max) * 1.3;
    let (mut lo, mut hi) = padded_range(finite.iter().map(|(_, l)| l));
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        (lo, hi) = (lo - 10.0, hi + 10.0);
    }
    let root = BitMapBackend::new(path, (1000, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FAMILY, 24))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((f_lo.max(1e-3)..f_hi.max(1.0)).log_scale(), lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("one-third-octave band centre frequency [Hz]")
        .y_desc(y_label)
        .x_label_formatter(&|f| format!("{f:.0}"))
        .label_style((FAMILY, 15))
        .axis_desc_style((FAMILY, 17))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(205, 205, 205))
        .draw()?;
    let c = color(0);
    chart.draw_series(LineSeries::new(finite.iter().copied(), c.stroke_width(2)))?;
    chart.draw_series(
        finite
            .iter()
            .map(|&(f, l)| Circle::new((f, l), 4, c.filled())),
    )?;
    root.present()?;
    Ok(())
}

/// A map of values at scattered points of a plane (an unrolled surface): each point a cell of
/// `cell` (width, height) in data units, coloured from white (0) through the viridis scale to the
/// largest value; the colour scale is drawn beside the map.
pub struct HeatMap<'a> {
    /// Title.
    pub title: &'a str,
    /// x axis description with unit.
    pub x_label: &'a str,
    /// y axis description with unit.
    pub y_label: &'a str,
    /// The value's description with unit (the colour bar).
    pub value_label: &'a str,
    /// `(x, y, value)`.
    pub points: &'a [(f64, f64, f64)],
    /// Cell size (width, height) in data units.
    pub cell: (f64, f64),
}

/// Draws a [`HeatMap`] into a PNG (atomically).
pub fn draw_heat_map(path: &Path, map: &HeatMap<'_>) -> Result<(), String> {
    ensure_font()?;
    draw_atomically(path, |tmp| {
        draw_heat_map_inner(tmp, map).map_err(|e| plot_err(path, e))
    })
}

/// White for 0, then the viridis scale (linear between five of its colours, #440154 #3b528b
/// #21918c #5ec962 #fde725) from its dark end to `t = 1`.
fn heat_colour(t: f64) -> RGBColor {
    const STOPS: [[f64; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    if t.is_nan() || t <= 0.0 {
        return RGBColor(255, 255, 255);
    }
    let x = t.min(1.0) * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let c = |k: usize| (STOPS[i][k] + f * (STOPS[i + 1][k] - STOPS[i][k])).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

fn draw_heat_map_inner(path: &Path, map: &HeatMap<'_>) -> Result<(), Box<dyn std::error::Error>> {
    let finite: Vec<(f64, f64, f64)> = map
        .points
        .iter()
        .copied()
        .filter(|(x, y, v)| x.is_finite() && y.is_finite() && v.is_finite())
        .collect();
    let (dx, dy) = (map.cell.0.abs().max(1e-12), map.cell.1.abs().max(1e-12));
    let x_lo = finite.iter().map(|p| p.0).fold(f64::INFINITY, f64::min) - 0.5 * dx;
    let x_hi = finite.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max) + 0.5 * dx;
    let y_lo = finite.iter().map(|p| p.1).fold(f64::INFINITY, f64::min) - 0.5 * dy;
    let y_hi = finite.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max) + 0.5 * dy;
    if !(x_hi > x_lo && y_hi > y_lo) {
        return Err("no points to draw".into());
    }
    let v_max = finite.iter().map(|p| p.2).fold(0.0, f64::max);
    let root = BitMapBackend::new(path, (1100, 640)).into_drawing_area();
    root.fill(&WHITE)?;
    let (main, bar) = root.split_horizontally(960);
    let mut chart = ChartBuilder::on(&main)
        .caption(map.title, (FAMILY, 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(map.x_label)
        .y_desc(map.y_label)
        .label_style((FAMILY, 15))
        .axis_desc_style((FAMILY, 17))
        .draw()?;
    chart.draw_series(finite.iter().map(|&(x, y, v)| {
        let t = if v_max > 0.0 { v / v_max } else { 0.0 };
        Rectangle::new(
            [(x - 0.5 * dx, y - 0.5 * dy), (x + 0.5 * dx, y + 0.5 * dy)],
            heat_colour(t).filled(),
        )
    }))?;
    // The colour bar: 0 at the bottom, the largest value at the top.
    let mut scale = ChartBuilder::on(&bar)
        .margin_top(60)
        .margin_bottom(60)
        .margin_right(10)
        .y_label_area_size(0)
        .x_label_area_size(0)
        .build_cartesian_2d(0.0..1.0, -0.06..1.08)?;
    let steps = 100;
    scale.draw_series((0..steps).map(|k| {
        let (a, b) = (k as f64 / steps as f64, (k + 1) as f64 / steps as f64);
        Rectangle::new([(0.0, a), (0.35, b)], heat_colour(b).filled())
    }))?;
    let style = (FAMILY, 14).into_font();
    scale.draw_series([
        Text::new(format!("{v_max:.3e}"), (0.4, 0.98), style.clone()),
        Text::new("0".to_string(), (0.4, 0.02), style.clone()),
        Text::new(map.value_label.to_string(), (0.0, 1.06), style),
    ])?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_extremes_and_ends() {
        let x: Vec<f64> = (0..10_000).map(f64::from).collect();
        let mut y = vec![0.0; 10_000];
        y[4321] = 7.0;
        y[777] = -3.0;
        let d = decimate(&x, &y, 100);
        assert!(d.len() <= 202, "{}", d.len());
        assert_eq!(d.first(), Some(&(0.0, 0.0)));
        assert_eq!(d.last(), Some(&(9999.0, 0.0)));
        assert!(d.contains(&(4321.0, 7.0)) && d.contains(&(777.0, -3.0)));
        assert!(d.windows(2).all(|w| w[0].0 <= w[1].0), "x order kept");
        assert_eq!(
            decimate(&[1.0, f64::NAN], &[1.0, 2.0], 10),
            vec![(1.0, 1.0)]
        );
    }

    #[test]
    fn ticks_have_the_decimals_the_span_needs() {
        assert_eq!(tick(240.0, 150.0, 12), "240");
        assert_eq!(tick(5.0, 5.5, 6), "5");
        assert_eq!(tick(1.5, 2.0, 6), "1.5");
        assert_eq!(tick(0.004, 0.02, 6), "0.004");
        assert_eq!(tick(-0.0001, 10.0, 6), "0");
    }

    #[test]
    fn padded_range_handles_flat_empty_and_nan() {
        assert_eq!(padded_range([].iter()), (0.0, 1.0));
        assert_eq!(padded_range([f64::NAN].iter()), (0.0, 1.0));
        let (lo, hi) = padded_range([5.0, 5.0].iter());
        assert!(lo < 5.0 && hi > 5.0);
        let (lo, hi) = padded_range([0.0, 0.0].iter());
        assert!(lo < 0.0 && hi > 0.0);
        let (lo, hi) = padded_range([0.0, 10.0, f64::INFINITY].iter());
        assert!(lo < 0.0 && hi > 10.0 && hi < 11.0);
    }
}

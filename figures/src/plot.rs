//! Figures (PNG and SVG) of runs, comparisons, sweeps and fits, drawn for print: panels in a
//! column (time series sharing the time axis) or a grid, each with its legend in a column of
//! its own to the right of the data (a legend never covers a curve), ticks chosen and written
//! here (so a tick never reads `-0.0`), linear or logarithmic axes, and one palette of twelve
//! distinct colours.
//!
//! Every figure is 1600 px wide; the SVG holds its text as `<text>` elements (searchable,
//! and sharp at any size). Text is drawn with a TrueType font read at run time (DejaVu Sans,
//! Debian package `fonts-dejavu-core`, or the file named by `HIL_RUNNER_FONT`); without one
//! the figures are still drawn, only without text.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Most points drawn per series; longer traces are reduced to per-bucket min/max so
/// peaks survive.
pub const MAX_POINTS: usize = 3000;

/// Width of every figure \[px\]: at 300 dpi about 13.5 cm, a page's text width.
pub const WIDTH: u32 = 1600;

const FONT_FILES: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
];

/// A colour, red, green, blue.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// As the SVG writes it: `#rrggbb`.
    pub fn hex(self) -> String {
        format!("#{:02X}{:02X}{:02X}", self.0, self.1, self.2)
    }

    fn color(self) -> RGBColor {
        RGBColor(self.0, self.1, self.2)
    }
}

/// The twelve colours curves take in turn: Tableau's ten (told apart by readers with the
/// common colour-vision deficiencies far better than the pure primaries), then black and a
/// dark magenta. Curve k of a figure takes colour k; from the thirteenth on they repeat dashed.
pub const PALETTE: [Rgb; 12] = [
    Rgb(31, 119, 180),  // blue
    Rgb(255, 127, 14),  // orange
    Rgb(44, 160, 44),   // green
    Rgb(214, 39, 40),   // red
    Rgb(148, 103, 189), // purple
    Rgb(140, 86, 75),   // brown
    Rgb(227, 119, 194), // pink
    Rgb(127, 127, 127), // grey
    Rgb(188, 189, 34),  // olive
    Rgb(23, 190, 207),  // cyan
    Rgb(0, 0, 0),       // black
    Rgb(120, 0, 90),    // dark magenta
];

/// The colour of references and criteria: drawn dashed, beneath the curves that follow them.
pub const REFERENCE: Rgb = Rgb(60, 60, 60);

/// How a curve is drawn.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Style {
    /// Its colour; `None`: the figure's next palette colour.
    pub color: Option<Rgb>,
    /// Dashed (references, fits).
    pub dashed: bool,
    /// Line width \[px\]; 0: 3 px.
    pub width: u32,
}

impl Style {
    /// A solid curve of `color`.
    pub fn solid(color: Rgb) -> Style {
        Style {
            color: Some(color),
            ..Style::default()
        }
    }

    /// A reference: dashed, dark grey, 2 px.
    pub fn reference() -> Style {
        Style {
            color: Some(REFERENCE),
            dashed: true,
            width: 2,
        }
    }
}

/// One curve of a panel.
#[derive(Debug, Clone, Default)]
pub struct Series<'a> {
    /// The curve's name in the panel's legend.
    pub label: String,
    /// The sample times, or the x values (borrowed: a panel's curves often share one column).
    pub t: &'a [f64],
    /// The values at `t`, in the panel's display unit; drawn up to the shorter of the two.
    pub y: Vec<f64>,
    /// How it is drawn.
    pub style: Style,
}

/// A straight line across a panel at a value (a criterion, a limit), drawn dashed beneath the
/// curves and named in the legend.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Its name in the legend.
    pub label: String,
    /// Where: an x value when `vertical`, else a y value.
    pub at: f64,
    /// Across the x axis (at x = `at`) rather than along it.
    pub vertical: bool,
}

/// One panel: curves with a common y axis.
#[derive(Debug, Clone, Default)]
pub struct Panel<'a> {
    /// The caption above the panel.
    pub title: String,
    /// The y axis's label, unit included (`elevation ψ [deg]`).
    pub y_label: String,
    /// The x axis's label; `None`: time t \[s\].
    pub x_label: Option<String>,
    /// The curves, drawn in order: the first lies beneath the others (give references first).
    pub series: Vec<Series<'a>>,
    /// Lines at fixed values, beneath the curves.
    pub markers: Vec<Marker>,
    /// A remark printed small below the legend (what a curve means beyond its name); `\n`
    /// starts a new line.
    pub note: Option<String>,
    /// Logarithmic x axis (values ≤ 0 are drawn at its left end).
    pub x_log: bool,
    /// Logarithmic y axis (values ≤ 0 are drawn at its bottom).
    pub y_log: bool,
    /// The y axis's range (a fraction's 0..1), else that of the data.
    pub y_range: Option<(f64, f64)>,
}

/// A figure could not be drawn or written.
#[derive(Debug, Clone, thiserror::Error)]
#[error("plot {path}: {message}")]
pub struct PlotError {
    /// The file that was being drawn.
    pub path: String,
    /// What the drawing backend said.
    pub message: String,
}

/// Registers the first usable font once; true when text can be drawn.
pub fn fonts_available() -> bool {
    static FONT: OnceLock<bool> = OnceLock::new();
    *FONT.get_or_init(|| {
        let env = std::env::var("HIL_RUNNER_FONT").ok();
        for path in env.iter().map(String::as_str).chain(FONT_FILES) {
            let file = std::path::Path::new(path);
            if let Ok(bytes) = cosim::file::read_limited(file, cosim::file::DATA_LIMIT) {
                // The font table needs 'static data; one font per process is leaked on purpose.
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return true;
                }
                log::warn!("font {path} could not be parsed");
            }
        }
        log::warn!("no TrueType font found (install fonts-dejavu-core or set HIL_RUNNER_FONT): plots have no text");
        false
    })
}

/// Reduces a trace to at most about [`MAX_POINTS`] points keeping each bucket's extremes.
pub fn decimate(t: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let n = t.len().min(y.len());
    if n <= MAX_POINTS {
        return (0..n).map(|i| (t[i], y[i])).collect();
    }
    let bucket = n.div_ceil(MAX_POINTS / 2);
    let mut out = Vec::with_capacity(MAX_POINTS + 2);
    for start in (0..n).step_by(bucket) {
        let end = (start + bucket).min(n);
        let (mut lo, mut hi) = (start, start);
        for i in start..end {
            if y[i] < y[lo] {
                lo = i;
            }
            if y[i] > y[hi] {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push((t[a], y[a]));
        if b != a {
            out.push((t[b], y[b]));
        }
    }
    out
}

/// A tick's text: `decimals` places, never a signed zero (`-0.0` is `0.0`).
pub fn tick_text(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_string(),
        _ => s,
    }
}

/// Ticks at 1, 2 or 5 times a power of ten, about six across `lo..hi`, and the decimals
/// that write them all apart.
pub fn linear_ticks(lo: f64, hi: f64) -> (Vec<f64>, usize) {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return (vec![lo], 0);
    }
    let raw = span / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw * 0.999)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    // k * step, not a running sum: no drift, and 0 is exactly 0.
    let ticks = (first..=last).map(|k| k as f64 * step).collect();
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    (ticks, decimals.min(12))
}

/// Decade ticks (with 2× and 5× when fewer than three decades show) across `lo..hi`, given
/// as log10 of the values.
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let mut out = Vec::new();
    for mults in [&[1.0][..], &[1.0, 2.0, 5.0], &[1.0, 2.0, 3.0, 5.0, 7.0]] {
        out.clear();
        for d in (lo.floor() as i64)..=(hi.ceil() as i64) {
            for m in mults {
                let v = (m * 10f64.powi(d as i32)).log10();
                if v >= lo - 1e-9 && v <= hi + 1e-9 {
                    out.push(v);
                }
            }
        }
        if out.len() >= 3 {
            break;
        }
    }
    out
}

/// The text of a log axis's tick at log10 value `v`: the value itself (`0.01`, `2`, `500`).
pub fn log_tick_text(v: f64) -> String {
    let x = 10f64.powf(v);
    if !(1e-5..1e6).contains(&x) {
        return format!("{x:.0e}");
    }
    let decimals = (-(x.log10() + 1e-9).floor()).max(0.0) as usize;
    tick_text(x, decimals)
}

/// One axis of a panel: its range in drawing space (log10 for a log axis), ticks and their
/// text.
struct Axis {
    log: bool,
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
    /// The decimals of the ticks' text; `usize::MAX` on a log axis of decade ticks.
    decimals: usize,
    /// Where a value ≤ 0 goes on a log axis.
    floor: f64,
}

impl Axis {
    fn new(values: impl Iterator<Item = f64> + Clone, log: bool, pad: bool) -> Axis {
        let finite = values.filter(|v| v.is_finite());
        let (lo, hi, floor) = if log {
            let pos = finite.filter(|v| *v > 0.0).map(f64::log10);
            let (lo, hi) = bounds(pos);
            let (lo, hi) = match (lo, hi) {
                (Some(lo), Some(hi)) if hi - lo > 1e-9 => (lo, hi),
                (Some(lo), _) => (lo - 0.5, lo + 0.5),
                _ => (-1.0, 1.0),
            };
            let pad = 0.03 * (hi - lo);
            (lo - pad, hi + pad, lo - pad)
        } else {
            match bounds(finite) {
                (Some(lo), Some(hi)) if hi - lo > 1e-12 * lo.abs().max(hi.abs()).max(1e-300) => {
                    let p = if pad { 0.05 * (hi - lo) } else { 0.0 };
                    (lo - p, hi + p, 0.0)
                }
                (Some(v), _) => {
                    let d = if v == 0.0 { 1.0 } else { 0.1 * v.abs() };
                    (v - d, v + d, 0.0)
                }
                _ => (-1.0, 1.0, 0.0),
            }
        };
        let (ticks, decimals) = if log {
            let ticks = log_ticks(lo, hi);
            if ticks.len() >= 3 {
                (ticks, usize::MAX)
            } else {
                // Less than a factor of about three: round values, as on a linear axis.
                let (t, d) = linear_ticks(10f64.powf(lo), 10f64.powf(hi));
                (
                    t.into_iter().filter(|v| *v > 0.0).map(f64::log10).collect(),
                    d,
                )
            }
        } else {
            linear_ticks(lo, hi)
        };
        Axis {
            log,
            lo,
            hi,
            ticks,
            decimals,
            floor,
        }
    }

    fn coord(&self) -> Ticked {
        Ticked {
            lo: self.lo,
            hi: self.hi,
            ticks: self.ticks.clone(),
        }
    }

    /// A value in drawing space.
    fn map(&self, v: f64) -> f64 {
        if !self.log {
            v
        } else if v > 0.0 {
            v.log10()
        } else {
            self.floor
        }
    }

    fn text(&self, v: f64) -> String {
        if self.log && self.decimals == usize::MAX {
            log_tick_text(v)
        } else if self.log {
            tick_text(10f64.powf(v), self.decimals)
        } else {
            tick_text(v, self.decimals)
        }
    }
}

/// A linear coordinate over `lo..hi` (log10 values on a log axis) whose ticks are ours, and
/// whose labels our formatter writes (plotters' own f64 coordinate formats its ticks itself).
struct Ticked {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl Ranged for Ticked {
    type ValueType = f64;
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let frac = (v - self.lo) / (self.hi - self.lo);
        let length = (limit.1 - limit.0) as f64;
        if !frac.is_finite() {
            return limit.0;
        }
        // Far outside the range (a clipped spike): kept within a few panel lengths, so the
        // backend's integer coordinates cannot overflow.
        limit.0 + (length * frac.clamp(-4.0, 5.0)).round() as i32
    }

    fn key_points<H: plotters::coord::ranged1d::KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

fn bounds(values: impl Iterator<Item = f64>) -> (Option<f64>, Option<f64>) {
    values.fold((None, None), |(lo, hi): (Option<f64>, Option<f64>), v| {
        (
            Some(lo.map_or(v, |l| l.min(v))),
            Some(hi.map_or(v, |h| h.max(v))),
        )
    })
}

/// Font sizes \[px\] at [`WIDTH`]: a 1600 px figure printed 13.5 cm wide puts 20 px at 8.5 pt.
const TITLE_PX: u32 = 34;
const CAPTION_PX: u32 = 26;
const LABEL_PX: u32 = 24;
const TICK_PX: u32 = 21;
const LEGEND_PX: u32 = 21;
const NOTE_PX: u32 = 18;
const TITLE_H: u32 = 64;

/// About how wide a line of `chars` characters is at `px` (DejaVu Sans averages 0.55 em).
fn text_width(chars: usize, px: u32) -> u32 {
    (chars as f64 * 0.56 * px as f64).ceil() as u32
}

/// `text` broken at spaces into lines of at most `width` characters (and at its newlines).
fn wrap(text: &str, width: usize) -> Vec<String> {
    text.lines().flat_map(|p| wrap_line(p, width)).collect()
}

fn wrap_line(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

/// A legend entry: a swatch of the curve's style and its name.
struct Entry<'s> {
    label: &'s str,
    color: Rgb,
    dashed: bool,
    width: u32,
}

/// The styles of every curve of the figure, the default colours handed out in figure order
/// (no two uncoloured curves of one figure share a colour, up to twelve).
fn resolve(panels: &[Panel]) -> Vec<Vec<Style>> {
    let mut next = 0;
    panels
        .iter()
        .map(|p| {
            p.series
                .iter()
                .map(|s| {
                    let mut st = s.style;
                    if st.color.is_none() {
                        st.color = Some(PALETTE[next % PALETTE.len()]);
                        st.dashed |= next >= PALETTE.len();
                        next += 1;
                    }
                    if st.width == 0 {
                        st.width = 3;
                    }
                    st
                })
                .collect()
        })
        .collect()
}

fn shape(st: &Style) -> ShapeStyle {
    st.color.unwrap_or(REFERENCE).color().stroke_width(st.width)
}

/// The legend column's width for a figure of `panels` in cells `cell_w` wide.
fn legend_width(panels: &[Panel], cell_w: u32) -> u32 {
    let longest = panels
        .iter()
        .flat_map(|p| {
            p.series
                .iter()
                .map(|s| s.label.chars().count())
                .chain(p.markers.iter().map(|m| m.label.chars().count()))
        })
        .max()
        .unwrap_or(0);
    (text_width(longest, LEGEND_PX) + 70).clamp((cell_w / 4).min(170), cell_w * 3 / 10)
}

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    note: Option<&str>,
    top: i32,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let w = area.dim_in_pixel().0;
    let chars = ((w.saturating_sub(60)) as f64 / (0.56 * LEGEND_PX as f64)) as usize;
    let font = ("sans-serif", LEGEND_PX).into_font().color(&BLACK);
    let mut y = top;
    let line_h = LEGEND_PX as i32 + 8;
    for e in entries {
        let style = e.color.color().stroke_width(e.width);
        let (x0, x1, ym) = (12, 48, y + LEGEND_PX as i32 / 2);
        let swatch: Vec<Vec<(i32, i32)>> = if e.dashed {
            vec![vec![(x0, ym), (x0 + 14, ym)], vec![(x1 - 14, ym), (x1, ym)]]
        } else {
            vec![vec![(x0, ym), (x1, ym)]]
        };
        for seg in swatch {
            area.draw(&PathElement::new(seg, style))
                .map_err(|e| e.to_string())?;
        }
        for (k, line) in wrap(e.label, chars.max(8)).iter().enumerate() {
            area.draw(&Text::new(
                line.clone(),
                (58, y + k as i32 * line_h),
                font.clone(),
            ))
            .map_err(|e| e.to_string())?;
            if k > 0 {
                y += line_h;
            }
        }
        y += line_h;
    }
    if let Some(note) = note {
        y += 6;
        let small = ("sans-serif", NOTE_PX)
            .into_font()
            .color(&RGBColor(70, 70, 70));
        let chars = ((w.saturating_sub(20)) as f64 / (0.56 * NOTE_PX as f64)) as usize;
        for line in wrap(note, chars.max(8)) {
            area.draw(&Text::new(line, (12, y), small.clone()))
                .map_err(|e| e.to_string())?;
            y += NOTE_PX as i32 + 5;
        }
    }
    Ok(())
}

/// A white page, with the title when the backend draws text.
fn titled<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    text: bool,
) -> Result<DrawingArea<DB, Shift>, String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    if !text {
        return Ok(root);
    }
    root.draw(&Text::new(
        title.to_string(),
        (WIDTH as i32 / 2, 18),
        ("sans-serif", TITLE_PX).into_font().color(&BLACK).pos(
            plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Top,
            ),
        ),
    ))
    .map_err(|e| e.to_string())?;
    Ok(root.margin(TITLE_H, 0, 0, 0))
}

/// The mesh's common look: light grey grid lines at the ticks, no minor lines.
const GRID: RGBColor = RGBColor(225, 225, 225);

fn draw_panel<DB: DrawingBackend>(
    cell: &DrawingArea<DB, Shift>,
    panel: &Panel,
    styles: &[Style],
    legend_w: u32,
    text: bool,
    legend: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let (w, _) = cell.dim_in_pixel();
    let (chart_area, legend_area) = cell.split_horizontally(w.saturating_sub(legend_w));
    let xs = panel
        .series
        .iter()
        .flat_map(|s| s.t.iter().copied())
        .chain(panel.markers.iter().filter(|m| m.vertical).map(|m| m.at));
    let ys = panel
        .series
        .iter()
        .flat_map(|s| s.y.iter().copied())
        .chain(panel.markers.iter().filter(|m| !m.vertical).map(|m| m.at));
    // The time axis spans the run exactly; other x axes (a CDF's values) get a margin.
    let xa = Axis::new(xs, panel.x_log, panel.x_label.is_some());
    let ya = match panel.y_range {
        Some((lo, hi)) => Axis::new([lo, hi].into_iter(), panel.y_log, false),
        None => Axis::new(ys, panel.y_log, true),
    };
    let mut builder = ChartBuilder::on(&chart_area);
    builder
        .margin_top(8)
        .margin_right(16)
        .margin_left(8)
        .margin_bottom(4)
        .x_label_area_size(if text { 62 } else { 5 })
        .y_label_area_size(if text { 110 } else { 5 });
    if text {
        builder.caption(&panel.title, ("sans-serif", CAPTION_PX));
    }
    let mut chart = builder
        .build_cartesian_2d(xa.coord(), ya.coord())
        .map_err(|e| e.to_string())?;
    let x_text = |v: &f64| xa.text(*v);
    let y_text = |v: &f64| ya.text(*v);
    let mut mesh = chart.configure_mesh();
    mesh.bold_line_style(GRID.stroke_width(1))
        .light_line_style(TRANSPARENT)
        .axis_style(BLACK.stroke_width(1));
    if text {
        mesh.x_desc(panel.x_label.as_deref().unwrap_or("time t [s]"))
            .y_desc(panel.y_label.as_str())
            .x_label_formatter(&x_text)
            .y_label_formatter(&y_text)
            .label_style(("sans-serif", TICK_PX))
            .axis_desc_style(("sans-serif", LABEL_PX));
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(|e| e.to_string())?;
    let mut entries = Vec::new();
    let marker = Style::reference();
    for m in &panel.markers {
        let line = if m.vertical {
            vec![(xa.map(m.at), ya.lo), (xa.map(m.at), ya.hi)]
        } else {
            vec![(xa.lo, ya.map(m.at)), (xa.hi, ya.map(m.at))]
        };
        chart
            .draw_series(DashedLineSeries::new(line, 10, 6, shape(&marker)))
            .map_err(|e| e.to_string())?;
        entries.push(Entry {
            label: &m.label,
            color: REFERENCE,
            dashed: true,
            width: 2,
        });
    }
    for (s, st) in panel.series.iter().zip(styles) {
        let points: Vec<(f64, f64)> = decimate(s.t, &s.y)
            .into_iter()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|(x, y)| (xa.map(x), ya.map(y)))
            .collect();
        if st.dashed {
            chart
                .draw_series(DashedLineSeries::new(points, 12, 7, shape(st)))
                .map_err(|e| e.to_string())?;
        } else {
            chart
                .draw_series(LineSeries::new(points, shape(st)))
                .map_err(|e| e.to_string())?;
        }
        entries.push(Entry {
            label: &s.label,
            color: st.color.unwrap_or(REFERENCE),
            dashed: st.dashed,
            width: st.width,
        });
    }
    if legend {
        draw_legend(
            &legend_area,
            &entries,
            panel.note.as_deref(),
            CAPTION_PX as i32 + 24,
        )?;
    }
    Ok(())
}

/// Whether every panel of a grid has the same legend (the modes of a sweep): then it is drawn
/// once, in a row under the title, and the panels take the full width.
fn shared_legend(panels: &[Panel], styles: &[Vec<Style>], cols: usize) -> bool {
    let key = |k: usize| {
        let p = &panels[k];
        (
            p.series.iter().map(|s| &s.label).collect::<Vec<_>>(),
            &styles[k],
            p.markers.iter().map(|m| &m.label).collect::<Vec<_>>(),
            &p.note,
        )
    };
    cols > 1 && panels.len() > 1 && (1..panels.len()).all(|k| key(k) == key(0))
}

/// Height of the shared legend's row \[px\].
const LEGEND_ROW_H: u32 = 44;

fn draw_legend_row<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panel: &Panel,
    styles: &[Style],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let font = ("sans-serif", LEGEND_PX).into_font().color(&BLACK);
    let mut x = 120;
    let y = 8;
    let ym = y + LEGEND_PX as i32 / 2;
    let items = panel
        .markers
        .iter()
        .map(|m| (m.label.as_str(), Style::reference()))
        .chain(
            panel
                .series
                .iter()
                .zip(styles)
                .map(|(s, st)| (s.label.as_str(), *st)),
        );
    for (label, st) in items {
        let style = shape(&st);
        if st.dashed {
            for seg in [[(x, ym), (x + 14, ym)], [(x + 22, ym), (x + 36, ym)]] {
                root.draw(&PathElement::new(seg.to_vec(), style))
                    .map_err(|e| e.to_string())?;
            }
        } else {
            root.draw(&PathElement::new(vec![(x, ym), (x + 36, ym)], style))
                .map_err(|e| e.to_string())?;
        }
        root.draw(&Text::new(label.to_string(), (x + 46, y), font.clone()))
            .map_err(|e| e.to_string())?;
        x += 46 + text_width(label.chars().count(), LEGEND_PX) as i32 + 40;
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
    cols: usize,
    text: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let mut root = titled(root, title, text)?;
    let cols = cols.clamp(1, panels.len().max(1));
    let rows = panels.len().div_ceil(cols).max(1);
    let styles = resolve(panels);
    let shared = shared_legend(panels, &styles, cols);
    if shared && text {
        draw_legend_row(&root, &panels[0], &styles[0])?;
    }
    if shared {
        root = root.margin(LEGEND_ROW_H, 0, 0, 0);
    }
    let cells = root.split_evenly((rows, cols));
    let legend_w = if text && !shared {
        legend_width(panels, WIDTH / cols as u32)
    } else {
        0
    };
    for ((cell, panel), st) in cells.iter().zip(panels).zip(&styles) {
        let (show, w) = if shared { (false, 0) } else { (text, legend_w) };
        draw_panel(&cell.margin(6, 6, 4, 4), panel, st, w, text, show)?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Pixel size of a figure of `panels`, `cols` to a row.
fn size(panels: &[Panel], cols: usize) -> (u32, u32) {
    let n = panels.len();
    let cols = cols.clamp(1, n.max(1));
    let rows = n.max(1).div_ceil(cols) as u32;
    let cell = if cols == 1 { 400 } else { 420 };
    let legend = if shared_legend(panels, &resolve(panels), cols) {
        LEGEND_ROW_H
    } else {
        0
    };
    (WIDTH, TITLE_H + legend + cell * rows)
}

/// The file extensions [`write_figure`] writes, in its order.
pub const FORMATS: [&str; 2] = experiment::products::FIGURE_FORMATS;

/// Writes `dir/stem.png` and `dir/stem.svg`, the panels stacked; returns both paths.
pub fn write_figure(
    dir: &Path,
    stem: &str,
    title: &str,
    panels: &[Panel],
) -> Result<Vec<PathBuf>, PlotError> {
    write_figure_grid(dir, stem, title, panels, 1)
}

/// Writes `dir/stem.png` and `dir/stem.svg`, the panels `cols` to a row; returns both paths.
pub fn write_figure_grid(
    dir: &Path,
    stem: &str,
    title: &str,
    panels: &[Panel],
    cols: usize,
) -> Result<Vec<PathBuf>, PlotError> {
    let text = fonts_available();
    write_png_svg(
        dir,
        stem,
        size(panels, cols),
        |a| draw(a, title, panels, cols, text),
        |a| draw(a, title, panels, cols, text),
    )
}

/// Draws a figure once into `dir/stem.png` and once into `dir/stem.svg`; returns both paths.
fn write_png_svg(
    dir: &Path,
    stem: &str,
    dims: (u32, u32),
    png_draw: impl FnOnce(DrawingArea<BitMapBackend, Shift>) -> Result<(), String>,
    svg_draw: impl FnOnce(DrawingArea<SVGBackend, Shift>) -> Result<(), String>,
) -> Result<Vec<PathBuf>, PlotError> {
    let [png, svg] = FORMATS.map(|ext| dir.join(format!("{stem}.{ext}")));
    let fail = |p: &Path| {
        let p = p.display().to_string();
        move |message: String| PlotError {
            path: p.clone(),
            message,
        }
    };
    png_draw(BitMapBackend::new(&png, dims).into_drawing_area()).map_err(fail(&png))?;
    svg_draw(SVGBackend::new(&svg, dims).into_drawing_area()).map_err(fail(&svg))?;
    Ok(vec![png, svg])
}

/// One box of a box plot: the p5–p95 whiskers, the quartile box, the median, the maximum.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxStats {
    /// The box's label on the x axis.
    pub label: String,
    /// 5th percentile: the lower whisker's end.
    pub p5: f64,
    /// 25th percentile: the box's bottom.
    pub p25: f64,
    /// The median: the line across the box.
    pub p50: f64,
    /// 75th percentile: the box's top.
    pub p75: f64,
    /// 95th percentile: the upper whisker's end.
    pub p95: f64,
    /// The largest value, marked with a cross (the worst case beyond the whisker).
    pub max: f64,
}

/// A panel of boxes side by side (e.g. one per controller mode; box k takes palette colour k,
/// as curve k of a figure does).
#[derive(Debug, Clone, Default)]
pub struct BoxPanel {
    /// The caption above the panel.
    pub title: String,
    /// The y axis's label, unit included.
    pub y_label: String,
    /// The boxes, left to right.
    pub boxes: Vec<BoxStats>,
    /// Horizontal lines at fixed values (a criterion), dashed; the caption should say what.
    pub markers: Vec<f64>,
    /// Logarithmic y axis (values ≤ 0 at its bottom).
    pub y_log: bool,
}

fn draw_boxes<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    panels: &[BoxPanel],
    text: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let root = titled(root, title, text)?;
    let cols = box_columns(panels.len());
    let rows = panels.len().div_ceil(cols).max(1);
    let areas = root.split_evenly((rows, cols));
    for (area, panel) in areas.iter().zip(panels) {
        let area = area.margin(6, 6, 4, 4);
        let n = panel.boxes.len().max(1);
        let ys = panel
            .boxes
            .iter()
            .flat_map(|b| [b.p5, b.max])
            .chain(panel.markers.iter().copied());
        let ya = Axis::new(ys, panel.y_log, true);
        let mut builder = ChartBuilder::on(&area);
        builder
            .margin(8)
            .x_label_area_size(if text { 40 } else { 5 })
            .y_label_area_size(if text { 100 } else { 5 });
        if text {
            builder.caption(&panel.title, ("sans-serif", LABEL_PX));
        }
        let positions: Vec<f64> = (0..panel.boxes.len()).map(|k| k as f64).collect();
        let mut chart = builder
            .build_cartesian_2d(
                Ticked {
                    lo: -0.5,
                    hi: n as f64 - 0.5,
                    ticks: positions,
                },
                ya.coord(),
            )
            .map_err(|e| e.to_string())?;
        let labels: Vec<String> = panel.boxes.iter().map(|b| b.label.clone()).collect();
        let label_of = |x: &f64| {
            let k = x.round();
            if (x - k).abs() < 1e-9 && k >= 0.0 {
                labels.get(k as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        };
        let y_text = |v: &f64| ya.text(*v);
        let mut mesh = chart.configure_mesh();
        mesh.disable_x_mesh()
            .bold_line_style(GRID.stroke_width(1))
            .light_line_style(TRANSPARENT)
            .x_label_formatter(&label_of)
            .y_label_formatter(&y_text);
        if text {
            mesh.y_desc(panel.y_label.as_str())
                .label_style(("sans-serif", TICK_PX))
                .axis_desc_style(("sans-serif", LABEL_PX - 2));
        } else {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(|e| e.to_string())?;
        for m in &panel.markers {
            let y = ya.map(*m);
            chart
                .draw_series(DashedLineSeries::new(
                    [(-0.5, y), (n as f64 - 0.5, y)],
                    10,
                    6,
                    shape(&Style::reference()),
                ))
                .map_err(|e| e.to_string())?;
        }
        for (k, b) in panel.boxes.iter().enumerate() {
            let (x, color) = (k as f64, PALETTE[k % PALETTE.len()].color());
            let style = color.stroke_width(3);
            let p = |v: f64| ya.map(v);
            let line = |a: (f64, f64), c: (f64, f64)| PathElement::new(vec![a, c], style);
            chart
                .draw_series([
                    line((x, p(b.p5)), (x, p(b.p25))),
                    line((x, p(b.p75)), (x, p(b.p95))),
                    line((x - 0.15, p(b.p5)), (x + 0.15, p(b.p5))),
                    line((x - 0.15, p(b.p95)), (x + 0.15, p(b.p95))),
                    line((x - 0.3, p(b.p50)), (x + 0.3, p(b.p50))),
                ])
                .map_err(|e| e.to_string())?;
            chart
                .draw_series([Rectangle::new(
                    [(x - 0.3, p(b.p25)), (x + 0.3, p(b.p75))],
                    style,
                )])
                .map_err(|e| e.to_string())?;
            chart
                .draw_series([Cross::new((x, p(b.max)), 7, style)])
                .map_err(|e| e.to_string())?;
        }
    }
    root.present().map_err(|e| e.to_string())
}

/// Box panels to a row: three, four when there are more than nine (a sweep's dozen figures in
/// four rows).
fn box_columns(n: usize) -> usize {
    if n > 9 { 4 } else { n.clamp(1, 3) }
}

/// Writes `dir/stem.png` and `dir/stem.svg` of box panels, three or four to a row; returns
/// both.
pub fn write_box_figure(
    dir: &Path,
    stem: &str,
    title: &str,
    panels: &[BoxPanel],
) -> Result<Vec<PathBuf>, PlotError> {
    let text = fonts_available();
    let rows = panels.len().div_ceil(box_columns(panels.len())).max(1) as u32;
    write_png_svg(
        dir,
        stem,
        (WIDTH, TITLE_H + 420 * rows),
        |a| draw_boxes(a, title, panels, text),
        |a| draw_boxes(a, title, panels, text),
    )
}

/// Reading a figure's SVG back: its text and its curves' colours, for tests of what a figure
/// says (here and in the crates that draw figures).
pub mod svg {
    use std::collections::BTreeSet;

    /// A drawn SVG: every `<text>`'s content in document order, and the stroke colour of
    /// every line drawn (`#RRGGBB`), with the text that follows it.
    #[derive(Debug, Clone, Default)]
    pub struct Svg {
        /// The texts, trimmed, in order.
        pub texts: Vec<String>,
        /// (stroke colour, number of points) of each `<polyline>` and `<line>`, in order,
        /// each with the index into `texts` of the next text after it.
        pub strokes: Vec<(String, usize, usize)>,
    }

    impl Svg {
        /// Parses `text`; panics on XML that is not well formed (a test's failure).
        pub fn parse(text: &str) -> Svg {
            use quick_xml::events::Event;
            let mut reader = quick_xml::Reader::from_str(text);
            let mut svg = Svg::default();
            let mut open: Option<String> = None;
            loop {
                match reader.read_event().expect("well-formed SVG") {
                    Event::Start(e) | Event::Empty(e) => {
                        let name = e.name().as_ref().to_string();
                        if name == "text" {
                            open = Some(String::new());
                        } else if name == "polyline" || name == "line" {
                            let attr = |k: &str| {
                                e.attributes()
                                    .flatten()
                                    .find(|a| a.key.as_ref() == k)
                                    .map(|a| a.value.to_string())
                            };
                            if let Some(stroke) = attr("stroke") {
                                let points =
                                    attr("points").map_or(2, |p| p.split_whitespace().count());
                                svg.strokes
                                    .push((stroke.to_uppercase(), points, svg.texts.len()));
                            }
                        }
                    }
                    Event::Text(t) => {
                        if let Some(s) = open.as_mut() {
                            s.push_str(&t.xml10_content());
                        }
                    }
                    // plotters writes &apos; &quot; &amp; &lt; &gt; for those characters
                    Event::GeneralRef(r) => {
                        if let Some(s) = open.as_mut() {
                            s.push_str(match &*r.into_inner() {
                                "apos" => "'",
                                "quot" => "\"",
                                "amp" => "&",
                                "lt" => "<",
                                "gt" => ">",
                                _ => "\u{FFFD}",
                            });
                        }
                    }
                    Event::End(e) if e.name().as_ref() == "text" => {
                        if let Some(s) = open.take() {
                            svg.texts.push(s.trim().to_string());
                        }
                    }
                    Event::Eof => break,
                    _ => {}
                }
            }
            svg
        }

        /// Reads and parses the SVG file at `path`.
        pub fn read(path: &std::path::Path) -> Svg {
            Svg::parse(&std::fs::read_to_string(path).expect("readable SVG"))
        }

        /// Whether some text is exactly `s`.
        pub fn has_text(&self, s: &str) -> bool {
            self.texts.iter().any(|t| t == s)
        }

        /// The colour of the legend swatch of the entry labelled `label`: the stroke drawn
        /// just before that text.
        pub fn legend_color(&self, label: &str) -> Option<String> {
            let k = self.texts.iter().position(|t| t == label)?;
            self.strokes
                .iter()
                .rev()
                .find(|(_, _, next)| *next == k)
                .map(|(c, _, _)| c.clone())
        }

        /// The colours of lines of more than `points` points (the curves, not the grid).
        pub fn curve_colors(&self, points: usize) -> BTreeSet<String> {
            self.strokes
                .iter()
                .filter(|(_, n, _)| *n > points)
                .map(|(c, _, _)| c.clone())
                .collect()
        }

        /// Texts that read as a signed zero (`-0`, `-0.0`, `−0.00`).
        pub fn signed_zeros(&self) -> Vec<&str> {
            self.texts
                .iter()
                .filter(|t| {
                    let t = t.trim();
                    let rest = t.strip_prefix('-').or_else(|| t.strip_prefix('\u{2212}'));
                    rest.is_some_and(|r| !r.is_empty() && r.bytes().all(|b| b == b'0' || b == b'.'))
                })
                .map(String::as_str)
                .collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::svg::Svg;
    use super::*;

    fn png_size(path: &Path) -> (u32, u32) {
        let b = std::fs::read(path).unwrap();
        assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
        assert_eq!(&b[12..16], b"IHDR");
        let w = u32::from_be_bytes(b[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(b[20..24].try_into().unwrap());
        (w, h)
    }

    fn two_panels(t: &[f64]) -> Vec<Panel<'_>> {
        vec![
            Panel {
                title: "Elevation".into(),
                y_label: "elevation ψ [deg]".into(),
                series: vec![
                    Series {
                        label: "reference ψ_ref".into(),
                        t,
                        y: vec![0.5; t.len()],
                        style: Style::reference(),
                    },
                    Series {
                        label: "measured ψ".into(),
                        t,
                        // crosses zero: its ticks include 0, which must not read -0.0
                        y: t.iter().map(|t| t.sin()).collect(),
                        style: Style::default(),
                    },
                ],
                ..Panel::default()
            },
            Panel {
                title: "Input".into(),
                y_label: "u₁ [MU]".into(),
                series: vec![Series {
                    label: "u₁".into(),
                    t,
                    y: t.iter().map(|t| -0.3 + 0.1 * t.cos()).collect(),
                    ..Series::default()
                }],
                ..Panel::default()
            },
        ]
    }

    #[test]
    fn figure_files_are_print_sized_png_and_svg_with_real_text() {
        let dir = tempfile::tempdir().unwrap();
        let t: Vec<f64> = (0..20_000).map(|i| i as f64 * 1e-3).collect();
        let files = write_figure(dir.path(), "fig", "Test figure", &two_panels(&t)).unwrap();
        assert_eq!(files.len(), 2);
        // 1600 px wide: 64 px of title and 400 px per panel.
        assert_eq!(png_size(&files[0]), (1600, 864));
        let svg = Svg::read(&files[1]);
        if !fonts_available() {
            return;
        }
        for s in [
            "Test figure",
            "Elevation",
            "elevation ψ [deg]",
            "time t [s]",
            "reference ψ_ref",
            "measured ψ",
            "u₁",
        ] {
            assert!(svg.has_text(s), "{s:?} in {:?}", svg.texts);
        }
        assert!(svg.has_text("0.0"), "a zero tick: {:?}", svg.texts);
        assert_eq!(svg.signed_zeros(), Vec::<&str>::new());
        // The default colours go in figure order: the measured curve takes the first, the
        // second panel's curve the second (the reference has its own).
        assert_eq!(
            svg.legend_color("measured ψ").as_deref(),
            Some(PALETTE[0].hex().as_str())
        );
        assert_eq!(
            svg.legend_color("u₁").as_deref(),
            Some(PALETTE[1].hex().as_str())
        );
        assert_eq!(
            svg.legend_color("reference ψ_ref").as_deref(),
            Some(REFERENCE.hex().as_str())
        );
    }

    #[test]
    fn the_legend_lies_right_of_the_data() {
        // Every legend text starts right of every curve point.
        let dir = tempfile::tempdir().unwrap();
        let t: Vec<f64> = (0..500).map(|i| i as f64 * 0.01).collect();
        let files = write_figure(dir.path(), "fig", "T", &two_panels(&t)).unwrap();
        if !fonts_available() {
            return;
        }
        let text = std::fs::read_to_string(&files[1]).unwrap();
        let attr = |s: &str, k: &str| -> Option<String> {
            Some(
                s.split(&format!(" {k}=\""))
                    .nth(1)?
                    .split('"')
                    .next()?
                    .to_string(),
            )
        };
        // The curves are the 3 px polylines; the legend's texts follow their own `<text`.
        let mut max_curve_x = 0.0f64;
        for el in text.split('<').filter(|e| e.starts_with("polyline")) {
            if attr(el, "stroke-width").as_deref() == Some("3") {
                for p in attr(el, "points").unwrap().split_whitespace() {
                    let x: f64 = p.split(',').next().unwrap().parse().unwrap();
                    max_curve_x = max_curve_x.max(x);
                }
            }
        }
        let xs: Vec<f64> = text
            .split("<text")
            .skip(1)
            .filter(|s| s.contains(">\nmeasured ψ\n") || s.contains(">\nu₁\n"))
            .map(|s| attr(s, "x").unwrap().parse().unwrap())
            .collect();
        assert_eq!(xs.len(), 2, "both legends' entries");
        assert!(max_curve_x > 0.0);
        assert!(
            xs.iter().all(|x| *x > max_curve_x),
            "{xs:?} vs {max_curve_x}"
        );
    }

    #[test]
    fn ticks_are_round_and_never_a_signed_zero() {
        assert_eq!(tick_text(-0.0001, 1), "0.0");
        assert_eq!(tick_text(-0.04, 1), "0.0");
        assert_eq!(tick_text(-0.06, 1), "-0.1");
        assert_eq!(tick_text(-0.0, 0), "0");
        let (t, d) = linear_ticks(-0.93, 1.07);
        assert_eq!(t, [-0.5, 0.0, 0.5, 1.0]);
        assert_eq!(d, 1);
        let (t, d) = linear_ticks(0.0, 60.0);
        assert_eq!(t, [0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0]);
        assert_eq!(d, 0);
        let (t, d) = linear_ticks(-20.3, -19.9);
        assert_eq!(d, 1);
        assert_eq!(t.len(), 5, "{t:?}"); // -20.3 .. -19.9 by 0.1 (up to rounding at the ends)
        // Log ticks: decades, with 2 and 5 between when the range is short.
        let l = log_ticks(-2.2, 2.1);
        assert_eq!(
            l.iter().map(|v| log_tick_text(*v)).collect::<Vec<_>>(),
            ["0.01", "0.1", "1", "10", "100"]
        );
        let l = log_ticks(-0.5, 0.8);
        assert_eq!(
            l.iter().map(|v| log_tick_text(*v)).collect::<Vec<_>>(),
            ["0.5", "1", "2", "5"]
        );
    }

    #[test]
    fn a_short_log_axis_has_round_ticks_all_the_same() {
        // 39.7 .. 56.5 deg (a sweep's max |e|): no decade and only 50 of 1-2-3-5-7 inside.
        let a = Axis::new([39.7, 56.5].into_iter(), true, true);
        let texts: Vec<String> = a.ticks.iter().map(|v| a.text(*v)).collect();
        assert_eq!(texts, ["40", "45", "50", "55"]);
        let a = Axis::new([0.02, 30.0].into_iter(), true, true);
        let texts: Vec<String> = a.ticks.iter().map(|v| a.text(*v)).collect();
        assert_eq!(texts, ["0.1", "1", "10"], "three decades: decade ticks");
    }

    #[test]
    fn the_palette_tells_a_dozen_curves_apart() {
        // Pairwise distance in RGB of at least 60 (of 441): no two alike at a glance.
        for (i, a) in PALETTE.iter().enumerate() {
            for b in &PALETTE[i + 1..] {
                let d = ((a.0 as f64 - b.0 as f64).powi(2)
                    + (a.1 as f64 - b.1 as f64).powi(2)
                    + (a.2 as f64 - b.2 as f64).powi(2))
                .sqrt();
                assert!(d > 60.0, "{a:?} and {b:?} are {d:.0} apart");
            }
            assert_ne!(*a, REFERENCE);
        }
    }

    #[test]
    fn decimation_keeps_extremes_and_order() {
        let n = 100_000;
        let t: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let mut y = vec![0.0; n];
        y[12_345] = 7.0;
        y[54_321] = -3.0;
        let d = decimate(&t, &y);
        assert!(d.len() <= MAX_POINTS + 2);
        assert!(d.contains(&(12_345.0, 7.0)) && d.contains(&(54_321.0, -3.0)));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "time increases");
    }

    #[test]
    fn unwritable_directory_is_an_error_naming_the_file() {
        let t = [0.0, 1.0];
        let panels = vec![Panel {
            title: "x".into(),
            y_label: "y".into(),
            series: vec![Series {
                label: "a".into(),
                t: &t,
                y: vec![0.0, 1.0],
                ..Series::default()
            }],
            ..Panel::default()
        }];
        let err =
            write_figure(Path::new("/nonexistent-dir/plots"), "fig", "t", &panels).unwrap_err();
        assert!(err.path.contains("/nonexistent-dir/plots/fig.png"), "{err}");
    }
}

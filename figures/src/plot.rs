//! Time-series figures (PNG and SVG) of a run or of a comparison, in the spirit of the
//! paper's Figs. 4–9: stacked panels sharing the time axis.
//!
//! Text is drawn with a TrueType font read at run time (DejaVu Sans, Debian package
//! `fonts-dejavu-core`, or the file named by `HIL_RUNNER_FONT`); without one the
//! figures are still drawn, only without text.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Most points drawn per series; longer traces are reduced to per-bucket min/max so
/// peaks survive.
pub const MAX_POINTS: usize = 3000;

const FONT_FILES: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
];

const COLORS: [RGBColor; 6] = [
    RGBColor(0, 90, 200),
    RGBColor(220, 40, 30),
    RGBColor(20, 150, 60),
    RGBColor(0, 0, 0),
    RGBColor(160, 60, 200),
    RGBColor(240, 140, 0),
];

/// One curve of a panel.
#[derive(Debug, Clone)]
pub struct Series<'a> {
    /// The curve's name in the panel's legend.
    pub label: String,
    /// The sample times (borrowed: a panel's curves often share one time column).
    pub t: &'a [f64],
    /// The values at `t`, in the panel's display unit; drawn up to the shorter of the two.
    pub y: Vec<f64>,
}

/// One panel: curves over time with a common y axis.
#[derive(Debug, Clone)]
pub struct Panel<'a> {
    /// The caption above the panel.
    pub title: String,
    /// The y axis's label, unit included (`psi [deg]`).
    pub y_label: String,
    /// The x axis's label; `None`: time \[s\].
    pub x_label: Option<String>,
    /// The curves, coloured in order.
    pub series: Vec<Series<'a>>,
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

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 1.0, hi + 1.0);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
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
    root.titled(title, ("sans-serif", 22))
        .map_err(|e| e.to_string())
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
    text: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let root = titled(root, title, text)?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (area, panel) in areas.iter().zip(panels) {
        let t_all = panel.series.iter().flat_map(|s| s.t.iter().copied());
        let (t0, t1) = range(t_all);
        let (y0, y1) = range(panel.series.iter().flat_map(|s| s.y.iter().copied()));
        let mut builder = ChartBuilder::on(area);
        builder
            .margin(8)
            .x_label_area_size(if text { 30 } else { 5 })
            .y_label_area_size(if text { 60 } else { 5 });
        if text {
            builder.caption(&panel.title, ("sans-serif", 16));
        }
        let mut chart = builder
            .build_cartesian_2d(t0..t1, y0..y1)
            .map_err(|e| e.to_string())?;
        let mut mesh = chart.configure_mesh();
        if text {
            mesh.x_desc(panel.x_label.as_deref().unwrap_or("time [s]"))
                .y_desc(panel.y_label.as_str());
        } else {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(|e| e.to_string())?;
        for (k, s) in panel.series.iter().enumerate() {
            let color = COLORS[k % COLORS.len()];
            let drawn = chart
                .draw_series(LineSeries::new(decimate(s.t, &s.y), color.stroke_width(2)))
                .map_err(|e| e.to_string())?;
            if text {
                drawn.label(s.label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                });
            }
        }
        if text && !panel.series.is_empty() {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .draw()
                .map_err(|e| e.to_string())?;
        }
    }
    root.present().map_err(|e| e.to_string())
}

/// Pixel size of a figure with `panels` stacked panels.
fn size(panels: usize) -> (u32, u32) {
    (1000, 80 + 260 * panels.max(1) as u32)
}

/// The file extensions [`write_figure`] writes, in its order.
pub const FORMATS: [&str; 2] = experiment::products::FIGURE_FORMATS;

/// Writes `dir/stem.png` and `dir/stem.svg`; returns both paths.
pub fn write_figure(
    dir: &Path,
    stem: &str,
    title: &str,
    panels: &[Panel],
) -> Result<Vec<PathBuf>, PlotError> {
    let text = fonts_available();
    write_png_svg(
        dir,
        stem,
        size(panels.len()),
        |a| draw(a, title, panels, text),
        |a| draw(a, title, panels, text),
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

/// A panel of boxes side by side (e.g. one per controller mode).
#[derive(Debug, Clone)]
pub struct BoxPanel {
    /// The caption above the panel.
    pub title: String,
    /// The y axis's label, unit included.
    pub y_label: String,
    /// The boxes, left to right.
    pub boxes: Vec<BoxStats>,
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
    let cols = panels.len().clamp(1, 3);
    let rows = panels.len().div_ceil(cols).max(1);
    let areas = root.split_evenly((rows, cols));
    for (area, panel) in areas.iter().zip(panels) {
        let n = panel.boxes.len().max(1);
        let (y0, y1) = range(panel.boxes.iter().flat_map(|b| [b.p5, b.max]));
        let mut builder = ChartBuilder::on(area);
        builder
            .margin(8)
            .x_label_area_size(if text { 24 } else { 5 })
            .y_label_area_size(if text { 60 } else { 5 });
        if text {
            builder.caption(&panel.title, ("sans-serif", 14));
        }
        let mut chart = builder
            .build_cartesian_2d(-0.5..n as f64 - 0.5, y0..y1)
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
        let mut mesh = chart.configure_mesh();
        mesh.disable_x_mesh()
            .x_labels(n * 2 + 1)
            .x_label_formatter(&label_of);
        if text {
            mesh.y_desc(panel.y_label.as_str());
        } else {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(|e| e.to_string())?;
        for (k, b) in panel.boxes.iter().enumerate() {
            let (x, color) = (k as f64, COLORS[k % COLORS.len()]);
            let style = color.stroke_width(2);
            let line = |a: (f64, f64), c: (f64, f64)| PathElement::new(vec![a, c], style);
            chart
                .draw_series([
                    line((x, b.p5), (x, b.p25)),
                    line((x, b.p75), (x, b.p95)),
                    line((x - 0.15, b.p5), (x + 0.15, b.p5)),
                    line((x - 0.15, b.p95), (x + 0.15, b.p95)),
                    line((x - 0.3, b.p50), (x + 0.3, b.p50)),
                ])
                .map_err(|e| e.to_string())?;
            chart
                .draw_series([Rectangle::new([(x - 0.3, b.p25), (x + 0.3, b.p75)], style)])
                .map_err(|e| e.to_string())?;
            chart
                .draw_series([Cross::new((x, b.max), 5, style)])
                .map_err(|e| e.to_string())?;
        }
    }
    root.present().map_err(|e| e.to_string())
}

/// Writes `dir/stem.png` and `dir/stem.svg` of box panels, three to a row; returns both.
pub fn write_box_figure(
    dir: &Path,
    stem: &str,
    title: &str,
    panels: &[BoxPanel],
) -> Result<Vec<PathBuf>, PlotError> {
    let text = fonts_available();
    let rows = panels.len().div_ceil(3).max(1) as u32;
    write_png_svg(
        dir,
        stem,
        (1200, 60 + 260 * rows),
        |a| draw_boxes(a, title, panels, text),
        |a| draw_boxes(a, title, panels, text),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png_size(path: &Path) -> (u32, u32) {
        let b = std::fs::read(path).unwrap();
        assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
        assert_eq!(&b[12..16], b"IHDR");
        let w = u32::from_be_bytes(b[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(b[20..24].try_into().unwrap());
        (w, h)
    }

    fn assert_svg_is_xml(path: &Path) {
        let text = std::fs::read_to_string(path).unwrap();
        let mut reader = quick_xml::Reader::from_str(&text);
        let mut root = None;
        let mut elements = 0;
        loop {
            match reader.read_event() {
                Ok(quick_xml::events::Event::Start(e)) | Ok(quick_xml::events::Event::Empty(e)) => {
                    elements += 1;
                    if root.is_none() {
                        root = Some(e.name().as_ref().to_string());
                    }
                }
                Ok(quick_xml::events::Event::Eof) => break,
                Ok(_) => {}
                Err(e) => panic!("{} is not XML: {e}", path.display()),
            }
        }
        assert_eq!(root.as_deref(), Some("svg"));
        assert!(elements > 10, "SVG has content");
    }

    #[test]
    fn figure_files_are_valid_png_and_svg() {
        let dir = tempfile::tempdir().unwrap();
        let t: Vec<f64> = (0..20_000).map(|i| i as f64 * 1e-3).collect();
        let panels = vec![
            Panel {
                title: "Elevation".into(),
                y_label: "psi [deg]".into(),
                x_label: None,
                series: vec![
                    Series {
                        label: "psi".into(),
                        t: &t,
                        y: t.iter().map(|t| t.sin()).collect(),
                    },
                    Series {
                        label: "psi_ref".into(),
                        t: &t,
                        y: vec![0.5; t.len()],
                    },
                ],
            },
            Panel {
                title: "Input".into(),
                y_label: "u1 [MU]".into(),
                x_label: None,
                series: vec![Series {
                    label: "u1".into(),
                    t: &t,
                    y: vec![0.0; t.len()],
                }],
            },
        ];
        let files = write_figure(dir.path(), "fig", "Test figure", &panels).unwrap();
        assert_eq!(files.len(), 2);
        // 1000 px wide, 80 px of title and 260 px per panel.
        assert_eq!(png_size(&files[0]), (1000, 600));
        assert_svg_is_xml(&files[1]);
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
            x_label: None,
            series: vec![Series {
                label: "a".into(),
                t: &t,
                y: vec![0.0, 1.0],
            }],
        }];
        let err =
            write_figure(Path::new("/nonexistent-dir/plots"), "fig", "t", &panels).unwrap_err();
        assert!(err.path.contains("/nonexistent-dir/plots/fig.png"), "{err}");
    }
}

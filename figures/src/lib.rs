#![warn(missing_docs)]

//! Figures of runs, comparisons, sweeps and fits, as PNG and SVG a paper could print: [`plot`]
//! draws panels over `plotters` (legends beside the data, ticks without `-0.0`, linear or log
//! axes, a palette of twelve distinct colours) and reads an SVG back for tests ([`plot::svg`]);
//! [`run`] says which figures a run and a comparison produce (the paper's Figs. 4–9
//! counterparts) from the experiment's axes and motors, in ψ, φ and physical units.
//!
//! One panel of two curves, written as `step.png` and `step.svg` (text needs a TrueType font,
//! see [`plot`]; without one the curves are drawn all the same):
//!
//! ```
//! use figures::{Panel, Series, Style, write_figure};
//!
//! let t: Vec<f64> = (0..=500).map(|i| i as f64 * 0.01).collect();
//! let panel = Panel {
//!     title: "Elevation after a step".into(),
//!     y_label: "elevation ψ [deg]".into(),
//!     series: vec![
//!         // The reference first: drawn beneath.
//!         Series {
//!             label: "reference ψ_ref".into(),
//!             t: &t,
//!             y: vec![10.0; t.len()],
//!             style: Style::reference(),
//!         },
//!         Series {
//!             label: "measured ψ".into(),
//!             t: &t,
//!             y: t.iter().map(|t| 10.0 * (1.0 - (-t).exp())).collect(),
//!             ..Series::default()
//!         },
//!     ],
//!     ..Panel::default()
//! };
//! let dir = tempfile::tempdir().unwrap();
//! let files = write_figure(dir.path(), "step", "A step", &[panel]).unwrap();
//! assert_eq!(files, [dir.path().join("step.png"), dir.path().join("step.svg")]);
//! let png = std::fs::read(&files[0]).unwrap();
//! assert_eq!(&png[1..4], b"PNG");
//! // 1600 px wide; 64 px of title and 400 px per panel high.
//! assert_eq!(png[16..24], [0, 0, 0x06, 0x40, 0, 0, 0x01, 0xd0]);
//! let svg = figures::plot::svg::Svg::read(&files[1]);
//! if figures::fonts_available() {
//!     assert!(svg.has_text("elevation ψ [deg]") && svg.has_text("measured ψ"));
//! }
//! ```

pub mod plot;
pub mod run;

pub use plot::{
    FORMATS, Marker, PALETTE, Panel, PlotError, Rgb, Series, Style, fonts_available, write_figure,
    write_figure_grid,
};
pub use run::{Units, compare_figures, draw_run, recorded_figure, run_figures};

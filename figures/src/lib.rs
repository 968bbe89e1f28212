#![warn(missing_docs)]

//! Figures of runs, comparisons, sweeps and fits, as PNG and SVG: [`plot`] draws stacked
//! time-series panels over `plotters`; [`run`] says which figures a run and a comparison
//! produce (the paper's Figs. 4–9 counterparts) from the experiment's axes and motors.
//!
//! One panel of two curves, written as `step.png` and `step.svg` (text needs a TrueType font,
//! see [`plot`]; without one the curves are drawn all the same):
//!
//! ```
//! use figures::{Panel, Series, write_figure};
//!
//! let t: Vec<f64> = (0..=500).map(|i| i as f64 * 0.01).collect();
//! let panel = Panel {
//!     title: "Elevation".into(),
//!     y_label: "psi [deg]".into(),
//!     x_label: None, // time [s]
//!     series: vec![
//!         Series {
//!             label: "psi".into(),
//!             t: &t,
//!             y: t.iter().map(|t| 10.0 * (1.0 - (-t).exp())).collect(),
//!         },
//!         Series {
//!             label: "psi_ref".into(),
//!             t: &t,
//!             y: vec![10.0; t.len()],
//!         },
//!     ],
//! };
//! let dir = tempfile::tempdir().unwrap();
//! let files = write_figure(dir.path(), "step", "A step", &[panel]).unwrap();
//! assert_eq!(files, [dir.path().join("step.png"), dir.path().join("step.svg")]);
//! let png = std::fs::read(&files[0]).unwrap();
//! assert_eq!(&png[1..4], b"PNG");
//! // 1000 px wide; 80 px of title and 260 px per panel high.
//! assert_eq!(png[16..24], [0, 0, 0x03, 0xe8, 0, 0, 0x01, 0x54]);
//! assert!(std::fs::read_to_string(&files[1]).unwrap().contains("<svg"));
//! ```

pub mod plot;
pub mod run;

pub use plot::{FORMATS, Panel, PlotError, Series, fonts_available, write_figure};
pub use run::{compare_figures, draw_run, recorded_figure, run_figures};

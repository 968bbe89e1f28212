//! Figures of runs, comparisons, sweeps and fits, as PNG and SVG: [`plot`] draws stacked
//! time-series panels over `plotters`; [`run`] says which figures a run and a comparison
//! produce (the paper's Figs. 4–9 counterparts) from the experiment's axes and motors.

pub mod plot;
pub mod run;

pub use plot::{FORMATS, Panel, PlotError, Series, fonts_available, write_figure};
pub use run::{compare_figures, draw_run, recorded_figure, run_figures};

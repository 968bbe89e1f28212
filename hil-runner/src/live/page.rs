//! The page and its assets, compiled in (the server reads no files).

pub const INDEX: &str = include_str!("../../web/index.html");
pub const SCRIPT: &str = include_str!("../../web/live.js");
pub const UPLOT_JS: &str = include_str!("../../web/vendor/uplot/uPlot.iife.min.js");
pub const UPLOT_CSS: &str = include_str!("../../web/vendor/uplot/uPlot.min.css");

//! The page and its assets, compiled in (the server reads no files). uPlot comes from the npm
//! registry (uplot@1.6.32, pinned by `web/package-lock.json`), checked by the build script.

pub const INDEX: &str = include_str!("../web/index.html");
pub const SCRIPT: &str = include_str!("../web/live.js");
pub const UPLOT_JS: &str = include_str!(concat!(env!("OUT_DIR"), "/uPlot.iife.min.js"));
pub const UPLOT_CSS: &str = include_str!(concat!(env!("OUT_DIR"), "/uPlot.min.css"));
/// uPlot's MIT licence, which goes with every copy of it (served at `/licenses`).
pub const UPLOT_LICENSE: &str = include_str!(concat!(env!("OUT_DIR"), "/LICENSE"));

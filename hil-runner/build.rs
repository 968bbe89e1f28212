//! Link settings for every binary of this crate (the CLI, tests, benchmarks).
//!
//! `bench` runs the plant and controller models in-process as plain Rust, so both model
//! crates are linked. Each also defines the FMI 2.0 C entry points (`fmi2DoStep`, …) for
//! its own FMU library; in one executable these unused duplicates would be a link error.
//! None of them is called here, and an executable exports no symbols to the FMU libraries
//! it loads, so the linker may keep either copy.

fn main() {
    println!("cargo:rustc-link-arg=-Wl,--allow-multiple-definition");
}

//! Compiles the variadic FMI logger callback (C, because stable Rust cannot define one).

fn main() {
    println!("cargo:rerun-if-changed=csrc/logger.c");
    cc::Build::new()
        .file("csrc/logger.c")
        .warnings(true)
        .compile("fmi_import_logger");
}

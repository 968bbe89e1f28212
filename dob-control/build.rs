//! The parameters' defaults from the model description (the one source of truth).
fn main() {
    let dir = std::path::PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    fmu_build::generate_starts(
        dir.join("../modelDescription/DOBController.xml"),
        "starts.rs",
    );
}

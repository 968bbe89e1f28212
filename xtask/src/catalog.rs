//! The FMUs this project ships, in one table: which crate builds each one, the library Cargo
//! produces, the model description it is packed with, and where its documentation lives.

/// One FMU to build and pack. Paths are relative to the workspace root.
#[derive(Debug, Clone, Copy)]
pub struct FmuSpec {
    /// Archive name without extension: `dist/<name>.fmu`.
    pub name: &'static str,
    /// Cargo package that builds the shared library.
    pub crate_name: &'static str,
    /// File Cargo writes into `target/release/` (`lib<crate>.so`, dashes as underscores).
    pub lib_file: &'static str,
    /// The model description, copied verbatim as `modelDescription.xml`.
    pub xml: &'static str,
    /// Every file in it goes to `documentation/`; `index.html` must be there.
    pub doc_dir: &'static str,
    /// The Real parameter that is the period of the model's sample clock, for an FMI 3.0
    /// Scheduled Execution archive `dist/fmi3/<name>SE.fmu` (the model's `SAMPLE_PERIOD` names
    /// the same parameter); `None`: no such archive.
    pub sample_period: Option<&'static str>,
}

pub const FMUS: [FmuSpec; 2] = [
    FmuSpec {
        name: "CE150Plant",
        crate_name: "fmu-plant",
        lib_file: "libfmu_plant.so",
        xml: "modelDescription/CE150Plant.xml",
        doc_dir: "fmu-plant/doc",
        sample_period: None,
    },
    FmuSpec {
        name: "DOBController",
        crate_name: "fmu-controller",
        lib_file: "libfmu_controller.so",
        xml: "modelDescription/DOBController.xml",
        doc_dir: "fmu-controller/doc",
        sample_period: Some("Ts"),
    },
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lib_file_follows_cargo_naming() {
        for spec in FMUS {
            let expected = format!("lib{}.so", spec.crate_name.replace('-', "_"));
            assert_eq!(spec.lib_file, expected, "{}", spec.name);
        }
    }
}

//! fmu-build

//! fmu-export

//! fmu-controller

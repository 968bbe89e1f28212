//! fmi-import

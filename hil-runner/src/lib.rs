//! hil-runner

//! hybrid-ode

//! Mechanical components against analytical solutions.

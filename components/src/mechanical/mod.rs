//! Mechanical (translational) components (force / velocity ports).

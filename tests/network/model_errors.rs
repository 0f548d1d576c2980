//! Bad model files give clear errors with line and column.

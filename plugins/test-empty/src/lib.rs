//! Test plugin: a library with the export line and nothing to export (no
//! `inventory::submit!`), as a crate whose registrations were forgotten or compiled out. The
//! program loads it with a warning that it adds no types.

percussim_core::export_plugin!(name = "test-empty");

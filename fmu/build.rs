//! Compiles the importer's C logger (`src/import/logger.c`): an FMU's logger is variadic, and
//! only C can receive a variable argument list on stable Rust.

fn main() {
    println!("cargo:rerun-if-changed=src/import/logger.c");
    cc::Build::new()
        .file("src/import/logger.c")
        .warnings(true)
        .compile("percussim_fmi_logger");
}

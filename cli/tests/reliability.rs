//! Reliability (issue 13): inputs that once crashed the program or lost results, and the
//! messages a user sees for them — each through the built binary, as a user meets it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn percussim() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_percussim"));
    cmd.env_remove("PERCUSSIM_PLUGIN_PATH");
    cmd
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "percussim-reliability-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The run failed with exit code 1 — an error message, not a signal or an abort.
fn assert_clean_failure(o: &Output) {
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(o.status.signal(), None, "killed by a signal: {}", stderr(o));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(o));
}

/// `percussim check` of `text` written to `dir/name`.
fn check(dir: &Path, name: &str, text: &str) -> Output {
    let model = dir.join(name);
    std::fs::write(&model, text).unwrap();
    percussim().arg("check").arg(&model).output().unwrap()
}

const STEEL: &str = r#"
[structure]
end_time_s = 1e-5

[[structure.material]]
name = "steel"
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.3
density_kg_m3 = 7850.0
"#;

// --- item 2: counts from files and flags are not trusted for an allocation ---

#[test]
fn a_gmsh_count_the_file_cannot_hold_is_a_located_error() {
    let dir = temp_dir("gmsh-count");
    // The header claims 10^12 nodes (once: `memory allocation of 8000000000000 bytes failed`).
    std::fs::write(
        dir.join("huge.msh"),
        "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 1000000000000 1 1000000000000\n\
         3 1 0 1000000000000\n1\n0 0 0\n$EndNodes\n",
    )
    .unwrap();
    let o = check(
        &dir,
        "m.toml",
        &format!(
            "{STEEL}\n[[structure.part]]\nname = \"rod\"\nmaterial = \"steel\"\n\
             mesh = {{ kind = \"gmsh\", file = \"huge.msh\" }}\n"
        ),
    );
    assert_clean_failure(&o);
    let err = stderr(&o);
    assert!(
        err.contains(
            "huge.msh: line 6: node block's node count 1000000000000 is more than the file holds"
        ),
        "{err}"
    );
}

#[test]
fn mesh_divisions_of_too_many_elements_are_refused() {
    let dir = temp_dir("divisions");
    let o = check(
        &dir,
        "m.toml",
        &format!(
            "{STEEL}\n[[structure.part]]\nname = \"rod\"\nmaterial = \"steel\"\n\
             mesh = {{ kind = \"block\", size_m = [0.01, 0.01, 0.1], divisions = [100000, 100000, 100000] }}\n"
        ),
    );
    assert_clean_failure(&o);
    let err = stderr(&o);
    assert!(
        err.contains("m.toml:") && err.contains("block divisions: they make 1000000000000000 elements, more than the 10000000 one mesh may have"),
        "{err}"
    );
}

#[test]
fn a_thread_count_and_gap_points_beyond_reason_are_refused() {
    let dir = temp_dir("threads");
    let part = "\n[[structure.part]]\nname = \"rod\"\nmaterial = \"steel\"\n\
                mesh = { kind = \"block\", size_m = [0.01, 0.01, 0.1], divisions = [1, 1, 2] }\n";
    let o = check(
        &dir,
        "m.toml",
        &format!(
            "{}{part}",
            STEEL.replace("end_time_s = 1e-5", "end_time_s = 1e-5\nthreads = 1000000")
        ),
    );
    assert_clean_failure(&o);
    let err = stderr(&o);
    assert!(
        err.contains("1000000 threads asked for; at most 1024"),
        "{err}"
    );

    let film = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/piston_oil_film.toml"
    ))
    .unwrap()
    .replace(
        "max_pressure_pa = 1.0e8 }",
        "max_pressure_pa = 1.0e8, gap_points = 1000000000000 }",
    );
    assert!(film.contains("gap_points"));
    let o = check(&dir, "film.toml", &film);
    assert_clean_failure(&o);
    let err = stderr(&o);
    assert!(
        err.contains("gap_points from 2 to 100000 (got 1000000000000)"),
        "{err}"
    );
}

#[test]
fn a_line_whose_delay_is_too_many_steps_is_refused() {
    let dir = temp_dir("line");
    // T = L/a = 1e5 m / sqrt(1e3/2e4) m/s = 4.5e5 s: 4.5e11 steps of 1 µs (once: an abort).
    let o = check(
        &dir,
        "m.toml",
        r#"
[simulation]
time_step_s = 1e-6
stop_time_s = 1e-3

[[component]]
name = "supply"
type = "hydraulic.pressure_source"
parameters = { p = 100e5 }

[[component]]
name = "inlet"
type = "hydraulic.turbulent_orifice"
parameters = { A = 1e-6 }

[[component]]
name = "pipe"
type = "hydraulic.line"
parameters = { L = 1e5, beta = 1e3, rho = 2e4 }

[[component]]
name = "outlet"
type = "hydraulic.turbulent_orifice"
parameters = { A = 1e-6 }

[[component]]
name = "tank"
type = "hydraulic.tank"

[network]
connections = [
  ["supply.P1", "inlet.P1"],
  ["inlet.P2", "pipe.P1"],
  ["pipe.P2", "outlet.P1"],
  ["outlet.P2", "tank.P1"],
]
"#,
    );
    assert_clean_failure(&o);
    let err = stderr(&o);
    assert!(err.contains("pipe"), "{err}");
    assert!(
        err.contains("more than the 16777216 a line may hold"),
        "{err}"
    );
}

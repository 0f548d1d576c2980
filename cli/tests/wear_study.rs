//! `percussim study wear` on `models/ref200-fsi.toml`: two short conditions from the start of
//! the first return stroke, with the housing's oil on the liner's outside. At 150 bar the bore
//! in chamber A (at tank) is squeezed by 13 µm (Lamé), less than the 20 µm clearance: no wear.
//! At 400 bar Lamé says 35 µm: the clearance closes at the collar's upper end, which is in the
//! squeezed bore, and both the piston and the liner wear there.

use std::path::{Path, PathBuf};
use std::process::Command;

fn model(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../models")
        .join(name)
}

#[test]
fn wear_appears_once_the_squeezed_liner_closes_the_clearance() {
    let out = std::env::temp_dir().join(format!("percussim-wear-study-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = Command::new(env!("CARGO_BIN_EXE_percussim"))
        .args(["study", "wear"])
        .arg(model("ref200-fsi.toml"))
        .args([
            "--pressures",
            "150e5,400e5",
            "--stop-time",
            "4e-4",
            "--no-misaligned",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("wear_study.json")).unwrap())
            .unwrap();
    let cases = json["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    let f = |c: &serde_json::Value, k: &str| c[k].as_f64().unwrap_or_else(|| panic!("{k}: {c}"));
    let (low, high) = (&cases[0], &cases[1]);
    eprintln!(
        "wear study: 150 bar: Max Δp {:.1} bar, Lamé {:.2} µm, smallest gap {:.2} µm, deepest {:e} m; \
         400 bar: Max Δp {:.1} bar, Lamé {:.2} µm, smallest gap {:.2} µm, deepest {:e} m",
        f(low, "max_dp_pa") / 1e5,
        f(low, "lame_squeeze_m") * 1e6,
        low["min_gap_m"]["collar"].as_f64().unwrap() * 1e6,
        f(low, "max_depth_m"),
        f(high, "max_dp_pa") / 1e5,
        f(high, "lame_squeeze_m") * 1e6,
        high["min_gap_m"]["collar"].as_f64().unwrap() * 1e6,
        f(high, "max_depth_m"),
    );
    // Max Δp: the supply pressure outside against the tank pressure in chamber A (and a start
    // transient of a few bar at most).
    for (c, p) in [(low, 150e5), (high, 400e5)] {
        let dp = f(c, "max_dp_pa");
        assert!(
            dp > p - 3e5 - 1e5 && dp < p * 1.15,
            "Max Δp {dp:e} at {p:e}"
        );
        // The Lamé squeeze is that of the liner's tube at Max Δp.
        let u = 2.0 * dp * 0.045f64.powi(2) * 0.034664653223954
            / (2.1e11 * (0.045f64.powi(2) - 0.034664653223954f64.powi(2)));
        assert!((f(c, "lame_squeeze_m") / u - 1.0).abs() < 1e-9);
    }
    assert!(f(low, "lame_squeeze_m") < 20e-6 && f(high, "lame_squeeze_m") > 20e-6);
    // Below the clearance: a film is left, no wear anywhere.
    assert_eq!(low["result"], "no wear", "{low}");
    assert_eq!(f(low, "max_depth_m"), 0.0);
    assert!(low["min_gap_m"]["collar"].as_f64().unwrap() > 3e-6, "{low}");
    // Above it: the piston touches the bore and both wear, at the collar's upper end (z from
    // 0.13 to 0.255 m at the start) in chamber A's squeezed bore.
    assert_eq!(high["result"], "wear", "{high}");
    assert!(
        high["min_gap_m"]["collar"].as_f64().unwrap() <= 0.0,
        "{high}"
    );
    let wear = high["wear"].as_array().unwrap();
    for side in ["a", "b"] {
        let w = wear
            .iter()
            .find(|w| w["contact"] == "metal_collar" && w["side"] == side)
            .unwrap_or_else(|| panic!("metal_collar side {side}: {high}"));
        assert!(f(w, "max_depth_m") > 0.0, "{w}");
        let z = f(w, "max_at_z_m");
        assert!(z > 0.2 && z < 0.27, "deepest at z = {z} on side {side}");
    }
    // Scaled by the default operating time: 21.4 Hz × 3600 s cycles in 1 h.
    let scaled = f(high, "scaled_max_depth_m") / f(high, "max_depth_m");
    assert!(
        (scaled / (21.4 * 3600.0) - 1.0).abs() < 1e-12,
        "scale {scaled}"
    );
    assert_eq!(json["cycles_per_hour"].as_f64(), Some(21.4 * 3600.0));
    for png in [
        "plots/wear_study.png",
        "condition_2_400bar/plots/wear_map_metal_collar.png",
        "condition_2_400bar/plots/wear_map_metal_collar_b.png",
    ] {
        assert!(
            std::fs::metadata(out.join(png))
                .map(|m| m.len())
                .unwrap_or(0)
                > 5_000,
            "{png}"
        );
    }
    let md = std::fs::read_to_string(out.join("wear_study.md")).unwrap();
    assert!(md.contains("lower bound"), "{md}");
    let csv = std::fs::read_to_string(out.join("wear_study.csv")).unwrap();
    assert!(csv.lines().count() >= 5, "{csv}");
    let _ = std::fs::remove_dir_all(&out);
}

/// What the study cannot run is refused before anything runs, saying why: a model without a
/// structure, a model without the housing coupling the default setup switches on, a template
/// that is not `{p}` or `{p*K}`, a pressure that is not positive.
#[test]
fn wear_study_refuses_what_it_cannot_run() {
    let out = std::env::temp_dir().join(format!("percussim-wear-refused-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let run = |model_file: &str, extra: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_percussim"))
            .args(["study", "wear"])
            .arg(model(model_file))
            .args(extra)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            !o.status.success(),
            "{model_file} {extra:?} was not refused"
        );
        format!(
            "{}\n{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        )
    };
    let t = run("ref200.toml", &[]);
    assert!(t.contains("needs a coupled model"), "{t}");
    let t = run("ref200-elastic.toml", &[]);
    assert!(t.contains("--setup") && t.contains("liner_housing"), "{t}");
    let t = run("ref200-fsi.toml", &["--condition-set", "supply.p={p+1e5}"]);
    assert!(t.contains("{p*K}"), "{t}");
    let t = run("ref200-fsi.toml", &["--pressures", "150e5,-1"]);
    assert!(t.contains("not a positive number"), "{t}");
    let t = run("ref200-fsi.toml", &["--hours", "0"]);
    assert!(t.contains("--hours"), "{t}");
    assert!(
        !out.join("condition_1_150bar").exists() && !out.join("condition_1_207bar").exists(),
        "nothing runs"
    );
    let _ = std::fs::remove_dir_all(&out);
}

//! The radiated noise indicator (book: structure.md#radiated-noise-indicator): the equivalent
//! radiated power `ERP(t) = ρc·Σ A·v_n²` of a surface, against the closed form of a surface in
//! rigid translation, and its time mean against the harmonic `½·ρc·A·v̂²`.

use percussim_core::structure::radiation::{
    power_level_db, AIR_DENSITY_KG_M3, AIR_SOUND_SPEED_M_S,
};
use percussim_core::structure::{
    ConstraintSpec, IntegrationParameters, PartOptions, Structure, StructureBuilder, TimeFunction,
};

use super::common::{bar, rel, steel_nu0};

const SIDE: f64 = 0.01;
const L: f64 = 0.1;

fn free_bar(v0: [f64; 3]) -> Structure {
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(steel_nu0()).unwrap();
    let opts = PartOptions {
        initial_velocity_m_s: v0,
        ..Default::default()
    };
    b.add_part("bar", "steel", bar(SIDE, L, 20, 0.0), opts)
        .unwrap();
    b.build().unwrap()
}

/// A free bar translating at `v = (vx, 0, vz)`: its end face radiates `ρc·A_end·vz²`, a side
/// face `ρc·A_side·vx²`, the face whose normal is across the motion nothing — at the start and
/// after it has moved (rigid translation leaves areas and normals as they are).
#[test]
fn a_translating_surface_radiates_rho_c_a_vn_squared() {
    let (vx, vz) = (0.3, 2.0);
    let mut s = free_bar([vx, 0.0, vz]);
    let rho_c = AIR_DENSITY_KG_M3 * AIR_SOUND_SPEED_M_S;
    let (end, side) = (SIDE * SIDE, SIDE * L);
    for _ in 0..2 {
        let face = |name: &str| {
            let segments = s.segment_set(name).unwrap().to_vec();
            s.equivalent_radiated_power_w(&segments, rho_c)
        };
        let (e_end, e_side, e_across) = (face("bar.zmax"), face("bar.xmin"), face("bar.ymin"));
        eprintln!(
            "translating bar at t = {:.3e} s: end {e_end:.6e} W vs {:.6e}, side {e_side:.6e} W vs {:.6e}, across {e_across:.1e} W",
            s.time_s(),
            rho_c * end * vz * vz,
            rho_c * side * vx * vx
        );
        assert!(rel(e_end, rho_c * end * vz * vz) < 1e-12, "{e_end}");
        assert!(rel(e_side, rho_c * side * vx * vx) < 1e-12, "{e_side}");
        assert!(e_across < 1e-12 * e_end, "{e_across}");
        for _ in 0..200 {
            s.step().unwrap();
        }
    }
    // 20 °C air: ρc = 413.2 Pa·s/m; 1 W is 120 dB re 1 pW.
    assert!((rho_c - 413.21).abs() < 0.01, "{rho_c}");
    assert!((power_level_db(1.0) - 120.0).abs() < 1e-12);
}

/// `sin 2πft` over `cycles` cycles as a table of 400 points per cycle.
fn sine_table(f: f64, cycles: f64) -> Vec<[f64; 2]> {
    let points = (400.0 * cycles) as usize;
    (0..=points)
        .map(|i| {
            let t = i as f64 / points as f64 * cycles / f;
            [t, (2.0 * std::f64::consts::PI * f * t).sin()]
        })
        .collect()
}

/// The bar (20 hexes) with every node's velocity prescribed to `(0, 0, v_hat·table(t))`: rigid
/// motion along its axis.
fn harmonic_bar(table: Vec<[f64; 2]>, v_hat: f64) -> Structure {
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(steel_nu0()).unwrap();
    b.add_part(
        "bar",
        "steel",
        bar(SIDE, L, 20, 0.0),
        PartOptions::default(),
    )
    .unwrap();
    b.add_constraint(ConstraintSpec::Velocity {
        node_set: "bar.all".into(),
        dofs: 0b111,
        velocity_m_s: [0.0, 0.0, v_hat],
        scale: TimeFunction::Table(table),
    });
    b.build().unwrap()
}

/// The whole bar driven in rigid motion at `v̂ sin ωt` along its axis (a prescribed velocity on
/// every node, its time function a table of 400 points per cycle): over whole cycles the mean of
/// `ERP(t)` on an end face is the harmonic ERP `½·ρc·A·v̂²`, and its peak `ρc·A·v̂²`.
#[test]
fn the_time_mean_over_a_harmonic_vibration_is_half_rho_c_a_v_hat_squared() {
    let (v_hat, f, cycles) = (0.05, 2000.0, 5.0);
    let table = sine_table(f, cycles);
    let mut s = harmonic_bar(table, v_hat);
    let rho_c = AIR_DENSITY_KG_M3 * AIR_SOUND_SPEED_M_S;
    let end = s.segment_set("bar.zmax").unwrap().to_vec();
    let (mut sum, mut peak, mut steps) = (0.0, 0.0f64, 0usize);
    while s.time_s() + s.time_step_s() <= cycles / f * (1.0 + 1e-12) {
        s.step().unwrap();
        let erp = s.equivalent_radiated_power_w(&end, rho_c);
        sum += erp;
        peak = peak.max(erp);
        steps += 1;
    }
    let mean = sum / steps as f64;
    let harmonic = 0.5 * rho_c * SIDE * SIDE * v_hat * v_hat;
    let covered = s.time_s() * f;
    eprintln!(
        "harmonic ERP over {covered:.4} cycles at {f} Hz ({steps} steps): mean {mean:.6e} W vs ½ρcAv̂² {harmonic:.6e} W ({:.2e}), peak {peak:.6e} W vs {:.6e} W ({:.2e})",
        rel(mean, harmonic),
        2.0 * harmonic,
        rel(peak, 2.0 * harmonic)
    );
    // The steps cover the cycles to within one step, the table follows the sine to
    // (π/400)²/8 ≈ 8e-6 relative: the mean is within a step's share of the run.
    let tolerance = 1.0 / steps as f64 + 1e-4;
    assert!(rel(mean, harmonic) < tolerance, "{mean} vs {harmonic}");
    assert!(rel(peak, 2.0 * harmonic) < 1e-3, "{peak}");
}

/// A `"radiation"` history in a model file writes `erp_w` and `erp_level_db`; an unknown
/// surface and a non-positive air density are refused with what is wrong.
#[test]
fn a_radiation_history_in_a_model_file_writes_its_columns_and_bad_ones_are_refused() {
    use percussim_core::structure::StructureSection;
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/bar_impact.toml"
    ))
    .unwrap();
    let table: toml::Table = toml::from_str(&text).unwrap();
    let mut section = table["structure"].as_table().unwrap().clone();
    section.insert("end_time_s".into(), toml::Value::Float(4e-6));
    let with_history = |extra: &str| {
        let mut section = section.clone();
        let extra: toml::Table = toml::from_str(extra).unwrap();
        for (k, v) in extra {
            section.insert(k, v);
        }
        let section: StructureSection = toml::Value::Table(section).try_into().unwrap();
        section
    };
    let good = with_history(
        r#"
history = [
  { kind = "radiation", name = "noise", surface = "striker.zmin" },
  { kind = "radiation", name = "water", surface = "rod.xmin", air_density_kg_m3 = 1000.0, sound_speed_m_s = 1480.0 },
]"#,
    );
    let mut s = good.build(std::path::Path::new(".")).unwrap();
    let v0 = s.velocities()[s.segment_set("striker.zmin").unwrap()[0][0] as usize];
    let out = tempfile::tempdir().unwrap();
    s.run_with(&good.run_settings(), out.path(), &mut |_| {})
        .unwrap();
    let csv = std::fs::read_to_string(out.path().join("structure/history.csv")).unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        "time_s,noise.erp_w,noise.erp_level_db,water.erp_w,water.erp_level_db"
    );
    let first: Vec<f64> = csv
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    // At t = 0 the striker's rear face moves at its initial 10 m/s.
    let expect = AIR_DENSITY_KG_M3 * AIR_SOUND_SPEED_M_S * SIDE * SIDE * v0[2] * v0[2];
    assert!(rel(first[1], expect) < 1e-6, "{} vs {expect}", first[1]);
    assert!((first[2] - power_level_db(expect)).abs() < 1e-5);
    for (extra, needle) in [
        (
            r#"history = [{ kind = "radiation", name = "n", surface = "rod.zmaks" }]"#,
            "rod.zmaks",
        ),
        (
            r#"history = [{ kind = "radiation", name = "n", surface = "rod.zmax", air_density_kg_m3 = -1.2 }]"#,
            "air_density_kg_m3",
        ),
    ] {
        let e = with_history(extra)
            .build(std::path::Path::new("."))
            .err()
            .expect("refused")
            .to_string();
        assert!(e.contains(needle), "{e}");
    }
}

/// The band spectrum of a vibration at 1 kHz, a band centre, over 0.2 s: the 1 kHz band holds
/// the harmonic ERP `½ρc·A·v̂²` (less the filters' start-up, about 1 %), the bands two away
/// (631 and 1585 Hz) under 3 % of it (the cascade's −18 dB there), and the bands of a second
/// surface moving across its normal nothing. The CSV lists the IEC 61260 base-ten centres.
#[test]
fn the_band_spectrum_puts_a_1_khz_vibration_in_the_1_khz_band() {
    use percussim_core::structure::{HistorySpec, RunSettings};
    let (v_hat, f, cycles) = (0.05, 1000.0, 200.0);
    let mut s = harmonic_bar(sine_table(f, cycles), v_hat);
    let radiation = |name: &str, surface: &str| HistorySpec::Radiation {
        name: name.into(),
        surface: surface.into(),
        air_density_kg_m3: AIR_DENSITY_KG_M3,
        sound_speed_m_s: AIR_SOUND_SPEED_M_S,
        spectrum_min_hz: Some(100.0),
        spectrum_max_hz: Some(20_000.0),
    };
    let settings = RunSettings {
        end_time_s: cycles / f,
        output_interval_s: None,
        history_interval_s: Some(1e-4),
        history: vec![radiation("end", "bar.zmax"), radiation("side", "bar.xmin")],
        vtu: percussim_core::structure::output::VtuOptions {
            enabled: false,
            ..Default::default()
        },
    };
    let out = tempfile::tempdir().unwrap();
    s.run_with(&settings, out.path(), &mut |_| {}).unwrap();
    let read = |name: &str| -> Vec<Vec<f64>> {
        let text =
            std::fs::read_to_string(out.path().join(format!("structure/erp_{name}_bands.csv")))
                .unwrap();
        assert_eq!(
            text.lines().next().unwrap(),
            "band_centre_hz,lower_hz,upper_hz,erp_w,erp_level_db"
        );
        text.lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect()
    };
    let end = read("end");
    assert_eq!(end.len(), 24, "100 Hz to 20 kHz: 24 bands");
    let band = |hz: f64| {
        end.iter()
            .find(|r| (r[0] / hz - 1.0).abs() < 0.02)
            .unwrap_or_else(|| panic!("no {hz} Hz band in {end:?}"))[3]
    };
    let harmonic = 0.5 * AIR_DENSITY_KG_M3 * AIR_SOUND_SPEED_M_S * SIDE * SIDE * v_hat * v_hat;
    let (at, below, above) = (band(1000.0), band(631.0), band(1585.0));
    eprintln!(
        "1 kHz vibration: 1 kHz band {at:.5e} W vs ½ρcAv̂² {harmonic:.5e} W ({:.2e}); 631 Hz band {:.2e}, 1585 Hz band {:.2e} of it",
        rel(at, harmonic),
        below / at,
        above / at
    );
    assert!(rel(at, harmonic) < 0.02, "{at} vs {harmonic}");
    assert!(
        below < 0.03 * at && above < 0.03 * at,
        "{below} {above} vs {at}"
    );
    assert!((end[0][0] - 100.0).abs() < 1e-9 && (end[0][1] - 89.125).abs() < 1e-3);
    let side = read("side");
    assert!(side.iter().all(|r| r[3] < 1e-20 * at), "{side:?}");
}

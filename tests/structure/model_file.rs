//! The `[structure]` table: parse the example model, build it, run it and check its outputs.

use std::path::PathBuf;

use percussim_core::structure::StructureSection;

#[derive(serde::Deserialize)]
struct Wrapper {
    structure: StructureSection,
}

fn models_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("models")
}

#[test]
fn bar_impact_model_file_runs_and_writes_outputs() {
    let text = std::fs::read_to_string(models_dir().join("bar_impact.toml")).unwrap();
    let w: Wrapper = toml::from_str(&text).unwrap();
    let mut s = w.structure.build(&models_dir()).unwrap();
    let out = std::env::temp_dir().join(format!("percussim_bar_impact_{}", std::process::id()));
    let mut last = 0.0;
    let summary = s
        .run_with(&w.structure.run_settings(), &out, &mut |f| last = f)
        .unwrap();
    assert!((last - 1.0).abs() < 1e-12);
    let dir = out.join("structure");
    for f in [
        "structure.pvd",
        "history.csv",
        "energy.csv",
        "energy_report.txt",
        "frame_00000.vtu",
    ] {
        assert!(dir.join(f).is_file(), "missing {f}");
    }
    // Frames: the initial one, one every round(20 µs/Δt) steps before the last step, the final one.
    let pvd = std::fs::read_to_string(dir.join("structure.pvd")).unwrap();
    let every = (2e-5 / summary.time_step_s).round() as u64;
    let expected = 2 + ((summary.steps - 1) / every) as usize;
    assert!(expected >= 5);
    assert_eq!(pvd.matches("<DataSet").count(), expected);
    let vtu = std::fs::read_to_string(dir.join("frame_00001.vtu")).unwrap();
    for field in [
        "displacement",
        "velocity",
        "contact_pressure",
        "stress",
        "von_mises",
        "part_id",
    ] {
        assert!(
            vtu.contains(&format!("Name=\"{field}\"")),
            "VTU lacks {field}"
        );
    }
    // Eq. 19 from the history CSV: W = (A c0/E) ∫σ² dt ≈ ½ m v0² = 3.925 J.
    let csv = std::fs::read_to_string(dir.join("history.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "rod_section.sigma_n_pa")
        .unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let dt = rows[1][0] - rows[0][0];
    let (e, c0, a) = (2.1e11, (2.1e11f64 / 7850.0).sqrt(), 1e-4);
    let w_eq19: f64 = a * c0 / e * rows.iter().map(|r| r[col] * r[col] * dt).sum::<f64>();
    eprintln!("model file: Eq. 19 energy {w_eq19:.4} J vs 3.925 J; summary {} steps, {:.3e} element-cycles/s", summary.steps, summary.element_cycles_per_s);
    assert!((w_eq19 - 3.925).abs() / 3.925 < 0.03);
    assert!(
        summary.energy.balance_error_j.abs() < 0.01 * 3.925,
        "energy balance {}",
        summary.energy.balance_error_j
    );
    let json = serde_json::to_string(&summary).unwrap();
    assert!(json.contains("\"steps\""));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn unknown_fields_are_rejected() {
    let bad = r#"
[structure]
end_time_s = 1e-5
stop_time = 3

[[structure.material]]
name = "steel"
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.3
density_kg_m3 = 7850.0
"#;
    let err = toml::from_str::<Wrapper>(bad).err().expect("must fail");
    assert!(err.to_string().contains("stop_time"), "{err}");
    let bad_mesh = r#"
[structure]
end_time_s = 1e-5
[[structure.part]]
name = "p"
material = "steel"
mesh = { kind = "block", size_m = [1.0, 1.0, 1.0], divisions = [1, 1, 1], radius = 2.0 }
"#;
    assert!(toml::from_str::<Wrapper>(bad_mesh).is_err());
    let unknown_set = r#"
[structure]
end_time_s = 1e-5
[[structure.material]]
name = "steel"
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.3
density_kg_m3 = 7850.0
[[structure.part]]
name = "p"
material = "steel"
mesh = { kind = "block", size_m = [0.01, 0.01, 0.01], divisions = [1, 1, 1] }
[[structure.constraint]]
kind = "fixed"
node_set = "p.bottom"
"#;
    let w: Wrapper = toml::from_str(unknown_set).unwrap();
    let e = w
        .structure
        .build(std::path::Path::new("."))
        .err()
        .expect("unknown set must fail");
    let msg = e.to_string();
    assert!(msg.contains("p.bottom") && msg.contains("p.zmin"), "{msg}");
}

/// The oil-film example: film, stacked penalty contact with wear, and a fitted sealing gap whose
/// eccentricity follows the piston's lateral drift.
#[test]
fn oil_film_model_file_records_gaps_and_wear() {
    let text = std::fs::read_to_string(models_dir().join("piston_oil_film.toml")).unwrap();
    let w: Wrapper = toml::from_str(&text).unwrap();
    let mut s = w.structure.build(&models_dir()).unwrap();
    let out = std::env::temp_dir().join(format!("percussim_oil_film_{}", std::process::id()));
    s.run_with(&w.structure.run_settings(), &out, &mut |_| {})
        .unwrap();
    let dir = out.join("structure");
    let read = |f: &str| -> (Vec<String>, Vec<Vec<f64>>) {
        let text = std::fs::read_to_string(dir.join(f)).unwrap();
        let mut l = text.lines();
        let h = l.next().unwrap().split(',').map(String::from).collect();
        let rows = l
            .map(|r| r.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        (h, rows)
    };
    let (gh, gaps) = read("gaps.csv");
    assert_eq!(
        gh,
        [
            "time_s",
            "seal.h_m",
            "seal.e_m",
            "seal.tilt_rad",
            "seal.overlap_m"
        ]
    );
    let (hh, hist) = read("history.csv");
    let cx = hh.iter().position(|h| h == "piston.x_m").unwrap();
    assert_eq!(gaps.len(), hist.len());
    let (g, h) = (gaps.last().unwrap(), hist.last().unwrap());
    let drift = h[cx] - hist[0][cx];
    eprintln!(
        "oil-film model: h = {:.6e} m, e = {:.6e} m vs piston drift {:.6e} m",
        g[1], g[2], drift
    );
    // Rigid bodies: the fitted radii are the meshed ones, the eccentricity is the drift.
    assert!((g[1] - 2e-4).abs() < 1e-10);
    assert!(drift > 1e-5 && (g[2] - drift).abs() < 1e-3 * drift);
    assert!((g[4] - 0.02).abs() < 1e-9);
    let (wh, wear) = read("wear_metal.csv");
    assert_eq!(wh[1], "max_depth_m");
    assert!(
        wear.iter().all(|r| r[1] == 0.0),
        "the film keeps the metal apart: no wear"
    );
    let vtu = std::fs::read_to_string(dir.join("frame_00001.vtu")).unwrap();
    assert!(vtu.contains("Name=\"wear_depth\"") && vtu.contains("Name=\"sliding_distance\""));
    std::fs::remove_dir_all(&out).ok();
}

/// Every TOML block of the book's structure page parses as a `[structure]` section (fragments get
/// a minimal `[structure]` header), so the reference stays true.
#[test]
fn structure_book_page_blocks_parse() {
    let page = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../sdk-docs/src/structure.md");
    let text = std::fs::read_to_string(page).unwrap();
    let mut blocks = Vec::new();
    let mut cur: Option<String> = None;
    for l in text.lines() {
        match (&mut cur, l.trim_start()) {
            (None, t) if t.starts_with("```toml") => cur = Some(String::new()),
            (Some(b), t) if t.starts_with("```") => {
                blocks.push(std::mem::take(b));
                cur = None;
            }
            (Some(b), _) => {
                b.push_str(l);
                b.push('\n');
            }
            _ => {}
        }
    }
    assert!(blocks.len() >= 4);
    for b in blocks {
        let full = if b.contains("[structure]\n") {
            b.clone()
        } else {
            format!("[structure]\nend_time_s = 1.0\n{b}")
        };
        if let Err(e) = toml::from_str::<Wrapper>(&full) {
            panic!("book block does not parse: {e}\n{b}");
        }
    }
}

/// The depths of every node of the worn face of `models/sliding_wear.toml`, its source changed
/// by `edit`, after the run (and the run's time).
fn sliding_wear_depths(edit: impl Fn(String) -> String) -> (Vec<f64>, f64, Vec<String>) {
    let text = edit(std::fs::read_to_string(models_dir().join("sliding_wear.toml")).unwrap());
    let w: Wrapper = toml::from_str(&text).unwrap();
    let mut s = w.structure.build(&models_dir()).unwrap();
    let end = w.structure.run_settings().end_time_s;
    while s.time_s() < end - 0.5 * s.time_step_s() {
        s.step().unwrap();
    }
    let warnings = s.warnings().to_vec();
    let depth = s.contacts()[0].sides[0]
        .wear
        .as_ref()
        .unwrap()
        .depth_m
        .clone();
    (depth, s.time_s(), warnings)
}

/// `models/sliding_wear.toml` wears as its comment states: Archard `w = k·p·s/H` with the
/// sliding distance at full load `s = v·(t − t_ramp/2)`, on every node of the face alike — its
/// contact has a wear law, so it integrates the pressure over the faces by default. The same
/// model with `integration = "node"` lumps the pressure at the nodes: the corners wear several
/// times the middle (and a warning says so).
#[test]
fn sliding_wear_model_wears_as_its_comment_states() {
    let (k, p, v, h, t_ramp) = (1e-3, 20e6, 2.0, 2e9, 5e-5);
    let (depth, t, warnings) = sliding_wear_depths(|s| s);
    let exact = k * p * v * (t - 0.5 * t_ramp) / h;
    let (lo, hi) = depth
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), d| (a.min(*d), b.max(*d)));
    let mean = depth.iter().sum::<f64>() / depth.len() as f64;
    eprintln!(
        "sliding_wear.toml: {} nodes, depth {lo:.6e} .. {hi:.6e} m (mean {mean:.6e}) vs \
         k·p·s/H = {exact:.6e} m at t = {t:.6e} s: {:.3} % .. {:.3} %",
        depth.len(),
        100.0 * (lo - exact) / exact,
        100.0 * (hi - exact) / exact
    );
    assert!(
        (exact - 3.95e-8).abs() < 3.95e-8 * 1e-3,
        "the comment's number"
    );
    assert_eq!(depth.len(), 25, "the 5 × 5 nodes of the face");
    // The damped block follows the load ramp a few µs late: under 1 % of the depth.
    assert!((lo - exact).abs() < 0.01 * exact && (hi - exact).abs() < 0.01 * exact);
    assert!(hi / lo < 1.001, "uniform: {lo} .. {hi}");
    assert!(warnings.is_empty(), "{warnings:?}");

    let (node, _, warnings) = sliding_wear_depths(|s| {
        s.replace(
            "one_way = true\nwear",
            "one_way = true\nintegration = \"node\"\nwear",
        )
    });
    let (lo, hi) = node
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), d| (a.min(*d), b.max(*d)));
    eprintln!(
        "with integration = \"node\": depth {lo:.6e} .. {hi:.6e} m ({:.3}·w .. {:.3}·w)",
        lo / exact,
        hi / exact
    );
    assert!(
        hi / lo > 2.0,
        "node integration is not uniform: {lo} .. {hi}"
    );
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("wear with node integration")),
        "{warnings:?}"
    );
}

/// `rotation_deg` turns a part about `rotation_point_m` after `offset_m`: a 10 mm cube moved to
/// z = −10 mm and tilted 30° about y through the point (0, 0, 0) has its corner (10, 0, 0) mm
/// at (10·cos 30°, 0, −10·sin 30°) mm and its corner (0, 0, −10) mm at (−10·sin 30°, 0,
/// −10·cos 30°) mm (Rodrigues' formula, exact to round-off); a rotation that is not a number
/// is refused with the part's name.
#[test]
fn part_rotation_turns_the_mesh_about_its_point() {
    let model = |rotation: &str| {
        format!(
            "[structure]\nend_time_s = 1e-6\n\
             [[structure.material]]\nname = \"steel\"\nyoungs_modulus_pa = 2.1e11\n\
             poisson_ratio = 0.3\ndensity_kg_m3 = 7850.0\n\
             [[structure.part]]\nname = \"cube\"\nmaterial = \"steel\"\n\
             mesh = {{ kind = \"block\", size_m = [0.01, 0.01, 0.01], divisions = [1, 1, 1] }}\n\
             offset_m = [0.0, 0.0, -0.01]\nrotation_deg = {rotation}\n\
             rotation_point_m = [0.0, 0.0, 0.0]\n"
        )
    };
    let w: Wrapper = toml::from_str(&model("[0.0, 30.0, 0.0]")).unwrap();
    let s = w.structure.build(&models_dir()).unwrap();
    let (c, sn) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let near = |p: [f64; 3], q: [f64; 3]| (0..3).all(|i| (p[i] - q[i]).abs() < 1e-15);
    let has = |q: [f64; 3]| s.positions().iter().any(|&p| near(p, q));
    assert!(has([0.01 * c, 0.0, -0.01 * sn]), "{:?}", s.positions());
    assert!(has([-0.01 * sn, 0.0, -0.01 * c]), "{:?}", s.positions());
    assert!(has([0.0, 0.01, 0.0]), "a node on the axis stays");
    let w: Wrapper = toml::from_str(&model("[0.0, nan, 0.0]")).unwrap();
    let Err(err) = w.structure.build(&models_dir()) else {
        panic!("a NaN rotation builds");
    };
    let err = err.to_string();
    assert!(err.contains("part 'cube' rotation_deg"), "{err}");
}

/// `structure/wear_map_<contact>.csv`: every slave node of the worn side once, at its initial
/// position, with its angle about the z axis through the side's centroid and the depth and
/// sliding distance the contact accumulated (read back exactly: `{:e}` is the shortest
/// round-trip form), for the 5 × 5 face of `models/sliding_wear.toml`.
#[test]
fn wear_map_lists_every_worn_node_with_its_depth() {
    let text = std::fs::read_to_string(models_dir().join("sliding_wear.toml")).unwrap();
    let w: Wrapper = toml::from_str(&text).unwrap();
    let mut s = w.structure.build(&models_dir()).unwrap();
    let out = std::env::temp_dir().join(format!("percussim_wear_map_{}", std::process::id()));
    s.run_with(&w.structure.run_settings(), &out, &mut |_| {})
        .unwrap();
    let side = &s.contacts()[0].sides[0];
    let wear = side.wear.as_ref().unwrap();
    let csv = std::fs::read_to_string(out.join("structure/wear_map_sliding.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "side,node,x_m,y_m,z_m,angle_deg,wear_depth_m,sliding_distance_m"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), side.slave_nodes.len());
    assert_eq!(rows.len(), 25);
    let n = rows.len() as f64;
    let pos0 = s.initial_positions();
    let (cx, cy) = side.slave_nodes.iter().fold((0.0, 0.0), |(x, y), &i| {
        (x + pos0[i as usize][0] / n, y + pos0[i as usize][1] / n)
    });
    for (i, row) in rows.iter().enumerate() {
        let num = |k: usize| row[k].parse::<f64>().unwrap();
        let node = side.slave_nodes[i];
        let p = pos0[node as usize];
        assert_eq!(row[0], "a");
        assert_eq!(row[1].parse::<u32>().unwrap(), node);
        assert_eq!([num(2), num(3), num(4)], p);
        let angle = (p[1] - cy).atan2(p[0] - cx).to_degrees();
        assert!((num(5) - angle).abs() < 1e-6);
        assert_eq!(num(6), wear.depth_m[i]);
        assert_eq!(num(7), wear.sliding_distance_m[i]);
        assert!(num(6) > 3.9e-8, "the face wore: {}", num(6));
    }
    let _ = std::fs::remove_dir_all(&out);
}

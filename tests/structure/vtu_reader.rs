//! The VTU/PVD output read back by an independent reader: VTK's own `vtkXMLUnstructuredGridReader`
//! (the reader ParaView uses, Python package `vtk`, installed by `.ci/run`). Every frame listed in
//! the PVD must load, with the mesh, the cell type (hexahedron, 12) and the fields the solver holds.

use std::process::Command;

use percussim_core::structure::output::{VtuEncoding, VtuOptions};
use percussim_core::structure::{
    mesher, ContactSpec, IntegrationParameters, PartOptions, RunSettings, Structure,
    StructureBuilder,
};

use super::common::steel;

/// Two short steel blocks, the upper one moving down onto the lower: contact pressure, stress.
fn two_blocks() -> Structure {
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(steel()).unwrap();
    let lower = mesher::block([0.01, 0.01, 0.01], [2, 2, 2]).unwrap();
    let mut upper = mesher::block([0.01, 0.01, 0.01], [2, 2, 2]).unwrap();
    upper.translate([0.0, 0.0, 0.01]);
    b.add_part("lower", "steel", lower, PartOptions::default())
        .unwrap();
    b.add_part(
        "upper",
        "steel",
        upper,
        PartOptions {
            initial_velocity_m_s: [0.0, 0.0, -5.0],
            ..Default::default()
        },
    )
    .unwrap();
    b.add_contact(ContactSpec::penalty("touch", "upper.zmin", "lower.zmax"));
    b.build().unwrap()
}

/// Every encoding (text, base64 binary, zlib-compressed binary) reads back in VTK as the solver's
/// state; the binary forms are smaller than the text.
#[test]
fn vtk_reads_every_frame_with_the_solver_fields() {
    let mut sizes = Vec::new();
    for encoding in [
        VtuEncoding::Ascii,
        VtuEncoding::Binary,
        VtuEncoding::Compressed,
    ] {
        sizes.push((encoding, check_encoding(encoding)));
    }
    eprintln!("last frame bytes: {sizes:?}");
    let size = |e: VtuEncoding| sizes.iter().find(|(x, _)| *x == e).unwrap().1;
    assert!(size(VtuEncoding::Binary) < size(VtuEncoding::Ascii));
    assert!(size(VtuEncoding::Compressed) < size(VtuEncoding::Binary));
}

/// Runs the two blocks with frames in `encoding`, reads them with VTK and compares them with the
/// solver; returns the size of the last frame.
fn check_encoding(encoding: VtuEncoding) -> u64 {
    let mut s = two_blocks();
    let out =
        std::env::temp_dir().join(format!("percussim_vtk_{}_{encoding:?}", std::process::id()));
    let end = 2e-6;
    let settings = RunSettings {
        end_time_s: end,
        output_interval_s: Some(0.5e-6),
        history_interval_s: None,
        history: Vec::new(),
        vtu: VtuOptions {
            encoding,
            ..Default::default()
        },
    };
    s.run_with(&settings, &out, &mut |_| {}).unwrap();

    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/structure/read_vtu.py");
    let run = Command::new("python3")
        .arg(script)
        .arg(out.join("structure"))
        .output()
        .expect("python3 runs (the VTK reader check needs python3 with `pip install vtk`)");
    assert!(
        run.status.success(),
        "VTK could not read the output (needs `pip install vtk`, as .ci/run does):\n{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let frames = report["frames"].as_array().unwrap();
    eprintln!(
        "{encoding:?}: VTK {} read {} frames",
        report["vtk"],
        frames.len()
    );
    assert!(frames.len() >= 5, "{} frames", frames.len());
    let (n, e) = (s.node_count(), s.element_count());
    for f in frames {
        assert_eq!(f["points"], n);
        assert_eq!(f["cells"], e);
        assert_eq!(f["cell_types"], serde_json::json!([12]), "VTK_HEXAHEDRON");
        for (name, comps) in [
            ("displacement", 3),
            ("velocity", 3),
            ("contact_pressure", 1),
        ] {
            let a = &f["point_data"][name];
            assert_eq!(a["components"], comps, "{name}");
            assert_eq!(a["values"].as_array().unwrap().len(), n * comps, "{name}");
        }
        for (name, comps) in [("stress", 9), ("von_mises", 1), ("part_id", 1)] {
            let a = &f["cell_data"][name];
            assert_eq!(a["components"], comps, "{name}");
            assert_eq!(a["values"].as_array().unwrap().len(), e * comps, "{name}");
        }
    }
    // The last frame is the solver's final state: reference coordinates plus displacement (what
    // ParaView's "Warp By Vector" shows) are the positions held, velocity as held.
    let last = frames.last().unwrap();
    assert!((last["time"].as_f64().unwrap() - s.time_s()).abs() < 1e-15);
    let values = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let coords = values(&last["coordinates"]);
    let disp = values(&last["point_data"]["displacement"]["values"]);
    let vel = values(&last["point_data"]["velocity"]["values"]);
    let mut worst: f64 = 0.0;
    for i in 0..n {
        for k in 0..3 {
            let u = s.positions()[i][k] - s.initial_positions()[i][k];
            let warped = coords[3 * i + k] + disp[3 * i + k];
            worst = worst
                .max((coords[3 * i + k] - s.initial_positions()[i][k]).abs() / 0.01)
                .max((warped - s.positions()[i][k]).abs() / 0.01)
                .max((disp[3 * i + k] - u).abs() / 1e-5)
                .max((vel[3 * i + k] - s.velocities()[i][k]).abs() / 5.0);
        }
    }
    eprintln!("VTK vs solver state: worst scaled difference {worst:.2e}");
    assert!(worst < 1e-12, "{worst}");
    // Stress: the tensor's zz of every element equals the solver's at the frame's time, von Mises
    // is its invariant.
    let stress = values(&last["cell_data"]["stress"]["values"]);
    let vm = values(&last["cell_data"]["von_mises"]["values"]);
    let now = s.current_element_states();
    let smax = now.iter().fold(0.0f64, |m, st| m.max(st.stress[2].abs()));
    assert!(smax > 1e6, "the impact loads the blocks: {smax}");
    for (j, st) in now.iter().enumerate() {
        let [xx, yy, zz, xy, yz, zx] = st.stress;
        assert!((stress[9 * j + 8] - zz).abs() <= 1e-12 * smax);
        let mises = (0.5 * ((xx - yy).powi(2) + (yy - zz).powi(2) + (zz - xx).powi(2))
            + 3.0 * (xy * xy + yz * yz + zx * zx))
            .sqrt();
        assert!((vm[j] - mises).abs() <= 1e-9 * smax, "{} vs {mises}", vm[j]);
    }
    let last_file = out
        .join("structure")
        .join(format!("frame_{:05}.vtu", frames.len() - 1));
    let bytes = std::fs::metadata(last_file).unwrap().len();
    let _ = std::fs::remove_dir_all(&out);
    bytes
}

/// Frames carry only the fields asked for; frames off write no VTU and no PVD, and the
/// element-cycle rate of the summary leaves the output time out.
#[test]
fn vtu_fields_are_selectable_and_frames_can_be_off() {
    use percussim_core::structure::output::VtuField;
    let mut s = two_blocks();
    let out = std::env::temp_dir().join(format!("percussim_vtk_fields_{}", std::process::id()));
    let mut settings = RunSettings {
        end_time_s: 1e-6,
        output_interval_s: Some(0.5e-6),
        history_interval_s: None,
        history: Vec::new(),
        vtu: VtuOptions {
            fields: vec![VtuField::Displacement, VtuField::VonMises],
            ..Default::default()
        },
    };
    s.run_with(&settings, &out, &mut |_| {}).unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/structure/read_vtu.py");
    let run = Command::new("python3")
        .arg(script)
        .arg(out.join("structure"))
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    for f in report["frames"].as_array().unwrap() {
        let names =
            |k: &str| -> Vec<String> { f[k].as_object().unwrap().keys().cloned().collect() };
        assert_eq!(names("point_data"), ["displacement"]);
        assert_eq!(names("cell_data"), ["von_mises"]);
    }

    let off = out.join("off");
    settings.vtu.enabled = false;
    let mut s = two_blocks();
    let summary = s.run_with(&settings, &off, &mut |_| {}).unwrap();
    let files: Vec<String> = std::fs::read_dir(off.join("structure"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        files
            .iter()
            .all(|f| !f.ends_with(".vtu") && !f.ends_with(".pvd")),
        "{files:?}"
    );
    assert!(summary
        .files
        .iter()
        .all(|f| f.extension().is_none_or(|e| e != "vtu" && e != "pvd")));
    assert!(summary.output_wall_time_s > 0.0 && summary.output_wall_time_s < summary.wall_time_s);
    let _ = std::fs::remove_dir_all(&out);
}

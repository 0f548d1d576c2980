//! The VTU/PVD output read back by independent readers. Two read every frame listed in the PVD:
//! the Rust crate `vtkio` in process (always), and VTK's own `vtkXMLUnstructuredGridReader` (the
//! reader ParaView uses; Python package `vtk`, which `.ci/run` installs). The VTK check is
//! mandatory when the `CI` environment variable is set; elsewhere, without Python's `vtk`, it
//! says loudly that it skipped and the `vtkio` check alone runs. Every frame must load, with
//! the mesh, the cell type (hexahedron, 12) and the fields the solver holds.

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::Path;
use std::process::Command;

use percussim_core::structure::output::{VtuEncoding, VtuOptions};
use percussim_core::structure::{
    mesher, ContactSpec, IntegrationParameters, PartOptions, RunSettings, Structure,
    StructureBuilder,
};

use super::common::steel;

/// One data array of a frame as a reader returns it.
struct Array {
    components: usize,
    /// Flattened, `components` per point or cell.
    values: Vec<f64>,
}

/// One frame of a PVD as a reader returns it.
struct Frame {
    time: f64,
    points: usize,
    cells: usize,
    /// The distinct VTK cell types, ascending.
    cell_types: Vec<u8>,
    /// The points, `x y z` flattened.
    coordinates: Vec<f64>,
    point_data: BTreeMap<String, Array>,
    cell_data: BTreeMap<String, Array>,
}

/// The `(timestep, file)` of every `DataSet` of `dir/structure.pvd`.
fn pvd_entries(dir: &Path) -> Vec<(f64, String)> {
    let pvd = std::fs::read_to_string(dir.join("structure.pvd")).unwrap();
    let attribute = |element: &str, name: &str| -> String {
        let key = format!(" {name}=\"");
        let from = element
            .find(&key)
            .unwrap_or_else(|| panic!("{name} in {element}"))
            + key.len();
        element[from..from + element[from..].find('"').unwrap()].to_string()
    };
    pvd.split("<DataSet")
        .skip(1)
        .map(|rest| {
            let element = &rest[..rest.find("/>").expect("a DataSet element closes")];
            (
                attribute(element, "timestep").parse().unwrap(),
                attribute(element, "file"),
            )
        })
        .collect()
}

/// The frames of `dir` read by `vtkio` (Rust, in process).
fn read_with_vtkio(dir: &Path) -> Vec<Frame> {
    use vtkio::model::{Attribute, DataSet, Piece};
    let arrays = |attributes: &[Attribute]| -> BTreeMap<String, Array> {
        attributes
            .iter()
            .filter_map(|a| match a {
                Attribute::DataArray(d) => Some((
                    d.name.clone(),
                    Array {
                        components: d.num_comp(),
                        values: d.data.clone().cast_into::<f64>().unwrap(),
                    },
                )),
                Attribute::Field { .. } => None,
            })
            .collect()
    };
    pvd_entries(dir)
        .into_iter()
        .map(|(time, file)| {
            let vtk = vtkio::Vtk::import(dir.join(&file))
                .unwrap_or_else(|e| panic!("vtkio could not read {file}: {e:?}"));
            let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
                panic!("{file} is not an UnstructuredGrid");
            };
            assert_eq!(pieces.len(), 1, "{file}: one piece");
            let Piece::Inline(grid) = pieces.into_iter().next().unwrap() else {
                panic!("{file}: the piece is inline");
            };
            let mut cell_types: Vec<u8> = grid.cells.types.iter().map(|&t| t as u8).collect();
            cell_types.sort_unstable();
            cell_types.dedup();
            Frame {
                time,
                points: grid.num_points(),
                cells: grid.cells.num_cells(),
                cell_types,
                coordinates: grid.points.clone().cast_into::<f64>().unwrap(),
                point_data: arrays(&grid.data.point),
                cell_data: arrays(&grid.data.cell),
            }
        })
        .collect()
}

/// The frames of `dir` read by VTK's Python reader, with VTK's version; `None` when Python's
/// `vtk` is not there and `CI` is not set (said on stderr; under `CI` that is a failure).
fn read_with_vtk(dir: &Path) -> Option<(String, Vec<Frame>)> {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/structure/read_vtu.py");
    let has_vtk = Command::new("python3")
        .args(["-c", "import vtk"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !has_vtk {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI is set, and the VTK reader check needs python3 with `pip install vtk` (.ci/run installs it)"
        );
        // Written past the test harness's capture, so that the skip shows in every run.
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED: the VTK reader check (python3 with the `vtk` package is not there; \
             `python3 -m pip install vtk` enables it, CI makes it mandatory); vtkio's check ran"
        );
        return None;
    }
    let run = Command::new("python3")
        .arg(script)
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "VTK could not read the output:\n{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let values = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let arrays = |v: &serde_json::Value| -> BTreeMap<String, Array> {
        v.as_object()
            .unwrap()
            .iter()
            .map(|(name, a)| {
                (
                    name.clone(),
                    Array {
                        components: a["components"].as_u64().unwrap() as usize,
                        values: values(&a["values"]),
                    },
                )
            })
            .collect()
    };
    let frames = report["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| Frame {
            time: f["time"].as_f64().unwrap(),
            points: f["points"].as_u64().unwrap() as usize,
            cells: f["cells"].as_u64().unwrap() as usize,
            cell_types: values(&f["cell_types"]).iter().map(|&t| t as u8).collect(),
            coordinates: values(&f["coordinates"]),
            point_data: arrays(&f["point_data"]),
            cell_data: arrays(&f["cell_data"]),
        })
        .collect();
    Some((report["vtk"].to_string(), frames))
}

/// Every reader that is there: `("vtkio", frames)` and, with Python's `vtk`, `("VTK …", frames)`.
fn read_frames(dir: &Path) -> Vec<(String, Vec<Frame>)> {
    let mut readers = vec![("vtkio".to_string(), read_with_vtkio(dir))];
    if let Some((version, frames)) = read_with_vtk(dir) {
        readers.push((format!("VTK {version}"), frames));
    }
    readers
}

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

/// Every encoding (text, base64 binary, zlib-compressed binary) reads back, in every reader, as
/// the solver's state; the binary forms are smaller than the text.
#[test]
fn every_reader_reads_every_frame_with_the_solver_fields() {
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

/// Runs the two blocks with frames in `encoding`, reads them with every reader and compares them
/// with the solver; returns the size of the last frame.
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
    let (n, e) = (s.node_count(), s.element_count());
    let now = s.current_element_states();
    let smax = now.iter().fold(0.0f64, |m, st| m.max(st.stress[2].abs()));
    assert!(smax > 1e6, "the impact loads the blocks: {smax}");
    for (reader, frames) in read_frames(&out.join("structure")) {
        eprintln!("{encoding:?}: {reader} read {} frames", frames.len());
        assert!(frames.len() >= 5, "{reader}: {} frames", frames.len());
        for f in &frames {
            assert_eq!(f.points, n, "{reader}");
            assert_eq!(f.cells, e, "{reader}");
            assert_eq!(f.cell_types, [12], "{reader}: VTK_HEXAHEDRON");
            assert_eq!(f.coordinates.len(), 3 * n, "{reader}");
            for (name, comps) in [
                ("displacement", 3),
                ("velocity", 3),
                ("contact_pressure", 1),
            ] {
                let a = &f.point_data[name];
                assert_eq!(a.components, comps, "{reader}: {name}");
                assert_eq!(a.values.len(), n * comps, "{reader}: {name}");
            }
            for (name, comps) in [("stress", 9), ("von_mises", 1), ("part_id", 1)] {
                let a = &f.cell_data[name];
                assert_eq!(a.components, comps, "{reader}: {name}");
                assert_eq!(a.values.len(), e * comps, "{reader}: {name}");
            }
        }
        // The last frame is the solver's final state: reference coordinates plus displacement
        // (what ParaView's "Warp By Vector" shows) are the positions held, velocity as held.
        let last = frames.last().unwrap();
        assert!((last.time - s.time_s()).abs() < 1e-15, "{reader}");
        let coords = &last.coordinates;
        let disp = &last.point_data["displacement"].values;
        let vel = &last.point_data["velocity"].values;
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
        eprintln!("{reader} vs solver state: worst scaled difference {worst:.2e}");
        assert!(worst < 1e-12, "{reader}: {worst}");
        // Stress: the tensor's zz of every element equals the solver's at the frame's time, von
        // Mises is its invariant.
        let stress = &last.cell_data["stress"].values;
        let vm = &last.cell_data["von_mises"].values;
        for (j, st) in now.iter().enumerate() {
            let [xx, yy, zz, xy, yz, zx] = st.stress;
            assert!((stress[9 * j + 8] - zz).abs() <= 1e-12 * smax, "{reader}");
            let mises = (0.5 * ((xx - yy).powi(2) + (yy - zz).powi(2) + (zz - xx).powi(2))
                + 3.0 * (xy * xy + yz * yz + zx * zx))
                .sqrt();
            assert!(
                (vm[j] - mises).abs() <= 1e-9 * smax,
                "{reader}: {} vs {mises}",
                vm[j]
            );
        }
    }
    let last_file = std::fs::read_dir(out.join("structure"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "vtu"))
        .max()
        .unwrap();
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
    for (reader, frames) in read_frames(&out.join("structure")) {
        assert!(!frames.is_empty(), "{reader}");
        for f in &frames {
            let names = |m: &BTreeMap<String, Array>| m.keys().cloned().collect::<Vec<_>>();
            assert_eq!(names(&f.point_data), ["displacement"], "{reader}");
            assert_eq!(names(&f.cell_data), ["von_mises"], "{reader}");
        }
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

//! User-defined sets: by ids, box, plane, part surface and intersection; a set picked by
//! geometry holds exactly the members of the mesher's set it stands for, and a model using it
//! gives the same results bit for bit.

use percussim_core::structure::{
    ConstraintSpec, ContactSpec, IntegrationParameters, PartOptions, SetKind, SetSelector, SetSpec,
    Structure, StructureBuilder, StructureSection, DOF_XYZ,
};

use super::common::{bar, steel_nu0};

fn set(name: &str, kind: SetKind, select: SetSelector) -> SetSpec {
    SetSpec {
        name: name.into(),
        kind,
        select,
    }
}

/// A 2×3×10 block (10 × 10 × 50 mm) with its user sets.
fn block_with(sets: Vec<SetSpec>) -> Result<Structure, percussim_core::structure::StructureError> {
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(steel_nu0()).unwrap();
    let mesh = percussim_core::structure::mesher::block([0.01, 0.01, 0.05], [2, 3, 10]).unwrap();
    b.add_part("blk", "steel", mesh, PartOptions::default())
        .unwrap();
    for s in sets {
        b.add_set(s);
    }
    b.build()
}

fn sorted_faces(v: &[[u32; 4]]) -> Vec<[u32; 4]> {
    let mut out: Vec<[u32; 4]> = v
        .iter()
        .map(|s| {
            let mut k = *s;
            k.sort_unstable();
            k
        })
        .collect();
    out.sort_unstable();
    out
}

#[test]
fn geometric_sets_equal_the_mesher_sets() {
    let plane_z0 = SetSelector::Plane {
        part: None,
        point_m: [0.0, 0.0, 0.0],
        normal: [0.0, 0.0, 2.0],
        tolerance_m: 1e-9,
    };
    let s = block_with(vec![
        set("base_nodes", SetKind::Nodes, plane_z0.clone()),
        set("base_faces", SetKind::Segments, plane_z0.clone()),
        set(
            "top_box",
            SetKind::Nodes,
            SetSelector::Box {
                part: Some("blk".into()),
                min_m: [-1.0, -1.0, 0.05 - 1e-9],
                max_m: [1.0, 1.0, 1.0],
            },
        ),
        set(
            "skin",
            SetKind::Segments,
            SetSelector::Surface { part: "blk".into() },
        ),
        set(
            "skin_base",
            SetKind::Segments,
            SetSelector::Intersection {
                sets: vec!["skin".into(), "blk.zmin".into()],
            },
        ),
        set(
            "corner_line",
            SetKind::Nodes,
            SetSelector::Intersection {
                sets: vec!["blk.xmin".into(), "blk.ymin".into()],
            },
        ),
        set(
            "one",
            SetKind::Elements,
            SetSelector::Ids {
                part: "blk".into(),
                ids: vec![7],
            },
        ),
        set(
            "mid_layer",
            SetKind::Elements,
            SetSelector::Box {
                part: None,
                min_m: [-1.0, -1.0, 0.02],
                max_m: [1.0, 1.0, 0.025],
            },
        ),
    ])
    .unwrap();
    assert_eq!(
        s.node_set("base_nodes").unwrap(),
        s.node_set("blk.zmin").unwrap()
    );
    assert_eq!(
        s.node_set("top_box").unwrap(),
        s.node_set("blk.zmax").unwrap()
    );
    assert_eq!(
        sorted_faces(s.segment_set("base_faces").unwrap()),
        sorted_faces(s.segment_set("blk.zmin").unwrap())
    );
    // A segment set's faces are the mesher's, outward: the same node order, not only the nodes.
    let mut a = s.segment_set("base_faces").unwrap().to_vec();
    let mut m = s.segment_set("blk.zmin").unwrap().to_vec();
    a.sort_unstable();
    m.sort_unstable();
    assert_eq!(a, m);
    // 2·(nx·ny + ny·nz + nz·nx) exterior faces.
    assert_eq!(
        s.segment_set("skin").unwrap().len(),
        2 * (2 * 3 + 3 * 10 + 10 * 2)
    );
    assert_eq!(
        sorted_faces(s.segment_set("skin_base").unwrap()),
        sorted_faces(s.segment_set("blk.zmin").unwrap())
    );
    assert_eq!(
        s.node_set("corner_line").unwrap().len(),
        11,
        "the x = y = 0 edge"
    );
    assert_eq!(s.element_set("one").unwrap(), [7]);
    assert_eq!(
        s.element_set("mid_layer").unwrap().len(),
        2 * 3,
        "one layer of centroids at z = 22.5 mm"
    );
}

#[test]
fn bad_sets_are_clear_errors() {
    let err = |sets: Vec<SetSpec>| block_with(sets).err().expect("an error").to_string();
    let e = err(vec![set(
        "far",
        SetKind::Nodes,
        SetSelector::Ids {
            part: "blk".into(),
            ids: vec![1000],
        },
    )]);
    assert!(
        e.contains("node id 1000 is not in part 'blk'") && e.contains("0 to 131"),
        "{e}"
    );
    let e = err(vec![set(
        "none",
        SetKind::Nodes,
        SetSelector::Box {
            part: None,
            min_m: [5.0; 3],
            max_m: [6.0; 3],
        },
    )]);
    assert!(
        e.contains("set 'none'") && e.contains("selects no node"),
        "{e}"
    );
    let e = err(vec![set(
        "blk.zmin",
        SetKind::Nodes,
        SetSelector::Surface { part: "blk".into() },
    )]);
    assert!(e.contains("exists already"), "{e}");
    let e = err(vec![set(
        "x",
        SetKind::Nodes,
        SetSelector::Intersection {
            sets: vec!["blk.zmin".into(), "blk.nope".into()],
        },
    )]);
    assert!(e.contains("unknown node set 'blk.nope'"), "{e}");
}

/// The fixed-end bar, held once by the mesher's set and once by a user set picked by a plane: the
/// same nodes, so the same run, bit for bit. And the striker/rod impact with its contact on a user
/// segment set picked by a box.
#[test]
fn a_model_on_user_sets_runs_as_on_the_mesher_sets() {
    let run_steps = |base: &str, contact_b: &str, steps: usize| -> Vec<[f64; 3]> {
        let mut b = StructureBuilder::new(IntegrationParameters::default());
        b.add_material(steel_nu0()).unwrap();
        let striker = PartOptions {
            initial_velocity_m_s: [0.0, 0.0, 5.0],
            ..Default::default()
        };
        b.add_part("striker", "steel", bar(0.01, 0.02, 10, -0.02), striker)
            .unwrap();
        b.add_part(
            "rod",
            "steel",
            bar(0.01, 0.05, 25, 0.0),
            PartOptions::default(),
        )
        .unwrap();
        b.add_set(set(
            "rod_far_end",
            SetKind::Nodes,
            SetSelector::Plane {
                part: Some("rod".into()),
                point_m: [0.0, 0.0, 0.05],
                normal: [0.0, 0.0, 1.0],
                tolerance_m: 1e-9,
            },
        ));
        b.add_set(set(
            "rod_face",
            SetKind::Segments,
            SetSelector::Box {
                part: Some("rod".into()),
                min_m: [-1.0, -1.0, -1e-9],
                max_m: [1.0, 1.0, 1e-9],
            },
        ));
        b.add_constraint(ConstraintSpec::Fixed {
            node_set: base.into(),
            dofs: DOF_XYZ,
        });
        b.add_contact(ContactSpec::penalty("impact", "striker.zmax", contact_b));
        let mut s = b.build().unwrap();
        for _ in 0..steps {
            s.step().unwrap();
        }
        s.positions().to_vec()
    };
    let run_initial = || run_steps("rod.zmax", "rod.zmin", 0);
    let run = |base: &str, contact_b: &str| run_steps(base, contact_b, 400);
    let mesher = run("rod.zmax", "rod.zmin");
    let user = run("rod_far_end", "rod_face");
    // The striker has hit the rod (else equal runs would prove nothing): rod nodes have moved.
    // The rod's nodes follow the striker's 2 × 2 × 11.
    let rod_moved = run_initial()
        .iter()
        .zip(&mesher)
        .skip(44)
        .map(|(a, b)| (a[2] - b[2]).abs())
        .fold(0.0f64, f64::max);
    assert!(
        rod_moved > 1e-7,
        "the impact reached the rod: {rod_moved:e} m"
    );
    assert_eq!(mesher, user, "user sets give the same run bit for bit");
}

/// `[[structure.set]]` in a model file: exactly one selector, and the set is usable by name.
#[test]
fn sets_in_a_model_file() {
    let text = r#"
end_time_s = 1e-6
[[material]]
name = "steel"
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.3
density_kg_m3 = 7850.0
[[part]]
name = "blk"
material = "steel"
mesh = { kind = "block", size_m = [0.01, 0.01, 0.05], divisions = [2, 3, 10] }
[[set]]
name = "symmetry"
plane = { point_m = [0.0, 0.0, 0.0], normal = [1.0, 0.0, 0.0] }
[[set]]
name = "picked"
kind = "elements"
part = "blk"
ids = [0, 59]
[[constraint]]
kind = "symmetry"
node_set = "symmetry"
axis = "x"
"#;
    let section: StructureSection = toml::from_str(text).unwrap();
    let s = section.build(std::path::Path::new(".")).unwrap();
    assert_eq!(
        s.node_set("symmetry").unwrap(),
        s.node_set("blk.xmin").unwrap()
    );
    assert_eq!(s.element_set("picked").unwrap(), [0, 59]);
    let two = text.replace("ids = [0, 59]", "ids = [0, 59]\nsurface = true");
    let section: StructureSection = toml::from_str(&two).unwrap();
    let e = section
        .build(std::path::Path::new("."))
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("give exactly one of") && e.contains("(2 given)"),
        "{e}"
    );
}

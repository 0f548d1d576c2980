//! Gmsh MSH 4.1 import: counts of nodes, elements and sets are exact.

use std::path::Path;

use percussim_core::structure::gmsh::parse_msh;
use percussim_core::structure::mesh::quad_area_vector;

const HEX_MSH: &str = r#"$MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
4
0 3 "corner"
2 1 "left"
2 2 "right"
3 4 "block"
$EndPhysicalNames
$Entities
1 0 2 1
1 0 0 0 1 3
1 0 0 0 0 1 1 1 1 0
2 2 0 0 2 1 1 1 2 0
1 0 0 0 2 1 1 1 4 0
$EndEntities
$Nodes
1 12 1 12
3 1 0 12
1
2
3
4
5
6
7
8
9
10
11
12
0 0 0
1 0 0
2 0 0
0 1 0
1 1 0
2 1 0
0 0 1
1 0 1
2 0 1
0 1 1
1 1 1
2 1 1
$EndNodes
$Elements
4 5 1 5
0 1 15 1
1 1
2 1 3 1
2 1 4 10 7
2 2 3 1
3 3 6 12 9
3 1 5 2
4 1 2 5 4 7 8 11 10
5 2 3 6 5 8 9 12 11
$EndElements
"#;

const TET_MSH: &str = r#"$MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
1
3 1 "pyramid"
$EndPhysicalNames
$Entities
0 0 0 1
1 0 0 0 1 1 1 1 1 0
$EndEntities
$Nodes
1 5 1 5
3 1 0 5
1
2
3
4
5
0 0 0
1 0 0
0 1 0
0 0 1
1 1 1
$EndNodes
$Elements
1 2 1 2
3 1 4 2
1 1 2 3 4
2 2 4 3 5
$EndElements
"#;

#[test]
fn gmsh_hex_import_counts() {
    let g = parse_msh(HEX_MSH, Path::new("block.msh")).unwrap();
    assert_eq!(g.nodes.len(), 12);
    assert_eq!(g.volumes.len(), 2);
    assert_eq!(g.surfaces.len(), 2);
    assert!(g.warnings.is_empty());
    let m = g.part_mesh(Some("block")).unwrap();
    assert_eq!(m.nodes.len(), 12);
    assert_eq!(m.elements.len(), 2);
    let left = m.segment_set("left").unwrap();
    assert_eq!(left.segments.len(), 1);
    assert_eq!(m.node_set("left").unwrap().nodes.len(), 4);
    assert_eq!(m.segment_set("right").unwrap().segments.len(), 1);
    assert_eq!(m.node_set("corner").unwrap().nodes.len(), 1);
    assert_eq!(m.node_set("block").unwrap().nodes.len(), 12);
    assert_eq!(m.segment_sets.len(), 2);
    // Segments are oriented outward: "left" (x = 0) points to −x with area 1 m².
    let a = quad_area_vector(m.segment_points(&left.segments[0]));
    assert!(
        (a[0] + 1.0).abs() < 1e-12 && a[1].abs() < 1e-12 && a[2].abs() < 1e-12,
        "{a:?}"
    );
    assert!(g.part_mesh(Some("nothing")).is_err());
}

#[test]
fn gmsh_tet_import_as_degenerate_hexes() {
    let g = parse_msh(TET_MSH, Path::new("tets.msh")).unwrap();
    assert_eq!(g.nodes.len(), 5);
    assert_eq!(g.volumes.len(), 2);
    assert_eq!(g.warnings.len(), 1, "tet4 must warn about stiffness");
    let m = g.part_mesh(None).unwrap();
    assert_eq!(m.elements.len(), 2);
    assert_eq!(m.nodes.len(), 5);
    // The second tet was given with negative orientation and must have been reversed.
    // Volumes: 1/6 and |det[(−1,0,1), (−1,1,0), (0,1,1)]|/6 = 1/3.
    for (e, expect) in m.elements.iter().zip([1.0 / 6.0, 1.0 / 3.0]) {
        let p = e.map(|n| m.nodes[n as usize]);
        let v = percussim_core::structure::element::hex_volume(
            &p.map(|q| q[0]),
            &p.map(|q| q[1]),
            &p.map(|q| q[2]),
        );
        assert!(
            (v - expect).abs() < 1e-12,
            "tet volume {v}, expected {expect}"
        );
    }
}

#[test]
fn gmsh_errors_name_the_line() {
    let bad = HEX_MSH.replace("3 1 5 2\n", "3 1 17 2\n");
    let e = parse_msh(&bad, Path::new("bad.msh"))
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("bad.msh") && e.contains("line") && e.contains("unsupported element type 17"),
        "{e}"
    );
}

//! The unrolled wear map: `percussim run` of a model whose contact has a wear law draws
//! `plots/wear_map_<contact>.png` from `structure/wear_map_<contact>.csv`.

use std::path::Path;
use std::process::Command;

#[test]
fn a_worn_contact_gets_its_wear_map_drawn() {
    let out = std::env::temp_dir().join(format!("percussim-wear-map-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/sliding_wear.toml");
    let o = Command::new(env!("CARGO_BIN_EXE_percussim"))
        .arg("run")
        .arg(&model)
        .args(["--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = out.join("structure/wear_map_sliding.csv");
    assert!(csv.is_file());
    let png = out.join("plots/wear_map_sliding.png");
    let bytes = std::fs::read(&png).unwrap();
    assert!(
        bytes.starts_with(b"\x89PNG") && bytes.len() > 10_000,
        "{png:?}"
    );
    // Redrawn by `percussim plot`, and gone when the map says nothing was worn.
    std::fs::remove_file(&png).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_percussim"))
        .arg("plot")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(png.is_file(), "percussim plot draws the wear map");
    let unworn: String = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                format!("{l}\n")
            } else {
                let mut f: Vec<&str> = l.split(',').collect();
                f[6] = "0e0";
                format!("{}\n", f.join(","))
            }
        })
        .collect();
    std::fs::write(&csv, unworn).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_percussim"))
        .arg("plot")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        !png.exists(),
        "a stale map of a surface that did not wear is removed"
    );
    let _ = std::fs::remove_dir_all(&out);
}

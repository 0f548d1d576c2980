//! `--set` on the model file's tables (`simulation.time_step_s`, `structure.threads`,
//! `structure.material.steel.youngs_modulus_pa`, …): an edit of the source text that keeps every
//! other line as written, so the edited model parses (and reports errors) like the file itself.

use toml_edit::{DocumentMut, Item, Value};

/// Sets the value at `path` (dot-separated keys from the top of the document) in `source` to
/// `value` (TOML value syntax: a number, `true`, `"text"`, `[1, 2]`, `{ a = 1 }`) and returns the
/// edited source. A key that meets an array of tables (`[[structure.material]]`) is followed by
/// the `name` of one of its entries. The tables on the way must exist (a misspelt table is an
/// error listing the keys there), but for a top-level table named in `creatable`, which is
/// written when the file has none; the last key may be new. An integer given where the file has a
/// floating-point number is written as one (`time_step_s=1e-6` and `=2` both work).
pub(crate) fn set_in_source(
    source: &str,
    path: &str,
    value: &str,
    creatable: &[&str],
) -> Result<String, String> {
    let mut doc: DocumentMut = source
        .parse()
        .map_err(|e: toml_edit::TomlError| format!("the model file does not parse: {e}"))?;
    let mut new: Value = value.trim().parse().map_err(|_| {
        format!(
            "`{value}` is not a TOML value (a number, true/false, \"text\", [list] or {{ table }})"
        )
    })?;
    let keys: Vec<&str> = path.split('.').map(str::trim).collect();
    if keys.iter().any(|k| k.is_empty()) {
        return Err(format!("`{path}` has an empty key"));
    }
    let (last, tables) = keys.split_last().expect("split gives one key at least");
    let mut item: &mut Item = doc.as_item_mut();
    let mut i = 0;
    let mut at = String::new();
    while i < tables.len() {
        let key = tables[i];
        let here = if at.is_empty() {
            "the top level".to_string()
        } else {
            format!("`{at}`")
        };
        let known = keys_of(item);
        if i == 0 && creatable.contains(&key) && item.get(key).is_none_or(Item::is_none) {
            // A table the file may leave out (`[cosim]`): `--set` writes it.
            item[key] = toml_edit::table();
        }
        let next = match item.get_mut(key) {
            Some(next) if !next.is_none() => next,
            _ => {
                return Err(format!(
                    "no `{key}` in {here} (it has: {})",
                    list_or_none(&known)
                ))
            }
        };
        at = join(&at, key);
        i += 1;
        item = if let Some(array) = next.as_array_of_tables_mut() {
            // `[[structure.material]]`: the next key names an entry.
            let names: Vec<String> = array
                .iter()
                .filter_map(|t| t.get("name").and_then(|n| n.as_str()).map(str::to_string))
                .collect();
            let Some(&name) = tables.get(i) else {
                return Err(format!(
                    "`{at}` is a list of tables: name an entry, `{at}.NAME.{last}` (entries: {})",
                    list_or_none(&names)
                ));
            };
            let Some(entry) = array
                .iter_mut()
                .find(|t| t.get("name").and_then(|n| n.as_str()) == Some(name))
            else {
                return Err(format!(
                    "no entry named `{name}` in `{at}` (entries: {})",
                    list_or_none(&names)
                ));
            };
            at = join(&at, name);
            i += 1;
            // The entry's table as an item: descend through its keys.
            let entry_item: &mut toml_edit::Table = entry;
            return finish(entry_item, &tables[i..], last, &mut new, &at).map(|()| doc.to_string());
        } else if next.is_table_like() {
            next
        } else {
            return Err(format!("`{at}` is a value, not a table"));
        };
    }
    let table = item
        .as_table_like_mut()
        .ok_or_else(|| "the model file's top level is not a table".to_string())?;
    set_key(table, last, &mut new, &at)?;
    Ok(doc.to_string())
}

/// Descends `rest` from the table `t` (no arrays of tables below an entry are addressed) and sets
/// `last`.
fn finish(
    t: &mut toml_edit::Table,
    rest: &[&str],
    last: &str,
    new: &mut Value,
    at: &str,
) -> Result<(), String> {
    let mut table: &mut dyn toml_edit::TableLike = t;
    let mut at = at.to_string();
    for key in rest {
        let known: Vec<String> = table.iter().map(|(k, _)| k.to_string()).collect();
        let next = match table.get_mut(key) {
            Some(next) if !next.is_none() => next,
            _ => {
                return Err(format!(
                    "no `{key}` in `{at}` (it has: {})",
                    list_or_none(&known)
                ))
            }
        };
        at = join(&at, key);
        table = next
            .as_table_like_mut()
            .ok_or_else(|| format!("`{at}` is a value, not a table"))?;
    }
    set_key(table, last, new, &at)
}

fn set_key(
    table: &mut dyn toml_edit::TableLike,
    key: &str,
    new: &mut Value,
    at: &str,
) -> Result<(), String> {
    if let Some(old) = table.get(key) {
        if old.is_table_like() || old.is_array_of_tables() {
            return Err(format!(
                "`{}` is a table: set one of its keys",
                join(at, key)
            ));
        }
        if let (Some(_), Some(i)) = (old.as_float(), new.as_integer()) {
            *new = Value::from(i as f64);
        }
    }
    // Keep the spacing of the line: the new value takes the old one's decoration.
    match table.get_mut(key).and_then(|i| i.as_value_mut()) {
        Some(old) => {
            let decor = old.decor().clone();
            *old = new.clone();
            *old.decor_mut() = decor;
        }
        None => {
            table.insert(key, Item::Value(new.clone()));
        }
    }
    Ok(())
}

fn keys_of(item: &Item) -> Vec<String> {
    item.as_table_like()
        .map(|t| t.iter().map(|(k, _)| k.to_string()).collect())
        .unwrap_or_default()
}

fn join(a: &str, b: &str) -> String {
    if a.is_empty() {
        b.to_string()
    } else {
        format!("{a}.{b}")
    }
}

fn list_or_none(v: &[String]) -> String {
    if v.is_empty() {
        "nothing".into()
    } else {
        v.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::set_in_source;

    const SRC: &str = r#"[simulation]
time_step_s = 1.0e-6   # the step
stop_time_s = 0.01

[structure]
end_time_s = 1e-4

[[structure.material]]
name = "steel"
youngs_modulus_pa = 2.1e11

[[structure.material]]
name = "bronze"
youngs_modulus_pa = 1.1e11

[[structure.part]]
name = "bar"
mesh = { kind = "block", divisions = [1, 1, 10] }
"#;

    #[test]
    fn edits_one_value_and_keeps_the_rest() {
        let out = set_in_source(SRC, "simulation.time_step_s", "2e-6", &[]).unwrap();
        assert!(out.contains("time_step_s = 2e-6   # the step"), "{out}");
        assert_eq!(out.lines().count(), SRC.lines().count());
        let out = set_in_source(
            SRC,
            "structure.material.bronze.youngs_modulus_pa",
            "9e10",
            &[],
        )
        .unwrap();
        assert!(out.contains("youngs_modulus_pa = 9e10"), "{out}");
        assert!(
            out.contains("youngs_modulus_pa = 2.1e11"),
            "the other material is kept"
        );
        let out = set_in_source(SRC, "structure.threads", "2", &[]).unwrap();
        let v: toml::Value = toml::from_str(&out).unwrap();
        assert_eq!(v["structure"]["threads"].as_integer(), Some(2));
        // An integer where the file has a float becomes a float.
        let out = set_in_source(SRC, "simulation.stop_time_s", "1", &[]).unwrap();
        let v: toml::Value = toml::from_str(&out).unwrap();
        assert_eq!(v["simulation"]["stop_time_s"].as_float(), Some(1.0));
        // Into an inline table of an entry.
        let out =
            set_in_source(SRC, "structure.part.bar.mesh.divisions", "[1, 1, 20]", &[]).unwrap();
        let v: toml::Value = toml::from_str(&out).unwrap();
        assert_eq!(
            v["structure"]["part"][0]["mesh"]["divisions"][2].as_integer(),
            Some(20)
        );
    }

    #[test]
    fn an_optional_table_the_file_leaves_out_is_written() {
        let out = set_in_source(SRC, "cosim.exchange_lag_steps", "16", &["cosim"]).unwrap();
        let v: toml::Value = toml::from_str(&out).unwrap();
        assert_eq!(v["cosim"]["exchange_lag_steps"].as_integer(), Some(16));
        assert_eq!(v["structure"]["end_time_s"].as_float(), Some(1e-4));
        // Not named as optional: still an error.
        let e = set_in_source(SRC, "cosim.exchange_lag_steps", "16", &[]).unwrap_err();
        assert!(e.contains("no `cosim`"), "{e}");
    }

    #[test]
    fn wrong_paths_say_what_is_there() {
        let e = set_in_source(SRC, "structur.threads", "2", &["cosim"]).unwrap_err();
        assert!(
            e.contains("no `structur`") && e.contains("simulation, structure"),
            "{e}"
        );
        let e = set_in_source(SRC, "structure.material.brass.density_kg_m3", "1", &[]).unwrap_err();
        assert!(
            e.contains("no entry named `brass`") && e.contains("steel, bronze"),
            "{e}"
        );
        let e = set_in_source(SRC, "structure.material", "1", &[]).unwrap_err();
        assert!(e.contains("is a table"), "{e}");
        let e = set_in_source(SRC, "structure.material.youngs_modulus_pa", "1", &[]).unwrap_err();
        assert!(
            e.contains("name an entry") && e.contains("steel, bronze"),
            "{e}"
        );
        let e = set_in_source(SRC, "simulation.time_step_s", "fast", &[]).unwrap_err();
        assert!(e.contains("not a TOML value"), "{e}");
        let e = set_in_source(SRC, "simulation.time_step_s.x", "1", &[]).unwrap_err();
        assert!(e.contains("is a value, not a table"), "{e}");
    }
}

//! Non-finite numbers in a table of the model file.
//!
//! TOML has `nan` and `inf` as float literals. No input of the structure means them (a NaN
//! modulus, offset or load only shows up as NaN results steps later), so the model refuses
//! them where they are written.

use std::ops::Range;

use toml_edit::{ImDocument, Item, Value};

/// The first `nan` or `±inf` under the top-level table `table` of `source`: its span, the
/// dotted path of its key (with `[i]` for array entries) and its text. `None` when there is
/// none, or when the source does not parse (the TOML parser reports that).
pub(super) fn first_non_finite(source: &str, table: &str) -> Option<(Range<usize>, String, f64)> {
    let doc = ImDocument::parse(source).ok()?;
    let item = doc.get(table)?;
    let mut found = None;
    walk_item(item, table.to_string(), &mut found);
    found
}

type Found = Option<(Range<usize>, String, f64)>;

fn walk_item(item: &Item, path: String, found: &mut Found) {
    if found.is_some() {
        return;
    }
    match item {
        Item::Value(v) => walk_value(v, path, found),
        Item::Table(t) => {
            for (k, i) in t.iter() {
                walk_item(i, format!("{path}.{k}"), found);
            }
        }
        Item::ArrayOfTables(a) => {
            for (n, t) in a.iter().enumerate() {
                for (k, i) in t.iter() {
                    walk_item(i, format!("{path}[{n}].{k}"), found);
                }
            }
        }
        Item::None => {}
    }
}

fn walk_value(v: &Value, path: String, found: &mut Found) {
    if found.is_some() {
        return;
    }
    match v {
        Value::Float(f) if !f.value().is_finite() => {
            *found = Some((f.span().unwrap_or(0..0), path, *f.value()));
        }
        Value::Array(a) => {
            for (n, x) in a.iter().enumerate() {
                walk_value(x, format!("{path}[{n}]"), found);
            }
        }
        Value::InlineTable(t) => {
            for (k, x) in t.iter() {
                walk_value(x, format!("{path}.{k}"), found);
            }
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::first_non_finite;

    #[test]
    fn finds_nan_and_inf_where_they_are_written_and_nothing_else() {
        let src = "[simulation]\nx = nan\n[structure]\nend_time_s = 1e-3\n\
                   [[structure.part]]\nname = \"a\"\n[[structure.part]]\nname = \"b\"\n\
                   mesh = { kind = \"block\", size_m = [0.1, -inf, 0.1] }\n";
        let (span, key, value) = first_non_finite(src, "structure").unwrap();
        assert_eq!(&src[span], "-inf");
        assert_eq!(key, "structure.part[1].mesh.size_m[1]");
        assert_eq!(value, f64::NEG_INFINITY);
        let (span, key, _) = first_non_finite(src, "simulation").unwrap();
        assert_eq!((&src[span], key.as_str()), ("nan", "simulation.x"));
        let fine = "[structure]\nend_time_s = 1e-3\ngravity_m_s2 = [0.0, 0.0, -9.81]\n";
        assert!(first_non_finite(fine, "structure").is_none());
        assert!(first_non_finite(fine, "analysis").is_none());
    }
}

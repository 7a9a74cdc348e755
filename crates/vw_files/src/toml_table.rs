//! Config files written as their choices: [`merge`] lays a file's keys over a set of
//! defaults, [`diff`] keeps only the keys that differ from them. Tables are compared and
//! merged key by key at every depth; any other value (arrays included) is one value.

use toml::{Table, Value};

/// `over`'s keys replace `base`'s, tables merged recursively.
pub fn merge(base: &mut Table, over: Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(Value::Table(b)), Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// The keys of `full` whose values differ from `base`'s (a table that differs keeps only
/// its differing keys; one that does not is left out), in `full`'s order. Keys of `base`
/// that `full` lacks are returned apart, as dotted paths: merging the first part over
/// `base` gives `full` exactly when that list is empty.
pub fn diff(full: &Table, base: &Table) -> (Table, Vec<String>) {
    let mut missing = Vec::new();
    let out = diff_at(full, base, "", &mut missing);
    (out, missing)
}

fn diff_at(full: &Table, base: &Table, at: &str, missing: &mut Vec<String>) -> Table {
    let mut out = Table::new();
    for (k, v) in full {
        match (v, base.get(k)) {
            (Value::Table(f), Some(Value::Table(b))) => {
                let sub = diff_at(f, b, &format!("{at}{k}."), missing);
                if !sub.is_empty() {
                    out.insert(k.clone(), Value::Table(sub));
                }
            }
            (v, Some(b)) if v == b => {}
            (v, _) => {
                out.insert(k.clone(), v.clone());
            }
        }
    }
    missing.extend(
        base.keys()
            .filter(|k| !full.contains_key(*k))
            .map(|k| format!("{at}{k}")),
    );
    out
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    fn table(text: &str) -> Table {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn merge_replaces_values_and_merges_tables_key_by_key() {
        let mut base = table("a = 1\nlist = [1, 2]\n[t]\nx = 1\ny = 2\n[t.u]\nz = 3\n");
        merge(
            &mut base,
            table("list = [3]\nnew = true\n[t]\ny = 5\n[t.u]\nw = 4\n"),
        );
        let want = table("a = 1\nlist = [3]\nnew = true\n[t]\nx = 1\ny = 5\n[t.u]\nz = 3\nw = 4\n");
        assert_eq!(base, want);
    }

    #[test]
    fn diff_keeps_what_differs_and_merging_it_back_gives_the_full_table() {
        let base = table("a = 1\nb = \"x\"\nlist = [1, 2]\n[t]\nx = 1\ny = 2\n[same]\nq = 1\n");
        let full = table("a = 1\nb = \"y\"\nlist = [1, 2, 3]\n[t]\nx = 1\ny = 7\n[same]\nq = 1\n");
        let (d, missing) = diff(&full, &base);
        assert_eq!(d, table("b = \"y\"\nlist = [1, 2, 3]\n[t]\ny = 7\n"));
        assert!(missing.is_empty());
        let mut back = base.clone();
        merge(&mut back, d);
        assert_eq!(back, full);
        assert_eq!(
            diff(&full, &full).0,
            Table::new(),
            "no difference, nothing written"
        );
    }

    #[test]
    fn diff_names_the_base_keys_a_merge_cannot_remove() {
        let base = table("a = 1\n[t]\nx = 1\ny = 2\n");
        let full = table("[t]\nx = 1\n");
        let (d, missing) = diff(&full, &base);
        assert!(d.is_empty());
        assert_eq!(missing, ["t.y", "a"]);
        // A value that changes type is written whole.
        let (d, _) = diff(&table("t = 3\n"), &base);
        assert_eq!(d, table("t = 3\n"));
    }
}

//! The crate's modules import each other in one order, the order `lib.rs` lists them in:
//! each uses only modules above it, so there is no import circle and the crate reads top
//! to bottom. Read from the sources: every `crate::<module>` path outside comments and
//! `#[cfg(test)]` modules is an import.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeSet;
use std::path::Path;

/// The top-level modules, each allowed to import only those before it.
const ORDER: [&str; 14] = [
    "error",
    "migrate",
    "experimental",
    "config",
    "curriculum",
    "envs",
    "gae",
    "loss",
    "noise",
    "normalize",
    "train_log",
    "state",
    "checkpoint",
    "trainer",
];

/// The top-level modules `text` (one file's code, tests cut off) names as `crate::<module>`.
fn imports(text: &str) -> BTreeSet<String> {
    let code = text.split("#[cfg(test)]").next().unwrap_or("");
    let mut found = BTreeSet::new();
    for line in code.lines().filter(|l| !l.trim_start().starts_with("//")) {
        for (at, _) in line.match_indices("crate::") {
            let rest = &line[at + "crate::".len()..];
            let name: String = rest
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            if ORDER.contains(&name.as_str()) {
                found.insert(name);
            }
        }
    }
    found
}

/// Every `.rs` file under `dir` with the top-level module it belongs to.
fn files(dir: &Path, module: Option<&str>, out: &mut Vec<(String, std::path::PathBuf)>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        let owner = module.map_or_else(|| stem.clone(), str::to_string);
        if path.is_dir() {
            files(&path, Some(&owner), out);
        } else if path.extension().is_some_and(|e| e == "rs") && stem != "lib" {
            out.push((owner, path));
        }
    }
}

#[test]
fn each_module_imports_only_the_modules_before_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut all = Vec::new();
    files(&src, None, &mut all);
    let mut wrong = Vec::new();
    for (module, path) in &all {
        let rank = ORDER
            .iter()
            .position(|m| m == module)
            .unwrap_or_else(|| panic!("{module} ({}) is not in ORDER", path.display()));
        for used in imports(&std::fs::read_to_string(path).unwrap()) {
            let used_rank = ORDER.iter().position(|m| *m == used).unwrap();
            if used_rank > rank {
                wrong.push(format!("{} imports {used}", path.display()));
            }
        }
    }
    assert!(wrong.is_empty(), "imports against the order: {wrong:#?}");
    assert!(all.len() > ORDER.len(), "read {} files", all.len());
}

#[test]
fn lib_rs_lists_the_modules_in_that_order() {
    let lib = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/lib.rs"));
    let listed: Vec<String> = lib
        .unwrap()
        .lines()
        .filter_map(|l| l.trim_start_matches("pub ").strip_prefix("mod "))
        .map(|m| m.trim_end_matches(';').to_string())
        .collect();
    assert_eq!(listed, ORDER);
}

#[test]
fn the_order_check_sees_a_backward_import() {
    let text = "use crate::trainer::Trainer;\n// use crate::state::X;\n#[cfg(test)]\nuse crate::checkpoint::Y;\n";
    let found: Vec<String> = imports(text).into_iter().collect();
    assert_eq!(found, ["trainer"]);
}

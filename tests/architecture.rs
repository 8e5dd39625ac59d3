//! The module graph of docs/architecture.md, checked: every top-level module of the library
//! uses (through `crate::`) only the modules the table allows it, so data flows one way and
//! no two modules need each other. A new dependency means a change to this table and to the
//! document, made on purpose.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Each module and the modules it may use directly (docs/architecture.md, "Module graph").
const ALLOWED: &[(&str, &[&str])] = &[
    ("error", &[]),
    ("hash", &[]),
    ("geometry", &[]),
    ("cache", &[]),
    ("huge_pages", &[]),
    ("hilbert", &["geometry"]),
    ("colour", &["error"]),
    (
        "mesh",
        &["geometry", "hilbert", "cache", "huge_pages", "error"],
    ),
    ("accel", &["mesh", "geometry", "cache"]),
    ("field", &["colour", "mesh", "accel", "geometry", "error"]),
    ("scatter", &["mesh", "geometry", "hilbert"]),
    ("surface", &["colour", "accel", "geometry", "hash"]),
    (
        "optics",
        &[
            "colour", "accel", "field", "mesh", "geometry", "hash", "error",
        ],
    ),
    ("light", &["colour", "optics", "hash", "error"]),
    ("camera", &["accel", "geometry"]),
    ("image", &["colour", "error"]),
    ("legend", &["colour", "field", "error"]),
    (
        "io",
        &[
            "light", "legend", "colour", "field", "mesh", "scatter", "surface", "image", "optics",
            "camera", "geometry", "hash", "error",
        ],
    ),
    (
        "pass",
        &[
            "colour", "optics", "light", "camera", "surface", "image", "io", "accel", "field",
            "geometry", "hash", "hilbert", "error",
        ],
    ),
    (
        "scene",
        &[
            "colour", "pass", "optics", "light", "camera", "image", "io", "field", "scatter",
            "geometry", "error",
        ],
    ),
    (
        "report",
        &[
            "scene", "pass", "camera", "image", "io", "optics", "field", "mesh", "accel",
            "geometry",
        ],
    ),
    (
        "renderer",
        &[
            "legend", "colour", "report", "scene", "pass", "optics", "light", "camera", "surface",
            "image", "io", "accel", "field", "mesh", "geometry", "error",
        ],
    ),
    (
        "study",
        &[
            "legend", "colour", "renderer", "report", "scene", "pass", "io", "image", "field",
            "surface", "error",
        ],
    ),
    (
        "viewer",
        &[
            "legend", "renderer", "scene", "light", "camera", "image", "io", "colour", "surface",
            "error",
        ],
    ),
];

/// The modules each top-level module names as `crate::NAME` outside comments and test
/// modules, from the sources under `dir`.
fn used_modules(dir: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut uses: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut files = vec![dir.to_path_buf()];
    while let Some(path) = files.pop() {
        if path.is_dir() {
            files.extend(std::fs::read_dir(&path).unwrap().map(|e| e.unwrap().path()));
            continue;
        }
        if path.extension().is_none_or(|e| e != "rs") {
            continue;
        }
        let relative = path.strip_prefix(dir).unwrap();
        let top = relative
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy()
            .trim_end_matches(".rs")
            .to_string();
        if ["lib", "main", "cli"].contains(&top.as_str()) {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap();
        let entry = uses.entry(top.clone()).or_default();
        for line in code.lines().filter(|l| !l.trim_start().starts_with("//")) {
            for (at, _) in line.match_indices("crate::") {
                let name: String = line[at + 7..]
                    .chars()
                    .take_while(|c| c.is_ascii_lowercase() || *c == '_')
                    .collect();
                if !name.is_empty() && name != top {
                    entry.insert(name);
                }
            }
        }
    }
    uses
}

#[test]
fn every_module_uses_only_the_modules_below_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let allowed: BTreeMap<&str, BTreeSet<&str>> = ALLOWED
        .iter()
        .map(|(m, deps)| (*m, deps.iter().copied().collect()))
        .collect();
    let uses = used_modules(&src);
    let mut wrong = Vec::new();
    for (module, used) in &uses {
        let Some(may) = allowed.get(module.as_str()) else {
            wrong.push(format!("{module}: not in the table"));
            continue;
        };
        for dep in used {
            if !may.contains(dep.as_str()) {
                wrong.push(format!("{module} uses {dep}"));
            }
        }
    }
    assert!(wrong.is_empty(), "outside the module graph: {wrong:?}");
    assert!(uses.len() >= 20, "the scan found the modules: {uses:?}");
}

/// The table itself has no cycle: every module may use only modules listed before it.
#[test]
fn the_allowed_graph_flows_one_way() {
    for (i, (module, deps)) in ALLOWED.iter().enumerate() {
        for dep in *deps {
            let at = ALLOWED.iter().position(|(m, _)| m == dep);
            assert!(
                at.is_some_and(|at| at < i),
                "{module} may use {dep}, which is not below it"
            );
        }
    }
}

#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! `docs/scenario-reference.md` and the JSON Schemas are what the code makes: a
//! key added, renamed or re-ranged without regenerating them fails here.

use std::path::{Path, PathBuf};

use scenario::reference::{generate, SHIPPED_SCENARIOS};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[test]
fn the_reference_page_and_schemas_are_current() {
    let paths: Vec<PathBuf> = SHIPPED_SCENARIOS
        .iter()
        .map(|s| root().join("scenarios").join(s))
        .collect();
    let refs: Vec<&Path> = paths.iter().map(PathBuf::as_path).collect();
    let r = generate(&refs).expect("generate");
    for (file, made) in [
        ("scenario-reference.md", &r.markdown),
        ("scenario.schema.json", &r.scenario_schema),
        ("ship.schema.json", &r.ship_schema),
    ] {
        let kept = std::fs::read_to_string(root().join("docs").join(file)).unwrap_or_default();
        assert!(
            kept == *made,
            "docs/{file} is not what the code makes: run\n  cargo run --release -p supervisor -- scenario reference --out docs\nand commit it (first differing line: {:?})",
            kept.lines().zip(made.lines()).find(|(a, b)| a != b)
        );
    }
}

#[test]
fn every_key_of_a_shipped_scenario_is_on_the_page() {
    let page = std::fs::read_to_string(root().join("docs/scenario-reference.md")).unwrap();
    let ships = ["ships/kvlcc2.toml", "ships/tianjin.toml"];
    for s in SHIPPED_SCENARIOS.iter().chain(&ships) {
        let text = std::fs::read_to_string(root().join("scenarios").join(s)).unwrap();
        let doc: toml::Table = toml::from_str(&text).unwrap();
        let mut keys = Vec::new();
        flatten(&doc, "", &mut keys);
        for k in keys {
            assert!(
                page.contains(&format!("| `{k}` |")),
                "{s}: `{k}` is not on the page"
            );
        }
    }
}

/// Dotted keys of a document, with the names in a table of tables as `NAME`.
fn flatten(t: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    const MAPS: [&str; 2] = ["design_models.", "rudder_variants."];
    let named = MAPS.contains(&prefix);
    for (k, v) in t {
        let key = if named {
            format!("{prefix}NAME")
        } else {
            format!("{prefix}{k}")
        };
        if !named {
            out.push(key.clone());
        }
        if let toml::Value::Table(inner) = v {
            flatten(inner, &format!("{key}."), out);
        }
    }
}

//! The reference page of the scenario and ship files, generated from the code:
//! every key and its type, default and meaning from the serde types (through
//! their JSON Schema, whose descriptions are the doc comments), and the accepted
//! values from the checks the loader makes (`helm_config::recording_checks`).
//! `docs/scenario-reference.md` is this page; a test fails when it is stale.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use helm_config::{recording_checks, Check, ConfigError};
use serde_json::Value;

use crate::{Scenario, ScenarioFile};

/// The shipped scenarios (under `scenarios/`) the page loads: between them they
/// reach every optional table (the bridge, the NMEA ship).
pub const SHIPPED_SCENARIOS: [&str; 7] = [
    "paper.toml",
    "paper-retuned.toml",
    "sharp-turns.toml",
    "bridge-replay.toml",
    "paper-hil.toml",
    "north-sea-route.toml",
    "north-sea-pilot.toml",
];

/// The generated files.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// The Markdown page.
    pub markdown: String,
    /// JSON Schema of a scenario file (for editors: taplo, VS Code's Even Better TOML).
    pub scenario_schema: String,
    /// JSON Schema of a ship file.
    pub ship_schema: String,
}

/// One key of a file.
struct Key {
    key: String,
    kind: String,
    default: String,
    description: String,
}

/// Builds the page; `scenarios` are loaded to record the checks the loader makes
/// (the shipped ones between them reach every optional table).
pub fn generate(scenarios: &[&Path]) -> Result<Reference, ConfigError> {
    let mut checks = Vec::new();
    for s in scenarios {
        let (loaded, mut c) = recording_checks(|| Scenario::load(s));
        loaded?;
        checks.append(&mut c);
    }
    let scenario_schema = schemars::schema_for!(ScenarioFile).to_value();
    let ship_schema = schemars::schema_for!(plant_proc::ship::ShipFile).to_value();
    let is_ship = |c: &Check| scenarios.iter().all(|s| c.path != *s);
    let ranges = |ship: bool| {
        let mut m: BTreeMap<String, Vec<String>> = BTreeMap::new();
        for c in checks.iter().filter(|c| is_ship(c) == ship) {
            let e = m.entry(generic(&c.key)).or_default();
            if !e.contains(&c.expected) {
                e.push(c.expected.clone());
            }
        }
        m
    };
    let mut md = String::from(HEADER);
    section(
        &mut md,
        "The scenario file",
        &scenario_schema,
        &ranges(false),
    );
    section(&mut md, "The ship file", &ship_schema, &ranges(true));
    let pretty = |v: &Value| serde_json::to_string_pretty(v).unwrap_or_default() + "\n";
    Ok(Reference {
        markdown: md,
        scenario_schema: pretty(&scenario_schema),
        ship_schema: pretty(&ship_schema),
    })
}

const HEADER: &str = "# Scenario and ship files: every key

Generated from the code by `supervisor scenario reference` (do not edit: a test fails
when this page and the code differ). Types, defaults and meanings come from the serde
types, the accepted values from the checks the loader makes, so neither can drift.
A key without a default must be given. Unknown keys are refused. Units are in the key
names (`_m` metres, `_s` seconds, `_mps` m/s, `_deg` degrees, `_dps` deg/s, `_lpp`
ship lengths between perpendiculars, ...). A scenario's `ship` path is relative to the
scenario file's folder; a name such as `ships/kvlcc2.toml` that is not there is the
shipped ship of that name. `NAME` in a key stands for any name (a table of tables).
Editors that read JSON Schema (taplo, Even Better TOML) check a file against
`docs/scenario.schema.json` or `docs/ship.schema.json` with a first line such as
`#:schema ../docs/scenario.schema.json`.

`supervisor scenario check FILE` runs every check below without starting anything;
`supervisor scenario new --from paper-retuned NAME` writes a commented starting point.
";

/// `design_models.identified.k_per_s` -> `design_models.NAME.k_per_s`, for the
/// keys under a map whose names the file chooses.
fn generic(key: &str) -> String {
    const MAPS: [&str; 2] = ["design_models.", "rudder_variants."];
    for m in MAPS {
        if let Some(rest) = key.strip_prefix(m) {
            if let Some((_, tail)) = rest.split_once('.') {
                return format!("{m}NAME.{tail}");
            }
        }
    }
    key.to_string()
}

fn section(md: &mut String, title: &str, schema: &Value, ranges: &BTreeMap<String, Vec<String>>) {
    let mut keys = Vec::new();
    walk(schema, schema, "", &mut keys);
    let _ = write!(
        md,
        "\n## {title}\n\n| key | type | unit | default | accepted | meaning |\n|---|---|---|---|---|---|\n"
    );
    for k in &keys {
        let accepted = ranges.get(&k.key).map(|r| r.join("; ")).unwrap_or_default();
        let _ = writeln!(
            md,
            "| `{}` | {} | {} | {} | {} | {} |",
            k.key,
            k.kind,
            unit_of(&k.key, &k.description),
            k.default,
            cell(&accepted),
            cell(&k.description)
        );
    }
}

/// Markdown-safe table cell on one line.
fn cell(s: &str) -> String {
    s.split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .replace('|', "\\|")
}

/// Follows `$ref`, and the one non-null branch of an `Option`'s `anyOf`.
fn resolve<'a>(root: &'a Value, v: &'a Value) -> &'a Value {
    if let Some(r) = v.get("$ref").and_then(Value::as_str) {
        let name = r.rsplit('/').next().unwrap_or("");
        return root
            .get("$defs")
            .and_then(|d| d.get(name))
            .map_or(v, |d| resolve(root, d));
    }
    for key in ["anyOf", "allOf"] {
        if let Some(list) = v.get(key).and_then(Value::as_array) {
            let real: Vec<&Value> = list
                .iter()
                .filter(|b| b.get("type").and_then(Value::as_str) != Some("null"))
                .collect();
            if real.len() == 1 {
                return resolve(root, real[0]);
            }
        }
    }
    v
}

fn walk(root: &Value, v: &Value, prefix: &str, out: &mut Vec<Key>) {
    let node = resolve(root, v);
    let Some(props) = node.get("properties").and_then(Value::as_object) else {
        return;
    };
    let required: Vec<&str> = node
        .get("required")
        .and_then(Value::as_array)
        .map(|r| r.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    for (name, p) in props {
        let key = format!("{prefix}{name}");
        let target = resolve(root, p);
        let description = p
            .get("description")
            .or_else(|| target.get("description"))
            .and_then(Value::as_str)
            .unwrap_or("")
            .to_string();
        let default = match p.get("default") {
            Some(Value::Object(_)) => "each key's own".to_string(),
            Some(d) => format!("`{}`", toml_like(d)),
            None if required.contains(&name.as_str()) => "required".to_string(),
            None => "none".to_string(),
        };
        if let Some(variants) = tagged_variants(root, target) {
            let tag = variants.first().map(|v| v.0.clone()).unwrap_or_default();
            let values: Vec<String> = variants.iter().map(|v| format!("`{}`", v.1)).collect();
            out.push(Key {
                key: key.clone(),
                kind: "table".into(),
                default,
                description,
            });
            out.push(Key {
                key: format!("{key}.{tag}"),
                kind: format!("one of {}", values.join(", ")),
                default: "required".into(),
                description: format!("Which kind; the keys below depend on `{tag}`."),
            });
            for (tag, value, what, branch) in variants {
                let mut inner = Vec::new();
                walk(root, branch, &format!("{key}."), &mut inner);
                for mut k in inner.into_iter().filter(|k| leaf(&k.key) != tag) {
                    let d = if k.description.is_empty() {
                        &what
                    } else {
                        &k.description
                    };
                    k.description = format!("With `{tag} = {value}`: {d}");
                    out.push(k);
                }
            }
        } else if target.get("properties").is_some() {
            out.push(Key {
                key: key.clone(),
                kind: "table".into(),
                default,
                description,
            });
            walk(root, target, &format!("{key}."), out);
        } else if let Some(inner) = target.get("additionalProperties").filter(|a| a.is_object()) {
            out.push(Key {
                key: key.clone(),
                kind: "table of tables".into(),
                default,
                description,
            });
            walk(root, inner, &format!("{key}.NAME."), out);
        } else {
            out.push(Key {
                key,
                kind: kind_of(root, target),
                default,
                description,
            });
        }
    }
}

fn leaf(key: &str) -> &str {
    key.rsplit('.').next().unwrap_or(key)
}

/// A branch of an internally tagged enum: the tag's key, its value as written,
/// the branch's description, the branch.
type Variant<'a> = (String, String, String, &'a Value);

/// The branches of an internally tagged enum (`rule = "circle"`, ...).
fn tagged_variants<'a>(root: &'a Value, v: &'a Value) -> Option<Vec<Variant<'a>>> {
    let branches = v.get("oneOf")?.as_array()?;
    branches
        .iter()
        .map(|b| {
            let b = resolve(root, b);
            let props = b.get("properties")?.as_object()?;
            let (name, c) = props
                .iter()
                .find_map(|(n, p)| p.get("const").map(|c| (n, c)))?;
            let what = b.get("description").and_then(Value::as_str).unwrap_or("");
            Some((name.clone(), c.to_string(), what.to_string(), b))
        })
        .collect()
}

fn kind_of(root: &Value, v: &Value) -> String {
    let choices: Vec<String> = ["oneOf", "anyOf"]
        .iter()
        .filter_map(|k| v.get(*k).and_then(Value::as_array))
        .flatten()
        .flat_map(|b| {
            let b = resolve(root, b);
            let one = b.get("const").map(|c| vec![c.clone()]);
            one.or_else(|| b.get("enum").and_then(Value::as_array).cloned())
                .unwrap_or_default()
        })
        .map(|c| format!("`{}`", toml_like(&c)))
        .collect();
    if !choices.is_empty() {
        return format!("one of {}", choices.join(", "));
    }
    if let Some(list) = v.get("enum").and_then(Value::as_array) {
        let names: Vec<String> = list.iter().map(|c| format!("`{}`", toml_like(c))).collect();
        return format!("one of {}", names.join(", "));
    }
    let ty = match v.get("type") {
        Some(Value::String(s)) => s.clone(),
        Some(Value::Array(a)) => a
            .iter()
            .filter_map(Value::as_str)
            .filter(|t| *t != "null")
            .collect::<Vec<_>>()
            .join(" or "),
        _ => "any".to_string(),
    };
    match ty.as_str() {
        "array" => match v.get("items") {
            Some(items) => format!("array of {}", kind_of(root, resolve(root, items))),
            None if v.get("prefixItems").is_some() => "array of [number, number]".into(),
            None => "array".into(),
        },
        "number" => "number".into(),
        other => other.to_string(),
    }
}

/// A JSON value as it is written in TOML.
fn toml_like(v: &Value) -> String {
    match v {
        Value::Null => "none".into(),
        Value::Object(_) => "{...}".into(),
        other => other.to_string(),
    }
}

/// The unit a key's name carries, else the one its description ends with.
fn unit_of(key: &str, description: &str) -> String {
    const SUFFIXES: [(&str, &str); 24] = [
        ("_radps2", "rad/s^2"),
        ("_radps", "rad/s"),
        ("_mps", "m/s"),
        ("_dps", "deg/s"),
        ("_deg", "deg"),
        ("_rad", "rad"),
        ("_kgpm3", "kg/m^3"),
        ("_kg", "kg"),
        ("_m2", "m^2"),
        ("_m3", "m^3"),
        ("_per_m", "1/m"),
        ("_per_s", "1/s"),
        ("_ns", "ns"),
        ("_us", "us"),
        ("_ms", "ms"),
        ("_hz", "Hz"),
        ("_rpm", "rpm"),
        ("_lpp", "L_pp"),
        ("_pct", "%"),
        ("_kn", "kn"),
        ("_s", "s"),
        ("_m", "m"),
        ("_l", "L"),
        ("_n", "N"),
    ];
    let last = key.rsplit('.').next().unwrap_or(key);
    if let Some((_, u)) = SUFFIXES.iter().find(|(s, _)| last.ends_with(s)) {
        return (*u).to_string();
    }
    // "Speed (m/s)." gives m/s; "sgn(s)" or "(send there)" give nothing.
    let d = description.trim_end_matches('.');
    let unit = d
        .strip_suffix(')')
        .and_then(|d| d.rsplit_once(" ("))
        .map(|(_, u)| u)
        .filter(|u| !u.is_empty() && u.len() < 12 && !u.contains([' ', '(', ')', ',']));
    unit.unwrap_or("-").to_string()
}

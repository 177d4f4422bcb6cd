//! Test helpers: the default case read from `cases/defaults.toml` (which also checks that the
//! Rust schema and the documented defaults agree).
use crate::case::Case;

pub fn default_case() -> Case {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../cases/defaults.toml");
    let text = std::fs::read_to_string(path).expect("cases/defaults.toml");
    let mut value: toml::Table = toml::from_str(&text).expect("defaults.toml parses");
    value.remove("output");
    let json = serde_json::to_string(&value).expect("json");
    serde_json::from_str(&json).expect("defaults.toml matches the core's case schema")
}

//! Built-in presets, embedded in the binary: a user's clone has no `../shared`.

/// The paper's Table 1 plus the values the paper omits (the reference configuration).
pub const PAPER: &str = include_str!("../../presets/paper.json");

/// Names of the built-in presets.
pub const NAMES: [&str; 1] = ["paper"];

/// The preset's JSON text by name.
pub fn preset(name: &str) -> Option<&'static str> {
    match name {
        "paper" => Some(PAPER),
        _ => None,
    }
}

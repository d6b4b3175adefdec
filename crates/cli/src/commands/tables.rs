//! `touchdown params` and `touchdown outputs`: the names, types and units, as markdown tables.
use super::*;
use crate::COLUMNS;

fn md_escape(s: &str) -> String {
    s.replace('|', "\\|")
}

/// `touchdown params`: a markdown table of every parameter (name, type, unit, default,
/// description).
pub fn params_table() -> String {
    let mut s = String::from(
        "Parameters (set with `touchdown run --set NAME=VALUE`). Defaults are the reference vehicle's \
         and case 0's; `--case N` changes the defaults of init.*, thrust.mode, wind.enable and modes.\n\n\
         | name | type | unit | default | description |\n|---|---|---|---|---|\n",
    );
    for p in Config::parameters() {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            p.name,
            p.param_type,
            p.unit,
            if p.default.is_empty() { "(empty)" } else { p.default },
            md_escape(p.description)
        );
    }
    s
}

/// `touchdown outputs`: a markdown table of the output columns (name, unit) in file order.
pub fn outputs_table() -> String {
    let mut s = String::from(
        "Output columns of `touchdown run` (CSV header and JSON keys, in this order). Booleans are 0/1.\n\n\
         | name | unit |\n|---|---|\n",
    );
    for c in COLUMNS.iter() {
        let _ = writeln!(s, "| {} | {} |", c.name, c.unit);
    }
    s
}

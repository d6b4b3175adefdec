//! The table of landings (`landings.csv`): one row per landing, written as each finishes
//! (appended and flushed, so a killed run keeps what it finished), read back on a rerun to skip
//! the landings already done, and rewritten in index order at the end.
//!
//! Numbers are written as `touchdown run` writes them (shortest text that reads back to the same
//! f64); an absent value (a settle time of a landing that did not settle, a leg load of a record
//! shorter than the window) is an empty field.
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use super::landing::Metrics;
use super::plan::{Checked, Kind};
use super::Outcome;
use crate::writer::push_f64;

/// The metric columns after the inputs, in order (units in docs/envelope.md).
pub const METRIC_COLUMNS: [&str; 34] = [
    "outcome",
    "reason",
    "stop",
    "t_stop",
    "steps",
    "min_margin",
    "max_tilt",
    "settle_time",
    "drift",
    "max_leg_load",
    "leg_load_1",
    "leg_load_2",
    "leg_load_3",
    "leg_load_4",
    "max_stroke",
    "stroke_1",
    "stroke_2",
    "stroke_3",
    "stroke_4",
    "main_joint_1",
    "main_joint_2",
    "main_joint_3",
    "main_joint_4",
    "aux_joint_1",
    "aux_joint_2",
    "aux_joint_3",
    "aux_joint_4",
    "tipped",
    "bottomed",
    "overload",
    "slide",
    "settled",
    "max_main_joint",
    "max_aux_joint",
];

/// The header: `index`, for a boundary plan `point` and `iteration`, the varied variables, the
/// metrics.
pub fn header(c: &Checked) -> Vec<String> {
    let mut h = vec!["index".to_string()];
    if c.kind == Kind::Boundary {
        h.push("point".into());
        h.push("iteration".into());
    }
    h.extend(c.vars.iter().map(|(n, _)| n.clone()));
    h.extend(METRIC_COLUMNS.iter().map(|s| s.to_string()));
    h
}

fn num(v: f64) -> String {
    let mut s = String::new();
    if v.is_finite() {
        push_f64(&mut s, v);
    }
    s
}

fn opt(v: Option<f64>) -> String {
    v.map(num).unwrap_or_default()
}

fn flag(b: bool) -> String {
    (if b { "1" } else { "0" }).to_string()
}

/// The fields of one row.
pub fn row_fields(index: u64, boundary: Option<(u64, u64)>, values: &[f64], outcome: Outcome, m: &Metrics, overload: bool, slide: bool) -> Vec<String> {
    let mut f = vec![index.to_string()];
    if let Some((p, i)) = boundary {
        f.push(p.to_string());
        f.push(i.to_string());
    }
    f.extend(values.iter().map(|v| num(*v)));
    let fold = |a: &[f64; 4]| a.iter().copied().fold(f64::NAN, f64::max);
    f.push(outcome.name().into());
    f.push(m.failure.clone().unwrap_or_default());
    f.push(m.stop.name().into());
    f.push(num(m.t_stop));
    f.push(m.steps.to_string());
    f.push(num(m.min_margin));
    f.push(num(m.max_tilt));
    f.push(opt(m.settle_time));
    f.push(num(m.drift));
    f.push(num(m.max_leg_load()));
    f.extend(m.leg_load.iter().map(|x| opt(*x)));
    f.push(num(m.max_stroke()));
    f.extend(m.stroke.iter().map(|x| num(*x)));
    f.extend(m.main_joint.iter().map(|x| num(*x)));
    f.extend(m.aux_joint.iter().map(|x| num(*x)));
    f.push(flag(m.tipped));
    f.push(flag(m.bottomed));
    f.push(flag(overload));
    f.push(flag(slide));
    f.push(flag(m.settle_time.is_some()));
    f.push(num(fold(&m.main_joint)));
    f.push(num(fold(&m.aux_joint)));
    f
}

/// One CSV line (with its newline) of `fields`.
pub fn csv_line(fields: &[String]) -> String {
    let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
    let _ = w.write_record(fields);
    let bytes = w.into_inner().unwrap_or_default();
    String::from_utf8(bytes).unwrap_or_default()
}

/// A row read back: its fields, and the index it is filed under.
pub type Rows = BTreeMap<u64, Vec<String>>;

/// Read the rows of an existing table. A last line without its newline (a run killed while
/// writing it) is dropped; so is any line that does not have the header's number of fields.
/// Returns the rows and the length in bytes of the good part of the file.
pub fn read_rows(path: &Path, header: &[String]) -> Result<(Rows, usize), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("reading `{}`: {e}", path.display()))?;
    let good_len = match text.rfind('\n') {
        Some(p) => p + 1,
        None => 0,
    };
    let good = &text[..good_len];
    let mut rd = csv::ReaderBuilder::new().has_headers(false).flexible(true).from_reader(good.as_bytes());
    let mut rows = Rows::new();
    let mut records = rd.records();
    match records.next() {
        None => return Ok((rows, 0)),
        Some(Ok(h)) => {
            let h: Vec<&str> = h.iter().collect();
            if h != header.iter().map(String::as_str).collect::<Vec<_>>() {
                return Err(format!(
                    "`{}` has the columns {} but this plan's table has {}: it was written by another plan (use another --out-dir, or --restart to discard it)",
                    path.display(),
                    h.join(","),
                    header.join(",")
                ));
            }
        }
        Some(Err(e)) => return Err(format!("reading `{}`: {e}", path.display())),
    }
    for r in records {
        let Ok(r) = r else { continue };
        if r.len() != header.len() {
            continue;
        }
        let Ok(i) = r[0].parse::<u64>() else { continue };
        rows.insert(i, r.iter().map(str::to_string).collect());
    }
    Ok((rows, good_len))
}

/// Write `rows` in index order with the header to `path` (through a temporary file and a rename,
/// so the table is never half written).
pub fn write_sorted(path: &Path, header: &[String], rows: &Rows) -> Result<(), String> {
    let tmp = path.with_extension("csv.tmp");
    let mut out = String::with_capacity(rows.len() * 400);
    out.push_str(&csv_line(header));
    for r in rows.values() {
        out.push_str(&csv_line(r));
    }
    let mut f = std::fs::File::create(&tmp).map_err(|e| format!("cannot create `{}`: {e}", tmp.display()))?;
    f.write_all(out.as_bytes()).and_then(|_| f.sync_all()).map_err(|e| format!("writing `{}`: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("renaming `{}` to `{}`: {e}", tmp.display(), path.display()))
}

/// A parsed row, for the summary and the figures.
#[derive(Clone, Debug)]
pub struct Landing {
    pub index: u64,
    pub point: Option<u64>,
    pub iteration: Option<u64>,
    /// The varied values, in column order.
    pub values: Vec<f64>,
    pub outcome: Outcome,
    pub reason: String,
    /// Metric columns by name (numbers; NaN for an empty field).
    metrics: Vec<f64>,
}

impl Landing {
    /// A metric column's value (NaN when empty or not a number column).
    pub fn get(&self, name: &str) -> f64 {
        METRIC_COLUMNS.iter().position(|c| *c == name).map_or(f64::NAN, |i| self.metrics[i])
    }
    /// Parse the fields of a row of `c`'s table.
    pub fn parse(c: &Checked, f: &[String]) -> Result<Landing, String> {
        let nv = c.vars.len();
        let off = if c.kind == Kind::Boundary { 3 } else { 1 };
        if f.len() != off + nv + METRIC_COLUMNS.len() {
            return Err(format!("a row has {} fields", f.len()));
        }
        let n = |s: &str| if s.is_empty() { f64::NAN } else { s.parse::<f64>().unwrap_or(f64::NAN) };
        let int = |s: &str| s.parse::<u64>().map_err(|_| format!("`{s}` is not an index"));
        let outcome = Outcome::from_name(&f[off + nv]).ok_or_else(|| format!("`{}` is not an outcome", f[off + nv]))?;
        Ok(Landing {
            index: int(&f[0])?,
            point: if off == 3 { Some(int(&f[1])?) } else { None },
            iteration: if off == 3 { Some(int(&f[2])?) } else { None },
            values: f[off..off + nv].iter().map(|s| n(s)).collect(),
            outcome,
            reason: f[off + nv + 1].clone(),
            metrics: f[off + nv..].iter().map(|s| n(s)).collect(),
        })
    }
}

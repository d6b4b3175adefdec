//! Writers (and a CSV reader) for [`Table`]s.
//!
//! Numbers are written with the shortest decimal representation that parses back to the same
//! f64 (`ryu`; integral values below 2^53 as plain integers, so Booleans and counts read `0`, `1`,
//! `42`), hence a written file reads back bit for bit. Non-finite values are written `NaN`, `inf`,
//! `-inf` in CSV and `null` in JSON.
use super::{CliError, Table};
use std::io::{Read, Write};

/// Append `v` to `out` so that parsing the text as f64 gives `v` back exactly: integral values
/// below 2^53 in magnitude as plain integers (`-0.0` keeps its sign as `-0.0`), others as `ryu`'s
/// shortest round-trip form, non-finite as `NaN`, `inf`, `-inf`.
pub fn push_f64(out: &mut String, v: f64) {
    use std::fmt::Write as _;
    if v.is_finite() && v.fract() == 0.0 && v.abs() < 9.007_199_254_740_992e15 && !(v == 0.0 && v.is_sign_negative()) {
        let _ = write!(out, "{}", v as i64);
    } else {
        out.push_str(ryu::Buffer::new().format(v));
    }
}

/// Write `table` as CSV: a header line of the column names, then one line per row.
pub fn write_csv<W: Write>(table: &Table, out: W) -> Result<(), CliError> {
    let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(out);
    w.write_record(table.names()).map_err(|e| CliError::Csv(e.to_string()))?;
    let cols = table.columns();
    let mut s = String::with_capacity(32);
    for r in 0..table.len() {
        for c in cols {
            s.clear();
            push_f64(&mut s, c[r]);
            w.write_field(&s).map_err(|e| CliError::Csv(e.to_string()))?;
        }
        w.write_record(None::<&[u8]>).map_err(|e| CliError::Csv(e.to_string()))?;
    }
    w.flush().map_err(|e| CliError::Io { what: "CSV output".into(), source: e })?;
    Ok(())
}

/// Read a CSV written by [`write_csv`] (or any CSV of numbers with a header line). Units are not
/// in the file: they are taken from `units_of(name)` (e.g. from [`super::COLUMNS`]), `""` when it
/// returns `None`. Errors name the line and column of a bad number.
pub fn read_csv<R: Read>(input: R, units_of: impl Fn(&str) -> Option<&'static str>) -> Result<Table, CliError> {
    let mut rd = csv::ReaderBuilder::new().has_headers(true).from_reader(input);
    let header: Vec<String> = rd.headers().map_err(|e| CliError::Csv(e.to_string()))?.iter().map(|s| s.trim().to_string()).collect();
    let cols: Vec<(String, String)> = header.iter().map(|n| (n.clone(), units_of(n).unwrap_or("").to_string())).collect();
    let mut table = Table::new(&cols, 0)?;
    let mut row = vec![0.0; header.len()];
    for (line, rec) in rd.records().enumerate() {
        let rec = rec.map_err(|e| CliError::Csv(e.to_string()))?;
        for (j, field) in rec.iter().enumerate() {
            row[j] = field.trim().parse::<f64>().map_err(|_| CliError::bad(&header[j], format!("line {}: `{field}` is not a number", line + 2)))?;
        }
        table.push_row(&row)?;
    }
    Ok(table)
}

/// The unit of an interface output column (for [`read_csv`]).
pub fn interface_unit(name: &str) -> Option<&'static str> {
    super::COLUMNS.iter().find(|c| c.name == name).map(|c| c.unit)
}

/// Write `table` as one JSON object: `{"units": {name: unit, ...}, "columns": {name: [values...],
/// ...}}`, both in column order. Non-finite values become `null`.
pub fn write_json<W: Write>(table: &Table, out: W) -> Result<(), CliError> {
    use serde::ser::{SerializeMap, Serializer};
    struct Col<'a>(&'a [f64]);
    impl serde::Serialize for Col<'_> {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            use serde::ser::SerializeSeq;
            let mut q = s.serialize_seq(Some(self.0.len()))?;
            for v in self.0 {
                if v.is_finite() {
                    q.serialize_element(v)?;
                } else {
                    q.serialize_element(&Option::<f64>::None)?;
                }
            }
            q.end()
        }
    }
    struct Units<'a>(&'a Table);
    impl serde::Serialize for Units<'_> {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            let mut m = s.serialize_map(Some(self.0.names().len()))?;
            for (n, u) in self.0.names().iter().zip(self.0.units()) {
                m.serialize_entry(n, u)?;
            }
            m.end()
        }
    }
    struct Cols<'a>(&'a Table);
    impl serde::Serialize for Cols<'_> {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            let mut m = s.serialize_map(Some(self.0.names().len()))?;
            for (n, c) in self.0.names().iter().zip(self.0.columns()) {
                m.serialize_entry(n, &Col(c))?;
            }
            m.end()
        }
    }
    let mut out = std::io::BufWriter::new(out);
    let mut ser = serde_json::Serializer::new(&mut out);
    let mut m = ser.serialize_map(Some(2)).map_err(|e| CliError::Json(e.to_string()))?;
    m.serialize_entry("units", &Units(table)).map_err(|e| CliError::Json(e.to_string()))?;
    m.serialize_entry("columns", &Cols(table)).map_err(|e| CliError::Json(e.to_string()))?;
    m.end().map_err(|e| CliError::Json(e.to_string()))?;
    out.write_all(b"\n").map_err(|e| CliError::Io { what: "JSON output".into(), source: e })?;
    out.flush().map_err(|e| CliError::Io { what: "JSON output".into(), source: e })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Recorder, COLUMNS};
    use touchdown_sim::Outputs;

    fn awkward_values() -> Vec<f64> {
        vec![
            0.0,
            -0.0,
            1.0,
            -3.0,
            0.1,
            1.0 / 3.0,
            -2.0f64.sqrt() * 1e-300,
            5e-324,
            f64::MAX,
            f64::MIN_POSITIVE,
            9.007_199_254_740_993e15,
            123456789.12345679,
            1e16,
            std::f64::consts::PI * 1e7,
        ]
    }

    #[test]
    fn format_round_trips() {
        let f = |v: f64| {
            let mut s = String::new();
            push_f64(&mut s, v);
            s
        };
        for v in awkward_values() {
            let s = f(v);
            let back: f64 = s.parse().unwrap();
            assert_eq!(back.to_bits(), v.to_bits(), "{v:e} written as {s}");
        }
        assert_eq!(f(42.0), "42");
        assert_eq!(f(0.0), "0");
        assert_eq!(f(-0.0), "-0.0");
        assert_eq!(f(f64::NAN), "NaN");
        assert_eq!(f(f64::NEG_INFINITY).parse::<f64>().unwrap(), f64::NEG_INFINITY);
    }

    #[test]
    fn csv_round_trip_exact() {
        let vals = awkward_values();
        let mut rec = Recorder::with_capacity(vals.len());
        for (i, v) in vals.iter().enumerate() {
            let mut o = Outputs { time: i as f64 * 1e-3, solver_steps: 7 * i as u64, ..Default::default() };
            o.body_pos[2] = *v;
            o.legs[1].impulse = -*v * 0.7;
            o.legs[3].in_contact = i % 2 == 1;
            o.energy.residual = v.sqrt();
            rec.record(&o);
        }
        let t = rec.into_table();
        let mut buf = Vec::new();
        write_csv(&t, &mut buf).unwrap();
        let text = String::from_utf8(buf.clone()).unwrap();
        let header = text.lines().next().unwrap();
        assert!(header.starts_with("time,body.x,body.y,body.z,"), "{header}");
        assert_eq!(header.split(',').count(), COLUMNS.len());
        assert!(text.lines().nth(2).unwrap().split(',').any(|f| f == "7"), "integers as integers");
        let back = read_csv(&buf[..], interface_unit).unwrap();
        assert_eq!(back.names(), t.names());
        assert_eq!(back.units(), t.units());
        assert_eq!(back.len(), t.len());
        for (a, b) in back.columns().iter().zip(t.columns()) {
            for (x, y) in a.iter().zip(b) {
                assert!(x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()), "{x} vs {y}");
            }
        }
    }

    #[test]
    fn csv_reader_names_bad_field() {
        let err = read_csv(&b"time,x\n0,1\n1,abc\n"[..], |_| None).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("`x`") && msg.contains("line 3") && msg.contains("abc"), "{msg}");
        assert!(read_csv(&b"time,x\n0,1\n1\n"[..], |_| None).is_err());
    }

    #[test]
    fn json_round_trip_exact() {
        #[derive(serde::Deserialize)]
        struct Doc {
            units: std::collections::BTreeMap<String, String>,
            columns: std::collections::BTreeMap<String, Vec<Option<f64>>>,
        }
        let vals = awkward_values();
        let mut t = crate::Table::new(&[("time", "s"), ("leg[1].Fn", "N")], 0).unwrap();
        for (i, v) in vals.iter().enumerate() {
            t.push_row(&[i as f64, *v]).unwrap();
        }
        t.push_row(&[99.0, f64::NAN]).unwrap();
        let mut buf = Vec::new();
        write_json(&t, &mut buf).unwrap();
        let text = String::from_utf8(buf.clone()).unwrap();
        assert!(text.starts_with("{\"units\":{\"time\":\"s\",\"leg[1].Fn\":\"N\"},\"columns\":{\"time\":["));
        let d: Doc = serde_json::from_slice(&buf).unwrap();
        assert_eq!(d.units["leg[1].Fn"], "N");
        let fnc = &d.columns["leg[1].Fn"];
        assert_eq!(fnc.len(), vals.len() + 1);
        for (x, y) in fnc.iter().zip(&vals) {
            assert_eq!(x.unwrap().to_bits(), y.to_bits());
        }
        assert_eq!(fnc[vals.len()], None);
    }
}

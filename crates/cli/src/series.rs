//! Time series of a run: the output columns (names and units of the variable table, as the FMU's),
//! a [`Recorder`] that samples [`Outputs`] into column vectors, and the
//! generic [`Table`] of named columns the writers, the summary and the plots work on.
use super::CliError;
use touchdown_sim::vars::{self, Causality, VarType};
use touchdown_sim::Outputs;

/// One output column: its interface name, its unit and which output of [`Outputs`] it reads.
#[derive(Clone, Copy, Debug)]
pub struct Column {
    /// Name as in interface.md, e.g. `body.vz`, `leg[2].Fn`.
    pub name: &'static str,
    /// Unit as in the variable table (`""` for Booleans and counts).
    pub unit: &'static str,
    /// The output read: its type and value reference (`None`: the time).
    output: Option<(VarType, u32)>,
}

impl Column {
    /// The value at `o`; Booleans as 0.0 / 1.0, counts as f64.
    #[inline]
    pub fn value(&self, o: &Outputs) -> f64 {
        match self.output {
            None => o.time,
            Some((VarType::Real, vr)) => vars::get_real_output(o, vr).unwrap_or(f64::NAN),
            Some((VarType::Boolean, vr)) => vars::get_boolean_output(o, vr).map_or(f64::NAN, |b| if b { 1.0 } else { 0.0 }),
            Some((VarType::Integer, vr)) => vars::get_integer_output(o, vr).map_or(f64::NAN, f64::from),
            Some((VarType::String, _)) => f64::NAN,
        }
    }
}

/// Every recorded column, in file order: `time`, then every output of the variable table
/// (`modelDescription/variables.toml`: the FMU's outputs, in modelDescription.xml's order, with
/// their names and units). Built once from the generated [`vars::VARIABLES`]; immutable.
pub static COLUMNS: std::sync::LazyLock<Vec<Column>> = std::sync::LazyLock::new(|| {
    let mut c = vec![Column { name: "time", unit: "s", output: None }];
    c.extend(vars::VARIABLES.iter().filter(|v| v.causality == Causality::Output && v.ty != VarType::String).map(|v| Column {
        name: v.name,
        unit: v.unit.unwrap_or(""),
        output: Some((v.ty, v.vr)),
    }));
    c
});

/// Index of the column `name` in [`COLUMNS`].
pub fn column_index(name: &str) -> Option<usize> {
    COLUMNS.iter().position(|c| c.name == name)
}

/// `n + 1` output times `0, dt, 2 dt, ..., t_end` computed as `i * dt` (no accumulated rounding);
/// the last one is exactly `t_end` (it is appended when `t_end` is not a multiple of `dt`).
/// Errors when `dt` or `t_end` is not finite and positive.
pub fn output_times(t_end: f64, dt: f64) -> Result<Vec<f64>, CliError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(CliError::bad("output interval", format!("must be finite and > 0, got {dt}")));
    }
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(CliError::bad("end time", format!("must be finite and > 0, got {t_end}")));
    }
    let n = t_end / dt;
    if n > 1e8 {
        return Err(CliError::bad("output interval", format!("{dt} s gives {n:.3e} samples up to {t_end} s (at most 1e8)")));
    }
    // Tolerate `t_end / dt` landing a hair off an integer.
    let mut n_full = (n * (1.0 + 1e-12)).floor() as usize;
    if (n_full as f64) * dt > t_end {
        n_full -= 1;
    }
    let mut t: Vec<f64> = (0..=n_full).map(|i| i as f64 * dt).collect();
    let last = *t.last().unwrap_or(&0.0);
    if (t_end - last).abs() <= 1e-9 * dt {
        *t.last_mut().unwrap() = t_end;
    } else {
        t.push(t_end);
    }
    Ok(t)
}

/// Linear interpolation of the samples `(t_src, y_src)` at the times `t_dst` (NaN outside
/// `[t_src[0], t_src[last]]`), e.g. to difference two runs recorded on different output grids.
/// Errors when the lengths differ or `t_src` is not strictly increasing.
pub fn resample(t_src: &[f64], y_src: &[f64], t_dst: &[f64]) -> Result<Vec<f64>, CliError> {
    if t_src.len() != y_src.len() {
        return Err(CliError::bad("resample", format!("{} values for {} times", y_src.len(), t_src.len())));
    }
    if t_src.iter().any(|t| !t.is_finite()) || t_src.windows(2).any(|w| w[1] <= w[0]) {
        return Err(CliError::bad("resample", "source times not finite and strictly increasing"));
    }
    let n = t_src.len();
    Ok(t_dst
        .iter()
        .map(|&x| {
            if n == 0 || !(x >= t_src[0] && x <= t_src[n - 1]) {
                return f64::NAN;
            }
            let j = t_src.partition_point(|&t| t <= x);
            if j >= n {
                return y_src[n - 1];
            }
            let (t0, t1) = (t_src[j - 1], t_src[j]);
            y_src[j - 1] + (x - t0) / (t1 - t0) * (y_src[j] - y_src[j - 1])
        })
        .collect())
}

/// A table of named f64 columns of equal length, with units. The first column is usually `time`.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    names: Vec<String>,
    units: Vec<String>,
    cols: Vec<Vec<f64>>,
}

impl Table {
    /// An empty table with these columns (`(name, unit)`), each with room for `capacity` rows.
    /// Errors on a repeated or empty name.
    pub fn new<S: AsRef<str>, U: AsRef<str>>(columns: &[(S, U)], capacity: usize) -> Result<Table, CliError> {
        let mut t = Table { names: Vec::new(), units: Vec::new(), cols: Vec::new() };
        for (n, u) in columns {
            t.check_new_name(n.as_ref())?;
            t.names.push(n.as_ref().to_string());
            t.units.push(u.as_ref().to_string());
            t.cols.push(Vec::with_capacity(capacity));
        }
        Ok(t)
    }

    fn check_new_name(&self, name: &str) -> Result<(), CliError> {
        if name.is_empty() {
            return Err(CliError::bad("column name", "empty"));
        }
        if self.names.iter().any(|n| n == name) {
            return Err(CliError::bad(name, "column appears twice"));
        }
        Ok(())
    }

    /// Add a column of values (with its unit). Errors when the name is taken or the length differs
    /// from the other columns'.
    pub fn push_column(&mut self, name: &str, unit: &str, values: Vec<f64>) -> Result<(), CliError> {
        self.check_new_name(name)?;
        if !self.cols.is_empty() && values.len() != self.len() {
            return Err(CliError::bad(name, format!("has {} values, the table has {} rows", values.len(), self.len())));
        }
        self.names.push(name.to_string());
        self.units.push(unit.to_string());
        self.cols.push(values);
        Ok(())
    }

    /// Append one row (one value per column, in column order).
    pub fn push_row(&mut self, row: &[f64]) -> Result<(), CliError> {
        if row.len() != self.cols.len() {
            return Err(CliError::bad("row", format!("has {} values, the table has {} columns", row.len(), self.cols.len())));
        }
        for (c, v) in self.cols.iter_mut().zip(row) {
            c.push(*v);
        }
        Ok(())
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.cols.first().map_or(0, |c| c.len())
    }
    /// True when there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Column names in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }
    /// Column units in order (`""` for dimensionless).
    pub fn units(&self) -> &[String] {
        &self.units
    }
    /// All columns in order.
    pub fn columns(&self) -> &[Vec<f64>] {
        &self.cols
    }
    /// The column called `name`, if present.
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        self.names.iter().position(|n| n == name).map(|i| self.cols[i].as_slice())
    }
    /// The column called `name`, or [`CliError::MissingColumn`].
    pub fn column(&self, name: &str) -> Result<&[f64], CliError> {
        self.get(name).ok_or_else(|| CliError::MissingColumn(name.to_string()))
    }
    /// The unit of column `name`, if present.
    pub fn unit(&self, name: &str) -> Option<&str> {
        self.names.iter().position(|n| n == name).map(|i| self.units[i].as_str())
    }
    /// The `time` column, checked to be finite and strictly increasing.
    pub fn time(&self) -> Result<&[f64], CliError> {
        let t = self.column("time")?;
        for w in t.windows(2) {
            if !w[0].is_finite() || !w[1].is_finite() || w[1] <= w[0] {
                return Err(CliError::bad("time", format!("not finite and strictly increasing ({} then {})", w[0], w[1])));
            }
        }
        Ok(t)
    }
}

/// Samples [`Outputs`] into the [`COLUMNS`] at each output time (the caller advances the
/// simulation to the output time, then calls [`Recorder::record`]).
#[derive(Clone, Debug)]
pub struct Recorder {
    table: Table,
}

impl Recorder {
    /// A recorder with room for `capacity` samples in every column (no reallocation below that).
    pub fn with_capacity(capacity: usize) -> Recorder {
        let cols: Vec<(&str, &str)> = COLUMNS.iter().map(|c| (c.name, c.unit)).collect();
        // COLUMNS' names are unique and non-empty (tested), so this cannot fail.
        let table = Table::new(&cols, capacity).expect("COLUMNS has unique names");
        Recorder { table }
    }
    /// Append one sample of every column.
    pub fn record(&mut self, o: &Outputs) {
        for (c, col) in COLUMNS.iter().zip(self.table.cols.iter_mut()) {
            col.push(c.value(o));
        }
    }
    /// Number of samples recorded.
    pub fn len(&self) -> usize {
        self.table.len()
    }
    /// True before the first sample.
    pub fn is_empty(&self) -> bool {
        self.table.is_empty()
    }
    /// The recorded table so far.
    pub fn table(&self) -> &Table {
        &self.table
    }
    /// The recorded table.
    pub fn into_table(self) -> Table {
        self.table
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use touchdown_sim::{LegOutputs, Outputs};

    #[test]
    fn names_unique_and_complete() {
        // time + every non-String output of the table
        let n_out = vars::VARIABLES.iter().filter(|v| v.causality == Causality::Output).count();
        assert_eq!(COLUMNS.len(), 1 + n_out);
        for (i, c) in COLUMNS.iter().enumerate() {
            assert!(!c.name.is_empty());
            assert!(COLUMNS[..i].iter().all(|d| d.name != c.name), "duplicate {}", c.name);
        }
        assert_eq!(COLUMNS[0].name, "time");
        for k in 1..=4 {
            for s in [
                "Fn",
                "Ft",
                "penetration",
                "inContact",
                "footX",
                "footY",
                "footZ",
                "stroke",
                "strokeRate",
                "springForce",
                "impulse",
                "mainJointForce",
                "auxJointForce",
                "footJointForce",
                "bottomed",
                "peakDeflection",
            ] {
                assert!(column_index(&format!("leg[{k}].{s}")).is_some(), "leg[{k}].{s}");
            }
        }
        for n in [
            "body.theta[3]",
            "body.tilt",
            "body.wz",
            "FnTotal",
            "thrust.T",
            "stability.margin",
            "tippedOver",
            "energy.residual",
            "energy.work",
            "solver.steps",
            "body.contactFn",
            "tippedOverTime",
        ] {
            assert!(column_index(n).is_some(), "{n}");
        }
        assert_eq!(COLUMNS[column_index("body.tilt").unwrap()].unit, "deg");
        assert_eq!(COLUMNS[column_index("leg[3].impulse").unwrap()].unit, "N.s");
        assert_eq!(COLUMNS[column_index("body.az").unwrap()].unit, "m/s2");
    }

    #[test]
    fn accessors_read_the_right_fields() {
        let mut o = Outputs { time: 1.25, solver_steps: 42, tipped_over: true, tipped_over_time: 0.75, body_contact_fn: 5.0, ..Default::default() };
        o.body_vel = [1.0, 2.0, 3.0];
        o.legs[2] = LegOutputs { fn_: 7.0, in_contact: true, foot: [0.1, 0.2, 0.3], ..Default::default() };
        o.legs[3].peak_deflection = 0.004;
        let mut r = Recorder::with_capacity(4);
        r.record(&o);
        let t = r.table();
        assert_eq!(t.column("time").unwrap(), &[1.25]);
        assert_eq!(t.column("body.vy").unwrap(), &[2.0]);
        assert_eq!(t.column("leg[3].Fn").unwrap(), &[7.0]);
        assert_eq!(t.column("leg[1].Fn").unwrap(), &[0.0]);
        assert_eq!(t.column("leg[3].inContact").unwrap(), &[1.0]);
        assert_eq!(t.column("leg[3].footZ").unwrap(), &[0.3]);
        assert_eq!(t.column("leg[4].peakDeflection").unwrap(), &[0.004]);
        assert_eq!(t.column("tippedOver").unwrap(), &[1.0]);
        assert_eq!(t.column("tippedOverTime").unwrap(), &[0.75]);
        assert_eq!(t.column("body.contactFn").unwrap(), &[5.0]);
        assert_eq!(t.column("solver.steps").unwrap(), &[42.0]);
        assert!(matches!(t.column("nope"), Err(CliError::MissingColumn(_))));
    }

    #[test]
    fn recorder_preallocates() {
        let mut r = Recorder::with_capacity(100);
        let p = r.table().columns()[5].as_ptr();
        for i in 0..100 {
            r.record(&Outputs { time: i as f64, ..Default::default() });
        }
        assert_eq!(r.table().columns()[5].as_ptr(), p);
        assert_eq!(r.len(), 100);
    }

    #[test]
    fn output_times_exact_grid() {
        let t = output_times(10.0, 1e-3).unwrap();
        assert_eq!(t.len(), 10001);
        assert_eq!(t[0], 0.0);
        assert_eq!(t[1234], 1234.0 * 1e-3);
        assert_eq!(*t.last().unwrap(), 10.0);
        let t = output_times(1.0, 0.3).unwrap();
        assert_eq!(t.len(), 5);
        assert_eq!(*t.last().unwrap(), 1.0);
        assert!(output_times(1.0, 0.0).is_err());
        assert!(output_times(f64::NAN, 0.1).is_err());
        assert!(output_times(1.0, 1e-12).is_err());
    }

    #[test]
    fn resample_interpolates() {
        let ts = [0.0, 1.0, 2.0];
        let ys = [0.0, 10.0, 30.0];
        let r = resample(&ts, &ys, &[0.0, 0.5, 1.0, 1.25, 2.0, 2.5, -1.0]).unwrap();
        assert_eq!(&r[..5], &[0.0, 5.0, 10.0, 15.0, 30.0]);
        assert!(r[5].is_nan() && r[6].is_nan());
        assert!(resample(&[0.0, 0.0], &[1.0, 2.0], &[0.0]).is_err());
        assert!(resample(&[0.0, 1.0], &[1.0], &[0.0]).is_err());
    }

    #[test]
    fn table_rejects_bad_shapes() {
        let mut t = Table::new(&[("time", "s"), ("x", "m")], 0).unwrap();
        assert!(t.push_row(&[1.0]).is_err());
        t.push_row(&[0.0, 1.0]).unwrap();
        t.push_row(&[0.0, 1.0]).unwrap();
        assert!(t.time().is_err(), "time not increasing");
        assert!(t.push_column("y", "m", vec![1.0]).is_err());
        assert!(t.push_column("x", "m", vec![1.0, 2.0]).is_err());
        assert!(Table::new(&[("a", ""), ("a", "")], 0).is_err());
    }
}

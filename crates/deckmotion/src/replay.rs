//! Replay of a measured ship-motion record: the six motions of the ship's CG (surge, sway, heave in
//! m; roll, pitch, yaw in rad) at given times, each interpolated by a natural cubic spline, so the
//! pose is twice continuously differentiable and its velocity and acceleration are the spline's
//! exact derivatives (consistent with the pose). The CSV text is parsed here; the file is read by
//! [`crate::file`].
use crate::DeckError;

/// The CSV header of a replay record.
pub const REPLAY_HEADER: &str = "time,surge,sway,heave,roll,pitch,yaw";

/// A natural cubic spline through `(x_i, y_i)`: second derivatives `m_i`, zero at both ends.
#[derive(Clone, Debug, PartialEq)]
pub struct CubicSpline {
    x: Vec<f64>,
    y: Vec<f64>,
    m: Vec<f64>,
}

impl CubicSpline {
    /// The spline through strictly increasing `x` (at least 2 points).
    pub fn new(x: &[f64], y: &[f64]) -> CubicSpline {
        let n = x.len();
        let mut m = vec![0.0; n];
        if n > 2 {
            // tridiagonal system for m_1..m_{n-2} (Thomas algorithm)
            let mut c = vec![0.0; n];
            let mut d = vec![0.0; n];
            for i in 1..n - 1 {
                let h0 = x[i] - x[i - 1];
                let h1 = x[i + 1] - x[i];
                let a = h0 / 6.0;
                let b = (h0 + h1) / 3.0;
                let cc = h1 / 6.0;
                let r = (y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0;
                let den = b - a * c[i - 1];
                c[i] = cc / den;
                d[i] = (r - a * d[i - 1]) / den;
            }
            for i in (1..n - 1).rev() {
                m[i] = d[i] - c[i] * m[i + 1];
            }
        }
        CubicSpline { x: x.to_vec(), y: y.to_vec(), m }
    }

    /// Value, first and second derivative at `t` (held at the end values, with zero derivatives,
    /// outside the range).
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let n = self.x.len();
        if t <= self.x[0] {
            return (self.y[0], 0.0, 0.0);
        }
        if t >= self.x[n - 1] {
            return (self.y[n - 1], 0.0, 0.0);
        }
        let i = match self.x.binary_search_by(|v| v.total_cmp(&t)) {
            Ok(i) => i.min(n - 2),
            Err(i) => i - 1,
        };
        let h = self.x[i + 1] - self.x[i];
        let a = (self.x[i + 1] - t) / h;
        let b = (t - self.x[i]) / h;
        let (m0, m1) = (self.m[i], self.m[i + 1]);
        let (y0, y1) = (self.y[i], self.y[i + 1]);
        let y = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
        let dy = (y1 - y0) / h + ((1.0 - 3.0 * a * a) * m0 + (3.0 * b * b - 1.0) * m1) * h / 6.0;
        let ddy = a * m0 + b * m1;
        (y, dy, ddy)
    }
}

/// A parsed record: times and the six motions.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    pub time: Vec<f64>,
    pub motion: [Vec<f64>; 6],
}

fn err(source: &str, line: usize, msg: impl Into<String>) -> DeckError {
    DeckError::Replay { file: source.to_string(), line, msg: msg.into() }
}

impl Record {
    /// Parse the CSV text (`#` comments and blank lines ignored; the header [`REPLAY_HEADER`]; at
    /// least 4 rows; times strictly increasing; finite values; angles in rad).
    pub fn parse(text: &str, source: &str) -> Result<Record, DeckError> {
        let names: Vec<&str> = REPLAY_HEADER.split(',').collect();
        let mut header = false;
        let mut time = Vec::new();
        let mut motion: [Vec<f64>; 6] = Default::default();
        for (n, raw) in text.lines().enumerate() {
            let line = n + 1;
            let l = raw.trim();
            if l.is_empty() || l.starts_with('#') {
                continue;
            }
            if !header {
                let h: Vec<&str> = l.split(',').map(str::trim).collect();
                if h != names {
                    return Err(err(source, line, format!("the header must be `{REPLAY_HEADER}`, found `{l}`")));
                }
                header = true;
                continue;
            }
            let cells: Vec<&str> = l.split(',').map(str::trim).collect();
            if cells.len() != 7 {
                return Err(err(source, line, format!("7 columns expected, found {}", cells.len())));
            }
            let mut v = [0.0; 7];
            for (k, c) in cells.iter().enumerate() {
                v[k] = c.parse::<f64>().map_err(|_| err(source, line, format!("column `{}`: `{c}` is not a number", names[k])))?;
                if !v[k].is_finite() {
                    return Err(err(source, line, format!("column `{}`: {c} is not finite", names[k])));
                }
            }
            if let Some(&last) = time.last() {
                if v[0] <= last {
                    return Err(err(source, line, format!("times must increase strictly: {} after {last}", v[0])));
                }
            }
            time.push(v[0]);
            for m in 0..6 {
                motion[m].push(v[1 + m]);
            }
        }
        if !header {
            return Err(err(source, 0, format!("no header line `{REPLAY_HEADER}` (empty file?)")));
        }
        if time.len() < 4 {
            return Err(err(source, 0, format!("at least 4 rows needed, found {}", time.len())));
        }
        Ok(Record { time, motion })
    }

    /// The six splines.
    pub fn splines(&self) -> [CubicSpline; 6] {
        std::array::from_fn(|m| CubicSpline::new(&self.time, &self.motion[m]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cubic_is_reproduced_between_natural_ends_and_derivatives_match() {
        // A natural spline reproduces a straight line exactly; on a sine its derivatives match the
        // analytic ones to interpolation accuracy (h = 0.05, error O(h^2) in the second
        // derivative away from the ends).
        let x: Vec<f64> = (0..201).map(|i| i as f64 * 0.05).collect();
        let line: Vec<f64> = x.iter().map(|t| 2.0 * t - 1.0).collect();
        let s = CubicSpline::new(&x, &line);
        let (y, dy, ddy) = s.eval(3.333);
        assert!((y - (2.0 * 3.333 - 1.0)).abs() < 1e-12 && (dy - 2.0).abs() < 1e-12 && ddy.abs() < 1e-12);
        let sine: Vec<f64> = x.iter().map(|&t| libm::sin(t)).collect();
        let s = CubicSpline::new(&x, &sine);
        for t in [2.0, 4.321, 7.5] {
            let (y, dy, ddy) = s.eval(t);
            assert!((y - libm::sin(t)).abs() < 1e-6, "{t}");
            assert!((dy - libm::cos(t)).abs() < 1e-4, "{t}");
            assert!((ddy + libm::sin(t)).abs() < 2e-3, "{t}");
        }
    }
}

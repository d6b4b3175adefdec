//! Akima (1970) cubic spline of a measured table, with linear extrapolation.
//!
//! Node slopes follow Akima's formula (field notes; SciPy `Akima1DInterpolator(method="akima")`
//! in the interior, including its relative cut-off for a vanishing denominator). The two extra
//! segment slopes at each end come from linear extrapolation of the segment slopes
//! (`m_{-1} = 2 m_0 - m_1`, `m_{-2} = 2 m_{-1} - m_0`, likewise at the right end). Between nodes the
//! spline is the cubic Hermite interpolant of the values and node slopes (C1). Outside the table it
//! continues linearly with the end node's slope, so value and first derivative stay continuous.
//!
//! The units are those of the table: `x` in the abscissa's unit, values in the ordinate's unit,
//! derivatives in ordinate per abscissa unit, integrals in ordinate times abscissa unit.
//!
//! Construction allocates; [`Akima::eval`] and [`Akima::integral_from_start`] do not.
//! Second derivatives of Akima splines are unreliable (field notes) and are not offered.

use thiserror::Error;

/// Why a table cannot be turned into an Akima spline.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum SplineError {
    /// Fewer than two points.
    #[error("spline table needs at least 2 points, got {0}")]
    TooFewPoints(usize),
    /// `x` and `y` have different lengths.
    #[error("spline table: x has {x} entries but y has {y}")]
    LengthMismatch {
        /// Length of `x`.
        x: usize,
        /// Length of `y`.
        y: usize,
    },
    /// A NaN or infinite entry.
    #[error("spline table: {column}[{index}] is not finite")]
    NonFinite {
        /// `"x"` or `"y"`.
        column: &'static str,
        /// Zero-based row index.
        index: usize,
    },
    /// `x[index] <= x[index - 1]`.
    #[error("spline table: x must be strictly increasing, but x[{index}] = {value} <= x[{}] = {previous}", index - 1)]
    NotIncreasing {
        /// Zero-based index of the offending entry.
        index: usize,
        /// `x[index]`.
        value: f64,
        /// `x[index - 1]`.
        previous: f64,
    },
}

/// Relative cut-off below which Akima's weight denominator counts as zero (SciPy's `break_mult`).
const BREAK_MULT: f64 = 1e-9;

/// An Akima cubic spline through a table `(x_i, y_i)`, `x` strictly increasing.
#[derive(Clone, Debug, PartialEq)]
pub struct Akima {
    /// Nodes `x_i`.
    x: Vec<f64>,
    /// Per segment `i` (between `x_i` and `x_{i+1}`): cubic coefficients `[a, b, c, d]` of
    /// `a + b u + c u^2 + d u^3`, `u = x - x_i`.
    coef: Vec<[f64; 4]>,
    /// Integral of the spline from `x_0` to `x_i`, per node.
    cum: Vec<f64>,
    /// Node values at the two ends.
    y_first: f64,
    y_last: f64,
    /// Node slopes at the two ends (the extrapolation slopes).
    t_first: f64,
    t_last: f64,
}

impl Akima {
    /// Builds the spline of the table `x -> y`.
    ///
    /// Errors: fewer than 2 points, lengths that differ, a non-finite entry, or `x` not strictly
    /// increasing (the error names the index). With exactly 2 points the spline is the straight
    /// line through them (as SciPy).
    pub fn new(x: &[f64], y: &[f64]) -> Result<Akima, SplineError> {
        if x.len() != y.len() {
            return Err(SplineError::LengthMismatch { x: x.len(), y: y.len() });
        }
        let n = x.len();
        if n < 2 {
            return Err(SplineError::TooFewPoints(n));
        }
        for (i, (&xi, &yi)) in x.iter().zip(y).enumerate() {
            if !xi.is_finite() {
                return Err(SplineError::NonFinite { column: "x", index: i });
            }
            if !yi.is_finite() {
                return Err(SplineError::NonFinite { column: "y", index: i });
            }
        }
        for i in 1..n {
            if x[i] <= x[i - 1] {
                return Err(SplineError::NotIncreasing { index: i, value: x[i], previous: x[i - 1] });
            }
        }

        let nseg = n - 1;
        // Segment slopes with two extra on each side: m[k + 2] is segment k's slope.
        let mut m = vec![0.0; nseg + 4];
        for k in 0..nseg {
            m[k + 2] = (y[k + 1] - y[k]) / (x[k + 1] - x[k]);
        }
        let mut t = vec![0.0; n];
        if n == 2 {
            t[0] = m[2];
            t[1] = m[2];
        } else {
            m[1] = 2.0 * m[2] - m[3];
            m[0] = 2.0 * m[1] - m[2];
            m[nseg + 2] = 2.0 * m[nseg + 1] - m[nseg];
            m[nseg + 3] = 2.0 * m[nseg + 2] - m[nseg + 1];
            // Node i: m_{i-2} = m[i], m_{i-1} = m[i+1], m_i = m[i+2], m_{i+1} = m[i+3].
            let f1 = |i: usize| (m[i + 3] - m[i + 2]).abs();
            let f2 = |i: usize| (m[i + 1] - m[i]).abs();
            let fmax = (0..n).map(|i| f1(i) + f2(i)).fold(f64::NEG_INFINITY, f64::max);
            for (i, ti) in t.iter_mut().enumerate() {
                let (a, b) = (f1(i), f2(i));
                let f12 = a + b;
                *ti = if f12 > BREAK_MULT * fmax { m[i + 1] + (b / f12) * (m[i + 2] - m[i + 1]) } else { 0.5 * (m[i + 3] + m[i]) };
            }
        }

        let mut coef = Vec::with_capacity(nseg);
        let mut cum = Vec::with_capacity(n);
        cum.push(0.0);
        for k in 0..nseg {
            let h = x[k + 1] - x[k];
            let mk = m[k + 2];
            let c = (3.0 * mk - 2.0 * t[k] - t[k + 1]) / h;
            let d = (t[k] + t[k + 1] - 2.0 * mk) / (h * h);
            let cf = [y[k], t[k], c, d];
            cum.push(cum[k] + poly_integral(&cf, h));
            coef.push(cf);
        }
        Ok(Akima { x: x.to_vec(), coef, cum, y_first: y[0], y_last: y[n - 1], t_first: t[0], t_last: t[n - 1] })
    }

    /// Smallest tabulated abscissa `x_0`.
    pub fn x_min(&self) -> f64 {
        self.x[0]
    }

    /// Largest tabulated abscissa `x_{n-1}`.
    pub fn x_max(&self) -> f64 {
        self.x[self.x.len() - 1]
    }

    /// Slopes used for extrapolation below `x_0` and above `x_{n-1}` (the end node slopes).
    pub fn end_slopes(&self) -> (f64, f64) {
        (self.t_first, self.t_last)
    }

    /// Value and analytic first derivative at `x`. Outside the table: linear extrapolation
    /// with the end slope (C1 at the ends). No allocation.
    pub fn eval(&self, x: f64) -> (f64, f64) {
        let x0 = self.x[0];
        let xn = self.x_max();
        if x < x0 {
            return (self.y_first + self.t_first * (x - x0), self.t_first);
        }
        if x > xn {
            return (self.y_last + self.t_last * (x - xn), self.t_last);
        }
        let k = self.segment(x);
        let [a, b, c, d] = self.coef[k];
        let u = x - self.x[k];
        (a + u * (b + u * (c + u * d)), b + u * (2.0 * c + u * 3.0 * d))
    }

    /// Exact integral of the spline from `x_0` to `x` (negative for `x < x_0`), including the
    /// linear extrapolation beyond either end. No allocation.
    pub fn integral_from_start(&self, x: f64) -> f64 {
        let x0 = self.x[0];
        let xn = self.x_max();
        if x <= x0 {
            let u = x - x0;
            return u * (self.y_first + 0.5 * self.t_first * u);
        }
        if x > xn {
            let u = x - xn;
            return self.cum[self.cum.len() - 1] + u * (self.y_last + 0.5 * self.t_last * u);
        }
        let k = self.segment(x);
        self.cum[k] + poly_integral(&self.coef[k], x - self.x[k])
    }

    /// Segment index `k` with `x_k <= x <= x_{k+1}` for `x` inside the table.
    fn segment(&self, x: f64) -> usize {
        let p = self.x.partition_point(|&xi| xi <= x);
        p.saturating_sub(1).min(self.coef.len() - 1)
    }
}

/// Integral of `a + b u + c u^2 + d u^3` from 0 to `u`.
fn poly_integral(cf: &[f64; 4], u: f64) -> f64 {
    let [a, b, c, d] = *cf;
    u * (a + u * (b / 2.0 + u * (c / 3.0 + u * d / 4.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Parses a CSV with optional `#` comment lines and one header line.
    fn parse_csv(text: &str) -> Vec<Vec<f64>> {
        text.lines()
            .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
            .skip(1)
            .map(|l| l.split(',').map(|v| v.trim().parse::<f64>().unwrap()).collect())
            .collect()
    }

    fn table(text: &str) -> Akima {
        let rows = parse_csv(text);
        let x: Vec<f64> = rows.iter().map(|r| r[0]).collect();
        let y: Vec<f64> = rows.iter().map(|r| r[1]).collect();
        Akima::new(&x, &y).unwrap()
    }

    const STIFF: &str = include_str!("../../../resources/data/spring_stiffness.csv");
    const DAMP: &str = include_str!("../../../resources/data/spring_damping.csv");
    const SYNTH: &str = include_str!("../../../tests/fixtures/akima_synthetic_table.csv");

    fn check_oracle(spline: &Akima, oracle: &str) {
        let rows = parse_csv(oracle);
        assert!(rows.len() >= 150, "oracle too short");
        let vscale = rows.iter().map(|r| r[1].abs()).fold(0.0, f64::max);
        let dscale = rows.iter().map(|r| r[2].abs()).fold(0.0, f64::max);
        // Relative error, with a floor of 1e-3 of the table's scale where the value crosses zero.
        let (mut max_ev, mut max_ed) = (0.0f64, 0.0f64);
        for r in &rows {
            let (v, d) = spline.eval(r[0]);
            let ev = (v - r[1]).abs() / r[1].abs().max(1e-3 * vscale);
            let ed = (d - r[2]).abs() / r[2].abs().max(1e-3 * dscale);
            assert!(ev < 1e-9, "value at x={}: {} vs scipy {} (rel {ev:e})", r[0], v, r[1]);
            assert!(ed < 1e-8, "derivative at x={}: {} vs scipy {} (rel {ed:e})", r[0], d, r[2]);
            max_ev = max_ev.max(ev);
            max_ed = max_ed.max(ed);
        }
        println!("oracle agreement: value {max_ev:e}, derivative {max_ed:e}");
    }

    #[test]
    fn matches_scipy_stiffness_table() {
        check_oracle(&table(STIFF), include_str!("../../../tests/fixtures/akima_spring_stiffness.csv"));
    }

    #[test]
    fn matches_scipy_damping_table() {
        check_oracle(&table(DAMP), include_str!("../../../tests/fixtures/akima_spring_damping.csv"));
    }

    #[test]
    fn matches_scipy_synthetic_flat_table() {
        check_oracle(&table(SYNTH), include_str!("../../../tests/fixtures/akima_synthetic.csv"));
    }

    #[test]
    fn interpolates_nodes_and_flat_runs_stay_flat() {
        let rows = parse_csv(SYNTH);
        let s = table(SYNTH);
        for r in &rows {
            assert!((s.eval(r[0]).0 - r[1]).abs() < 1e-14);
        }
        // Between x = 0.5 and 1.2 the data are flat on both sides: Akima keeps it flat.
        for k in 0..=10 {
            let x = 0.5 + 0.07 * k as f64;
            let (v, d) = s.eval(x);
            assert!((v - 1.0).abs() < 1e-14 && d.abs() < 1e-14, "x={x}: {v} {d}");
        }
    }

    #[test]
    fn zero_denominator_uses_mean_slope() {
        // At x = 3.1 a flat run (slope 0) meets a straight run (slope -2): Akima's weights are
        // 0/0 and the node slope is the mean, -1. At the flat ends it is 0.
        let s = table(SYNTH);
        assert!((s.eval(3.1).1 + 1.0).abs() < 1e-14, "{}", s.eval(3.1).1);
        assert_eq!(s.end_slopes(), (0.0, 0.0));
        // A node whose left neighbours are flat and right ones are not takes the flat slope.
        assert!(s.eval(0.5).1.abs() < 1e-14);
    }

    #[test]
    fn derivative_matches_central_difference() {
        for text in [STIFF, DAMP, SYNTH] {
            let s = table(text);
            let (a, b) = (s.x_min(), s.x_max());
            let span = b - a;
            let h = 1e-6 * span;
            for k in 0..=400 {
                // Includes points outside the table on both sides.
                let x = a - 0.1 * span + 1.2 * span * (k as f64 + 0.37) / 400.0;
                let fd = (s.eval(x + h).0 - s.eval(x - h).0) / (2.0 * h);
                let d = s.eval(x).1;
                let scale = s.eval(x).0.abs().max(1.0) / span;
                assert!((fd - d).abs() < 1e-6 * scale.max(d.abs()), "x={x}: fd {fd} vs {d}");
            }
        }
    }

    #[test]
    fn c1_at_nodes() {
        for text in [STIFF, DAMP, SYNTH] {
            let s = table(text);
            for r in parse_csv(text) {
                let e = 1e-9 * (s.x_max() - s.x_min());
                let (vl, dl) = s.eval(r[0] - e);
                let (vr, dr) = s.eval(r[0] + e);
                // Values continuous: the jump is only the slope times the 2e gap.
                assert!((vr - vl - 2.0 * e * dl).abs() <= 1e-6 * (2.0 * e * dl).abs() + 1e-9 * vl.abs().max(1.0));
                assert!((dl - dr).abs() <= 1e-5 * dl.abs().max(1.0), "x={}: {dl} {dr}", r[0]);
            }
        }
    }

    /// Composite Gauss-Legendre (5 points) quadrature of the spline value on [a, b].
    fn quad(s: &Akima, a: f64, b: f64, n: usize) -> f64 {
        let g = [
            (0.0, 128.0 / 225.0),
            (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
            (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
            (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
            (0.906_179_845_938_664, 0.236_926_885_056_189_1),
        ];
        let h = (b - a) / n as f64;
        let mut sum = 0.0;
        for i in 0..n {
            let c = a + h * (i as f64 + 0.5);
            for (xi, w) in g {
                sum += w * 0.5 * h * s.eval(c + 0.5 * h * xi).0;
            }
        }
        sum
    }

    #[test]
    fn integral_matches_quadrature_inside_and_outside() {
        for text in [STIFF, DAMP, SYNTH] {
            let s = table(text);
            let (a, b) = (s.x_min(), s.x_max());
            let span = b - a;
            for &x in &[a + 0.3 * span, b, b + 0.25 * span, a - 0.2 * span, a + 0.77 * span] {
                let exact = s.integral_from_start(x);
                // Many sub-intervals so the (only C1) node kinks are resolved well.
                let q = quad(&s, a, x, 20_000);
                let scale = quad(&s, a, b, 2000).abs().max(1e-300);
                assert!((exact - q).abs() < 1e-9 * scale, "x={x}: {exact} vs {q}");
            }
            // Additivity and the derivative of the integral is the value.
            let x = a + 0.61 * span;
            let h = 1e-5 * span;
            let fd = (s.integral_from_start(x + h) - s.integral_from_start(x - h)) / (2.0 * h);
            assert!((fd - s.eval(x).0).abs() < 1e-7 * s.eval(x).0.abs().max(1.0));
            assert_eq!(s.integral_from_start(a), 0.0);
        }
    }

    #[test]
    fn extrapolates_linearly_with_end_slope() {
        let s = table(STIFF);
        let (t0, tn) = s.end_slopes();
        let (a, b) = (s.x_min(), s.x_max());
        let (ya, da) = s.eval(a);
        let (yb, db) = s.eval(b);
        assert!((da - t0).abs() < 1e-9 * t0.abs() && (db - tn).abs() < 1e-9 * tn.abs());
        for dx in [1e-3, 0.05, 0.4] {
            let (v, d) = s.eval(b + dx);
            assert_eq!(d, tn);
            assert!((v - (yb + tn * dx)).abs() < 1e-9 * yb);
            let (v, d) = s.eval(a - dx);
            assert_eq!(d, t0);
            assert!((v - (ya - t0 * dx)).abs() < 1e-9 * ya);
        }
        // The stiffness curve is convex and rising: end slopes positive, the right one steeper.
        assert!(t0 > 0.0 && tn > t0);
        // Continuity of the slope when crossing the end.
        let e = 1e-9;
        assert!((s.eval(b - e).1 - s.eval(b + e).1).abs() < 1e-4 * tn);
    }

    #[test]
    fn two_points_is_a_line() {
        let s = Akima::new(&[1.0, 3.0], &[2.0, 6.0]).unwrap();
        for x in [-1.0, 1.0, 2.2, 3.0, 5.0] {
            let (v, d) = s.eval(x);
            assert!((v - 2.0 * x).abs() < 1e-14 && (d - 2.0).abs() < 1e-14);
            assert!((s.integral_from_start(x) - (x * x - 1.0)).abs() < 1e-13);
        }
    }

    #[test]
    fn bad_tables_are_errors_naming_the_problem() {
        assert_eq!(Akima::new(&[1.0], &[1.0]), Err(SplineError::TooFewPoints(1)));
        assert_eq!(Akima::new(&[1.0, 2.0, 3.0], &[1.0, 2.0]), Err(SplineError::LengthMismatch { x: 3, y: 2 }));
        assert_eq!(Akima::new(&[0.0, 1.0, f64::NAN], &[1.0, 2.0, 3.0]), Err(SplineError::NonFinite { column: "x", index: 2 }));
        assert_eq!(Akima::new(&[0.0, 1.0, 2.0], &[1.0, f64::INFINITY, 3.0]), Err(SplineError::NonFinite { column: "y", index: 1 }));
        let e = Akima::new(&[0.0, 1.0, 1.0, 2.0], &[0.0; 4]).unwrap_err();
        assert!(matches!(e, SplineError::NotIncreasing { index: 2, .. }));
        assert!(e.to_string().contains("x[2]"), "{e}");
    }
}

//! The envelope plan (a TOML file, docs/envelope.md) and the design it describes: the landings to
//! run, each a row index and one value per varied variable, sampled up front from the seed.
//!
//! Sampling is deterministic and independent of `--jobs`: the whole design is drawn in one
//! sequence before anything runs, and a row's index identifies its landing. The generator is
//! SplitMix64 (a 64-bit counter through a fixed mixing function); uniforms are its top 53 bits,
//! normals the inverse normal CDF of a uniform (Acklam's rational approximation, relative error
//! below 1.2e-9), truncated normals the inverse CDF between the CDF values of the bounds. The
//! Python package (python/touchdown_envelope) draws the same numbers.
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::names::{self, Target};

/// The plan as written in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    /// Free text shown in the summary.
    #[serde(default)]
    pub title: String,
    /// The model every landing uses.
    #[serde(default)]
    pub model: ModelSection,
    /// Values every landing uses (any plan variable name, see [`names`]).
    #[serde(default)]
    pub fixed: BTreeMap<String, toml::Value>,
    /// How the varied values are chosen.
    pub design: DesignSection,
    /// The varied variables, in column order.
    #[serde(default)]
    pub vary: Vec<VarSpec>,
    /// Simulated time, sampling and early stop.
    #[serde(default)]
    pub run: RunSection,
    /// Classification thresholds.
    #[serde(default)]
    pub limits: LimitsSection,
    /// Boundary mode (design kind `boundary`): the variable to bisect.
    #[serde(default)]
    pub boundary: Option<BoundarySection>,
    /// Figures.
    #[serde(default)]
    pub plots: PlotsSection,
}

/// `[model]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(Default)]
pub struct ModelSection {
    /// Base case: 0 = custom (interface.md defaults), 1..6 = the paper's cases.
    #[serde(default)]
    pub case: i32,
    /// Modes per flexible body (0 = rigid). Default: rigid.
    #[serde(default)]
    pub modes: i32,
    /// Base vehicle file, relative to the plan's folder (empty: the reference vehicle).
    #[serde(default)]
    pub vehicle: String,
}

/// `[design]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignSection {
    /// `grid`, `monte_carlo`, `latin_hypercube` or `boundary`.
    pub kind: String,
    /// Number of landings (`monte_carlo`, `latin_hypercube`).
    #[serde(default)]
    pub samples: Option<usize>,
    /// Seed of the generator (`monte_carlo`, `latin_hypercube`).
    #[serde(default)]
    pub seed: Option<u64>,
}

/// One `[[vary]]` entry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VarSpec {
    /// Plan variable name.
    pub name: String,
    /// Grid: explicit values.
    #[serde(default)]
    pub values: Option<Vec<f64>>,
    /// Grid: `count` equally spaced values from `min` to `max`. Uniform: the range. Truncated
    /// normal: the truncation bounds.
    #[serde(default)]
    pub min: Option<f64>,
    #[serde(default)]
    pub max: Option<f64>,
    #[serde(default)]
    pub count: Option<usize>,
    /// Random designs: `uniform` (default), `normal`, `truncnormal`.
    #[serde(default)]
    pub dist: Option<String>,
    #[serde(default)]
    pub mean: Option<f64>,
    #[serde(default)]
    pub sd: Option<f64>,
}

/// `[run]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunSection {
    /// Simulated time of a landing that does not stop early, s.
    pub t_end: f64,
    /// Sampling interval while the landing is active (for `impact_window` after a leg's
    /// touchdown, or while a stroke rate is above `active_stroke_rate`), s.
    pub dt: f64,
    /// Sampling interval once it is quiet, s (a whole multiple of `dt`).
    pub dt_quiet: f64,
    /// Fine sampling for this long after each touchdown of a leg, s.
    pub impact_window: f64,
    /// Stroke rate above which a leg is active, m/s.
    pub active_stroke_rate: f64,
    /// The fine sampling continues this long after the last active sample, s.
    pub active_hold: f64,
    /// Stop once settled (vehicle.md section 11) for `settle_hold`, or clearly tipped.
    pub early_stop: bool,
    /// Settled: cabin CoM speed below this, m/s (vehicle.md: 0.01).
    pub settle_speed: f64,
    /// Settled: cabin angular rate below this, deg/s (vehicle.md: 0.1).
    pub settle_rate_deg: f64,
    /// Stop when the settle criterion has held this long, s.
    pub settle_hold: f64,
    /// Clearly tipped: stability margin below this (negative), m ...
    pub tip_margin: f64,
    /// ... and tilt beyond this, deg.
    pub tip_tilt_deg: f64,
    /// Leg-load averaging window, s (vehicle.md: 5 ms).
    pub leg_load_window: f64,
}

impl Default for RunSection {
    fn default() -> Self {
        RunSection {
            t_end: 10.0,
            dt: 1e-3,
            dt_quiet: 2e-2,
            impact_window: 0.05,
            active_stroke_rate: 0.5,
            active_hold: 0.05,
            early_stop: true,
            settle_speed: 0.01,
            settle_rate_deg: 0.1,
            settle_hold: 0.5,
            tip_margin: -0.2,
            tip_tilt_deg: 20.0,
            leg_load_window: 5e-3,
        }
    }
}

/// `[limits]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSection {
    /// Leg overload: peak leg load above this, N (none: not checked).
    #[serde(default)]
    pub leg_load: Option<f64>,
    /// Excessive slide: horizontal CoM drift above this, m (none: not checked).
    #[serde(default)]
    pub slide: Option<f64>,
}

/// `[boundary]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundarySection {
    /// The variable to bisect.
    pub name: String,
    /// Its search interval.
    pub lo: f64,
    pub hi: f64,
    /// Stop when the bracket is at most this wide.
    pub tol: f64,
    /// The failure the boundary separates: `any` (every outcome but stable fails, the default)
    /// or one outcome name (e.g. `tipped_over`).
    #[serde(default = "default_any")]
    pub failure: String,
}

fn default_any() -> String {
    "any".into()
}

/// `[plots]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlotsSection {
    /// Outcome maps: pairs of varied variables (x, y). Default: the first two varied.
    #[serde(default)]
    pub maps: Vec<[String; 2]>,
    /// Margin contour levels, m (default: every 0.5 m).
    #[serde(default)]
    pub margin_levels: Vec<f64>,
}

/// The design kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Grid,
    MonteCarlo,
    LatinHypercube,
    Boundary,
}

/// A distribution of a random design.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Dist {
    Uniform { min: f64, max: f64 },
    Normal { mean: f64, sd: f64 },
    TruncNormal { mean: f64, sd: f64, min: f64, max: f64 },
}

/// A checked plan: the file plus what follows from it.
#[derive(Clone, Debug)]
pub struct Checked {
    pub plan: Plan,
    pub kind: Kind,
    /// Folder of the plan file (relative paths in it are relative to this).
    pub dir: PathBuf,
    /// Targets of the fixed values, in the map's order.
    pub fixed: Vec<(String, Target, f64)>,
    /// Targets of the varied variables, in column order (for a boundary plan the bisected
    /// variable is last).
    pub vars: Vec<(String, Target)>,
}

fn err(m: impl Into<String>) -> String {
    m.into()
}

/// The number a `[fixed]` value stands for (Booleans 0/1).
fn fixed_number(name: &str, v: &toml::Value) -> Result<f64, String> {
    match v {
        toml::Value::Float(f) => Ok(*f),
        toml::Value::Integer(i) => Ok(*i as f64),
        toml::Value::Boolean(b) => Ok(if *b { 1.0 } else { 0.0 }),
        other => Err(err(format!("[fixed] `{name}`: expected a number or a Boolean, got {}", other.type_str()))),
    }
}

impl Plan {
    /// Parse a plan file's text (errors with line and column).
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Plan, String> {
        toml::from_str::<Plan>(text).map_err(|e| {
            let at = e
                .span()
                .map(|s| {
                    let before = &text[..s.start.min(text.len())];
                    format!(" at line {}", before.matches('\n').count() + 1)
                })
                .unwrap_or_default();
            format!("plan `{}`{at}: {}", file.display(), e.message().trim())
        })
    }

    /// The parts of the plan that decide the table (everything but the figures), as canonical
    /// text: a resumed run must have the same.
    pub fn table_key(&self) -> String {
        let mut p = self.clone();
        p.plots = PlotsSection::default();
        p.title = String::new();
        serde_json::to_string(&p).unwrap_or_default()
    }

    /// Check the plan and resolve its names. `dir` is the plan file's folder.
    pub fn check(self, dir: &Path) -> Result<Checked, String> {
        let kind = match self.design.kind.as_str() {
            "grid" => Kind::Grid,
            "monte_carlo" => Kind::MonteCarlo,
            "latin_hypercube" => Kind::LatinHypercube,
            "boundary" => Kind::Boundary,
            k => return Err(err(format!("[design] kind = `{k}`: expected grid, monte_carlo, latin_hypercube or boundary"))),
        };
        let r = &self.run;
        let pos = |n: &str, v: f64| if v.is_finite() && v > 0.0 { Ok(()) } else { Err(err(format!("[run] {n} = {v}: must be > 0"))) };
        pos("t_end", r.t_end)?;
        pos("dt", r.dt)?;
        pos("dt_quiet", r.dt_quiet)?;
        pos("leg_load_window", r.leg_load_window)?;
        pos("settle_speed", r.settle_speed)?;
        pos("settle_rate_deg", r.settle_rate_deg)?;
        for (n, v) in [
            ("active_stroke_rate", r.active_stroke_rate),
            ("impact_window", r.impact_window),
            ("active_hold", r.active_hold),
            ("settle_hold", r.settle_hold),
            ("tip_tilt_deg", r.tip_tilt_deg),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(err(format!("[run] {n} = {v}: must be >= 0")));
            }
        }
        if !(r.tip_margin.is_finite() && r.tip_margin <= 0.0) {
            return Err(err(format!(
                "[run] tip_margin = {}: must be <= 0 (a margin below it, with the tilt beyond tip_tilt_deg, stops the landing as tipped)",
                r.tip_margin
            )));
        }
        let ratio = r.dt_quiet / r.dt;
        if (ratio - ratio.round()).abs() > 1e-9 * ratio || ratio.round() < 1.0 {
            return Err(err(format!("[run] dt_quiet = {} must be a whole multiple of dt = {}", r.dt_quiet, r.dt)));
        }
        if r.t_end / r.dt > 1e8 {
            return Err(err(format!("[run] t_end / dt = {:.3e}: too many samples (at most 1e8)", r.t_end / r.dt)));
        }
        for (n, v) in [("leg_load", self.limits.leg_load), ("slide", self.limits.slide)] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(err(format!("[limits] {n} = {v}: must be > 0")));
                }
            }
        }
        if !(0..=20).contains(&self.model.modes) {
            return Err(err(format!("[model] modes = {}: must be 0..20", self.model.modes)));
        }
        let mut fixed = Vec::new();
        for (name, v) in &self.fixed {
            let t = names::target(name).map_err(|e| format!("[fixed] {e}"))?;
            fixed.push((name.clone(), t, fixed_number(name, v)?));
        }
        let mut vars = Vec::new();
        for v in &self.vary {
            let t = names::target(&v.name).map_err(|e| format!("[[vary]] {e}"))?;
            if vars.iter().any(|(n, _)| n == &v.name) {
                return Err(err(format!("[[vary]] `{}` is listed twice", v.name)));
            }
            if self.fixed.contains_key(&v.name) {
                return Err(err(format!("`{}` is both in [fixed] and in [[vary]]", v.name)));
            }
            vars.push((v.name.clone(), t));
        }
        match kind {
            Kind::Grid | Kind::Boundary => {
                for v in &self.vary {
                    grid_values(v)?;
                }
            }
            Kind::MonteCarlo | Kind::LatinHypercube => {
                for v in &self.vary {
                    dist_of(v)?;
                }
                match self.design.samples {
                    Some(n) if n > 0 => {}
                    _ => return Err(err("[design] samples: a monte_carlo or latin_hypercube design needs samples > 0")),
                }
                if self.design.seed.is_none() {
                    return Err(err("[design] seed: a random design needs a seed (any whole number)"));
                }
            }
        }
        if kind == Kind::Boundary {
            let b = self.boundary.as_ref().ok_or("[design] kind = boundary needs a [boundary] table (name, lo, hi, tol)")?;
            let t = names::target(&b.name).map_err(|e| format!("[boundary] {e}"))?;
            if vars.iter().any(|(n, _)| n == &b.name) || self.fixed.contains_key(&b.name) {
                return Err(err(format!("[boundary] `{}` must not also be in [fixed] or [[vary]]", b.name)));
            }
            if !(b.lo.is_finite() && b.hi.is_finite() && b.hi > b.lo) {
                return Err(err(format!("[boundary] lo = {}, hi = {}: need lo < hi", b.lo, b.hi)));
            }
            if !(b.tol.is_finite() && b.tol > 0.0 && b.tol < b.hi - b.lo) {
                return Err(err(format!("[boundary] tol = {}: need 0 < tol < hi - lo", b.tol)));
            }
            super::Outcome::failure_filter(&b.failure)?;
            vars.push((b.name.clone(), t));
        } else if self.boundary.is_some() {
            return Err(err("[boundary] is only used with [design] kind = \"boundary\""));
        }
        if vars.is_empty() && kind != Kind::Grid {
            return Err(err("[[vary]]: the design varies nothing"));
        }
        for m in &self.plots.maps {
            for n in m {
                if !vars.iter().any(|(v, _)| v == n) {
                    return Err(err(format!("[plots] maps: `{n}` is not a varied variable")));
                }
            }
        }
        Ok(Checked { plan: self, kind, dir: dir.to_path_buf(), fixed, vars })
    }
}

/// The values of a grid variable.
pub fn grid_values(v: &VarSpec) -> Result<Vec<f64>, String> {
    let bad = |m: &str| Err(err(format!("[[vary]] `{}`: {m}", v.name)));
    if v.dist.is_some() || v.mean.is_some() || v.sd.is_some() {
        return bad("dist/mean/sd belong to random designs; a grid takes `values` or `min`, `max`, `count`");
    }
    let vals = match (&v.values, v.min, v.max, v.count) {
        (Some(vals), None, None, None) => vals.clone(),
        (None, Some(a), Some(b), Some(n)) => {
            if n < 2 || !(a.is_finite() && b.is_finite()) || a == b {
                return bad("needs count >= 2 and finite min != max");
            }
            // Equally spaced, the ends exact.
            (0..n).map(|i| if i + 1 == n { b } else { a + (b - a) * (i as f64) / ((n - 1) as f64) }).collect()
        }
        _ => return bad("give either `values = [...]` or `min`, `max` and `count`"),
    };
    if vals.is_empty() || vals.iter().any(|x| !x.is_finite()) {
        return bad("values must be finite and not empty");
    }
    Ok(vals)
}

/// The distribution of a random-design variable.
pub fn dist_of(v: &VarSpec) -> Result<Dist, String> {
    let bad = |m: String| Err(err(format!("[[vary]] `{}`: {m}", v.name)));
    if v.values.is_some() || v.count.is_some() {
        return bad("values/count belong to grid designs".into());
    }
    let fin = |x: Option<f64>| x.filter(|x| x.is_finite());
    match v.dist.as_deref().unwrap_or("uniform") {
        "uniform" => match (fin(v.min), fin(v.max)) {
            (Some(min), Some(max)) if max > min && v.mean.is_none() && v.sd.is_none() => Ok(Dist::Uniform { min, max }),
            _ => bad("uniform needs finite min < max (and no mean/sd)".into()),
        },
        "normal" => match (fin(v.mean), fin(v.sd)) {
            (Some(mean), Some(sd)) if sd > 0.0 && v.min.is_none() && v.max.is_none() => Ok(Dist::Normal { mean, sd }),
            _ => bad("normal needs a finite mean and sd > 0 (and no min/max: use truncnormal)".into()),
        },
        "truncnormal" => match (fin(v.mean), fin(v.sd), fin(v.min), fin(v.max)) {
            (Some(mean), Some(sd), Some(min), Some(max)) if sd > 0.0 && max > min => {
                let (a, b) = (norm_cdf((min - mean) / sd), norm_cdf((max - mean) / sd));
                if !(b - a > 1e-12) {
                    return bad(format!("the interval [{min}, {max}] has probability {:.1e} under the normal distribution", b - a));
                }
                Ok(Dist::TruncNormal { mean, sd, min, max })
            }
            _ => bad("truncnormal needs a finite mean, sd > 0 and min < max".into()),
        },
        d => bad(format!("dist = `{d}`: expected uniform, normal or truncnormal")),
    }
}

/// SplitMix64 (Steele, Lea and Flood 2014).
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform on (0, 1): the top 53 bits, offset by half a unit (never 0 or 1).
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) * (1.0 / 9_007_199_254_740_992.0)
    }
    /// Uniform integer in 0..n (n > 0), by rejection (no modulo bias).
    pub fn below(&mut self, n: u64) -> u64 {
        let zone = u64::MAX - u64::MAX % n;
        loop {
            let x = self.next_u64();
            if x < zone {
                return x % n;
            }
        }
    }
}

/// Standard normal CDF, from the complementary error function (Numerical Recipes' erfc
/// approximation, fractional error below 1.2e-7: ample for sampling).
pub fn norm_cdf(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.26551223
        + t * (1.00002368
            + t * (0.37409196
                + t * (0.09678418 + t * (-0.18628806 + t * (0.27886807 + t * (-1.13520398 + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277))))))));
    let erfc = t * poly.exp();
    if x >= 0.0 {
        1.0 - 0.5 * erfc
    } else {
        0.5 * erfc
    }
}

/// Inverse standard normal CDF (Acklam's algorithm, relative error below 1.15e-9), p in (0, 1).
pub fn norm_inv(p: f64) -> f64 {
    const A: [f64; 6] =
        [-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02, 1.383_577_518_672_69e2, -3.066479806614716e+01, 2.506628277459239e+00];
    const B: [f64; 5] = [-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02, 6.680131188771972e+01, -1.328068155288572e+01];
    const C: [f64; 6] =
        [-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00, -2.549732539343734e+00, 4.374664141464968e+00, 2.938163982698783e+00];
    const D: [f64; 4] = [7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00, 3.754408661907416e+00];
    let plow = 0.02425;
    if p < plow {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5]) / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - plow {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        let q = (-2.0 * (1.0 - p).ln()).sqrt();
        -(((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5]) / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    }
}

impl Dist {
    /// The value at probability `u` in (0, 1) (inverse CDF).
    pub fn at(&self, u: f64) -> f64 {
        match *self {
            Dist::Uniform { min, max } => min + (max - min) * u,
            Dist::Normal { mean, sd } => mean + sd * norm_inv(u),
            Dist::TruncNormal { mean, sd, min, max } => {
                let (a, b) = (norm_cdf((min - mean) / sd), norm_cdf((max - mean) / sd));
                (mean + sd * norm_inv(a + (b - a) * u)).clamp(min, max)
            }
        }
    }
}

/// The design: one row of values (in [`Checked::vars`] order) per landing. For a boundary plan,
/// the rows are the grid points of the other variables (the bisected variable is not included).
pub fn design(c: &Checked) -> Result<Vec<Vec<f64>>, String> {
    let p = &c.plan;
    match c.kind {
        Kind::Grid | Kind::Boundary => {
            let axes: Vec<Vec<f64>> = p.vary.iter().map(grid_values).collect::<Result<_, _>>()?;
            let total: usize = axes.iter().map(Vec::len).product();
            if total > 10_000_000 {
                return Err(err(format!("the grid has {total} points (at most 1e7)")));
            }
            // Full factorial, the last variable fastest.
            let mut rows = Vec::with_capacity(total);
            for i in 0..total {
                let mut rem = i;
                let mut row = vec![0.0; axes.len()];
                for (k, ax) in axes.iter().enumerate().rev() {
                    row[k] = ax[rem % ax.len()];
                    rem /= ax.len();
                }
                rows.push(row);
            }
            Ok(rows)
        }
        Kind::MonteCarlo => {
            let dists: Vec<Dist> = p.vary.iter().map(dist_of).collect::<Result<_, _>>()?;
            let n = p.design.samples.unwrap_or(0);
            let mut rng = Rng::new(p.design.seed.unwrap_or(0));
            // Sample-major: landing 0's variables in order, then landing 1's, ...
            Ok((0..n).map(|_| dists.iter().map(|d| d.at(rng.uniform())).collect()).collect())
        }
        Kind::LatinHypercube => {
            let dists: Vec<Dist> = p.vary.iter().map(dist_of).collect::<Result<_, _>>()?;
            let n = p.design.samples.unwrap_or(0);
            let mut rng = Rng::new(p.design.seed.unwrap_or(0));
            let mut rows = vec![vec![0.0; dists.len()]; n];
            // Variable-major: for each variable a random permutation of the n strata (Fisher-Yates,
            // from the last position down), then one uniform within each landing's stratum.
            for (k, d) in dists.iter().enumerate() {
                let mut perm: Vec<u64> = (0..n as u64).collect();
                for i in (1..n).rev() {
                    let j = rng.below(i as u64 + 1) as usize;
                    perm.swap(i, j);
                }
                for (i, row) in rows.iter_mut().enumerate() {
                    let u = (perm[i] as f64 + rng.uniform()) / n as f64;
                    row[k] = d.at(u);
                }
            }
            Ok(rows)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_reference_values() {
        // The first output for seed 0 is 0xE220A8397B1DCDAF, the value quoted with the
        // algorithm's reference implementation (Vigna's splitmix64.c); the seed-1234567 sequence
        // from an independent Python implementation (python/touchdown_envelope/design.py).
        assert_eq!(Rng::new(0).next_u64(), 0xE220_A839_7B1D_CDAF);
        let mut r = Rng::new(1234567);
        assert_eq!(r.next_u64(), 6457827717110365317);
        assert_eq!(r.next_u64(), 3203168211198807973);
        assert_eq!(r.next_u64(), 9817491932198370423);
    }

    #[test]
    fn normal_quantiles_and_cdf() {
        // Known quantiles of the standard normal.
        for (p, x) in [(0.5, 0.0), (0.975, 1.959963984540054), (0.01, -2.326347874040841), (0.999, 3.090232306167813)] {
            assert!((norm_inv(p) - x).abs() < 1e-8, "{p}: {}", norm_inv(p));
            assert!((norm_cdf(x) - p).abs() < 2e-7, "{x}: {}", norm_cdf(x));
        }
        // Sample moments of 20 000 draws: mean within 4 standard errors, sd within 3 %.
        let mut r = Rng::new(7);
        let d = Dist::Normal { mean: 2.0, sd: 0.5 };
        let xs: Vec<f64> = (0..20_000).map(|_| d.at(r.uniform())).collect();
        let m = xs.iter().sum::<f64>() / xs.len() as f64;
        let sd = (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (xs.len() - 1) as f64).sqrt();
        assert!((m - 2.0).abs() < 4.0 * 0.5 / (20_000f64).sqrt(), "{m}");
        assert!((sd - 0.5).abs() < 0.015, "{sd}");
        // Truncation keeps every draw inside and is symmetric for a centred interval.
        let t = Dist::TruncNormal { mean: 0.0, sd: 1.0, min: -0.5, max: 0.5 };
        let ys: Vec<f64> = (0..5_000).map(|_| t.at(r.uniform())).collect();
        assert!(ys.iter().all(|y| (-0.5..=0.5).contains(y)));
        assert!((ys.iter().sum::<f64>() / 5_000.0).abs() < 0.02);
    }

    fn spec(name: &str) -> VarSpec {
        VarSpec { name: name.into(), values: None, min: Some(0.0), max: Some(1.0), count: None, dist: None, mean: None, sd: None }
    }

    #[test]
    fn latin_hypercube_fills_every_stratum_once() {
        let plan = Plan {
            title: String::new(),
            model: ModelSection::default(),
            fixed: BTreeMap::new(),
            design: DesignSection { kind: "latin_hypercube".into(), samples: Some(50), seed: Some(3) },
            vary: vec![spec("init.vx"), spec("init.vy")],
            run: RunSection::default(),
            limits: LimitsSection::default(),
            boundary: None,
            plots: PlotsSection::default(),
        };
        let c = plan.clone().check(Path::new(".")).unwrap();
        let rows = design(&c).unwrap();
        assert_eq!(rows.len(), 50);
        for k in 0..2 {
            let mut strata: Vec<usize> = rows.iter().map(|r| (r[k] * 50.0).floor() as usize).collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..50).collect::<Vec<_>>());
        }
        // Deterministic for the seed.
        assert_eq!(design(&c).unwrap(), rows);
        let mut other = plan;
        other.design.seed = Some(4);
        assert_ne!(design(&other.check(Path::new(".")).unwrap()).unwrap(), rows);
    }

    #[test]
    fn grid_is_full_factorial_last_fastest() {
        let a = VarSpec { values: Some(vec![1.0, 2.0]), min: None, max: None, ..spec("init.vx") };
        let b = VarSpec { min: Some(0.0), max: Some(1.0), count: Some(3), ..spec("init.vy") };
        assert_eq!(grid_values(&b).unwrap(), vec![0.0, 0.5, 1.0]);
        let plan = Plan {
            title: String::new(),
            model: ModelSection::default(),
            fixed: BTreeMap::new(),
            design: DesignSection { kind: "grid".into(), samples: None, seed: None },
            vary: vec![a, b],
            run: RunSection::default(),
            limits: LimitsSection::default(),
            boundary: None,
            plots: PlotsSection::default(),
        };
        let rows = design(&plan.check(Path::new(".")).unwrap()).unwrap();
        assert_eq!(rows, vec![vec![1.0, 0.0], vec![1.0, 0.5], vec![1.0, 1.0], vec![2.0, 0.0], vec![2.0, 0.5], vec![2.0, 1.0]]);
    }
}

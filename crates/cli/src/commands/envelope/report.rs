//! The envelope's summary: the probability of a stable landing with its Wilson 95 % interval,
//! counts per outcome, the worst cases, the statistics of the key metrics, the ranking of the
//! varied parameters by their effect on failure, and (boundary plans) the boundary at each point.
//! Written as `summary.md` and `summary.json` (and `boundary.csv`).
use std::fmt::Write as _;
use std::path::Path;

use super::table::Landing;
use super::{boundary_points, BoundaryPoint, Outcome, Study};
use crate::writer::push_f64;

/// z of a two-sided 95 % normal interval.
pub const Z95: f64 = 1.959963984540054;

/// Wilson score interval of `k` successes in `n` trials: (low, high). (0, 1) for n = 0.
pub fn wilson(k: usize, n: usize, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let nf = n as f64;
    let p = k as f64 / nf;
    let z2 = z * z;
    let denom = 1.0 + z2 / nf;
    let centre = (p + z2 / (2.0 * nf)) / denom;
    let half = z * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// Ranks 1..n of `x` with ties given their average rank.
pub fn ranks(x: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]).then(a.cmp(&b)));
    let mut r = vec![0.0; x.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && x[idx[j + 1]] == x[idx[i]] {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0 + 1.0;
        for &k in &idx[i..=j] {
            r[k] = avg;
        }
        i = j + 1;
    }
    r
}

/// Pearson correlation of two equally long samples (NaN when either is constant or n < 2).
pub fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len();
    if n < 2 {
        return f64::NAN;
    }
    let ma = a.iter().sum::<f64>() / n as f64;
    let mb = b.iter().sum::<f64>() / n as f64;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (da, db) = (a[i] - ma, b[i] - mb);
        sab += da * db;
        saa += da * da;
        sbb += db * db;
    }
    if saa == 0.0 || sbb == 0.0 {
        return f64::NAN;
    }
    sab / (saa * sbb).sqrt()
}

/// Spearman's rank correlation.
pub fn spearman(a: &[f64], b: &[f64]) -> f64 {
    pearson(&ranks(a), &ranks(b))
}

/// The effect of one varied parameter on failure.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Effect {
    pub name: String,
    /// Failure rate (any outcome but stable) in each group of the parameter's values: by value
    /// when it takes at most 10 distinct values, else in 5 groups of equal count by rank.
    pub groups: Vec<(f64, f64, f64, usize)>,
    /// Largest minus smallest failure rate over the groups.
    pub spread: f64,
    /// Spearman correlation with the failure indicator.
    pub rho_failure: f64,
    /// Spearman correlation with the minimum stability margin (landings that have one).
    pub rho_margin: f64,
}

/// A worst case.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Worst {
    pub index: u64,
    pub value: f64,
    pub outcome: &'static str,
    pub values: Vec<f64>,
}

/// Statistics of one metric over the landings that have it.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Stat {
    pub name: &'static str,
    pub n: usize,
    pub min: f64,
    pub median: f64,
    pub max: f64,
}

/// The summary of a table.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Summary {
    pub title: String,
    pub landings: usize,
    pub counts: Vec<(&'static str, usize)>,
    pub stable: usize,
    pub p_stable: f64,
    pub wilson95: (f64, f64),
    pub variables: Vec<String>,
    pub worst_margin: Vec<Worst>,
    pub worst_leg_load: Vec<Worst>,
    pub worst_stroke: Vec<Worst>,
    pub stats: Vec<Stat>,
    pub ranking: Vec<Effect>,
    #[serde(skip)]
    pub boundary: Vec<BoundaryPoint>,
}

/// Metrics with statistics in the summary (column, label).
pub const KEY_METRICS: [(&str, &str); 7] = [
    ("max_leg_load", "peak 5 ms leg load, N"),
    ("max_stroke", "peak stroke, m"),
    ("min_margin", "minimum stability margin, m"),
    ("max_tilt", "maximum tilt, deg"),
    ("settle_time", "settle time, s"),
    ("drift", "CoM drift, m"),
    ("max_main_joint", "peak main-joint force, N"),
];

fn worst(ls: &[Landing], metric: &str, highest: bool, n: usize) -> Vec<Worst> {
    let mut v: Vec<&Landing> = ls.iter().filter(|l| l.get(metric).is_finite()).collect();
    v.sort_by(|a, b| {
        let (x, y) = (a.get(metric), b.get(metric));
        (if highest { y.total_cmp(&x) } else { x.total_cmp(&y) }).then(a.index.cmp(&b.index))
    });
    v.into_iter().take(n).map(|l| Worst { index: l.index, value: l.get(metric), outcome: l.outcome.name(), values: l.values.clone() }).collect()
}

impl Summary {
    pub fn new(study: &Study, ls: &[Landing]) -> Summary {
        let n = ls.len();
        let counts: Vec<(&'static str, usize)> = Outcome::ALL.iter().map(|o| (o.name(), ls.iter().filter(|l| l.outcome == *o).count())).collect();
        let stable = counts[0].1;
        let variables: Vec<String> = study.c.vars.iter().map(|(n, _)| n.clone()).collect();
        let stats = KEY_METRICS
            .iter()
            .map(|(m, _)| {
                let mut v: Vec<f64> = ls.iter().map(|l| l.get(m)).filter(|x| x.is_finite()).collect();
                v.sort_by(f64::total_cmp);
                let k = v.len();
                let median = if k == 0 {
                    f64::NAN
                } else if k % 2 == 1 {
                    v[k / 2]
                } else {
                    0.5 * (v[k / 2 - 1] + v[k / 2])
                };
                Stat { name: m, n: k, min: v.first().copied().unwrap_or(f64::NAN), median, max: v.last().copied().unwrap_or(f64::NAN) }
            })
            .collect();
        let fail: Vec<f64> = ls.iter().map(|l| if l.outcome == Outcome::Stable { 0.0 } else { 1.0 }).collect();
        let mut ranking: Vec<Effect> = variables
            .iter()
            .enumerate()
            .map(|(k, name)| {
                let x: Vec<f64> = ls.iter().map(|l| l.values[k]).collect();
                let mut distinct = x.clone();
                distinct.sort_by(f64::total_cmp);
                distinct.dedup();
                let mut groups = Vec::new();
                if distinct.len() <= 10 {
                    for d in &distinct {
                        let members: Vec<usize> = (0..n).filter(|&i| x[i] == *d).collect();
                        let rate = members.iter().map(|&i| fail[i]).sum::<f64>() / members.len() as f64;
                        groups.push((*d, *d, rate, members.len()));
                    }
                } else {
                    let mut idx: Vec<usize> = (0..n).collect();
                    idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]).then(a.cmp(&b)));
                    for g in 0..5 {
                        let members: Vec<usize> = idx[g * n / 5..(g + 1) * n / 5].to_vec();
                        if members.is_empty() {
                            continue;
                        }
                        let rate = members.iter().map(|&i| fail[i]).sum::<f64>() / members.len() as f64;
                        groups.push((x[members[0]], x[*members.last().unwrap_or(&members[0])], rate, members.len()));
                    }
                }
                let rates: Vec<f64> = groups.iter().map(|g| g.2).collect();
                let spread = rates.iter().copied().fold(f64::NEG_INFINITY, f64::max) - rates.iter().copied().fold(f64::INFINITY, f64::min);
                let with_margin: Vec<usize> = (0..n).filter(|&i| ls[i].get("min_margin").is_finite()).collect();
                let xm: Vec<f64> = with_margin.iter().map(|&i| x[i]).collect();
                let mm: Vec<f64> = with_margin.iter().map(|&i| ls[i].get("min_margin")).collect();
                Effect {
                    name: name.clone(),
                    groups,
                    spread: if spread.is_finite() { spread } else { 0.0 },
                    rho_failure: spearman(&x, &fail),
                    rho_margin: spearman(&xm, &mm),
                }
            })
            .collect();
        let key = |e: &Effect| (e.spread, if e.rho_margin.is_finite() { e.rho_margin.abs() } else { 0.0 });
        ranking.sort_by(|a, b| {
            let (ka, kb) = (key(a), key(b));
            kb.0.total_cmp(&ka.0).then(kb.1.total_cmp(&ka.1))
        });
        Summary {
            title: study.c.plan.title.clone(),
            landings: n,
            counts,
            stable,
            p_stable: if n > 0 { stable as f64 / n as f64 } else { f64::NAN },
            wilson95: wilson(stable, n, Z95),
            variables,
            worst_margin: worst(ls, "min_margin", false, 5),
            worst_leg_load: worst(ls, "max_leg_load", true, 5),
            worst_stroke: worst(ls, "max_stroke", true, 5),
            stats,
            ranking,
            boundary: boundary_points(study, ls),
        }
    }

    /// One paragraph: the probability of a stable landing and the counts.
    pub fn headline(&self) -> String {
        let counts = self.counts.iter().filter(|c| c.1 > 0).map(|(o, k)| format!("{o} {k}")).collect::<Vec<_>>().join(", ");
        let mut s = format!(
            "P(stable) = {:.4} ({} of {}), Wilson 95 % interval [{:.4}, {:.4}]; {counts}",
            self.p_stable, self.stable, self.landings, self.wilson95.0, self.wilson95.1
        );
        let bracketed = self.boundary.iter().filter(|b| b.bracketed).count();
        if !self.boundary.is_empty() {
            let _ = write!(s, "; boundary bracketed at {bracketed} of {} points", self.boundary.len());
        }
        s
    }
}

fn g(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.5}")
    } else {
        "-".into()
    }
}

fn sci(v: f64) -> String {
    if !v.is_finite() {
        "-".into()
    } else if v != 0.0 && (v.abs() >= 1e5 || v.abs() < 1e-3) {
        format!("{v:.4e}")
    } else {
        format!("{v:.4}")
    }
}

fn markdown(study: &Study, s: &Summary) -> String {
    let c = &study.c;
    let mut m = String::new();
    let _ = writeln!(m, "# Landing-stability envelope{}\n", if s.title.is_empty() { String::new() } else { format!(": {}", s.title) });
    let r = &c.plan.run;
    let _ = writeln!(
        m,
        "Design `{}`, {} landings; model: case {} base, {}; simulated to {} s at most, sampled every {} s while active and {} s when quiet; early stop {} (settled for {} s, or margin < {} m with tilt > {} deg).\n",
        c.plan.design.kind,
        s.landings,
        c.plan.model.case,
        crate::commands::model_label(c.plan.model.modes),
        r.t_end,
        r.dt,
        r.dt_quiet,
        if r.early_stop { "on" } else { "off" },
        r.settle_hold,
        r.tip_margin,
        r.tip_tilt_deg
    );
    let _ = writeln!(m, "**{}**\n", s.headline());
    let _ = writeln!(m, "| outcome | landings | share |\n|---|---|---|");
    for (o, k) in &s.counts {
        let _ = writeln!(m, "| {o} | {k} | {:.4} |", if s.landings > 0 { *k as f64 / s.landings as f64 } else { 0.0 });
    }
    let lim = &c.plan.limits;
    let _ = writeln!(
        m,
        "\nLimits: leg overload above {}; excessive slide above {}. Outcome precedence: solver_failure, tipped_over, bottomed, leg_overload, excessive_slide, stable.\n",
        lim.leg_load.map_or("(not checked)".to_string(), |v| format!("{v} N")),
        lim.slide.map_or("(not checked)".to_string(), |v| format!("{v} m"))
    );
    let _ = writeln!(m, "## Key metrics\n\n| metric | landings | min | median | max |\n|---|---|---|---|---|");
    for (st, (_, label)) in s.stats.iter().zip(KEY_METRICS.iter()) {
        let _ = writeln!(m, "| {label} | {} | {} | {} | {} |", st.n, sci(st.min), sci(st.median), sci(st.max));
    }
    let vars = s.variables.join(" | ");
    for (title, list, unit) in [
        ("Worst cases: smallest stability margin", &s.worst_margin, "m"),
        ("Worst cases: largest leg load", &s.worst_leg_load, "N"),
        ("Worst cases: largest stroke", &s.worst_stroke, "m"),
    ] {
        let _ = writeln!(m, "\n## {title}\n\n| index | value ({unit}) | outcome | {vars} |\n|---|---|---|{}", "---|".repeat(s.variables.len()));
        for w in list {
            let vals = w.values.iter().map(|v| g(*v)).collect::<Vec<_>>().join(" | ");
            let _ = writeln!(m, "| {} | {} | {} | {vals} |", w.index, sci(w.value), w.outcome);
        }
    }
    let _ = writeln!(
        m,
        "\n## Parameters ranked by their effect on failure\n\nFailure = any outcome but stable. Spread: largest minus smallest failure rate over the groups of the parameter's values (by value when it takes at most 10, else 5 equal-count groups by rank). Spearman's rho with the failure indicator and with the minimum stability margin.\n\n| rank | parameter | spread | rho (failure) | rho (min margin) | failure rate per group (range: rate) |\n|---|---|---|---|---|---|"
    );
    for (i, e) in s.ranking.iter().enumerate() {
        let groups = e
            .groups
            .iter()
            .map(|(a, b, r, _)| if a == b { format!("{}: {r:.3}", g(*a)) } else { format!("{}..{}: {r:.3}", g(*a), g(*b)) })
            .collect::<Vec<_>>()
            .join("; ");
        let _ = writeln!(m, "| {} | {} | {:.3} | {} | {} | {groups} |", i + 1, e.name, e.spread, g(e.rho_failure), g(e.rho_margin));
    }
    if let Some(b) = &c.plan.boundary {
        let others: Vec<&str> = s.variables[..s.variables.len() - 1].iter().map(String::as_str).collect();
        let _ = writeln!(
            m,
            "\n## Boundary along `{}`\n\nBisection on [{}, {}] to {} (failure: {}); the boundary is the middle of the final bracket.\n\n| point | {} | lo side | hi side | boundary | outcome at lo / hi | landings |\n|---|{}---|---|---|---|---|",
            b.name,
            b.lo,
            b.hi,
            b.tol,
            b.failure,
            others.join(" | "),
            "---|".repeat(others.len())
        );
        for p in &s.boundary {
            let o = p.others.iter().map(|v| g(*v)).collect::<Vec<_>>().join(" | ");
            let bv = if p.bracketed { g(p.value()) } else { "not bracketed".into() };
            let _ = writeln!(
                m,
                "| {} | {o} | {} | {} | {bv} | {} / {} | {} |",
                p.point,
                g(p.lo_side),
                g(p.hi_side),
                p.lo_outcome.name(),
                p.hi_outcome.name(),
                p.landings
            );
        }
    }
    m
}

fn boundary_csv(study: &Study, s: &Summary) -> String {
    let mut h: Vec<String> = vec!["point".into()];
    h.extend(s.variables[..s.variables.len() - 1].iter().cloned());
    let name = study.c.plan.boundary.as_ref().map_or("x", |b| b.name.as_str());
    h.extend([
        format!("{name}_lo_side"),
        format!("{name}_hi_side"),
        "boundary".into(),
        "bracketed".into(),
        "outcome_lo".into(),
        "outcome_hi".into(),
        "landings".into(),
    ]);
    let mut out = super::table::csv_line(&h);
    for p in &s.boundary {
        let num = |v: f64| {
            let mut t = String::new();
            push_f64(&mut t, v);
            t
        };
        let mut f = vec![p.point.to_string()];
        f.extend(p.others.iter().map(|v| num(*v)));
        f.push(num(p.lo_side));
        f.push(num(p.hi_side));
        f.push(if p.bracketed { num(p.value()) } else { String::new() });
        f.push(if p.bracketed { "1".into() } else { "0".into() });
        f.push(p.lo_outcome.name().into());
        f.push(p.hi_outcome.name().into());
        f.push(p.landings.to_string());
        out.push_str(&super::table::csv_line(&f));
    }
    out
}

/// Write summary.md, summary.json (and boundary.csv); returns the file names.
pub fn write(study: &Study, s: &Summary, _ls: &[Landing], dir: &Path) -> Result<Vec<String>, String> {
    let mut files = Vec::new();
    let w = |name: &str, text: &str, files: &mut Vec<String>| -> Result<(), String> {
        let p = dir.join(name);
        std::fs::write(&p, text).map_err(|e| format!("writing `{}`: {e}", p.display()))?;
        files.push(p.display().to_string());
        Ok(())
    };
    w("summary.md", &markdown(study, s), &mut files)?;
    let json = serde_json::to_string_pretty(s).map_err(|e| format!("summary JSON: {e}"))?;
    w("summary.json", &(json + "\n"), &mut files)?;
    if study.c.kind == super::Kind::Boundary {
        w("boundary.csv", &boundary_csv(study, s), &mut files)?;
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_reference_values() {
        // Wilson (1927) score interval; reference values from the closed form by hand:
        // 8 of 10 -> [0.4902, 0.9433]; 0 of 20 -> [0, 0.1611]; 50 of 100 -> [0.4038, 0.5962].
        let (a, b) = wilson(8, 10, Z95);
        assert!((a - 0.4902).abs() < 1e-4 && (b - 0.9433).abs() < 1e-4, "{a} {b}");
        let (a, b) = wilson(0, 20, Z95);
        assert!(a == 0.0 && (b - 0.1611).abs() < 1e-4, "{a} {b}");
        let (a, b) = wilson(50, 100, Z95);
        assert!((a - 0.4038).abs() < 1e-4 && (b - 0.5962).abs() < 1e-4, "{a} {b}");
        assert_eq!(wilson(0, 0, Z95), (0.0, 1.0));
    }

    #[test]
    fn rank_correlation() {
        assert_eq!(ranks(&[3.0, 1.0, 2.0, 1.0]), vec![4.0, 1.5, 3.0, 1.5]);
        let x = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert!((spearman(&x, &[1.0, 4.0, 9.0, 16.0, 25.0]) - 1.0).abs() < 1e-15);
        assert!((spearman(&x, &[5.0, 4.0, 3.0, 2.0, 1.0]) + 1.0).abs() < 1e-15);
        assert!(spearman(&x, &[1.0; 5]).is_nan());
    }
}

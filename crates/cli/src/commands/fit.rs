//! `touchdown fit-thrust`: the Levenberg-Marquardt fit of the thrust aftereffect to a measured curve.
use super::*;
use crate::plot::{axis_label, write_png, write_svg, Figure, Panel, Series};
use touchdown_core::fit::{fit_thrust, ThrustFit};

/// Read a two-column CSV of `(time, value)`: header line optional, blank lines and lines starting
/// with `#` ignored, fields separated by commas (or by white space / semicolons). Errors name the
/// file and the line.
pub fn read_two_columns(path: &Path) -> Result<(Vec<f64>, Vec<f64>), CmdError> {
    let text = std::fs::read_to_string(path).map_err(|e| usage(format!("cannot read `{}`: {e}", path.display())))?;
    let (mut t, mut y) = (Vec::new(), Vec::new());
    let mut seen_data = false;
    let mut seen_header = false;
    for (i, line) in text.lines().enumerate() {
        let l = line.trim().trim_start_matches('\u{feff}');
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = if l.contains(',') {
            l.split(',').map(str::trim).collect()
        } else {
            l.split(|c: char| c.is_whitespace() || c == ';').filter(|s| !s.is_empty()).collect()
        };
        let nums: Vec<Option<f64>> = fields.iter().map(|f| f.parse::<f64>().ok()).collect();
        let where_ = || format!("`{}` line {}", path.display(), i + 1);
        if !seen_data && !seen_header && nums.iter().any(Option::is_none) {
            if fields.len() != 2 {
                return Err(usage(format!("{}: expected 2 columns (time, normalised thrust), found {}: `{l}`", where_(), fields.len())));
            }
            seen_header = true;
            continue;
        }
        if fields.len() != 2 {
            return Err(usage(format!("{}: expected 2 columns (time, normalised thrust), found {}", where_(), fields.len())));
        }
        match (nums[0], nums[1]) {
            (Some(a), Some(b)) => {
                t.push(a);
                y.push(b);
                seen_data = true;
            }
            _ => {
                return Err(usage(format!("{}: `{l}` is not two numbers", where_())));
            }
        }
    }
    if t.is_empty() {
        return Err(usage(format!("`{}`: no data rows", path.display())));
    }
    Ok((t, y))
}

/// The `[thrust.profile]` table of a vehicle file for a fitted profile (with a comment header).
pub fn profile_toml(fit: &ThrustFit, source: &str, n: usize) -> String {
    let p = &fit.profile;
    let arr = |a: &[f64; 3]| format!("[{:?}, {:?}, {:?}]", a[0], a[1], a[2]);
    format!(
        "# Thrust aftereffect profile fitted by `touchdown fit-thrust` to {source} ({n} points):\n\
         # RMS residual {:.6}, f(0) = {:.6}. Replace the [thrust.profile] table of a vehicle file\n\
         # (docs/vehicle-file.md) with this one.\n\
         [thrust.profile]                   # f(t) = p0 + sum_i p_i tanh(alpha_i t + beta_i)\n\
         p0 = {:?}\n\
         p = {}\n\
         alpha = {} # 1/s\n\
         beta = {}\n",
        fit.rms,
        p.f(0.0),
        p.p0,
        arr(&p.p),
        arr(&p.alpha),
        arr(&p.beta),
    )
}

/// Options of `touchdown fit-thrust`.
#[derive(Clone, Debug, PartialEq)]
pub struct FitOptions {
    /// The data file.
    pub input: PathBuf,
    /// Where to write the TOML snippet (`None`: standard output).
    pub out: Option<PathBuf>,
    /// Where to draw data vs fit (`.svg` or `.png`).
    pub plot: Option<PathBuf>,
}

/// Output of `touchdown fit-thrust`.
#[derive(Clone, Debug, PartialEq)]
pub struct FitReport {
    /// The fit.
    pub fit: ThrustFit,
    /// The report, as TOML comment lines (`# p0 = ...`).
    pub report: String,
    /// The `[thrust.profile]` snippet.
    pub toml: String,
}

/// `touchdown fit-thrust`: fit the aftereffect profile to a data file, write the snippet to
/// `out` (when given) and the plot (when asked for).
pub fn fit(opts: &FitOptions) -> Result<FitReport, CmdError> {
    if let Some(p) = &opts.plot {
        plot_kind(p)?;
    }
    let (t, y) = read_two_columns(&opts.input)?;
    let fit = fit_thrust(&t, &y).map_err(|e| usage(format!("`{}`: {e}", opts.input.display())))?;
    let p = &fit.profile;
    let mut r = String::new();
    let _ = writeln!(r, "# fit-thrust: {} ({} points, t = {} .. {} s)", opts.input.display(), t.len(), t[0], t[t.len() - 1]);
    let _ = writeln!(r, "# f(t) = p0 + sum_i p_i tanh(alpha_i t + beta_i)");
    let _ = writeln!(r, "# p0 = {:.6}", p.p0);
    for i in 0..3 {
        let _ = writeln!(
            r,
            "# stage {}: p = {:.6}, alpha = {:.4} 1/s, beta = {:.4} (drop at t = {:.4} s)",
            i + 1,
            p.p[i],
            p.alpha[i],
            p.beta[i],
            -p.beta[i] / p.alpha[i]
        );
    }
    let _ = writeln!(r, "# RMS residual = {:.6}", fit.rms);
    let _ = writeln!(r, "# f(0) = {:.6}", p.f(0.0));
    let _ = writeln!(
        r,
        "# {} Levenberg-Marquardt iterations, {}",
        fit.iterations,
        if fit.converged { "converged" } else { "NOT converged (best parameters found)" }
    );
    let toml = profile_toml(&fit, &opts.input.display().to_string(), t.len());
    if let Some(out) = &opts.out {
        std::fs::write(out, &toml).map_err(|e| runtime(format!("cannot write `{}`: {e}", out.display())))?;
    }
    if let Some(pp) = &opts.plot {
        let fig = fit_figure(&t, &y, &fit);
        let res = if plot_kind(pp)? { write_png(&fig, pp) } else { write_svg(&fig, pp) };
        res.map_err(rt)?;
    }
    Ok(FitReport { fit, report: r, toml })
}

/// `true` for `.png`, `false` for `.svg`; other names are a usage error.
fn plot_kind(p: &Path) -> Result<bool, CmdError> {
    match p.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("svg") => Ok(false),
        Some("png") => Ok(true),
        _ => Err(usage(format!("--plot `{}`: the file name must end in .svg or .png", p.display()))),
    }
}

/// Paper Fig. 3: the data, the fitted curve and the residual.
pub fn fit_figure<'a>(t: &'a [f64], y: &'a [f64], fit: &ThrustFit) -> Figure<'a> {
    let (t0, t1) = (t[0], t[t.len() - 1]);
    let n = 600;
    let tf: Vec<f64> = (0..=n).map(|i| t0 + (t1 - t0) * i as f64 / n as f64).collect();
    let yf: Vec<f64> = tf.iter().map(|&x| fit.profile.f(x)).collect();
    let res: Vec<f64> = t.iter().zip(y).map(|(&x, &v)| v - fit.profile.f(x)).collect();
    let fitted = Series { label: format!("fit, RMS {:.4}", fit.rms), x: tf.into(), y: yf.into(), markers: false };
    Figure::new("Thrust aftereffect: data and fitted profile", axis_label("time", "s"))
        .panel(Panel::new(axis_label("normalised thrust", "")).with(Series::points("data", t, y)).with(fitted))
        .panel(Panel::new(axis_label("residual (data - fit)", "")).with(Series::with_y("residual", t, res)))
}

//! The paper's figures (Li et al. 2025, Figs. 6-16; issue 5) built from recorded runs: each
//! function takes [`Table`]s with the interface columns and returns a [`Figure`] to write with
//! [`super::plot::write_svg`] / [`super::plot::write_png`]. Forces are plotted in kN. Contact
//! forces are shown raw (as sampled) and as the leg load (centred window average from the
//! impulse, vehicle.md section 11), because the raw first-contact spikes dwarf the load the leg
//! carries.
use super::plot::{axis_label, Figure, Panel, Series};
use super::summary::leg_load_series;
use super::{resample, CliError, Table};

/// A vertical quantity of the cabin CoM (Figs. 6-8).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Vertical {
    /// `body.z`, m.
    Displacement,
    /// `body.vz`, m/s.
    Velocity,
    /// `body.az`, m/s^2.
    Acceleration,
}

impl Vertical {
    fn column(self) -> (&'static str, &'static str, &'static str) {
        match self {
            Vertical::Displacement => ("body.z", "vertical displacement", "m"),
            Vertical::Velocity => ("body.vz", "vertical velocity", "m/s"),
            Vertical::Acceleration => ("body.az", "vertical acceleration", "m/s^2"),
        }
    }
}

/// A lateral quantity of the cabin CoM (Figs. 11-12).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lateral {
    /// `body.x`, `body.y`, m.
    Displacement,
    /// `body.vx`, `body.vy`, m/s.
    Velocity,
}

fn check_runs(runs: &[(&str, &Table)], what: &str) -> Result<(), CliError> {
    if runs.is_empty() {
        return Err(CliError::bad(what, "no run to plot"));
    }
    Ok(())
}

fn check_leg(leg: usize) -> Result<(), CliError> {
    if !(1..=4).contains(&leg) {
        return Err(CliError::bad("leg", format!("must be 1..=4, got {leg}")));
    }
    Ok(())
}

/// Figs. 6-8: a vertical quantity of the rigid and the flexible run, and their difference
/// (flexible - rigid, the rigid run interpolated at the flexible run's times).
pub fn rigid_vs_flexible<'a>(rigid: (&str, &'a Table), flexible: (&str, &'a Table), q: Vertical) -> Result<Figure<'a>, CliError> {
    let (col, name, unit) = q.column();
    let (tr, yr) = (rigid.1.time()?, rigid.1.column(col)?);
    let (tf, yf) = (flexible.1.time()?, flexible.1.column(col)?);
    let yr_at_f = resample(tr, yr, tf)?;
    let diff: Vec<f64> = yf.iter().zip(&yr_at_f).map(|(a, b)| a - b).collect();
    let cap = |s: &str| {
        let mut c = s.chars();
        c.next().map_or_else(String::new, |f| f.to_uppercase().collect::<String>() + c.as_str())
    };
    Ok(Figure::new(format!("{}: rigid vs flexible", cap(name)), axis_label("time", "s"))
        .panel(Panel::new(axis_label(name, unit)).with(Series::new(rigid.0, tr, yr)).with(Series::new(flexible.0, tf, yf)))
        .panel(Panel::new(axis_label("difference", unit)).with(Series::with_y(format!("{} - {}", flexible.0, rigid.0), tf, diff))))
}

/// The low-pass of Fig. 9, Hz: the mode study compares `body.az` below the structural ringing of
/// the kHz constraint modes (docs/reproduction.md, row 2).
pub const MODE_STUDY_LOWPASS_HZ: f64 = 100.0;

/// `a` sampled at `t` low-passed at [`MODE_STUDY_LOWPASS_HZ`] (zero-phase Butterworth, order 4,
/// `touchdown_core::signal`), on the grid's first interval (the outputs' fixed interval); `None`
/// when the interval is too coarse for the filter (`>= 1 / (2 fc)`).
fn mode_study_lowpass(t: &[f64], a: &[f64]) -> Option<Vec<f64>> {
    let dt = if t.len() >= 2 { t[1] - t[0] } else { 0.0 };
    (dt > 0.0 && MODE_STUDY_LOWPASS_HZ * dt < 0.5).then(|| touchdown_core::signal::lowpass_zero_phase(a, dt, MODE_STUDY_LOWPASS_HZ, 4))
}

/// Fig. 9: vertical acceleration of runs with different mode counts, low-passed at
/// [`MODE_STUDY_LOWPASS_HZ`], and each run's difference from `runs[reference]` (interpolated at
/// that run's times).
pub fn mode_study<'a>(runs: &[(&str, &'a Table)], reference: usize) -> Result<Figure<'a>, CliError> {
    check_runs(runs, "mode study")?;
    let Some(&(ref_label, ref_table)) = runs.get(reference) else {
        return Err(CliError::bad("mode study", format!("reference run {reference} out of range")));
    };
    let t_ref = ref_table.time()?;
    // every run low-passed, or (outputs too coarse for the filter) none, said in the labels
    let mut filtered = Vec::with_capacity(runs.len());
    for (_, tab) in runs {
        filtered.push(mode_study_lowpass(tab.time()?, tab.column("body.az")?));
    }
    let all = filtered.iter().all(Option::is_some);
    let lp = if all { format!("{MODE_STUDY_LOWPASS_HZ} Hz low-pass") } else { "raw (outputs too coarse for the low-pass)".to_string() };
    let pick = |i: usize, raw: &[f64]| if all { filtered[i].clone().expect("all filtered") } else { raw.to_vec() };
    let a_ref = pick(reference, ref_table.column("body.az")?);
    let mut top = Panel::new(axis_label(&format!("vertical acc., {lp}"), "m/s^2"));
    let mut bottom = Panel::new(axis_label(&format!("difference from {ref_label}"), "m/s^2"));
    for (i, (label, tab)) in runs.iter().enumerate() {
        let t = tab.time()?;
        let a = pick(i, tab.column("body.az")?);
        if i != reference {
            let r = resample(t_ref, &a_ref, t)?;
            let e = a.iter().zip(&r).map(|(x, y)| x - y).collect();
            bottom = bottom.with(Series::with_y(format!("{label} - {ref_label}"), t, e));
        }
        top = top.with(Series::with_y(label.to_string(), t, a));
    }
    Ok(Figure::new("Vertical acceleration and mode truncation", axis_label("time", "s")).panel(top).panel(bottom))
}

/// Fig. 10: contact force (raw and as the leg load over `window` s) and spring force of `leg` for
/// several runs (e.g. 1.8 vs 2.45 m/s), optionally over `x_range` only.
pub fn speed_comparison<'a>(runs: &[(&str, &'a Table)], leg: usize, window: f64, x_range: Option<(f64, f64)>) -> Result<Figure<'a>, CliError> {
    check_runs(runs, "speed comparison")?;
    check_leg(leg)?;
    let mut raw = Panel::new(axis_label(&format!("leg {leg} contact force, raw"), "kN"));
    let mut load = Panel::new(axis_label(&format!("leg {leg} load, {} ms avg.", window * 1e3), "kN"));
    let mut spring = Panel::new(axis_label(&format!("leg {leg} spring force"), "kN"));
    for (label, tab) in runs {
        let t = tab.time()?;
        raw = raw.with(Series::scaled(*label, t, tab.column(&format!("leg[{leg}].Fn"))?, 1e-3));
        let ll = leg_load_series(t, tab.column(&format!("leg[{leg}].impulse"))?, window)?;
        load = load.with(Series::scaled(*label, t, &ll, 1e-3));
        spring = spring.with(Series::scaled(*label, t, tab.column(&format!("leg[{leg}].springForce"))?, 1e-3));
    }
    let mut f = Figure::new(format!("Leg {leg}: contact and spring forces"), axis_label("time", "s")).panel(raw).panel(load).panel(spring);
    f.x_range = x_range;
    Ok(f)
}

/// Figs. 11-12: lateral displacement or velocity (x and y components) of several runs.
pub fn lateral<'a>(runs: &[(&str, &'a Table)], q: Lateral) -> Result<Figure<'a>, CliError> {
    check_runs(runs, "lateral motion")?;
    let (cx, cy, name, unit) = match q {
        Lateral::Displacement => ("body.x", "body.y", "displacement", "m"),
        Lateral::Velocity => ("body.vx", "body.vy", "velocity", "m/s"),
    };
    let mut px = Panel::new(axis_label(&format!("lateral {name} x"), unit));
    let mut py = Panel::new(axis_label(&format!("lateral {name} y"), unit));
    for (label, tab) in runs {
        let t = tab.time()?;
        px = px.with(Series::new(*label, t, tab.column(cx)?));
        py = py.with(Series::new(*label, t, tab.column(cy)?));
    }
    Ok(Figure::new(format!("Lateral {name} of the cabin CoM"), axis_label("time", "s")).panel(px).panel(py))
}

/// Figs. 13, 15, 16: the contact force of each leg, raw and as the leg load over `window` s,
/// optionally over `x_range` only (the paper's 0-0.3 s detail).
pub fn leg_contact_forces<'a>(run: (&str, &'a Table), window: f64, x_range: Option<(f64, f64)>) -> Result<Figure<'a>, CliError> {
    let (label, tab) = run;
    let t = tab.time()?;
    let mut raw = Panel::new(axis_label("contact force, raw", "kN"));
    let mut load = Panel::new(axis_label(&format!("leg load, {} ms avg.", window * 1e3), "kN"));
    for k in 1..=4 {
        raw = raw.with(Series::scaled(format!("leg {k}"), t, tab.column(&format!("leg[{k}].Fn"))?, 1e-3));
        let ll = leg_load_series(t, tab.column(&format!("leg[{k}].impulse"))?, window)?;
        load = load.with(Series::scaled(format!("leg {k}"), t, &ll, 1e-3));
    }
    let mut f = Figure::new(format!("{label}: contact forces per leg"), axis_label("time", "s")).panel(raw).panel(load);
    f.x_range = x_range;
    Ok(f)
}

/// Fig. 14: the forces in one leg: contact force (raw and leg load over `window` s), spring
/// force, and the joint reactions (main strut at B, auxiliary struts at A+/A-, footpad at C).
pub fn leg_forces<'a>(run: (&str, &'a Table), leg: usize, window: f64, x_range: Option<(f64, f64)>) -> Result<Figure<'a>, CliError> {
    check_leg(leg)?;
    let (label, tab) = run;
    let t = tab.time()?;
    let c = |s: &str| tab.column(&format!("leg[{leg}].{s}"));
    let ll = leg_load_series(t, c("impulse")?, window)?;
    let raw = Panel::new(axis_label("contact force, raw", "kN")).with(Series::scaled("contact force, raw", t, c("Fn")?, 1e-3));
    let forces = Panel::new(axis_label("force", "kN")).with(Series::scaled(format!("leg load, {} ms avg.", window * 1e3), t, &ll, 1e-3)).with(Series::scaled(
        "spring force",
        t,
        c("springForce")?,
        1e-3,
    ));
    let joints = Panel::new(axis_label("joint reaction", "kN"))
        .with(Series::scaled("main strut joint (B)", t, c("mainJointForce")?, 1e-3))
        .with(Series::scaled("auxiliary strut joints (A+, A-)", t, c("auxJointForce")?, 1e-3))
        .with(Series::scaled("footpad joint (C)", t, c("footJointForce")?, 1e-3));
    let mut f = Figure::new(format!("{label}: forces in leg {leg}"), axis_label("time", "s")).panel(raw).panel(forces).panel(joints);
    f.x_range = x_range;
    Ok(f)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::render_svg;
    use crate::Recorder;
    use touchdown_sim::Outputs;

    fn run(v0: f64, dt: f64, wobble: f64) -> Table {
        let t = crate::output_times(1.0, dt).unwrap();
        let mut r = Recorder::with_capacity(t.len());
        for &x in &t {
            let mut o = Outputs { time: x, ..Default::default() };
            o.body_pos = [-0.5 * x, 0.01 * x, 5.0 - v0 * x + 0.5 * x * x];
            o.body_vel = [-0.5, 0.01, -v0 + x];
            o.body_acc = [0.0, 0.0, 1.0 + wobble * (80.0 * x).sin()];
            for k in 0..4 {
                let l = &mut o.legs[k];
                l.fn_ = 1e4 * (k + 1) as f64 * v0;
                l.impulse = l.fn_ * x;
                l.spring_force = 0.8 * l.fn_;
                l.main_joint_force = 0.9 * l.fn_;
                l.aux_joint_force = 0.5 * l.fn_;
                l.foot_joint_force = 0.95 * l.fn_;
            }
            r.record(&o);
        }
        r.into_table()
    }

    #[test]
    fn every_figure_renders_with_its_labels() {
        let rigid = run(1.8, 1e-3, 0.0);
        let flex = run(1.8, 5e-4, 0.3);
        let fast = run(2.45, 1e-3, 0.3);
        let f = rigid_vs_flexible(("rigid", &rigid), ("N = 5", &flex), Vertical::Acceleration).unwrap();
        let svg = render_svg(&f).unwrap();
        assert!(svg.contains("vertical acceleration (m/s^2)") && svg.contains("N = 5 - rigid"));
        // the difference is the wobble: 0.3 sin(80 t), resampled across grids
        let d = &f.panels[1].series[0].y;
        assert!(d.iter().all(|v| v.abs() <= 0.3 + 1e-6) && d.iter().any(|v| v.abs() > 0.29));
        let f = mode_study(&[("N = 0", &rigid), ("N = 5", &flex)], 1).unwrap();
        assert_eq!(f.panels[1].series.len(), 1);
        assert!(render_svg(&f).unwrap().contains("difference from N = 5 (m/s^2)"));
        assert!(render_svg(&f).unwrap().contains("vertical acc., 100 Hz low-pass (m/s^2)"));
        let f = speed_comparison(&[("1.8 m/s", &rigid), ("2.45 m/s", &fast)], 1, 5e-3, Some((0.0, 0.5))).unwrap();
        let svg = render_svg(&f).unwrap();
        assert!(svg.contains("leg 1 spring force (kN)") && svg.contains("2.45 m/s"));
        // the 5 ms leg load of a constant force is that force, in kN
        let ll = &f.panels[1].series[1].y;
        assert!((ll[500] - 24.5).abs() < 1e-9, "{}", ll[500]);
        let svg = render_svg(&lateral(&[("case 4", &rigid), ("case 5", &fast)], Lateral::Velocity).unwrap()).unwrap();
        assert!(svg.contains("lateral velocity x (m/s)"));
        let svg = render_svg(&leg_contact_forces(("case 4", &rigid), 5e-3, Some((0.0, 0.3))).unwrap()).unwrap();
        assert!(svg.contains("leg 4") && svg.contains("leg load, 5 ms avg. (kN)"));
        let svg = render_svg(&leg_forces(("case 4", &rigid), 1, 5e-3, None).unwrap()).unwrap();
        assert!(svg.contains("auxiliary strut joints (A+, A-)"));
    }

    #[test]
    fn bad_requests_are_errors() {
        let r = run(1.8, 1e-2, 0.0);
        assert!(leg_forces(("x", &r), 5, 5e-3, None).is_err());
        assert!(mode_study(&[("a", &r)], 3).is_err());
        assert!(lateral(&[], Lateral::Displacement).is_err());
        let empty = Table::new(&[("time", "s")], 0).unwrap();
        let e = leg_contact_forces(("x", &empty), 5e-3, None).unwrap_err();
        assert!(e.to_string().contains("leg[1].Fn"), "{e}");
    }
}

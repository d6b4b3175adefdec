//! The envelope's figures (SVG and PNG): outcome maps over two varied parameters with the
//! stability boundary and stability-margin contours, histograms of the key metrics, and the
//! ranking of the parameters by their effect on failure.
//!
//! Contours are drawn by marching squares on a grid of nodes: the design's own grid when the two
//! parameters take few distinct values and every pair occurs (values at a node are averaged over
//! the other varied parameters), else a 24 x 24 grid of bins over the data's range (bins without
//! a landing leave a hole). The stability boundary is the 0.5 contour of the stable share; for a
//! boundary plan it is the bisection's result, point by point.
use std::path::Path;

use plotters::prelude::*;

use super::report::{Summary, KEY_METRICS};
use super::table::Landing;
use super::{Kind, Outcome, Study};
use crate::CliError;

const W: u32 = 900;
const H: u32 = 700;

fn colour(o: Outcome) -> RGBColor {
    match o {
        Outcome::Stable => RGBColor(44, 160, 44),
        Outcome::TippedOver => RGBColor(214, 39, 40),
        Outcome::Bottomed => RGBColor(255, 127, 14),
        Outcome::LegOverload => RGBColor(148, 103, 189),
        Outcome::ExcessiveSlide => RGBColor(23, 190, 207),
        Outcome::SolverFailure => RGBColor(0, 0, 0),
    }
}

fn perr(what: &str) -> impl Fn(String) -> String + '_ {
    move |e| format!("figure {what}: {e}")
}

/// A scalar field on a rectangular grid of nodes (NaN: no data).
struct Field {
    x: Vec<f64>,
    y: Vec<f64>,
    /// v[i][j] at (x[i], y[j]).
    v: Vec<Vec<f64>>,
}

/// Nodes for the points `(x, y)`: the distinct values when they form a full grid of at most 60 x
/// 60, else 24 x 24 bin centres. Returns the node coordinates and each point's node.
fn nodes(px: &[f64], py: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<(usize, usize)>) {
    let distinct = |v: &[f64]| {
        let mut d = v.to_vec();
        d.sort_by(f64::total_cmp);
        d.dedup();
        d
    };
    let (dx, dy) = (distinct(px), distinct(py));
    if dx.len() <= 60 && dy.len() <= 60 && dx.len() >= 2 && dy.len() >= 2 {
        let at: Vec<(usize, usize)> = px.iter().zip(py).map(|(x, y)| (dx.partition_point(|v| v < x), dy.partition_point(|v| v < y))).collect();
        let mut seen = vec![vec![false; dy.len()]; dx.len()];
        for &(i, j) in &at {
            seen[i][j] = true;
        }
        if seen.iter().flatten().all(|&s| s) {
            return (dx, dy, at);
        }
    }
    let n = 24;
    let range = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if hi > lo {
            (lo, hi)
        } else {
            (lo - 0.5, lo + 0.5)
        }
    };
    let ((x0, x1), (y0, y1)) = (range(px), range(py));
    let bin = |v: f64, a: f64, b: f64| (((v - a) / (b - a) * n as f64).floor() as usize).min(n - 1);
    let cx: Vec<f64> = (0..n).map(|i| x0 + (x1 - x0) * (i as f64 + 0.5) / n as f64).collect();
    let cy: Vec<f64> = (0..n).map(|j| y0 + (y1 - y0) * (j as f64 + 0.5) / n as f64).collect();
    let at = px.iter().zip(py).map(|(&x, &y)| (bin(x, x0, x1), bin(y, y0, y1))).collect();
    (cx, cy, at)
}

/// The mean of `val` per node (NaN values skipped).
fn field(nx: &[f64], ny: &[f64], at: &[(usize, usize)], val: &[f64]) -> Field {
    let mut sum = vec![vec![0.0; ny.len()]; nx.len()];
    let mut cnt = vec![vec![0usize; ny.len()]; nx.len()];
    for (&(i, j), &v) in at.iter().zip(val) {
        if v.is_finite() {
            sum[i][j] += v;
            cnt[i][j] += 1;
        }
    }
    let v = sum.iter().zip(&cnt).map(|(s, c)| s.iter().zip(c).map(|(s, &c)| if c > 0 { s / c as f64 } else { f64::NAN }).collect()).collect();
    Field { x: nx.to_vec(), y: ny.to_vec(), v }
}

/// Segments of the `level` contour of `f` (marching squares, linear interpolation on the cell
/// edges, saddles resolved by the cell's mean).
fn contour(f: &Field, level: f64) -> Vec<[(f64, f64); 2]> {
    let mut segs = Vec::new();
    for i in 0..f.x.len().saturating_sub(1) {
        for j in 0..f.y.len().saturating_sub(1) {
            // corners counter-clockwise from (i, j)
            let c = [
                (f.x[i], f.y[j], f.v[i][j]),
                (f.x[i + 1], f.y[j], f.v[i + 1][j]),
                (f.x[i + 1], f.y[j + 1], f.v[i + 1][j + 1]),
                (f.x[i], f.y[j + 1], f.v[i][j + 1]),
            ];
            if c.iter().any(|p| !p.2.is_finite()) {
                continue;
            }
            let above: Vec<bool> = c.iter().map(|p| p.2 >= level).collect();
            let cross = |a: usize, b: usize| {
                let (pa, pb) = (c[a], c[b]);
                let t = (level - pa.2) / (pb.2 - pa.2);
                (pa.0 + t * (pb.0 - pa.0), pa.1 + t * (pb.1 - pa.1))
            };
            let edges: Vec<(usize, usize)> = (0..4).map(|e| (e, (e + 1) % 4)).filter(|&(a, b)| above[a] != above[b]).collect();
            match edges.len() {
                2 => segs.push([cross(edges[0].0, edges[0].1), cross(edges[1].0, edges[1].1)]),
                4 => {
                    let mean = c.iter().map(|p| p.2).sum::<f64>() / 4.0;
                    // the corners above the level are joined through the centre when the mean is
                    // above it too
                    let pts: Vec<(f64, f64)> = edges.iter().map(|&(a, b)| cross(a, b)).collect();
                    if (mean >= level) == above[0] {
                        segs.push([pts[0], pts[1]]);
                        segs.push([pts[2], pts[3]]);
                    } else {
                        segs.push([pts[3], pts[0]]);
                        segs.push([pts[1], pts[2]]);
                    }
                }
                _ => {}
            }
        }
    }
    segs
}

fn pad((lo, hi): (f64, f64)) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let d = if hi > lo { 0.04 * (hi - lo) } else { 0.5_f64.max(0.1 * lo.abs()) };
    (lo - d, hi + d)
}

fn extent(v: impl Iterator<Item = f64>) -> (f64, f64) {
    v.filter(|x| x.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)))
}

/// One outcome map on a drawing area.
fn draw_map<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    study: &Study,
    s: &Summary,
    ls: &[Landing],
    kx: usize,
    ky: usize,
) -> Result<(), String> {
    let names = &s.variables;
    let px: Vec<f64> = ls.iter().map(|l| l.values[kx]).collect();
    let py: Vec<f64> = ls.iter().map(|l| l.values[ky]).collect();
    let (xr, yr) = (pad(extent(px.iter().copied())), pad(extent(py.iter().copied())));
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let title = format!("Outcomes over {} and {} ({} landings)", names[kx], names[ky], ls.len());
    let mut ch = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(70)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(|e| e.to_string())?;
    ch.configure_mesh().x_desc(names[kx].as_str()).y_desc(names[ky].as_str()).label_style(("sans-serif", 15)).draw().map_err(|e| e.to_string())?;
    let r = if ls.len() > 2000 {
        2
    } else if ls.len() > 300 {
        3
    } else {
        5
    };
    for o in Outcome::ALL {
        let pts: Vec<(f64, f64)> = ls.iter().filter(|l| l.outcome == o).map(|l| (l.values[kx], l.values[ky])).collect();
        if pts.is_empty() {
            continue;
        }
        let c = colour(o);
        ch.draw_series(pts.iter().map(|&p| Circle::new(p, r, c.filled())))
            .map_err(|e| e.to_string())?
            .label(format!("{} ({})", o.name(), pts.len()))
            .legend(move |(x, y)| Circle::new((x + 8, y), 5, c.filled()));
    }
    let boundary_axis = study.c.kind == Kind::Boundary && ky == names.len() - 1 && names.len() == 2;
    if boundary_axis {
        let mut line: Vec<(f64, f64)> = s.boundary.iter().filter(|b| b.bracketed).map(|b| (b.others[0], b.value())).collect();
        line.sort_by(|a, b| a.0.total_cmp(&b.0));
        ch.draw_series(LineSeries::new(line.clone(), BLACK.stroke_width(3)))
            .map_err(|e| e.to_string())?
            .label("stability boundary (bisection)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK.stroke_width(3)));
        ch.draw_series(line.iter().map(|&p| Cross::new(p, 5, BLACK.stroke_width(2)))).map_err(|e| e.to_string())?;
    } else {
        let (nx, ny, at) = nodes(&px, &py);
        let stable: Vec<f64> = ls.iter().map(|l| if l.outcome == Outcome::Stable { 1.0 } else { 0.0 }).collect();
        let margin: Vec<f64> = ls.iter().map(|l| l.get("min_margin")).collect();
        let fs = field(&nx, &ny, &at, &stable);
        let segs = contour(&fs, 0.5);
        if !segs.is_empty() {
            ch.draw_series(segs.iter().map(|s| PathElement::new(s.to_vec(), BLACK.stroke_width(3))))
                .map_err(|e| e.to_string())?
                .label("stability boundary (50 % stable)")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK.stroke_width(3)));
        }
        let fm = field(&nx, &ny, &at, &margin);
        let levels: Vec<f64> = if study.c.plan.plots.margin_levels.is_empty() {
            let (lo, hi) = extent(margin.iter().copied());
            if lo.is_finite() {
                let (a, b) = ((lo / 0.5).ceil() as i64, (hi / 0.5).floor() as i64);
                (a..=b).map(|k| k as f64 * 0.5).collect()
            } else {
                Vec::new()
            }
        } else {
            study.c.plan.plots.margin_levels.clone()
        };
        let grey = RGBColor(90, 90, 160);
        let mut first = true;
        for lv in levels {
            let segs = contour(&fm, lv);
            if segs.is_empty() {
                continue;
            }
            let style = if lv == 0.0 { grey.stroke_width(2) } else { grey.stroke_width(1) };
            let s = ch.draw_series(segs.iter().map(move |s| PathElement::new(s.to_vec(), style))).map_err(|e| e.to_string())?;
            if first {
                s.label("min stability margin contours (m)").legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], grey.stroke_width(1)));
                first = false;
            }
            // label the contour at its first segment's midpoint
            let m = segs[segs.len() / 2];
            let at = (0.5 * (m[0].0 + m[1].0), 0.5 * (m[0].1 + m[1].1));
            ch.draw_series(std::iter::once(Text::new(format!("{lv}"), at, ("sans-serif", 13).into_font().color(&grey)))).map_err(|e| e.to_string())?;
        }
    }
    ch.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

fn draw_histograms<DB: DrawingBackend>(root: &DrawingArea<DB, plotters::coord::Shift>, ls: &[Landing]) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (title, body) = root.split_vertically(40);
    title.titled(&format!("Key metrics over {} landings", ls.len()), ("sans-serif", 22)).map_err(|e| e.to_string())?;
    let areas = body.split_evenly((2, 3));
    for (area, (m, label)) in areas.iter().zip(KEY_METRICS.iter()) {
        let v: Vec<f64> = ls.iter().map(|l| l.get(m)).filter(|x| x.is_finite()).collect();
        let (lo, hi) = extent(v.iter().copied());
        let (lo, hi) = if lo.is_finite() && hi > lo {
            (lo, hi)
        } else if lo.is_finite() {
            (lo - 0.5, lo + 0.5)
        } else {
            (0.0, 1.0)
        };
        let bins = 30usize;
        let mut counts = vec![0u32; bins];
        for x in &v {
            counts[(((x - lo) / (hi - lo) * bins as f64).floor() as usize).min(bins - 1)] += 1;
        }
        let top = counts.iter().copied().max().unwrap_or(1).max(1);
        let mut ch = ChartBuilder::on(area)
            .margin(8)
            .x_label_area_size(40)
            .y_label_area_size(45)
            .build_cartesian_2d(lo..hi, 0u32..(top + top / 10 + 1))
            .map_err(|e| e.to_string())?;
        let short = |v: &f64| if v.abs() >= 1e4 { format!("{:.0}k", v / 1e3) } else { format!("{v:.3}") };
        ch.configure_mesh()
            .x_desc(*label)
            .y_desc("landings")
            .x_labels(5)
            .x_label_formatter(&short)
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(|e| e.to_string())?;
        let wbin = (hi - lo) / bins as f64;
        ch.draw_series(counts.iter().enumerate().map(|(i, &c)| {
            let x0 = lo + wbin * i as f64;
            Rectangle::new([(x0, 0), (x0 + wbin, c)], RGBColor(31, 119, 180).filled())
        }))
        .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

fn draw_ranking<DB: DrawingBackend>(root: &DrawingArea<DB, plotters::coord::Shift>, s: &Summary) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let n = s.ranking.len().max(1);
    let mut ch = ChartBuilder::on(root)
        .caption("Parameters ranked by their effect on failure", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(220)
        .build_cartesian_2d(0.0..1.05f64, 0.0..n as f64)
        .map_err(|e| e.to_string())?;
    let labels: Vec<String> = s.ranking.iter().map(|e| e.name.clone()).collect();
    ch.configure_mesh()
        .x_desc("bar: failure-rate spread over the parameter's groups; line: |Spearman rho| with the min margin")
        .y_labels(2 * n + 1)
        .y_label_formatter(&|v| {
            let k = (v - 0.5).round();
            if (v - 0.5 - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < n {
                labels.get(n - 1 - k as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .disable_y_mesh()
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| e.to_string())?;
    for (k, e) in s.ranking.iter().enumerate() {
        let row = (n - 1 - k) as f64;
        ch.draw_series(std::iter::once(Rectangle::new([(0.0, row + 0.2), (e.spread, row + 0.8)], RGBColor(214, 39, 40).mix(0.8).filled())))
            .map_err(|e| e.to_string())?;
        if e.rho_margin.is_finite() {
            ch.draw_series(std::iter::once(PathElement::new(vec![(0.0, row + 0.5), (e.rho_margin.abs(), row + 0.5)], BLACK.stroke_width(4))))
                .map_err(|e| e.to_string())?;
        }
    }
    root.present().map_err(|e| e.to_string())
}

/// A figure drawn on an SVG / a PNG backend's drawing area.
type DrawSvg<'a> = &'a dyn for<'b> Fn(&DrawingArea<SVGBackend<'b>, plotters::coord::Shift>) -> Result<(), String>;
type DrawPng<'a> = &'a dyn for<'b> Fn(&DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>) -> Result<(), String>;

fn both(dir: &Path, stem: &str, size: (u32, u32), draw: DrawSvg<'_>, draw_png: DrawPng<'_>) -> Result<Vec<String>, String> {
    let svg = dir.join(format!("{stem}.svg"));
    let png = dir.join(format!("{stem}.png"));
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        draw(&root).map_err(perr(stem))?;
    }
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        draw_png(&root).map_err(perr(stem))?;
    }
    Ok(vec![svg.display().to_string(), png.display().to_string()])
}

/// Draw every figure the table allows; returns the files written.
pub fn draw_all(study: &Study, s: &Summary, ls: &[Landing], dir: &Path) -> Result<Vec<String>, CliError> {
    crate::plot::register_fonts()?;
    let rt = |e: String| CliError::Plot { what: "envelope".into(), reason: e };
    let mut files = Vec::new();
    if ls.is_empty() {
        return Ok(files);
    }
    let names = &s.variables;
    let mut maps: Vec<(usize, usize)> =
        study.c.plan.plots.maps.iter().filter_map(|[a, b]| Some((names.iter().position(|n| n == a)?, names.iter().position(|n| n == b)?))).collect();
    if maps.is_empty() && names.len() >= 2 {
        maps.push(if study.c.kind == Kind::Boundary { (0, names.len() - 1) } else { (0, 1) });
    }
    for (kx, ky) in maps {
        let stem = format!("map_{}__{}", names[kx].replace(['[', ']', '.'], "_"), names[ky].replace(['[', ']', '.'], "_"));
        files.extend(both(dir, &stem, (W, H), &|r| draw_map(r, study, s, ls, kx, ky), &|r| draw_map(r, study, s, ls, kx, ky)).map_err(rt)?);
    }
    files.extend(both(dir, "histograms", (1200, 760), &|r| draw_histograms(r, ls), &|r| draw_histograms(r, ls)).map_err(rt)?);
    if !s.ranking.is_empty() {
        let h = 160 + 50 * s.ranking.len() as u32;
        files.extend(both(dir, "ranking", (W, h), &|r| draw_ranking(r, s), &|r| draw_ranking(r, s)).map_err(rt)?);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contour_of_a_plane_is_a_straight_line() {
        // f = x + y on a 5 x 5 grid: the 2.0 contour is the line x + y = 2.
        let x: Vec<f64> = (0..5).map(|i| i as f64 * 0.5).collect();
        let v = x.iter().map(|a| x.iter().map(|b| a + b).collect()).collect();
        let f = Field { x: x.clone(), y: x, v };
        let segs = contour(&f, 2.0);
        assert!(!segs.is_empty());
        for s in &segs {
            for p in s {
                assert!((p.0 + p.1 - 2.0).abs() < 1e-12, "{p:?}");
            }
        }
    }

    #[test]
    fn nodes_use_the_design_grid_when_complete() {
        let px = [0.0, 0.0, 1.0, 1.0, 2.0, 2.0];
        let py = [5.0, 6.0, 5.0, 6.0, 5.0, 6.0];
        let (nx, ny, at) = nodes(&px, &py);
        assert_eq!(nx, vec![0.0, 1.0, 2.0]);
        assert_eq!(ny, vec![5.0, 6.0]);
        assert_eq!(at[3], (1, 1));
        // incomplete: bins
        let (nx, _, _) = nodes(&px[..5], &py[..5]);
        assert_eq!(nx.len(), 24);
    }
}

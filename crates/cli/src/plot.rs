//! Line plots of time series as SVG and PNG (plotters), for the `run` and `cases` commands.
//!
//! A [`Figure`] is one or more [`Panel`]s stacked vertically over a common x axis; each panel has
//! its own y axis label (with unit), any number of [`Series`] and a legend. An optional x range
//! shows a detail (e.g. 0-0.3 s): the lines are clipped exactly at the range's edges. Long series are
//! thinned for drawing with a min/max envelope per pixel column, which keeps every spike visible.
//!
//! Text is laid out with the DejaVu Sans font that the `dejavu` crate embeds (registered with
//! plotters' font table under `sans-serif` at each render), so PNGs need no system fonts; SVGs name
//! the family `sans-serif` and are rendered with the viewer's font.
use super::CliError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::borrow::Cow;
use std::path::Path;

/// One line: x and y values of equal length (non-finite values break the line) and a legend label.
#[derive(Clone, Debug)]
pub struct Series<'a> {
    /// Legend label.
    pub label: String,
    /// Abscissae (usually time, s).
    pub x: Cow<'a, [f64]>,
    /// Ordinates, in the panel's unit.
    pub y: Cow<'a, [f64]>,
    /// Draw a marker at each point instead of a line (e.g. measured data under a fitted curve).
    pub markers: bool,
}

impl<'a> Series<'a> {
    /// A series borrowing its data.
    pub fn new(label: impl Into<String>, x: &'a [f64], y: &'a [f64]) -> Series<'a> {
        Series { label: label.into(), x: Cow::Borrowed(x), y: Cow::Borrowed(y), markers: false }
    }
    /// A series drawn as markers (one small circle per point), borrowing its data.
    pub fn points(label: impl Into<String>, x: &'a [f64], y: &'a [f64]) -> Series<'a> {
        Series { markers: true, ..Series::new(label, x, y) }
    }
    /// A series whose y values are computed (e.g. scaled to kN, or a difference of two runs).
    pub fn with_y(label: impl Into<String>, x: &'a [f64], y: Vec<f64>) -> Series<'a> {
        Series { label: label.into(), x: Cow::Borrowed(x), y: Cow::Owned(y), markers: false }
    }
    /// A series with `y` multiplied by `factor` (e.g. `1e-3` for N -> kN).
    pub fn scaled(label: impl Into<String>, x: &'a [f64], y: &[f64], factor: f64) -> Series<'a> {
        Series::with_y(label, x, y.iter().map(|v| v * factor).collect())
    }
}

/// Where a panel's legend goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Legend {
    /// The inside corner that hides the fewest drawn points; when every corner would hide some,
    /// the upper right one, with the y range extended upwards to make room for it (auto y range
    /// only).
    #[default]
    Auto,
    /// Inside the plot, upper right corner.
    UpperRight,
    /// Inside the plot, upper left corner.
    UpperLeft,
    /// Inside the plot, lower right corner.
    LowerRight,
    /// Inside the plot, lower left corner.
    LowerLeft,
    /// No legend.
    Hidden,
}

/// One plot area of a figure.
#[derive(Clone, Debug, Default)]
pub struct Panel<'a> {
    /// Optional caption above the panel.
    pub title: Option<String>,
    /// y axis label with its unit, e.g. `vertical acceleration (m/s^2)` (see [`axis_label`]).
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series<'a>>,
    /// Fixed y range `(min, max)`; `None` = fit the data visible in the x range (5 % margin).
    pub y_range: Option<(f64, f64)>,
    /// Legend placement.
    pub legend: Legend,
}

impl<'a> Panel<'a> {
    /// A panel with a y axis label and no series yet.
    pub fn new(y_label: impl Into<String>) -> Panel<'a> {
        Panel { y_label: y_label.into(), ..Default::default() }
    }
    /// Add a series.
    pub fn with(mut self, s: Series<'a>) -> Panel<'a> {
        self.series.push(s);
        self
    }
    /// Set the caption.
    pub fn titled(mut self, t: impl Into<String>) -> Panel<'a> {
        self.title = Some(t.into());
        self
    }
    /// Set the legend placement.
    pub fn legend(mut self, l: Legend) -> Panel<'a> {
        self.legend = l;
        self
    }
    /// Fix the y range.
    pub fn y_range(mut self, lo: f64, hi: f64) -> Panel<'a> {
        self.y_range = Some((lo, hi));
        self
    }
}

/// A figure: a title, panels stacked top to bottom sharing the x axis.
#[derive(Clone, Debug)]
pub struct Figure<'a> {
    /// Title on top of the figure.
    pub title: String,
    /// x axis label with unit, e.g. `time (s)`; drawn under the bottom panel.
    pub x_label: String,
    /// Shown x range `(min, max)`; `None` = all data.
    pub x_range: Option<(f64, f64)>,
    /// Panels, top to bottom.
    pub panels: Vec<Panel<'a>>,
    /// Width, px.
    pub width: u32,
    /// Height of each panel, px.
    pub panel_height: u32,
}

impl<'a> Figure<'a> {
    /// An empty figure, 1200 px wide, 420 px per panel.
    pub fn new(title: impl Into<String>, x_label: impl Into<String>) -> Figure<'a> {
        Figure { title: title.into(), x_label: x_label.into(), x_range: None, panels: Vec::new(), width: 1200, panel_height: 420 }
    }
    /// Add a panel below the others.
    pub fn panel(mut self, p: Panel<'a>) -> Figure<'a> {
        self.panels.push(p);
        self
    }
    /// Show only `lo <= x <= hi`.
    pub fn x_range(mut self, lo: f64, hi: f64) -> Figure<'a> {
        self.x_range = Some((lo, hi));
        self
    }
    /// Total height, px (title band + panels).
    pub fn height(&self) -> u32 {
        TITLE_BAND + self.panel_height * self.panels.len().max(1) as u32
    }
}

/// `"quantity (unit)"`, or just the quantity when the unit is empty.
pub fn axis_label(quantity: &str, unit: &str) -> String {
    if unit.is_empty() {
        quantity.to_string()
    } else {
        format!("{quantity} ({unit})")
    }
}

const TITLE_BAND: u32 = 64;
const FONT: FontFamily<'static> = FontFamily::SansSerif;
/// Tableau 10: distinguishable, colour-blind-friendly enough for 4 legs.
const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

pub(crate) fn register_fonts() -> Result<(), CliError> {
    // plotters keeps its ab_glyph fonts in its own process-wide table; registering the same
    // embedded bytes again just replaces the entry.
    let err = |_| CliError::Plot { what: "fonts".into(), reason: "embedded DejaVu font rejected".into() };
    plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular()).map_err(err)?;
    plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold()).map_err(err)?;
    Ok(())
}

/// A legend corner.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Corner {
    UR,
    UL,
    LR,
    LL,
}

impl Corner {
    /// The legend's box in data coordinates, `(x_min, x_max, y_min, y_max)`, for a box of
    /// fractions `fw`, `fh` of the plot area.
    fn data_box(self, (x0, x1): (f64, f64), (y0, y1): (f64, f64), fw: f64, fh: f64) -> (f64, f64, f64, f64) {
        let (w, h) = (fw * (x1 - x0), fh * (y1 - y0));
        let (xa, xb) = match self {
            Corner::UR | Corner::LR => (x1 - w, x1),
            Corner::UL | Corner::LL => (x0, x0 + w),
        };
        let (ya, yb) = match self {
            Corner::UR | Corner::UL => (y1 - h, y1),
            Corner::LR | Corner::LL => (y0, y0 + h),
        };
        (xa, xb, ya, yb)
    }
}

/// Validate the figure and compute the x range.
fn check(fig: &Figure) -> Result<(f64, f64), CliError> {
    if fig.panels.is_empty() {
        return Err(CliError::bad(&fig.title, "figure has no panel"));
    }
    if fig.width < 200 || fig.panel_height < 120 || fig.width > 20000 || fig.panel_height > 20000 {
        return Err(CliError::bad(&fig.title, format!("size {} x {} px per panel is out of range", fig.width, fig.panel_height)));
    }
    for p in &fig.panels {
        for s in &p.series {
            if s.x.len() != s.y.len() {
                return Err(CliError::bad(&s.label, format!("{} x values but {} y values", s.x.len(), s.y.len())));
            }
        }
        if let Some((lo, hi)) = p.y_range {
            if !(lo.is_finite() && hi.is_finite() && hi > lo) {
                return Err(CliError::bad(&p.y_label, format!("bad y range ({lo}, {hi})")));
            }
        }
    }
    if let Some((lo, hi)) = fig.x_range {
        if !(lo.is_finite() && hi.is_finite() && hi > lo) {
            return Err(CliError::bad(&fig.x_label, format!("bad x range ({lo}, {hi})")));
        }
        return Ok((lo, hi));
    }
    let mut r = (f64::INFINITY, f64::NEG_INFINITY);
    for s in fig.panels.iter().flat_map(|p| &p.series) {
        for (x, y) in s.x.iter().zip(s.y.iter()) {
            if x.is_finite() && y.is_finite() {
                r = (r.0.min(*x), r.1.max(*x));
            }
        }
    }
    Ok(widen(r, (0.0, 1.0)))
}

/// A usable range from data extremes: `default` when empty, widened when flat.
fn widen((lo, hi): (f64, f64), default: (f64, f64)) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return default;
    }
    if hi > lo {
        return (lo, hi);
    }
    let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
    (lo - d, hi + d)
}

/// Pieces of the polyline `(x, y)` inside the rectangle, clipped exactly (Liang-Barsky);
/// non-finite points break the line.
pub(crate) fn clip_polyline(x: &[f64], y: &[f64], (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let finite = |i: usize| x[i].is_finite() && y[i].is_finite();
    let inside = |px: f64, py: f64| px >= x0 && px <= x1 && py >= y0 && py <= y1;
    for i in 0..x.len() {
        if !finite(i) {
            if cur.len() > 1 {
                out.push(std::mem::take(&mut cur));
            }
            cur.clear();
            continue;
        }
        if i == 0 || !finite(i - 1) {
            // a lone point that starts a line; kept only when the next segment keeps it
            if inside(x[i], y[i]) && (i + 1 == x.len() || !finite(i + 1)) && cur.is_empty() {
                // isolated visible point: draw it as a zero-length line
                out.push(vec![(x[i], y[i]), (x[i], y[i])]);
            }
            continue;
        }
        let (px, py, qx, qy) = (x[i - 1], y[i - 1], x[i], y[i]);
        let (dx, dy) = (qx - px, qy - py);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let mut visible = true;
        for (p, q) in [(-dx, px - x0), (dx, x1 - px), (-dy, py - y0), (dy, y1 - py)] {
            if p == 0.0 {
                if q < 0.0 {
                    visible = false;
                    break;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
                if t0 > t1 {
                    visible = false;
                    break;
                }
            }
        }
        if !visible {
            if cur.len() > 1 {
                out.push(std::mem::take(&mut cur));
            }
            cur.clear();
            continue;
        }
        let a = if t0 > 0.0 { (px + t0 * dx, py + t0 * dy) } else { (px, py) };
        let b = if t1 < 1.0 { (px + t1 * dx, py + t1 * dy) } else { (qx, qy) };
        if t0 > 0.0 || cur.is_empty() {
            if cur.len() > 1 {
                out.push(std::mem::take(&mut cur));
            }
            cur.clear();
            cur.push(a);
        }
        cur.push(b);
        if t1 < 1.0 {
            out.push(std::mem::take(&mut cur));
        }
    }
    if cur.len() > 1 {
        out.push(cur);
    }
    out
}

/// Split a polyline (with its pixel coordinates `c`) at every vertex where it turns back by more
/// than about 100 degrees, the two pieces sharing that vertex. Thick polylines are drawn with
/// mitred joins, and the miter of a near-reversal (a spike: up one pixel column, down the next)
/// reaches far outside the data, even outside the plot area, in plotters' bitmap polygoniser.
/// Pieces without such corners have short miters only.
fn split_at_sharp_turns(line: Vec<(f64, f64)>, c: &[(i32, i32)]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut start = 0;
    for k in 1..line.len().saturating_sub(1) {
        let a = ((c[k].0 - c[k - 1].0) as f64, (c[k].1 - c[k - 1].1) as f64);
        let b = ((c[k + 1].0 - c[k].0) as f64, (c[k + 1].1 - c[k].1) as f64);
        let dot = a.0 * b.0 + a.1 * b.1;
        let norm = (a.0.hypot(a.1)) * (b.0.hypot(b.1));
        if norm > 0.0 && dot < -0.17 * norm {
            out.push(line[start..=k].to_vec());
            start = k;
        }
    }
    out.push(line[start..].to_vec());
    out
}

/// Thin a polyline to at most about 4 points per pixel column (first, min, max, last of each
/// column, in order), so spikes survive.
fn thin(line: Vec<(f64, f64)>, (x0, x1): (f64, f64), px: u32) -> Vec<(f64, f64)> {
    if line.len() <= 4 * px as usize {
        return line;
    }
    let col = |x: f64| (((x - x0) / (x1 - x0)) * px as f64).floor() as i64;
    let mut out = Vec::with_capacity(4 * px as usize + 4);
    let mut i = 0;
    while i < line.len() {
        let c = col(line[i].0);
        let mut j = i;
        let (mut imin, mut imax) = (i, i);
        while j < line.len() && col(line[j].0) == c {
            if line[j].1 < line[imin].1 {
                imin = j;
            }
            if line[j].1 > line[imax].1 {
                imax = j;
            }
            j += 1;
        }
        let mut idx = [i, imin, imax, j - 1];
        idx.sort_unstable();
        let mut last = usize::MAX;
        for k in idx {
            if k != last {
                out.push(line[k]);
                last = k;
            }
        }
        i = j;
    }
    out
}

/// Tick label text: plain decimals suited to the axis span, exponent form for very large or small
/// values.
fn tick(v: f64, span: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let mag = span.abs().max(f64::MIN_POSITIVE).log10().floor();
    if !(-3.0..6.0).contains(&mag) || v.abs() >= 1e6 {
        let s = format!("{v:.2e}");
        return s;
    }
    let dec = (2.0 - mag).clamp(0.0, 8.0) as usize;
    let mut s = format!("{v:.dec$}");
    if s.contains('.') {
        s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    }
    if s == "-0" {
        s = "0".into();
    }
    s
}

fn plot_err<E: std::fmt::Display>(what: &str) -> impl Fn(E) -> CliError + '_ {
    move |e| CliError::Plot { what: what.to_string(), reason: e.to_string() }
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> Result<(), CliError>
where
    DB::ErrorType: 'static,
{
    let what = fig.title.as_str();
    let (x0, x1) = check(fig)?;
    root.fill(&WHITE).map_err(plot_err(what))?;
    let body = root.margin(8, 0, 0, 0).titled(&fig.title, FontDesc::new(FONT, 34.0, FontStyle::Bold)).map_err(plot_err(what))?;
    let areas = body.split_evenly((fig.panels.len(), 1));
    let n = fig.panels.len();
    let y_label_px = 115;
    let plot_px = fig.width.saturating_sub(y_label_px + 40).max(100);
    for (ip, (panel, area)) in fig.panels.iter().zip(areas.iter()).enumerate() {
        let bottom = ip + 1 == n;
        // lines clipped to the x range, y range from what is visible
        let wide_y = panel.y_range.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
        let clipped: Vec<Vec<Vec<(f64, f64)>>> = panel
            .series
            .iter()
            .map(|s| {
                if s.markers {
                    let inside = |(x, y): &(f64, f64)| *x >= x0 && *x <= x1 && *y >= wide_y.0 && *y <= wide_y.1;
                    let p: Vec<(f64, f64)> = s.x.iter().copied().zip(s.y.iter().copied()).filter(inside).collect();
                    vec![p]
                } else {
                    clip_polyline(&s.x, &s.y, (x0, x1), wide_y)
                }
            })
            .collect();
        let (mut y0, mut y1) = match panel.y_range {
            Some(r) => r,
            None => {
                let mut r = (f64::INFINITY, f64::NEG_INFINITY);
                for p in clipped.iter().flatten().flatten() {
                    r = (r.0.min(p.1), r.1.max(p.1));
                }
                let (lo, hi) = widen(r, (0.0, 1.0));
                let m = 0.05 * (hi - lo);
                (lo - m, hi + m)
            }
        };
        // legend box as fractions of the plot area (estimated from the label lengths)
        let plot_h = (fig.panel_height as f64 - if bottom { 70.0 } else { 40.0 } - 16.0 - if panel.title.is_some() { 36.0 } else { 0.0 }).max(50.0);
        let chars = panel.series.iter().map(|s| s.label.chars().count()).max().unwrap_or(0);
        let fw = ((50.0 + 9.5 * chars as f64 + 12.0) / plot_px as f64).min(0.9);
        let fh = ((20.0 + 26.0 * panel.series.len() as f64 + 12.0) / plot_h).min(0.9);
        let corner = match panel.legend {
            Legend::Auto if !panel.series.is_empty() => {
                let hidden = |c: Corner| {
                    let (xa, xb, ya, yb) = c.data_box((x0, x1), (y0, y1), fw, fh);
                    clipped.iter().flatten().flatten().filter(|p| p.0 >= xa && p.0 <= xb && p.1 >= ya && p.1 <= yb).count()
                };
                let best = [Corner::UR, Corner::UL, Corner::LR, Corner::LL].into_iter().map(|c| (hidden(c), c)).min_by_key(|(n, _)| *n).unwrap();
                if best.0 > 0 && panel.y_range.is_none() && fh < 0.6 {
                    // make room above the data in the right-hand columns the legend covers
                    let xa = x1 - fw * (x1 - x0);
                    let top = clipped.iter().flatten().flatten().filter(|p| p.0 >= xa).map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
                    if top.is_finite() {
                        let m = 0.02 * (y1 - y0);
                        y1 = y1.max((top + m - fh * y0) / (1.0 - fh));
                    }
                    Some(Corner::UR)
                } else {
                    Some(best.1)
                }
            }
            Legend::Auto => None,
            Legend::UpperRight => Some(Corner::UR),
            Legend::UpperLeft => Some(Corner::UL),
            Legend::LowerRight => Some(Corner::LR),
            Legend::LowerLeft => Some(Corner::LL),
            Legend::Hidden => None,
        };
        if y1 <= y0 {
            (y0, y1) = widen((y0, y0), (0.0, 1.0));
        }
        let mut cb = ChartBuilder::on(area);
        cb.margin(8).margin_right(40).y_label_area_size(y_label_px).x_label_area_size(if bottom { 70 } else { 40 });
        if let Some(t) = &panel.title {
            cb.caption(t, (FONT, 26));
        }
        let mut chart = cb.build_cartesian_2d(x0..x1, y0..y1).map_err(plot_err(what))?;
        let (xs, ys) = (x1 - x0, y1 - y0);
        let fx = move |v: &f64| tick(*v, xs);
        let fy = move |v: &f64| tick(*v, ys);
        let mut mesh = chart.configure_mesh();
        mesh.y_desc(panel.y_label.as_str())
            .x_labels(12)
            .y_labels(8)
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .label_style((FONT, 20))
            .axis_desc_style((FONT, 23))
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(200, 200, 200));
        if bottom {
            mesh.x_desc(fig.x_label.as_str());
        }
        mesh.draw().map_err(plot_err(what))?;
        for (is, (s, pieces)) in panel.series.iter().zip(clipped).enumerate() {
            let color = COLORS[is % COLORS.len()];
            let style = color.stroke_width(2);
            if s.markers {
                let mut last = None;
                let pts: Vec<(f64, f64)> = pieces
                    .into_iter()
                    .flatten()
                    .filter(|q| {
                        let c = chart.backend_coord(q);
                        let keep = last != Some(c);
                        last = Some(c);
                        keep
                    })
                    .collect();
                let fill = color.filled();
                chart
                    .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, fill)))
                    .map_err(plot_err(what))?
                    .label(s.label.as_str())
                    .legend(move |(x, y)| Circle::new((x + 10, y), 4, fill));
                continue;
            }
            let mut first = true;
            // thin, then drop points that land on the previous point's pixel (the bitmap
            // backend's thick-line polygoniser breaks on zero-length segments)
            let mut pieces = pieces
                .into_iter()
                .map(|p| {
                    let mut last = None;
                    thin(p, (x0, x1), plot_px)
                        .into_iter()
                        .filter(|q| {
                            let c = chart.backend_coord(q);
                            let keep = last != Some(c);
                            last = Some(c);
                            keep
                        })
                        .collect::<Vec<_>>()
                })
                .filter(|p| p.len() > 1)
                .flat_map(|p| {
                    let c: Vec<(i32, i32)> = p.iter().map(|q| chart.backend_coord(q)).collect();
                    split_at_sharp_turns(p, &c)
                })
                .collect::<Vec<_>>()
                .into_iter()
                .peekable();
            if pieces.peek().is_none() {
                // keep the legend entry of a series with nothing visible
                let ann = chart.draw_series(LineSeries::new(Vec::<(f64, f64)>::new(), style)).map_err(plot_err(what))?;
                ann.label(s.label.as_str()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
                continue;
            }
            for piece in pieces {
                let ann = chart.draw_series(LineSeries::new(piece, style)).map_err(plot_err(what))?;
                if first {
                    ann.label(s.label.as_str()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
                    first = false;
                }
            }
        }
        let pos = corner.map(|c| match c {
            Corner::UR => SeriesLabelPosition::UpperRight,
            Corner::UL => SeriesLabelPosition::UpperLeft,
            Corner::LR => SeriesLabelPosition::LowerRight,
            Corner::LL => SeriesLabelPosition::LowerLeft,
        });
        if let (Some(pos), false) = (pos, panel.series.is_empty()) {
            chart
                .configure_series_labels()
                .position(pos)
                .margin(12)
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(120, 120, 120))
                .label_font((FONT, 21))
                .draw()
                .map_err(plot_err(what))?;
        }
    }
    root.present().map_err(plot_err(what))?;
    Ok(())
}

/// Render the figure as an SVG document.
pub fn render_svg(fig: &Figure) -> Result<String, CliError> {
    register_fonts()?;
    check(fig)?;
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, (fig.width, fig.height())).into_drawing_area();
        draw(&root, fig)?;
    }
    Ok(s)
}

/// Write the figure as an SVG file.
pub fn write_svg(fig: &Figure, path: &Path) -> Result<(), CliError> {
    let s = render_svg(fig)?;
    std::fs::write(path, s).map_err(|e| CliError::Io { what: path.display().to_string(), source: e })
}

/// Write the figure as a PNG file (rasterised by plotters with the embedded font).
pub fn write_png(fig: &Figure, path: &Path) -> Result<(), CliError> {
    register_fonts()?;
    check(fig)?;
    let root = BitMapBackend::new(path, (fig.width, fig.height())).into_drawing_area();
    draw(&root, fig).map_err(|e| match e {
        CliError::Plot { what, reason } => CliError::Plot { what, reason: format!("{reason} (writing {})", path.display()) },
        other => other,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spikes_are_split_at_their_tips() {
        // flat, up (spike tip at index 2), back down, flat: split at the tip only
        let line = vec![(0.0, 0.0), (1.0, 0.0), (2.0, 10.0), (3.0, 0.0), (4.0, 0.0)];
        let c = [(0, 100), (1, 100), (2, 0), (3, 100), (4, 100)];
        let parts = split_at_sharp_turns(line.clone(), &c);
        assert_eq!(parts, vec![line[..3].to_vec(), line[2..].to_vec()]);
        // a right angle and gentle bends are kept in one piece
        let c2 = [(0, 0), (10, 0), (10, 10), (20, 12), (30, 10)];
        assert_eq!(split_at_sharp_turns(line.clone(), &c2).len(), 1);
    }

    fn demo<'a>(t: &'a [f64], a: &'a [f64], b: &'a [f64]) -> Figure<'a> {
        Figure::new("Vertical motion & <case 1>", axis_label("time", "s"))
            .panel(Panel::new(axis_label("vertical displacement", "m")).titled("rigid vs flexible").with(Series::new("rigid (N = 0)", t, a)).with(Series::new(
                "flexible (N = 5)",
                t,
                b,
            )))
            .panel(Panel::new(axis_label("difference", "mm")).legend(Legend::LowerRight).with(Series::with_y(
                "flexible - rigid",
                t,
                a.iter().zip(b).map(|(x, y)| (y - x) * 1e3).collect(),
            )))
    }

    fn data() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let t = crate::output_times(2.0, 1e-4).unwrap();
        let a: Vec<f64> = t.iter().map(|x| 5.0 - 0.2 * (1.0 - (-3.0 * x).exp())).collect();
        let b: Vec<f64> = t.iter().zip(&a).map(|(x, y)| y + 0.002 * (40.0 * x).sin() * (-x).exp()).collect();
        (t, a, b)
    }

    #[test]
    fn svg_is_valid_and_has_the_labels() {
        let (t, a, b) = data();
        let svg = render_svg(&demo(&t, &a, &b)).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        for needle in [
            "Vertical motion &amp; &lt;case 1&gt;",
            "time (s)",
            "vertical displacement (m)",
            "difference (mm)",
            "rigid (N = 0)",
            "flexible (N = 5)",
            "flexible - rigid",
            "rigid vs flexible",
            "<polyline",
        ] {
            assert!(svg.contains(needle), "missing {needle}");
        }
        // thinned: 20001 points per series become at most ~4 per pixel column
        let points: usize = svg.lines().filter(|l| l.contains("<polyline")).map(|l| l.matches(',').count()).sum();
        assert!(points < 3 * 4 * 1200, "{points} points");
        // balanced tags (a crude well-formedness check: every opened <text> is closed)
        assert_eq!(svg.matches("<text").count(), svg.matches("</text>").count());
    }

    /// x coordinates (px) of the points of the coloured (data) polylines of an SVG.
    fn data_xs(svg: &str) -> Vec<f64> {
        let mut xs = Vec::new();
        for l in svg.lines().filter(|l| l.starts_with("<polyline") && !l.contains("stroke=\"#000000\"")) {
            let c = &COLORS[0];
            if !l.to_uppercase().contains(&format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)) {
                continue;
            }
            let pts = l.split("points=\"").nth(1).unwrap().split('"').next().unwrap();
            xs.extend(pts.split_whitespace().map(|p| p.split(',').next().unwrap().parse::<f64>().unwrap()));
        }
        xs
    }

    #[test]
    fn x_range_clips_lines() {
        let (t, a, b) = data();
        let full = render_svg(&demo(&t, &a, &b)).unwrap();
        let detail = render_svg(&demo(&t, &a, &b).x_range(0.0, 0.3)).unwrap();
        let tick = |s: &str, v: &str| s.contains(&format!(">\n{v}\n</text>"));
        assert!(tick(&full, "1.2") && !tick(&full, "0.25"));
        assert!(tick(&detail, "0.25") && !tick(&detail, "1.2"), "detail ticks stop at 0.3 s");
        // every drawn point of the detail lies inside the plot area (the data run to 2 s)
        let xs = data_xs(&detail);
        assert!(xs.len() > 100);
        let (lo, hi) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |r, x| (r.0.min(*x), r.1.max(*x)));
        assert!(lo >= 100.0 && hi <= 1200.0 - 30.0, "x from {lo} to {hi} px");
        assert!(hi > 1100.0, "the detail fills the width: {hi}");
    }

    /// The largest y tick value of an SVG (y ticks are the right-anchored texts).
    fn max_y_tick(svg: &str) -> f64 {
        let mut lines = svg.lines();
        let mut best = f64::NEG_INFINITY;
        while let Some(l) = lines.next() {
            if l.starts_with("<text") && l.contains("text-anchor=\"end\"") {
                if let Some(v) = lines.next().and_then(|v| v.trim().parse::<f64>().ok()) {
                    best = best.max(v);
                }
            }
        }
        best
    }

    #[test]
    fn auto_legend_makes_room_or_moves() {
        let t = crate::output_times(1.0, 1e-3).unwrap();
        let busy: Vec<f64> = t.iter().map(|x| 100.0 * (20.0 * x).sin().abs()).collect();
        let ramp: Vec<f64> = t.iter().map(|x| 100.0 * x).collect();
        let fig = |y: &[f64], l: Legend| {
            let y = y.to_vec();
            let tt = t.clone();
            render_svg(&Figure::new("legend", "t").panel(Panel::new("y").legend(l).with(Series::with_y("a long legend label", &tt, y)))).unwrap()
        };
        // data in every corner: the auto legend gets head room above the data
        assert!(max_y_tick(&fig(&busy, Legend::Auto)) > 110.0);
        assert!(max_y_tick(&fig(&busy, Legend::UpperRight)) <= 105.0);
        // a free corner (upper left for a rising ramp): no head room needed
        assert!(max_y_tick(&fig(&ramp, Legend::Auto)) <= 105.0);
    }

    #[test]
    fn markers_are_circles() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let y = [1.0, 2.0, f64::NAN, 4.0];
        let fit = [1.0, 2.0, 3.0, 4.0];
        let f = Figure::new("fit", "t").panel(Panel::new("thrust (kN)").with(Series::points("measured", &x, &y)).with(Series::new("fit", &x, &fit)));
        let svg = render_svg(&f).unwrap();
        // 3 finite data points + 1 legend marker
        assert_eq!(svg.matches("<circle").count(), 4, "{svg}");
        assert!(svg.contains("measured") && svg.contains("fit"));
        let f = Figure::new("fit", "t").x_range(0.5, 2.5).panel(Panel::new("y").with(Series::points("measured", &x, &y)));
        assert_eq!(render_svg(&f).unwrap().matches("<circle").count(), 2);
    }

    #[test]
    fn clip_polyline_cases() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [0.0, 10.0, 0.0, f64::NAN, 1.0];
        let p = clip_polyline(&x, &y, (0.5, 2.0), (0.0, 5.0));
        // 0..1 rises through y = 5 at x = 0.5 (enters the box at (0.5, 5)); 1..2 comes back at 1.5
        assert_eq!(p.len(), 2, "{p:?}");
        assert_eq!(p[0], vec![(0.5, 5.0), (0.5, 5.0)]);
        assert_eq!(p[1], vec![(1.5, 5.0), (2.0, 0.0)]);
        let p = clip_polyline(&x, &y, (0.0, 4.0), (-1.0, 11.0));
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].len(), 3);
        assert_eq!(p[1], vec![(4.0, 1.0), (4.0, 1.0)]);
    }

    #[test]
    fn tick_labels() {
        assert_eq!(tick(0.25, 0.3), "0.25");
        assert_eq!(tick(2.0, 10.0), "2");
        assert_eq!(tick(0.025, 0.3), "0.025");
        assert_eq!(tick(1e-9, 0.3), "0");
        assert_eq!(tick(150.0, 400.0), "150");
        assert_eq!(tick(2.5e6, 3e6), "2.50e6");
        assert_eq!(tick(0.0, 1.0), "0");
    }

    #[test]
    fn bad_figures_are_errors() {
        let (t, a, _) = data();
        let empty = Figure::new("empty", "t");
        assert!(render_svg(&empty).is_err());
        let short = &a[..10];
        let f = Figure::new("f", "t").panel(Panel::new("y").with(Series::new("bad", &t, short)));
        let e = render_svg(&f).unwrap_err();
        assert!(e.to_string().contains("bad"), "{e}");
        let f = Figure::new("f", "t").panel(Panel::new("y").with(Series::new("ok", &t, &a))).x_range(1.0, 1.0);
        assert!(render_svg(&f).is_err());
        // all-NaN data still draws (empty axes), a panel with no series too
        let nan = vec![f64::NAN; t.len()];
        let f = Figure::new("f", "t").panel(Panel::new("y").with(Series::new("nan", &t, &nan))).panel(Panel::new("z"));
        assert!(render_svg(&f).unwrap().contains("nan"));
    }

    #[test]
    fn png_is_written() {
        let (t, a, b) = data();
        let dir = std::env::temp_dir().join(format!("touchdown-plot-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("demo.png");
        write_png(&demo(&t, &a, &b).x_range(0.0, 0.3), &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let svg = dir.join("demo.svg");
        write_svg(&demo(&t, &a, &b), &svg).unwrap();
        assert!(std::fs::metadata(&svg).unwrap().len() > 1000);
        let bad = write_png(&demo(&t, &a, &b), &dir.join("no/such/dir/x.png"));
        assert!(bad.is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

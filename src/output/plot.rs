//! SVG line plots (linear or logarithmic axes) for benchmark documents.
//!
//! Drawn with the `plotters` crate's SVG backend built without its `ttf`
//! feature: text is emitted as SVG `<text>` elements (`font-family=
//! "sans-serif"`) and laid out with plotters' built-in size estimate, so no
//! font is loaded and nothing depends on the fonts installed on the machine.
//!
//! Logarithmic axes are drawn by plotting `log10` of the data on a linear
//! axis with explicit tick positions: labelled grid lines at decades
//! (`1e-3`, `1e-2`, `0.1`, `1`, `10`, …) and light lines at 2…9 times each
//! decade, so ticks are exact whatever the range.

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Pixel coordinate (as `plotters_backend::BackendCoord`).
type BackendCoord = (i32, i32);
use std::path::Path;

/// One data series: a polyline with markers and a legend entry.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Data points `(x, y)`, drawn in the given order.
    pub points: Vec<(f64, f64)>,
}

/// Titles and axis scales of a plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlotSpec<'a> {
    /// Plot title, above the chart.
    pub title: &'a str,
    /// Label of the horizontal axis.
    pub x_label: &'a str,
    /// Label of the vertical axis.
    pub y_label: &'a str,
    /// Logarithmic horizontal axis (non-positive x values are skipped).
    pub log_x: bool,
    /// Logarithmic vertical axis (non-positive y values are skipped).
    pub log_y: bool,
}

/// Default image size in pixels (width, height).
pub const DEFAULT_SIZE: (u32, u32) = (800, 560);

/// Writes a line plot of `series` as an SVG file at `path` (parent
/// directories are created), with [`DEFAULT_SIZE`].
///
/// Each series becomes a polyline with markers in its own colour and marker
/// shape, with a legend entry. Points with a non-finite coordinate, or a
/// non-positive one on a logarithmic axis, are skipped; a series left with
/// no points is not drawn and its legend entry reads `"<label> (no data)"`.
/// The legend is put in the corner of the chart that hides the least data.
///
/// Errors (never panics) when the data range cannot be drawn or the file
/// cannot be written.
pub fn line_plot_svg(path: &Path, spec: &PlotSpec, series: &[Series]) -> Result<(), String> {
    let svg = line_plot_svg_string(spec, series, DEFAULT_SIZE)?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create directory {}: {e}", dir.display()))?;
    }
    std::fs::write(path, svg).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Renders the plot of [`line_plot_svg`] to an SVG string of `size` pixels
/// (each side clamped to 200…8000).
pub fn line_plot_svg_string(spec: &PlotSpec, series: &[Series], size: (u32, u32)) -> Result<String, String> {
    let size = (size.0.clamp(200, 8000), size.1.clamp(200, 8000));
    let data: Vec<Vec<(f64, f64)>> = series.iter().map(|s| transform(spec, &s.points)).collect();
    let x_axis = Axis::new(data.iter().flatten().map(|p| p.0), spec.log_x)?;
    let y_axis = Axis::new(data.iter().flatten().map(|p| p.1), spec.log_y)?;
    let mut svg = String::new();
    let drawn = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        draw(&mut svg, size, spec, series, &data, &x_axis, &y_axis)
    }));
    match drawn {
        Ok(Ok(())) => Ok(svg),
        Ok(Err(e)) => Err(format!("plot \"{}\": {e}", spec.title)),
        Err(_) => Err(format!("plot \"{}\": the plotting library panicked", spec.title)),
    }
}

/// Series data in plot coordinates (`log10` on logarithmic axes), with
/// points that cannot be shown removed.
fn transform(spec: &PlotSpec, points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let tr = |v: f64, log: bool| -> Option<f64> {
        if !v.is_finite() {
            None
        } else if log {
            (v > 0.0).then(|| v.log10())
        } else {
            Some(v)
        }
    };
    points
        .iter()
        .filter_map(|&(x, y)| Some((tr(x, spec.log_x)?, tr(y, spec.log_y)?)))
        .collect()
}

/// Range and ticks of one axis, in plot coordinates.
struct Axis {
    lo: f64,
    hi: f64,
    bold: Vec<f64>,
    light: Vec<f64>,
    log: bool,
    /// Tick spacing (linear axes), for label formatting.
    step: f64,
}

impl Axis {
    fn new(values: impl Iterator<Item = f64>, log: bool) -> Result<Self, String> {
        let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values {
            min = min.min(v);
            max = max.max(v);
        }
        if log {
            Ok(Self::log(min, max))
        } else {
            Self::linear(min, max)
        }
    }

    /// Decade range covering `[min, max]` (exponents).
    fn log(min: f64, max: f64) -> Self {
        let (mut lo, mut hi) = if min <= max {
            // Round before floor/ceil so that exact decades (log10 a hair
            // off an integer) do not get an extra empty decade.
            ((min + 1e-9).floor(), (max - 1e-9).ceil())
        } else {
            (0.0, 1.0)
        };
        if hi - lo < 1.0 {
            lo = (min - 0.5).floor();
            hi = lo + 1.0;
        }
        // Label every `every`-th decade (a 1-2-5 step, at most ~16 labels),
        // aligned to multiples of `every`, with light lines in between.
        let span = hi - lo;
        let (every, light_step) = [(1.0, 0.0), (2.0, 1.0), (5.0, 1.0), (10.0, 2.0), (20.0, 5.0)]
            .into_iter()
            .chain((1..=300).map(|k| {
                let e = 50.0 * f64::from(k);
                (e, e / 5.0)
            }))
            .find(|(e, _)| span / e <= 16.0)
            .unwrap_or((span, 0.0));
        lo = (lo / every).floor() * every;
        hi = (hi / every).ceil() * every;
        let mut bold = Vec::new();
        let mut light = Vec::new();
        let decades = (hi - lo).round() as usize;
        for k in 0..=decades {
            let e = lo + k as f64;
            if (e / every).round() * every == e {
                bold.push(e);
            } else if light_step > 0.0 && (e / light_step).round() * light_step == e {
                light.push(e);
            }
            if every == 1.0 && decades <= 10 && k < decades {
                light.extend((2..10).map(|m| e + f64::from(m).log10()));
            }
        }
        Self {
            lo,
            hi,
            bold,
            light,
            log: true,
            step: 1.0,
        }
    }

    /// "Nice" linear range and ticks (steps of 1, 2 or 5 × 10ᵏ).
    fn linear(min: f64, max: f64) -> Result<Self, String> {
        let (min, max) = if min > max {
            (0.0, 1.0)
        } else if min == max {
            let d = if min == 0.0 { 1.0 } else { min.abs() * 0.1 };
            (min - d, max + d)
        } else {
            (min, max)
        };
        let span = max - min;
        if !span.is_finite() || span <= 0.0 || !(min.is_finite() && max.is_finite()) {
            return Err(format!("cannot draw the data range [{min:e}, {max:e}]"));
        }
        let raw = span / 6.0;
        let mag = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0]
            .iter()
            .map(|m| m * mag)
            .find(|s| *s >= raw)
            .unwrap_or(10.0 * mag);
        let lo = (min / step).floor() * step;
        let hi = (max / step).ceil() * step;
        let n = ((hi - lo) / step).round();
        if !(1.0..=100.0).contains(&n) {
            return Err(format!("cannot draw the data range [{min:e}, {max:e}]"));
        }
        let n = n as usize;
        let bold: Vec<f64> = (0..=n).map(|k| lo + k as f64 * step).collect();
        let light = (0..n)
            .flat_map(|k| (1..5).map(move |m| lo + (k as f64 + f64::from(m) / 5.0) * step))
            .collect();
        Ok(Self {
            lo,
            hi,
            bold,
            light,
            log: false,
            step,
        })
    }

    fn coord(&self) -> TickCoord {
        TickCoord {
            inner: (self.lo..self.hi).into(),
            bold: self.bold.clone(),
            light: self.light.clone(),
        }
    }

    fn label(&self, v: f64) -> String {
        if self.log {
            decade_label(v.round() as i32)
        } else {
            linear_label(v, self.step)
        }
    }
}

/// A linear `f64` coordinate with explicit bold (labelled) and light grid
/// positions.
struct TickCoord {
    inner: RangedCoordf64,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl Ranged for TickCoord {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

/// `10^e` as `1e-3`, `0.01`, `0.1`, `1`, `10`, `100`, `1e3`, ….
fn decade_label(e: i32) -> String {
    match e {
        -2 => "0.01".into(),
        -1 => "0.1".into(),
        0 => "1".into(),
        1 => "10".into(),
        2 => "100".into(),
        _ => format!("1e{e}"),
    }
}

/// Tick label on a linear axis with spacing `step`.
fn linear_label(v: f64, step: f64) -> String {
    let v = (v / step).round() * step;
    if v.abs() < step * 1e-6 {
        return "0".into();
    }
    let step_exp = step.log10().floor() as i32;
    let v_exp = v.abs().log10().floor() as i32;
    if !(-3..6).contains(&v_exp) || !(-4..6).contains(&step_exp) {
        let digits = (v_exp - step_exp).clamp(0, 15) as usize;
        format!("{v:.digits$e}")
    } else {
        let decimals = (-step_exp).max(0) as usize;
        format!("{v:.decimals$}")
    }
}

/// Colour-blind-friendly palette (Tableau 10).
const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Marker shapes, cycled through with a period coprime to the colours'.
#[derive(Clone, Copy)]
enum Marker {
    Circle,
    Square,
    Triangle,
}

const MARKERS: [Marker; 3] = [Marker::Circle, Marker::Square, Marker::Triangle];
const MARKER_SIZE: i32 = 4;
/// At most this many markers per series (long series get every n-th point).
const MAX_MARKERS: usize = 40;

fn one_line(s: &str) -> String {
    s.split(['\n', '\r'])
        .filter(|p| !p.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

const FONT: &str = "sans-serif";

#[allow(clippy::too_many_arguments)]
fn draw(
    svg: &mut String,
    size: (u32, u32),
    spec: &PlotSpec,
    series: &[Series],
    data: &[Vec<(f64, f64)>],
    x_axis: &Axis,
    y_axis: &Axis,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<_>| e.to_string();
    let root = SVGBackend::with_string(svg, size).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;

    let tick_font: TextStyle = (FONT, 13).into();
    let y_label_width = y_axis
        .bold
        .iter()
        .map(|v| {
            root.estimate_text_size(&y_axis.label(*v), &tick_font)
                .map(|d| d.0)
        })
        .try_fold(0u32, |m, w| w.map(|w| m.max(w)))
        .map_err(|e| e.to_string())?;

    let title = one_line(spec.title);
    let mut builder = ChartBuilder::on(&root);
    builder
        .margin(14)
        .margin_right(24)
        .x_label_area_size(48)
        .y_label_area_size(y_label_width + 36);
    if !title.is_empty() {
        builder.caption(&title, (FONT, 20));
    }
    let mut chart = builder
        .build_cartesian_2d(x_axis.coord(), y_axis.coord())
        .map_err(err)?;

    let x_fmt = |v: &f64| x_axis.label(*v);
    let y_fmt = |v: &f64| y_axis.label(*v);
    chart
        .configure_mesh()
        .x_desc(one_line(spec.x_label))
        .y_desc(one_line(spec.y_label))
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15))
        .bold_line_style(BLACK.mix(0.25))
        .light_line_style(BLACK.mix(0.08))
        .draw()
        .map_err(err)?;

    let mut labels = Vec::with_capacity(series.len());
    for (k, (s, pts)) in series.iter().zip(data).enumerate() {
        let color = COLORS[k % COLORS.len()];
        let marker = MARKERS[k % MARKERS.len()];
        let mut label = one_line(&s.label);
        if pts.is_empty() {
            label = if label.is_empty() {
                "(no data)".into()
            } else {
                format!("{label} (no data)")
            };
        }
        labels.push(label);
        if pts.is_empty() {
            continue;
        }
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
            .map_err(err)?;
        let every = pts.len().div_ceil(MAX_MARKERS).max(1);
        let markers: Vec<(f64, f64)> = pts.iter().copied().step_by(every).collect();
        let style = color.filled();
        let (m, t) = (MARKER_SIZE, MARKER_SIZE + 1);
        match marker {
            Marker::Circle => chart
                .draw_series(markers.iter().map(|p| Circle::new(*p, m, style)))
                .map(|_| ()),
            Marker::Square => chart
                .draw_series(
                    markers
                        .iter()
                        .map(|p| EmptyElement::at(*p) + Rectangle::new([(-m, -m), (m, m)], style)),
                )
                .map(|_| ()),
            Marker::Triangle => chart
                .draw_series(
                    markers
                        .iter()
                        .map(|p| EmptyElement::at(*p) + Polygon::new(vec![(0, -t), (-t, m), (t, m)], style)),
                )
                .map(|_| ()),
        }
        .map_err(err)?;
    }

    if !labels.is_empty() {
        draw_legend(&root, &chart, &labels, data).map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Draws one marker centred at pixel `at`.
fn draw_marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    marker: Marker,
    at: BackendCoord,
    style: ShapeStyle,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (m, t) = (MARKER_SIZE, MARKER_SIZE + 1);
    let (x, y) = at;
    match marker {
        Marker::Circle => area.draw(&Circle::new(at, m, style)),
        Marker::Square => area.draw(&Rectangle::new([(x - m, y - m), (x + m, y + m)], style)),
        Marker::Triangle => area.draw(&Polygon::new(
            vec![(x, y - t), (x - t, y + m), (x + t, y + m)],
            style,
        )),
    }
}

/// Draws the legend box in the corner of the plotting area where it covers
/// the fewest data points (polylines sampled between their vertices);
/// upper right on ties.
fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &ChartContext<DB, Cartesian2d<TickCoord, TickCoord>>,
    labels: &[String],
    data: &[Vec<(f64, f64)>],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    const PAD: i32 = 8;
    const SWATCH: i32 = 28;
    const GAP: i32 = 4;
    let font: TextStyle = (FONT, 13).into();
    let mut text_w = 0i32;
    let mut line_h = 14i32;
    for l in labels {
        let (lw, lh) = root
            .estimate_text_size(l, &font)
            .unwrap_or((8 * l.chars().count() as u32, 14));
        text_w = text_w.max(lw as i32);
        line_h = line_h.max(lh as i32);
    }
    let n = labels.len() as i32;
    let w = PAD + SWATCH + 8 + text_w + PAD;
    let h = PAD + n * line_h + (n - 1) * GAP + PAD;

    let area = chart.plotting_area().strip_coord_spec();
    let (x0, y0) = area.get_base_pixel();
    let (aw, ah) = area.dim_in_pixel();
    let (aw, ah) = (aw as i32, ah as i32);
    let corners = [(aw - w - 6, 6), (6, 6), (aw - w - 6, ah - h - 6), (6, ah - h - 6)];
    let mut hits = [0usize; 4];
    for pts in data {
        let pix: Vec<(i32, i32)> = pts
            .iter()
            .map(|p| {
                let (px, py) = chart.backend_coord(p);
                (px - x0, py - y0)
            })
            .collect();
        let mut samples = pix.clone();
        for seg in pix.windows(2) {
            for t in 1..16 {
                let f = f64::from(t) / 16.0;
                samples.push((
                    seg[0].0 + (f64::from(seg[1].0 - seg[0].0) * f) as i32,
                    seg[0].1 + (f64::from(seg[1].1 - seg[0].1) * f) as i32,
                ));
            }
        }
        for (hit, (bx, by)) in hits.iter_mut().zip(&corners) {
            *hit += samples
                .iter()
                .filter(|(px, py)| (bx - 6..=bx + w + 6).contains(px) && (by - 6..=by + h + 6).contains(py))
                .count();
        }
    }
    let best = (0..4).min_by_key(|&k| (hits[k], k)).unwrap_or(0);
    let (bx, by) = corners[best];

    area.draw(&Rectangle::new(
        [(bx, by), (bx + w, by + h)],
        WHITE.mix(0.92).filled(),
    ))?;
    area.draw(&Rectangle::new([(bx, by), (bx + w, by + h)], BLACK.mix(0.5)))?;
    for (k, label) in labels.iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        let marker = MARKERS[k % MARKERS.len()];
        let top = by + PAD + k as i32 * (line_h + GAP);
        let mid = top + line_h / 2;
        area.draw(&PathElement::new(
            vec![(bx + PAD, mid), (bx + PAD + SWATCH, mid)],
            color.stroke_width(2),
        ))?;
        draw_marker(&area, marker, (bx + PAD + SWATCH / 2, mid), color.filled())?;
        area.draw(&Text::new(
            label.clone(),
            (bx + PAD + SWATCH + 8, top),
            font.clone(),
        ))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn convergence() -> Vec<Series> {
        let hs: Vec<f64> = (0..6).map(|k| 0.5f64.powi(k)).collect();
        vec![
            Series {
                label: "Q4 (p = 2)".into(),
                points: hs.iter().map(|&h| (h, 0.3 * h * h)).collect(),
            },
            Series {
                label: "ANCF <cubic> & co".into(),
                points: hs.iter().map(|&h| (h, 0.05 * h.powi(4))).collect(),
            },
        ]
    }

    #[test]
    fn writes_svg_with_legend_labels() {
        let dir = std::env::temp_dir().join(format!("ancf-plot-{}", std::process::id()));
        let path = dir.join("conv.svg");
        let mut series = convergence();
        series.push(Series {
            label: "diverged".into(),
            points: vec![(1.0, f64::NAN), (0.5, -1.0), (0.0, 1.0)],
        });
        let spec = PlotSpec {
            title: "Convergence",
            x_label: "element size h",
            y_label: "relative error",
            log_x: true,
            log_y: true,
        };
        line_plot_svg(&path, &spec, &series).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(svg.contains("<svg"));
        assert!(svg.contains("Q4 (p = 2)"));
        assert!(svg.contains("ANCF &lt;cubic&gt; &amp; co"));
        assert!(svg.contains("diverged (no data)"));
        assert!(svg.contains("Convergence") && svg.contains("relative error"));
        // Decade tick labels: y data spans 1.5e-8 … 0.3.
        for tick in ["1e-8", "1e-3", "0.01", "0.1", "1"] {
            assert!(svg.contains(&format!("\n{tick}\n")), "missing tick {tick}");
        }
    }

    #[test]
    fn linear_axes_and_degenerate_data() {
        let spec = PlotSpec {
            title: "",
            x_label: "t",
            y_label: "w",
            log_x: false,
            log_y: false,
        };
        let one = [Series {
            label: "single".into(),
            points: vec![(2.0, 2.0)],
        }];
        let svg = line_plot_svg_string(&spec, &one, (400, 300)).unwrap();
        assert!(svg.contains("single"));
        // No series at all, and only empty series, still produce a plot.
        assert!(line_plot_svg_string(&spec, &[], DEFAULT_SIZE)
            .unwrap()
            .contains("<svg"));
        let log = PlotSpec {
            log_x: true,
            log_y: true,
            ..spec
        };
        let empty = [Series {
            label: "none".into(),
            points: vec![(0.0, 0.0)],
        }];
        let svg = line_plot_svg_string(&log, &empty, DEFAULT_SIZE).unwrap();
        assert!(svg.contains("none (no data)"));
        // Huge ranges: no panic, either a plot or an error.
        let huge = [Series {
            label: "huge".into(),
            points: vec![(-f64::MAX, 0.0), (f64::MAX, 1.0)],
        }];
        assert!(line_plot_svg_string(&spec, &huge, DEFAULT_SIZE).is_err());
        let wide = [Series {
            label: "wide".into(),
            points: vec![(1e-300, 1e-300), (1e300, 1e300)],
        }];
        assert!(line_plot_svg_string(&log, &wide, DEFAULT_SIZE).is_ok());
        // Unwritable path is an error.
        assert!(line_plot_svg(Path::new("/proc/no/such/dir/x.svg"), &spec, &one).is_err());
    }

    #[test]
    fn tick_labels() {
        assert_eq!(decade_label(-3), "1e-3");
        assert_eq!(decade_label(0), "1");
        assert_eq!(decade_label(4), "1e4");
        assert_eq!(linear_label(0.30000000000000004, 0.1), "0.3");
        assert_eq!(linear_label(1e-17, 0.1), "0");
        assert_eq!(linear_label(2.5e6, 5e5), "2.5e6");
        assert_eq!(linear_label(40.0, 20.0), "40");
        let a = Axis::log(-3.0, -1e-12);
        assert_eq!((a.lo, a.hi), (-3.0, 0.0));
        assert_eq!(a.bold, vec![-3.0, -2.0, -1.0, 0.0]);
        let a = Axis::linear(0.0, 1.0).unwrap();
        assert_eq!(a.step, 0.2);
    }

    /// Writes a sample plot for visual inspection when `ANCF_PLOT_SAMPLE`
    /// names an output file.
    #[test]
    fn sample_plot_for_inspection() {
        let Ok(path) = std::env::var("ANCF_PLOT_SAMPLE") else {
            return;
        };
        let spec = PlotSpec {
            title: "Plate centre deflection: mesh convergence",
            x_label: "element size h / L",
            y_label: "relative error |w - w_ref| / |w_ref|",
            log_x: true,
            log_y: true,
        };
        let mut series = convergence();
        series.push(Series {
            label: "diverged run".into(),
            points: vec![(1.0, f64::NAN)],
        });
        line_plot_svg(Path::new(&path), &spec, &series).unwrap();
    }
}

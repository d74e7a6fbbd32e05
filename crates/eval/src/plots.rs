//! Convergence and timing plots of a run, drawn with plotters into an RGB buffer and written as
//! PNG (atomically, like every file here). Text uses DejaVu Sans bundled in `assets/` and
//! registered with `plotters::style::register_font`, so nothing is looked up at run time
//! (no fontconfig, no system fonts) and the plots look the same on every machine.
//!
//! Every plot shows every mode the rows have (unguided, vct, learn; a two-mode run shows two),
//! each in its own colour and named in the legend: the mean over seeds as a line and the
//! min..max over seeds as a translucent band.

use crate::csv::{FrameRow, Mode};
use crate::image::{ImageError, write_png_rgb8};
use crate::summary::{Stat, per_frame};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// DejaVu Sans 2.37 (Bitstream Vera licence, see `assets/DejaVuSans-LICENSE.txt`).
pub const FONT_TTF: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Registers the bundled font as plotters' "sans-serif" (its default family). Idempotent.
pub fn register_fonts() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        for name in ["sans-serif", "DejaVu Sans"] {
            if plotters::style::register_font(name, FontStyle::Normal, FONT_TTF).is_err() {
                panic!("bundled font assets/DejaVuSans.ttf does not parse");
            }
        }
    });
}

/// Pixel size of a plot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlotSize {
    pub width: u32,
    pub height: u32,
}

impl Default for PlotSize {
    fn default() -> PlotSize {
        PlotSize { width: 960, height: 640 }
    }
}

/// Which error column of [`FrameRow`] a plot shows; its [`ErrorColumn::label`] names the axis.
pub use crate::metrics::ErrorMetric as ErrorColumn;

/// The rows that have `column`: FLIP is computed on a subset of frames only
/// ([`crate::metrics::flip_frame`]), and a frame without it is left out of the curve, not
/// drawn as a gap or a zero.
fn rows_with(rows: &[FrameRow], column: ErrorColumn) -> Vec<FrameRow> {
    rows.iter().filter(|r| r.error(column).is_some()).cloned().collect()
}

/// The value of `column` in a row kept by [`rows_with`].
fn value(r: &FrameRow, column: ErrorColumn) -> f64 {
    r.error(column).unwrap_or(f64::NAN)
}

#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("{scene}: no {what} to plot")]
    NoData { scene: String, what: String },
    #[error("{}: drawing failed: {message}", path.display())]
    Draw { path: PathBuf, message: String },
    #[error(transparent)]
    Io(#[from] ImageError),
}

/// Line colour of a mode: matplotlib's tab10 blue, orange and green, the first three of a
/// palette made to stay distinct for colour-blind readers (vct keeps the orange "guided" had).
pub fn mode_color(mode: Mode) -> RGBColor {
    match mode {
        Mode::Unguided => RGBColor(31, 119, 180),
        Mode::Vct => RGBColor(255, 127, 14),
        Mode::Learn => RGBColor(44, 160, 44),
    }
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// Draws into a white RGB buffer and writes it as PNG.
fn render(path: &Path, size: PlotSize, draw: impl FnOnce(&Area) -> DrawResult) -> Result<(), PlotError> {
    register_fonts();
    let mut buf = vec![255u8; size.width as usize * size.height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (size.width, size.height)).into_drawing_area();
        let fail = |e: &dyn std::fmt::Display| PlotError::Draw { path: path.into(), message: e.to_string() };
        draw(&root).map_err(|e| fail(&e))?;
        root.present().map_err(|e| fail(&e))?;
    }
    write_png_rgb8(path, size.width, size.height, &buf)?;
    Ok(())
}

/// One mode's series: x, and the spread of y over seeds.
struct Series {
    mode: Mode,
    points: Vec<(f64, Stat)>,
    seeds: usize,
}

fn series(
    rows: &[FrameRow],
    scene: &str,
    x: impl Fn(&FrameRow) -> f64 + Copy,
    y: impl Fn(&FrameRow) -> f64 + Copy,
) -> Vec<Series> {
    Mode::ALL
        .iter()
        .filter_map(|&mode| {
            let ys = per_frame(rows, scene, mode, y);
            if ys.is_empty() {
                return None;
            }
            let xs = per_frame(rows, scene, mode, x);
            let points = xs.iter().zip(&ys).map(|((_, xs), (_, ys))| (xs.mean, *ys)).collect();
            let seeds = ys.iter().map(|(_, s)| s.n).max().unwrap_or(0);
            Some(Series { mode, points, seeds })
        })
        .collect()
}

/// The finite (and, for a log axis, positive) extent of values.
fn extent(values: impl Iterator<Item = f64>, log: bool) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    (lo <= hi).then_some((lo, hi))
}

/// A log axis range with a margin, spanning at least a factor 3 so that a 1-2-5 tick falls in it.
fn log_range(lo: f64, hi: f64) -> (f64, f64) {
    // Zero, negative or non-finite values have no place on a log axis (a broken timer can
    // report 0 ms, i.e. infinite FPS): fall back to a decade around whatever is usable.
    let (lo, hi) = match (lo.is_finite() && lo > 0.0, hi.is_finite() && hi > 0.0) {
        (true, true) => (lo, hi),
        (true, false) => (lo, lo * 10.0),
        (false, true) => (hi / 10.0, hi),
        (false, false) => (0.1, 1.0),
    };
    let (mut lo, mut hi) = (lo / 1.2, hi * 1.2);
    if hi / lo < 3.0 {
        let c = (lo * hi).sqrt();
        (lo, hi) = (c / 3f64.sqrt(), c * 3f64.sqrt());
    }
    (lo, hi)
}

/// Ticks of a log axis: labelled ones at 1, 2, 5 x 10^k (only 10^k when the range is wide),
/// grid lines at 1..9 x 10^k. (plotters' own log ticks skip everything below the first decade.)
fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    // Also called for linear axes, whose range may start at 0.
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return (Vec::new(), Vec::new());
    }
    let (e0, e1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let wide = e1 - e0 > 4;
    let (mut bold, mut light) = (Vec::new(), Vec::new());
    for e in e0..=e1 {
        for m in 1..=9 {
            let v = f64::from(m) * 10f64.powi(e);
            if v < lo || v > hi {
                continue;
            }
            if m == 1 || (!wide && (m == 2 || m == 5)) {
                bold.push(v);
            } else if e1 - e0 <= 8 {
                light.push(v);
            }
        }
    }
    (bold, light)
}

/// A tick value on a log axis: plain decimals near 1, `5e-6` style far from it.
fn log_label(v: &f64) -> String {
    if *v <= 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let e = v.log10().floor() as i32;
    let m = (v / 10f64.powi(e) * 1000.0).round() / 1000.0;
    if (-3..=3).contains(&e) {
        let digits = (-e).max(0) as usize + usize::from(m != m.round());
        format!("{v:.digits$}")
    } else if m == m.round() {
        format!("{m:.0}e{e}")
    } else {
        format!("{m}e{e}")
    }
}

fn short(v: &f64) -> String {
    if v.abs() >= 100.0 || *v == v.round() {
        format!("{v:.0}")
    } else if v.abs() >= 1.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

/// A linear range with a margin, never empty.
fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let m = if hi > lo { (hi - lo) * frac } else { lo.abs().max(1.0) * 0.1 };
    (lo - m, hi + m)
}

struct Axes<'s> {
    title: String,
    x_desc: &'s str,
    y_desc: &'s str,
    x: (f64, f64),
    y: (f64, f64),
    x_log: bool,
    y_log: bool,
}

/// The largest font size up to `max` at which `text` fits in `width` pixels (at least 8).
fn fit_font(area: &Area, text: &str, max: f64, width: u32) -> f64 {
    let mut size = max;
    while size > 8.0 {
        match area.estimate_text_size(text, &("sans-serif", size).into_text_style(area)) {
            Ok((tw, _)) if tw > width => size -= 1.0,
            _ => break,
        }
    }
    size
}

/// How a legend entry is drawn.
#[derive(Clone, Copy)]
enum Swatch {
    Band,
    Line,
    Dashed,
}

/// A horizontal grey dashed line: the reference's noise floor on the error plots, the level
/// below which a measured error says nothing about the image.
pub struct Floor {
    pub value: f64,
    pub label: String,
}

/// Draws `banded` series (min..max band, mean line with markers), `dashed` series (mean
/// only) and an optional `floor` line on axes `ax`, with the legend in a panel right of the
/// plot where it hides no data.
fn draw_plot(
    root: &Area,
    ax: &Axes,
    banded: &[Series],
    dashed: &[(Series, String)],
    floor: Option<&Floor>,
) -> DrawResult {
    let (w, _) = root.dim_in_pixel();
    let title_size = fit_font(root, &ax.title, 24.0, w.saturating_sub(16));
    let area = root.margin(10, 0, 0, 0).titled(&ax.title, ("sans-serif", title_size))?;
    let legend_w = (w / 3).min(250);
    let (main, side) = area.split_horizontally(w - legend_w);
    let mut legend: Vec<(Swatch, RGBColor, String)> = Vec::new();
    // Generic over the four linear/log combinations, which have different coordinate types.
    macro_rules! with_chart {
        ($xr:expr, $yr:expr) => {{
            let mut chart = ChartBuilder::on(&main)
                .margin_top(8)
                .margin_left(12)
                .margin_right(16)
                .margin_bottom(8)
                .x_label_area_size(50)
                .y_label_area_size(76)
                .build_cartesian_2d($xr, $yr)?;
            chart
                .configure_mesh()
                .x_desc(ax.x_desc)
                .y_desc(ax.y_desc)
                .label_style(("sans-serif", 15))
                .axis_desc_style(("sans-serif", 17))
                // A linear x axis is always frames: label whole frames only.
                .x_labels(((ax.x.1 - ax.x.0).round() as usize).clamp(2, 10))
                .x_label_formatter(&|v| {
                    if ax.x_log {
                        log_label(v)
                    } else if v.fract() == 0.0 {
                        format!("{v:.0}")
                    } else {
                        String::new()
                    }
                })
                .y_label_formatter(&|v| if ax.y_log { log_label(v) } else { short(v) })
                .light_line_style(RGBColor(238, 238, 238))
                .bold_line_style(RGBColor(200, 200, 200))
                .draw()?;
            let ok = |p: &(f64, f64)| {
                p.0.is_finite() && p.1.is_finite() && (!ax.y_log || p.1 > 0.0) && (!ax.x_log || p.0 > 0.0)
            };
            for s in banded {
                let c = mode_color(s.mode);
                let mut band: Vec<(f64, f64)> = s.points.iter().map(|(x, st)| (*x, st.min)).collect();
                band.extend(s.points.iter().rev().map(|(x, st)| (*x, st.max)));
                band.retain(ok);
                if s.seeds > 1 && band.len() >= 3 {
                    chart.draw_series(std::iter::once(Polygon::new(band, c.mix(0.22).filled())))?;
                    legend.push((Swatch::Band, c, format!("{} min–max", s.mode)));
                }
            }
            for s in banded {
                let c = mode_color(s.mode);
                let mean: Vec<(f64, f64)> = s.points.iter().map(|(x, st)| (*x, st.mean)).filter(ok).collect();
                chart.draw_series(LineSeries::new(mean.clone(), c.stroke_width(3)))?;
                if mean.len() <= 60 {
                    chart.draw_series(mean.iter().map(|p| Circle::new(*p, 3, c.filled())))?;
                }
                legend.push((Swatch::Line, c, format!("{} mean", s.mode)));
            }
            for (s, label) in dashed {
                let c = mode_color(s.mode);
                let mean: Vec<(f64, f64)> = s.points.iter().map(|(x, st)| (*x, st.mean)).filter(ok).collect();
                chart.draw_series(DashedLineSeries::new(mean, 7, 5, c.stroke_width(2)))?;
                legend.push((Swatch::Dashed, c, label.clone()));
            }
            if let Some(f) = floor.filter(|f| ok(&(ax.x.0, f.value))) {
                let c = RGBColor(110, 110, 110);
                let line = vec![(ax.x.0, f.value), (ax.x.1, f.value)];
                chart.draw_series(DashedLineSeries::new(line, 7, 5, c.stroke_width(2)))?;
                legend.push((Swatch::Dashed, c, f.label.clone()));
            }
        }};
    }
    let (x0, x1) = ax.x;
    let (y0, y1) = ax.y;
    let (xb, xl) = log_ticks(x0, x1);
    let (yb, yl) = log_ticks(y0, y1);
    match (ax.x_log, ax.y_log) {
        (false, false) => with_chart!(x0..x1, y0..y1),
        (false, true) => with_chart!(x0..x1, (y0..y1).log_scale().with_key_points(yb).with_light_points(yl)),
        (true, false) => with_chart!((x0..x1).log_scale().with_key_points(xb).with_light_points(xl), y0..y1),
        (true, true) => with_chart!(
            (x0..x1).log_scale().with_key_points(xb).with_light_points(xl),
            (y0..y1).log_scale().with_key_points(yb).with_light_points(yl)
        ),
    }
    let seeds = banded.iter().map(|s| s.seeds).max().unwrap_or(0);
    draw_legend(&side, &legend, seeds, legend_w)
}

/// The legend panel right of the plot: the seed count, then one swatch and label per entry,
/// the font shrunk until the longest label fits `legend_w`.
fn draw_legend(
    side: &Area,
    legend: &[(Swatch, RGBColor, String)],
    seeds: usize,
    legend_w: u32,
) -> DrawResult {
    let longest = legend.iter().map(|l| l.2.as_str()).max_by_key(|l| l.len()).unwrap_or("");
    let font =
        ("sans-serif", fit_font(side, longest, 15.0, legend_w.saturating_sub(50))).into_font().color(&BLACK);
    let head = ("sans-serif", 15).into_font().color(&RGBColor(90, 90, 90));
    side.draw_text(&format!("{seeds} seed{}", if seeds == 1 { "" } else { "s" }), &head, (8, 14))?;
    for (i, (swatch, c, label)) in legend.iter().enumerate() {
        let y = 46 + 26 * i as i32;
        let (x0, x1) = (8, 38);
        match swatch {
            Swatch::Band => side.draw(&Rectangle::new([(x0, y - 7), (x1, y + 7)], c.mix(0.22).filled()))?,
            Swatch::Line => {
                side.draw(&PathElement::new(vec![(x0, y), (x1, y)], c.stroke_width(3)))?;
                side.draw(&Circle::new(((x0 + x1) / 2, y), 3, c.filled()))?;
            }
            Swatch::Dashed => {
                side.draw(&PathElement::new(vec![(x0, y), (x0 + 9, y)], c.stroke_width(2)))?;
                side.draw(&PathElement::new(vec![(x0 + 15, y), (x1, y)], c.stroke_width(2)))?;
            }
        }
        side.draw_text(label, &font, (x1 + 8, y - 8))?;
    }
    Ok(())
}

fn no_data(scene: &str, what: &str) -> PlotError {
    PlotError::NoData { scene: scene.into(), what: what.into() }
}

fn frame_range(series: &[Series]) -> (f64, f64) {
    let hi = series.iter().flat_map(|s| s.points.iter().map(|p| p.0)).fold(1.0, f64::max);
    (0.5, hi + 0.5)
}

/// Error of the running mean against the reference per frame, log y, with the reference's
/// noise floor of that error if given.
pub fn plot_error_vs_frame(
    path: &Path,
    rows: &[FrameRow],
    scene: &str,
    column: ErrorColumn,
    floor: Option<&Floor>,
    size: PlotSize,
) -> Result<(), PlotError> {
    let rows = rows_with(rows, column);
    let s = series(&rows, scene, |r| f64::from(r.frame), |r| value(r, column));
    let values = s.iter().flat_map(|s| s.points.iter().flat_map(|(_, st)| [st.min, st.max, st.mean]));
    let (lo, hi) =
        extent(values.chain(floor.map(|f| f.value)), true).ok_or_else(|| no_data(scene, column.label()))?;
    let ax = Axes {
        title: format!("{scene}: {} vs frame", column.label()),
        x_desc: "frame (1 spp each)",
        y_desc: column.label(),
        x: frame_range(&s),
        y: log_range(lo, hi),
        x_log: false,
        y_log: true,
    };
    render(path, size, |root| draw_plot(root, &ax, &s, &[], floor))
}

/// Frames per second per frame: from GPU time (line and band) and from wall time (dashed mean).
pub fn plot_fps_vs_frame(
    path: &Path,
    rows: &[FrameRow],
    scene: &str,
    size: PlotSize,
) -> Result<(), PlotError> {
    let s = series(rows, scene, |r| f64::from(r.frame), |r| 1000.0 / r.gpu_ms);
    let wall = series(rows, scene, |r| f64::from(r.frame), |r| 1000.0 / r.wall_ms);
    let all =
        s.iter().chain(&wall).flat_map(|s| s.points.iter().flat_map(|(_, st)| [st.min, st.max, st.mean]));
    let (lo, hi) = extent(all, false).ok_or_else(|| no_data(scene, "frame times"))?;
    let (lo, hi) = padded(lo, hi, 0.08);
    let ax = Axes {
        title: format!("{scene}: frames per second (GPU time; dashed: wall clock)"),
        x_desc: "frame",
        y_desc: "frames per second",
        x: frame_range(&s),
        y: (lo.max(0.0), hi),
        x_log: false,
        y_log: false,
    };
    let dashed: Vec<(Series, String)> = wall
        .into_iter()
        .map(|w| {
            let label = format!("{} wall-clock", w.mode);
            (w, label)
        })
        .collect();
    render(path, size, |root| draw_plot(root, &ax, &s, &dashed, None))
}

/// Error against cumulative GPU time (mean over seeds), log-log: the equal-time comparison.
pub fn plot_error_vs_time(
    path: &Path,
    rows: &[FrameRow],
    scene: &str,
    column: ErrorColumn,
    floor: Option<&Floor>,
    size: PlotSize,
) -> Result<(), PlotError> {
    let rows = rows_with(rows, column);
    let s = series(&rows, scene, |r| r.cum_gpu_ms / 1000.0, |r| value(r, column));
    let values = s.iter().flat_map(|s| s.points.iter().flat_map(|(_, st)| [st.min, st.max, st.mean]));
    let (ylo, yhi) =
        extent(values.chain(floor.map(|f| f.value)), true).ok_or_else(|| no_data(scene, column.label()))?;
    let (xlo, xhi) = extent(s.iter().flat_map(|s| s.points.iter().map(|p| p.0)), true)
        .ok_or_else(|| no_data(scene, "GPU times"))?;
    let ax = Axes {
        title: format!("{scene}: {} vs GPU time (equal-time view)", column.label()),
        x_desc: "cumulative GPU time [s]",
        y_desc: column.label(),
        x: log_range(xlo, xhi),
        y: log_range(ylo, yhi),
        x_log: true,
        y_log: true,
    };
    render(path, size, |root| draw_plot(root, &ax, &s, &[], floor))
}

/// The plots of one scene.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenePlots {
    pub mse_vs_frame: PathBuf,
    pub fps_vs_frame: PathBuf,
    pub mse_vs_time: PathBuf,
    /// FLIP against GPU time, if the scene's rows have FLIP.
    pub flip_vs_time: Option<PathBuf>,
}

/// Writes `{scene}-mse-frame.png`, `{scene}-fps-frame.png`, `{scene}-mse-time.png` and, where
/// the rows have FLIP, `{scene}-flip-time.png` in `dir`; `mse_floor` is the reference's noise
/// floor of the (linear) MSE.
pub fn plot_scene(
    dir: &Path,
    rows: &[FrameRow],
    scene: &str,
    mse_floor: Option<f64>,
    size: PlotSize,
) -> Result<ScenePlots, PlotError> {
    let floor = mse_floor.map(|value| Floor { value, label: "reference noise".into() });
    let p = ScenePlots {
        mse_vs_frame: dir.join(format!("{scene}-mse-frame.png")),
        fps_vs_frame: dir.join(format!("{scene}-fps-frame.png")),
        mse_vs_time: dir.join(format!("{scene}-mse-time.png")),
        flip_vs_time: rows
            .iter()
            .any(|r| r.scene == scene && r.flip.is_some())
            .then(|| dir.join(format!("{scene}-flip-time.png"))),
    };
    plot_error_vs_frame(&p.mse_vs_frame, rows, scene, ErrorColumn::Mse, floor.as_ref(), size)?;
    plot_fps_vs_frame(&p.fps_vs_frame, rows, scene, size)?;
    plot_error_vs_time(&p.mse_vs_time, rows, scene, ErrorColumn::Mse, floor.as_ref(), size)?;
    if let Some(path) = &p.flip_vs_time {
        plot_error_vs_time(path, rows, scene, ErrorColumn::Flip, None, size)?;
    }
    Ok(p)
}

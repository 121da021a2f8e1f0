//! PNG figures with plotters and an embedded font (DejaVu Sans, `assets/fonts`), so that no
//! system font packages are needed: log-log convergence charts, panels of time series (the
//! paper's Figs. 4-9), semi-log charts of the Lyapunov function and its parts, and a Monte
//! Carlo study's histogram and scatter.

use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// Registers the embedded font as `sans-serif` (once per process).
pub fn register_embedded_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is a valid TrueType file, so registration cannot fail on its data.
        let _ = register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// A plotting failure, with the file it concerns.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw {path}: {reason}")]
pub struct PlotError {
    pub path: String,
    pub reason: String,
}

fn err(path: &Path, e: impl std::fmt::Display) -> PlotError {
    PlotError {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}

/// A named series of points.
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// A log-log chart of several series (points with non-positive coordinates are dropped).
pub fn loglog(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<(), PlotError> {
    register_embedded_font();
    let pts: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
        .collect();
    if pts.is_empty() {
        return Err(err(path, "no positive data to draw on log axes"));
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in &pts {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        y0 = y0.min(*y);
        y1 = y1.max(*y);
    }
    let root = BitMapBackend::new(path, (1200, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 28))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d(
            (x0 / 1.5..x1 * 1.5).log_scale(),
            (y0 / 3.0..y1 * 3.0).log_scale(),
        )
        .map_err(|e| err(path, e))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 22))
        .x_labels(12)
        .y_labels(12)
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .x_label_formatter(&|v| format!("{v:.3}"))
        .draw()
        .map_err(|e| err(path, e))?;
    for (i, s) in series.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        let data: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
            .collect();
        chart
            .draw_series(LineSeries::new(data.clone(), color.stroke_width(2)))
            .map_err(|e| err(path, e))?
            .label(&s.name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 25, y)], color.stroke_width(3))
            });
        chart
            .draw_series(data.iter().map(|p| Circle::new(*p, 5, color.filled())))
            .map_err(|e| err(path, e))?;
    }
    draw_legend(&mut chart, path, 18)?;
    root.present().map_err(|e| err(path, e))?;
    Ok(())
}

/// A chart of several series on linear axes, lines, and `marked` as circles.
pub fn lines(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    marked: &[Series],
) -> Result<(), PlotError> {
    register_embedded_font();
    let all: Vec<&Series> = series.iter().chain(marked).collect();
    let range = |f: fn(&(f64, f64)) -> f64| {
        let v: Vec<f64> = all
            .iter()
            .flat_map(|s| s.points.iter().map(f))
            .filter(|x| x.is_finite())
            .collect();
        (!v.is_empty()).then(|| {
            (
                v.iter().copied().fold(f64::INFINITY, f64::min),
                v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            )
        })
    };
    let (Some((x0, x1)), Some((y0, y1))) = (range(|p| p.0), range(|p| p.1)) else {
        return Err(err(path, "no finite data to draw"));
    };
    let (x1, pad) = (
        if x1 > x0 { x1 } else { x0 + 1.0 },
        0.05 * (y1 - y0).max(1e-12),
    );
    let root = BitMapBackend::new(path, (1200, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 28))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(100)
        .build_cartesian_2d(x0..x1, y0 - pad..y1 + pad)
        .map_err(|e| err(path, e))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 22))
        .draw()
        .map_err(|e| err(path, e))?;
    for (i, s) in series.iter().enumerate() {
        let data: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        draw_line(&mut chart, path, i, &s.name, data, 2)?;
    }
    for (i, s) in marked.iter().enumerate() {
        let color = Palette99::pick(series.len() + i).to_rgba();
        chart
            .draw_series(s.points.iter().map(|p| Circle::new(*p, 7, color.filled())))
            .map_err(|e| err(path, e))?
            .label(&s.name)
            .legend(move |(x, y)| Circle::new((x + 12, y), 6, color.filled()));
    }
    draw_legend(&mut chart, path, 18)?;
    root.present().map_err(|e| err(path, e))?;
    Ok(())
}

/// Size of the time-series figures: the paper's four panels need room to be read.
pub const FIGURE_SIZE: (u32, u32) = (1600, 1100);

/// One panel of a time-series figure.
pub struct Panel {
    pub title: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

// Long runs have 10^5 samples; a panel is ~1500 pixels wide. Keeping each bucket's first,
// minimum and maximum points draws the same envelope from a few thousand points, peaks
// included.
fn decimate(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    if points.len() <= 3 * buckets {
        return points.to_vec();
    }
    let per = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(3 * buckets + 1);
    for chunk in points.chunks(per) {
        let (mut lo, mut hi) = (chunk[0], chunk[0]);
        for p in chunk {
            if p.1 < lo.1 {
                lo = *p;
            }
            if p.1 > hi.1 {
                hi = *p;
            }
        }
        let mut three = [chunk[0], lo, hi];
        three.sort_by(|a, b| a.0.total_cmp(&b.0));
        out.extend_from_slice(&three);
    }
    out.push(*points.last().expect("non-empty"));
    out
}

fn finite_range(series: &[Series], f: impl Fn(&(f64, f64)) -> Option<f64>) -> Option<(f64, f64)> {
    let mut r: Option<(f64, f64)> = None;
    for v in series.iter().flat_map(|s| s.points.iter()).filter_map(f) {
        if v.is_finite() {
            r = Some(r.map_or((v, v), |(a, b)| (a.min(v), b.max(v))));
        }
    }
    r
}

/// Tick labels with as many decimals as the axis span needs, and no "-0.000".
fn tick_formatter(lo: f64, hi: f64) -> impl Fn(&f64) -> String {
    let span = (hi - lo).abs().max(f64::MIN_POSITIVE);
    let decimals = (1.0 - (span / 5.0).log10().floor()).clamp(0.0, 12.0) as usize;
    move |v: &f64| {
        if v.abs() < 1e-9 * span {
            "0".into()
        } else if !(1e-4..=1e5).contains(&span) {
            format!("{v:.2e}")
        } else {
            format!("{v:.decimals$}")
        }
    }
}

// A time series as a line with its legend entry, in the i-th palette colour.
fn draw_line<'a, DB, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    path: &Path,
    i: usize,
    name: &str,
    points: Vec<(f64, f64)>,
    width: u32,
) -> Result<(), PlotError>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let color = Palette99::pick(i).to_rgba();
    chart
        .draw_series(LineSeries::new(points, color.stroke_width(width)))
        .map_err(|e| err(path, e))?
        .label(name)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 25, y)], color.stroke_width(3)));
    Ok(())
}

// The legend box, upper right.
fn draw_legend<'a, DB, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    path: &Path,
    font: u32,
) -> Result<(), PlotError>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", font))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| err(path, e))
}

/// A figure of panels of time series (2 x 2 for four panels), headed by a title (the run
/// and its law) and a subtitle (the parameters).
pub fn time_panels(
    path: &Path,
    title: &str,
    subtitle: &str,
    panels: &[Panel],
) -> Result<(), PlotError> {
    register_embedded_font();
    let root = BitMapBackend::new(path, FIGURE_SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(path, e))?;
    let (head, root) = root.split_vertically(86);
    let centre = |size: u32| {
        ("sans-serif", size)
            .into_text_style(&head)
            .pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Top,
            ))
    };
    let mid = (FIGURE_SIZE.0 / 2) as i32;
    head.draw_text(title, &centre(30), (mid, 10))
        .map_err(|e| err(path, e))?;
    head.draw_text(subtitle, &centre(19), (mid, 52))
        .map_err(|e| err(path, e))?;
    let cols = if panels.len() > 2 { 2 } else { 1 };
    let rows = panels.len().div_ceil(cols);
    let areas = root.split_evenly((rows, cols));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let (t0, t1) = finite_range(&panel.series, |p| Some(p.0)).unwrap_or((0.0, 1.0));
        let (mut y0, mut y1) = finite_range(&panel.series, |p| Some(p.1)).unwrap_or((-1.0, 1.0));
        let pad = 0.06 * (y1 - y0).max(1e-12 * y1.abs().max(1e-300));
        y0 -= pad;
        y1 += pad;
        let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(48)
            .y_label_area_size(96)
            .build_cartesian_2d(t0..t1, y0..y1)
            .map_err(|e| err(path, e))?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc(&panel.y_label)
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .y_label_formatter(&tick_formatter(y0, y1))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| err(path, e))?;
        for (i, s) in panel.series.iter().enumerate() {
            draw_line(&mut chart, path, i, &s.name, decimate(&s.points, 1500), 2)?;
        }
        draw_legend(&mut chart, path, 16)?;
    }
    root.present().map_err(|e| err(path, e))?;
    Ok(())
}

/// A chart against time on a logarithmic y axis spanning `decades` below the largest value.
/// Values below that floor, zero and negative ones included, are drawn on the floor, so a
/// zero crossing shows as a dip to the axis rather than a gap.
pub fn semilogy(
    path: &Path,
    title: &str,
    y_label: &str,
    decades: f64,
    series: &[Series],
) -> Result<(), PlotError> {
    register_embedded_font();
    let positive: Vec<Series> = series
        .iter()
        .map(|s| Series {
            name: s.name.clone(),
            points: s
                .points
                .iter()
                .copied()
                .filter(|p| p.1 > 0.0 && p.1.is_finite())
                .collect(),
        })
        .filter(|s| !s.points.is_empty())
        .collect();
    let Some((_, y1)) = finite_range(&positive, |p| Some(p.1)) else {
        return Err(err(path, "no positive values to draw on a log axis"));
    };
    let (y0, _) = finite_range(&positive, |p| Some(p.1)).expect("non-empty");
    let y0 = y0.max(y1 * 10f64.powf(-decades));
    let (t0, t1) = finite_range(series, |p| Some(p.0)).unwrap_or((0.0, 1.0));
    let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
    let root = BitMapBackend::new(path, FIGURE_SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 28))
        .margin(24)
        .x_label_area_size(60)
        .y_label_area_size(100)
        .build_cartesian_2d(t0..t1, (y0..y1 * 2.0).log_scale())
        .map_err(|e| err(path, e))?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc(y_label)
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 22))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(|e| err(path, e))?;
    for (i, s) in series.iter().enumerate() {
        let data: Vec<(f64, f64)> = s
            .points
            .iter()
            .filter(|p| !p.1.is_nan())
            .map(|p| (p.0, p.1.clamp(y0, y1 * 2.0)))
            .collect();
        // One pixel wide: plotters joins wider strokes with mitres, which spike far past the
        // sharp dips that energies have on a log axis.
        draw_line(&mut chart, path, i, &s.name, decimate(&data, 1500), 1)?;
    }
    draw_legend(&mut chart, path, 18)?;
    root.present().map_err(|e| err(path, e))?;
    Ok(())
}

/// Two panels: a histogram of `values` (`bins` equal bins over their finite range) and a
/// scatter of `values` against `against` (the Monte Carlo study's metric against its most
/// sensitive parameter).
pub fn histogram_and_scatter(
    path: &Path,
    title: &str,
    label: &str,
    values: &[f64],
    against: (&str, &[f64]),
    bins: usize,
) -> Result<(), PlotError> {
    register_embedded_font();
    let pts: Vec<(f64, f64)> = against
        .1
        .iter()
        .zip(values)
        .map(|(&x, &y)| (x, y))
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let range = |f: &dyn Fn(&(f64, f64)) -> f64| {
        let (lo, hi) = pts
            .iter()
            .map(f)
            .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
        let pad = if hi > lo {
            0.05 * (hi - lo)
        } else {
            lo.abs().max(1.0) * 0.05
        };
        (lo - pad, hi + pad)
    };
    if pts.is_empty() {
        return Err(err(path, "no finite values to draw"));
    }
    let (v0, v1) = range(&|p| p.1);
    let (x0, x1) = range(&|p| p.0);
    let width = (v1 - v0) / bins as f64;
    let mut counts = vec![0u32; bins];
    for (_, v) in &pts {
        counts[(((v - v0) / width) as usize).min(bins - 1)] += 1;
    }
    let top = f64::from(counts.iter().copied().max().unwrap_or(1)) * 1.1;
    let root = BitMapBackend::new(path, (1600, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(path, e))?;
    let root = root
        .titled(title, ("sans-serif", 28))
        .map_err(|e| err(path, e))?;
    let (left, right) = root.split_horizontally(800);
    let mut h = ChartBuilder::on(&left)
        .margin(24)
        .x_label_area_size(60)
        .y_label_area_size(80)
        .build_cartesian_2d(v0..v1, 0.0..top)
        .map_err(|e| err(path, e))?;
    h.configure_mesh()
        .x_desc(label)
        .y_desc("samples")
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 22))
        .x_label_formatter(&tick_formatter(v0, v1))
        .draw()
        .map_err(|e| err(path, e))?;
    h.draw_series(counts.iter().enumerate().map(|(k, &c)| {
        let a = v0 + k as f64 * width;
        Rectangle::new(
            [(a, 0.0), (a + width, f64::from(c))],
            BLUE.mix(0.6).filled(),
        )
    }))
    .map_err(|e| err(path, e))?;
    let mut sc = ChartBuilder::on(&right)
        .margin(24)
        .x_label_area_size(60)
        .y_label_area_size(100)
        .build_cartesian_2d(x0..x1, v0..v1)
        .map_err(|e| err(path, e))?;
    sc.configure_mesh()
        .x_desc(against.0)
        .y_desc(label)
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 22))
        .x_label_formatter(&tick_formatter(x0, x1))
        .y_label_formatter(&tick_formatter(v0, v1))
        .draw()
        .map_err(|e| err(path, e))?;
    sc.draw_series(
        pts.iter()
            .map(|&p| Circle::new(p, 3, RED.mix(0.5).filled())),
    )
    .map_err(|e| err(path, e))?;
    root.present().map_err(|e| err(path, e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_every_peak() {
        let pts: Vec<(f64, f64)> = (0..100_000)
            .map(|i| {
                let t = i as f64 * 1e-3;
                (t, (7.0 * t).sin() + if i == 54_321 { 5.0 } else { 0.0 })
            })
            .collect();
        let d = decimate(&pts, 1000);
        assert!(d.len() <= 3001 + 1, "{}", d.len());
        let max = d.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = d.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert_eq!(max, pts[54_321].1);
        assert_eq!(min, pts.iter().map(|p| p.1).fold(f64::MAX, f64::min));
        assert!(d.windows(2).all(|w| w[0].0 <= w[1].0), "time stays ordered");
    }
}

//! PNG plots (plotters, bitmap backend) using the embedded DejaVu Sans font, so no system
//! fonts are needed. Images are rendered to a temporary `.png` next to the target and renamed
//! into place, so a crash never leaves a truncated image under the final name.

use super::atomic::{commit_temp, temp_path_for};
use plotters::chart::SeriesLabelPosition;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::path::Path;
use std::sync::OnceLock;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
const W: u32 = 1000;
const H: u32 = 700;
const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// Plotting errors.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Nothing to draw (no series, or all series empty).
    #[error("no data to plot")]
    NoData,
    /// A NaN or infinite coordinate or value.
    #[error("non-finite data in '{0}'")]
    NonFinite(String),
    /// Points and values differ in length.
    #[error("{0} points but {1} values")]
    LengthMismatch(usize, usize),
    /// The embedded font could not be loaded.
    #[error("embedded font could not be registered")]
    Font,
    /// The plotting library failed.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// Writing the file failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for PlotError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        PlotError::Draw(e.to_string())
    }
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Style {
    /// Solid line.
    #[default]
    Line,
    /// Dashed line.
    Dashed,
    /// Markers only.
    Points,
}

/// One named curve; its colour is `palette[index % 8]` by position in the series list unless
/// `color` picks a palette entry (so that e.g. SPH and FEM of one quantity share a colour).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// (x, y) data.
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    pub style: Style,
    /// Palette index overriding the position.
    pub color: Option<usize>,
}

impl Series {
    /// Convenience constructor.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Self {
        Self {
            name: name.into(),
            points,
            style,
            color: None,
        }
    }

    /// The same series drawn in palette colour `k`.
    pub fn with_color(mut self, k: usize) -> Self {
        self.color = Some(k);
        self
    }
}

fn ensure_font() -> Result<(), PlotError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| register_font("sans-serif", FontStyle::Normal, FONT).is_ok());
    ok.then_some(()).ok_or(PlotError::Font)
}

/// `(lo, hi)` of `it` widened by 5 % (by half its magnitude when degenerate); an error if
/// the range is not representable (plotters would loop forever on infinite spans).
fn range(it: impl Iterator<Item = f64>) -> Result<(f64, f64), PlotError> {
    let (lo, hi) = it.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let (span, mag) = (hi - lo, lo.abs().max(hi.abs()));
    let pad = if span > 1e-9 * mag {
        0.05 * span
    } else {
        0.5 * mag.max(1e-12)
    };
    checked(lo - pad, hi + pad)
}

fn checked(lo: f64, hi: f64) -> Result<(f64, f64), PlotError> {
    match (hi - lo).is_finite() && hi > lo {
        true => Ok((lo, hi)),
        false => Err(PlotError::NonFinite("axis range".into())),
    }
}

/// Render with `draw` into a temporary PNG next to `path`, then fsync and rename it.
fn render(
    path: &Path,
    draw: impl FnOnce(&DrawingArea<BitMapBackend, Shift>) -> Result<(), PlotError>,
) -> Result<(), PlotError> {
    ensure_font()?;
    let tmp = temp_path_for(path, ".png");
    let res = (|| {
        let root = BitMapBackend::new(&tmp, (W, H)).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
        Ok(())
    })();
    match res {
        Ok(()) => Ok(commit_temp(&tmp, path)?),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// Line plot of `series` (1000x700 PNG) with automatic ranges, legend and axis labels.
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<(), PlotError> {
    if series.iter().all(|s| s.points.is_empty()) {
        return Err(PlotError::NoData);
    }
    if let Some(s) = series.iter().find(|s| {
        s.points
            .iter()
            .any(|p| !(p.0.is_finite() && p.1.is_finite()))
    }) {
        return Err(PlotError::NonFinite(s.name.clone()));
    }
    let all = || series.iter().flat_map(|s| s.points.iter());
    let (x0, x1) = range(all().map(|p| p.0))?;
    let (y0, y1) = range(all().map(|p| p.1))?;
    render(path, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 28))
            .margin(20)
            .x_label_area_size(55)
            .y_label_area_size(90)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 20))
            .draw()?;
        for (i, s) in series
            .iter()
            .enumerate()
            .filter(|(_, s)| !s.points.is_empty())
        {
            let st =
                ShapeStyle::from(PALETTE[s.color.unwrap_or(i) % PALETTE.len()]).stroke_width(2);
            let pts = s.points.iter().copied();
            let seg = move |(x, y): (i32, i32)| PathElement::new(vec![(x, y), (x + 24, y)], st);
            match s.style {
                Style::Line => chart.draw_series(LineSeries::new(pts, st))?.legend(seg),
                // the legend's sample is dashed too, so SPH and a reference of one colour
                // can be told apart
                Style::Dashed => chart
                    .draw_series(DashedLineSeries::new(pts, 10, 6, st))?
                    .legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (9, 0)], st)
                            + PathElement::new(vec![(15, 0), (24, 0)], st)
                    }),
                Style::Points => chart
                    .draw_series(pts.map(|p| Circle::new(p, 3, st.filled())))?
                    .legend(move |(x, y)| Circle::new((x + 12, y), 3, st.filled())),
            }
            .label(s.name.as_str());
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 16))
            .draw()?;
        Ok(())
    })
}

/// Blue (t = 0) to red (t = 1) colormap.
pub fn blue_red(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.5
    };
    let g = 90.0 * (1.0 - (2.0 * t - 1.0).abs());
    RGBColor((255.0 * t) as u8, g as u8, (255.0 * (1.0 - t)) as u8)
}

/// Compact tick text: plain for moderate magnitudes, 3 significant digits otherwise.
fn tick(v: f64) -> String {
    if v == 0.0 || (1e-2..1e4).contains(&v.abs()) {
        format!("{}", (v * 1e4).round() / 1e4)
    } else {
        format!("{v:.2e}")
    }
}

/// Particles coloured by `values` (blue = min, red = max) with equal axis scaling and a
/// colour bar labelled `colorbar_label` (1000x700 PNG).
pub fn scatter_field_plot(
    path: &Path,
    title: &str,
    points: &[[f64; 2]],
    values: &[f64],
    colorbar_label: &str,
) -> Result<(), PlotError> {
    if points.len() != values.len() {
        return Err(PlotError::LengthMismatch(points.len(), values.len()));
    }
    if points.is_empty() {
        return Err(PlotError::NoData);
    }
    if points
        .iter()
        .flatten()
        .chain(values)
        .any(|v| !v.is_finite())
    {
        return Err(PlotError::NonFinite(title.to_string()));
    }
    let (vmin, vmax) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let (cb0, cb1) = if vmax - vmin > 1e-9 * vmin.abs().max(vmax.abs()) {
        checked(vmin, vmax)?
    } else {
        range([vmin].into_iter())?
    };
    let (x0, x1) = range(points.iter().map(|p| p[0]))?;
    let (y0, y1) = range(points.iter().map(|p| p[1]))?;
    render(path, |root| {
        let root = root.titled(title, ("sans-serif", 28))?;
        let (left, right) = root.split_horizontally(W - 170);
        let (m, xa, ya) = (15u32, 50u32, 90u32);
        let (w, h) = left.dim_in_pixel();
        let (pw, ph) = ((w - 2 * m - ya) as f64, (h - 2 * m - xa) as f64);
        // Equal aspect: widen whichever range is too short for its pixel extent.
        let scale = ((x1 - x0) / pw).max((y1 - y0) / ph);
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let (x0, x1) = checked(cx - 0.5 * scale * pw, cx + 0.5 * scale * pw)?;
        let (y0, y1) = checked(cy - 0.5 * scale * ph, cy + 0.5 * scale * ph)?;
        let mut chart = ChartBuilder::on(&left)
            .margin(m)
            .x_label_area_size(xa)
            .y_label_area_size(ya)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .label_style(("sans-serif", 16))
            .draw()?;
        let r = (0.35 * pw / (points.len() as f64).sqrt()).clamp(1.0, 6.0) as i32;
        chart.draw_series(points.iter().zip(values).map(|(p, &v)| {
            Circle::new((p[0], p[1]), r, blue_red((v - cb0) / (cb1 - cb0)).filled())
        }))?;
        let mut bar = ChartBuilder::on(&right)
            .margin(m)
            .margin_left(10)
            .x_label_area_size(xa)
            .y_label_area_size(110)
            .build_cartesian_2d(0.0..1.0, cb0..cb1)?;
        bar.configure_mesh()
            .disable_x_mesh()
            .disable_x_axis()
            .disable_y_mesh()
            .y_desc(colorbar_label)
            .y_label_formatter(&|v| tick(*v))
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 18))
            .draw()?;
        let n = 128;
        let dv = (cb1 - cb0) / n as f64;
        bar.draw_series((0..n).map(|k| {
            let v = cb0 + k as f64 * dv;
            Rectangle::new(
                [(0.0, v), (1.0, v + dv)],
                blue_red((k as f64 + 0.5) / n as f64).filled(),
            )
        }))?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::atomic::tests::tmpdir;

    fn is_png(p: &Path) -> bool {
        let b = std::fs::read(p).unwrap();
        b.len() > 1000 && b.starts_with(b"\x89PNG\r\n\x1a\n")
    }

    #[test]
    fn plots_and_errors() {
        let d = tmpdir("plot");
        let xs: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
        let s = vec![
            Series::new(
                "sin",
                xs.iter().map(|&x| (x, x.sin())).collect(),
                Style::Line,
            ),
            Series::new(
                "cos",
                xs.iter().map(|&x| (x, x.cos())).collect(),
                Style::Dashed,
            ),
            Series::new(
                "data",
                xs.iter().map(|&x| (x, 0.5 * x.sin())).collect(),
                Style::Points,
            ),
        ];
        let p = d.join("lines.png");
        line_plot(&p, "Test", "t [s]", "y [-]", &s).unwrap();
        assert!(is_png(&p));
        let one = [Series::new("c", vec![(1.0, 2.0)], Style::Line)];
        line_plot(&d.join("const.png"), "c", "x", "y", &one).unwrap();
        let huge = [Series::new(
            "h",
            vec![(-1e308, 0.0), (1e308, 1e-300)],
            Style::Points,
        )];
        assert!(line_plot(&d.join("h.png"), "h", "x", "y", &huge).is_err());
        let hp = [[-1e308, 0.0], [1e308, 1.0]];
        assert!(scatter_field_plot(&d.join("h.png"), "h", &hp, &[0.0, 1.0], "p").is_err());
        let hv = [f64::MAX, -f64::MAX];
        assert!(
            scatter_field_plot(&d.join("h.png"), "h", &[[0.0; 2], [1.0; 2]], &hv, "p").is_err()
        );
        let tiny = [Series::new(
            "t",
            vec![(0.0, 1.0), (1.0, 1.0 + 1e-15)],
            Style::Line,
        )];
        line_plot(&d.join("tiny.png"), "t", "x", "y", &tiny).unwrap();

        assert!(matches!(
            line_plot(&d.join("e.png"), "e", "x", "y", &[]),
            Err(PlotError::NoData)
        ));
        let nan = [Series::new(
            "bad",
            vec![(0.0, f64::NAN), (1.0, 1.0)],
            Style::Line,
        )];
        assert!(matches!(
            line_plot(&d.join("n.png"), "n", "x", "y", &nan),
            Err(PlotError::NonFinite(_))
        ));

        let pts: Vec<[f64; 2]> = (0..400)
            .map(|i| [(i % 20) as f64 * 0.01, (i / 20) as f64 * 0.005])
            .collect();
        let vals: Vec<f64> = pts.iter().map(|p| p[1] * 1e5).collect();
        let q = d.join("field.png");
        scatter_field_plot(&q, "pressure", &pts, &vals, "p [Pa]").unwrap();
        assert!(is_png(&q));
        scatter_field_plot(&d.join("flat.png"), "flat", &pts, &vec![1.0; 400], "p").unwrap();
        assert!(scatter_field_plot(&d.join("x.png"), "x", &pts, &vals[1..], "p").is_err());
        assert!(scatter_field_plot(&d.join("x.png"), "x", &[], &[], "p").is_err());
        let mut v2 = vals.clone();
        v2[3] = f64::INFINITY;
        assert!(scatter_field_plot(&d.join("x.png"), "x", &pts, &v2, "p").is_err());
        // Only the finished PNGs remain: no temp files, nothing for failed plots.
        let mut names: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        names.sort();
        assert_eq!(
            names,
            [
                "const.png",
                "field.png",
                "flat.png",
                "lines.png",
                "tiny.png"
            ]
        );
        let _ = std::fs::remove_dir_all(&d);
    }
}

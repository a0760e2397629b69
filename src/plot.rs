//! Line charts as SVG and PNG, with the bundled DejaVu Sans font (no system font libraries):
//! one function draws on any plotters backend, files are written through a temporary name and
//! a rename so that a failed run leaves no half-written chart.

use anyhow::{Context, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Registers the bundled font as `sans-serif` (plotters panics drawing text without one).
pub fn register_font() {
    REGISTER.call_once(|| {
        // The font is bundled and known to parse; a failure would show as missing text.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// One line of a chart.
#[derive(Clone, Debug)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    /// Draw markers at the points as well as the line.
    pub markers: bool,
}

/// A chart: axes, scales and lines.
#[derive(Clone, Debug)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub log_y: bool,
    pub series: Vec<Series>,
}

const PALETTE: [RGBColor; 10] = [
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

fn transform(v: f64, log: bool) -> Option<f64> {
    if log {
        (v > 0.0 && v.is_finite()).then(|| v.log10())
    } else {
        v.is_finite().then_some(v)
    }
}

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Tick label; on a linear axis a value within 1e-9 of the axis span of zero is `0` (plotters
/// computes ticks in floating point, so zero comes out as e.g. -5.6e-17).
pub(crate) fn tick(v: f64, log: bool, span: f64) -> String {
    if log {
        let r = v.round();
        let x = 10f64.powf(v);
        if (v - r).abs() < 1e-9 {
            format!("1e{}", r as i64)
        } else if (1.0..1e4).contains(&x) {
            // Between decades on an axis of ordinary numbers (a mode count, a size): 2.5, 6.3.
            let s = format!("{x:.1}");
            s.trim_end_matches(".0").to_string()
        } else {
            format!("{:.1e}", 10f64.powf(v))
        }
    } else {
        let a = v.abs();
        if a <= 1e-9 * span {
            return "0".to_string();
        }
        if a != 0.0 && !(1e-3..1e4).contains(&a) {
            format!("{v:.1e}")
        } else {
            format!("{v:.3}")
        }
    }
}

fn draw<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, chart: &Chart) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing the chart: {e:?}");
    area.fill(&WHITE).map_err(err)?;
    let pts: Vec<Vec<(f64, f64)>> = chart
        .series
        .iter()
        .map(|s| {
            s.points
                .iter()
                .filter_map(|&(x, y)| {
                    Some((transform(x, chart.log_x)?, transform(y, chart.log_y)?))
                })
                .collect()
        })
        .collect();
    let (x0, x1) = range(pts.iter().flatten().map(|p| p.0));
    let (y0, y1) = range(pts.iter().flatten().map(|p| p.1));
    let mut ctx = ChartBuilder::on(area)
        .caption(&chart.title, ("sans-serif", 22))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    let (lx, ly) = (chart.log_x, chart.log_y);
    ctx.configure_mesh()
        .x_desc(&chart.x_label)
        .y_desc(&chart.y_label)
        .x_label_formatter(&|v| tick(*v, lx, x1 - x0))
        .y_label_formatter(&|v| tick(*v, ly, y1 - y0))
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()
        .map_err(err)?;
    for (k, (s, p)) in chart.series.iter().zip(&pts).enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        let style = ShapeStyle {
            color: color.to_rgba(),
            filled: false,
            stroke_width: 2,
        };
        ctx.draw_series(LineSeries::new(p.iter().copied(), style))
            .map_err(err)?
            .label(s.name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        if s.markers {
            ctx.draw_series(p.iter().map(|&c| Circle::new(c, 3, color.filled())))
                .map_err(err)?;
        }
    }
    ctx.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)?;
    area.present().map_err(err)?;
    Ok(())
}

/// Something drawn the same way on the SVG and the PNG backend.
pub trait Figure {
    /// Size in pixels.
    fn size(&self) -> (u32, u32);
    /// Draws the whole figure on `area`.
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static;
}

impl Figure for Chart {
    fn size(&self) -> (u32, u32) {
        (1000, 640)
    }
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static,
    {
        draw(area, self)
    }
}

/// Writes `stem.svg` and `stem.png` (1000×640) and returns both paths.
pub fn write_chart(chart: &Chart, stem: &Path) -> anyhow::Result<(PathBuf, PathBuf)> {
    write_figure(chart, stem)
}

/// Writes `stem.svg` and `stem.png` of `figure` and returns both paths.
pub fn write_figure(figure: &impl Figure, stem: &Path) -> anyhow::Result<(PathBuf, PathBuf)> {
    register_font();
    let (w, h) = figure.size();
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    let tmp_svg = stem.with_extension("svg.tmp");
    let tmp_png = stem.with_extension("tmp.png");
    {
        let area = SVGBackend::new(&tmp_svg, (w, h)).into_drawing_area();
        figure.draw(&area)?;
    }
    {
        let area = BitMapBackend::new(&tmp_png, (w, h)).into_drawing_area();
        figure.draw(&area)?;
    }
    std::fs::rename(&tmp_svg, &svg).with_context(|| format!("writing {}", svg.display()))?;
    std::fs::rename(&tmp_png, &png).with_context(|| format!("writing {}", png.display()))?;
    Ok((svg, png))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_valid_svg_and_png() {
        let dir = tempfile::tempdir().unwrap();
        let chart = Chart {
            title: "test".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            log_x: true,
            log_y: true,
            series: vec![Series {
                name: "y = x^2".into(),
                points: (1..10).map(|i| (i as f64, (i * i) as f64)).collect(),
                markers: true,
            }],
        };
        let (svg, png) = write_chart(&chart, &dir.path().join("c")).unwrap();
        if let Ok(keep) = std::env::var("QF_KEEP_CHART") {
            std::fs::copy(&png, keep).unwrap();
        }
        let s = std::fs::read_to_string(svg).unwrap();
        assert!(s.starts_with("<svg") && s.contains("y = x^2"));
        let p = std::fs::read(png).unwrap();
        assert_eq!(&p[..8], b"\x89PNG\r\n\x1a\n");
    }
}

//! A stability map as a figure: panels of cells (setting on a log axis × a row per parameter
//! value or per method), each coloured and lettered by its class, and one legend.

use super::classify::{Class, Failure};
use crate::plot::Figure;
use anyhow::anyhow;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One panel: `columns` are the settings (log axis), `rows` the row labels, bottom to top.
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub columns: Vec<f64>,
    pub rows: Vec<String>,
    /// `(row, setting, class)`.
    pub cells: Vec<(usize, f64, Class)>,
}

/// Panels on a grid of `cols` columns, a title above and the legend below.
pub struct MapFigure {
    pub title: String,
    pub panels: Vec<Panel>,
    pub cols: usize,
    pub panel_size: (u32, u32),
}

pub fn color(c: Class) -> RGBColor {
    match c {
        Class::Accurate => RGBColor(102, 189, 99),
        Class::Inaccurate => RGBColor(254, 224, 139),
        Class::Unchecked => RGBColor(220, 220, 220),
        Class::Failed(f) => match f {
            Failure::BlowUp => RGBColor(215, 48, 39),
            Failure::MonitorStop => RGBColor(152, 78, 163),
            Failure::StepLimit => RGBColor(69, 117, 180),
            Failure::Newton => RGBColor(140, 86, 75),
            Failure::Other => RGBColor(120, 120, 120),
        },
    }
}

const TITLE_H: u32 = 44;
/// Height of one legend line and the width of one legend entry, px.
const LEGEND_LINE: u32 = 26;
const LEGEND_SLOT: u32 = 250;

/// Cell edges on the log axis: geometric midpoints between neighbouring settings, the ends
/// half a neighbouring gap out (a single column spans a factor of 2 either side).
fn edges(log_cols: &[f64]) -> Vec<(f64, f64, f64)> {
    let mut s: Vec<f64> = log_cols.to_vec();
    s.sort_by(f64::total_cmp);
    s.dedup();
    let gap = |i: usize| -> f64 {
        if s.len() < 2 {
            2f64.log10()
        } else if i == 0 {
            (s[1] - s[0]) / 2.0
        } else {
            (s[i] - s[i - 1]) / 2.0
        }
    };
    (0..s.len())
        .map(|i| {
            let lo = s[i] - gap(i);
            let hi = if i + 1 < s.len() {
                (s[i] + s[i + 1]) / 2.0
            } else {
                s[i] + gap(i)
            };
            (s[i], lo, hi)
        })
        .collect()
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing the map: {e:?}");
    let log: Vec<f64> = p.columns.iter().map(|c| c.log10()).collect();
    let cols = edges(&log);
    let (x0, x1) = match (cols.first(), cols.last()) {
        (Some(a), Some(b)) => (a.1, b.2),
        _ => (0.0, 1.0),
    };
    // A discrete axis `0..k` has k + 1 segments: one per row.
    let n = p.rows.len().max(1);
    let rows = p.rows.clone();
    let mut ctx = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 17))
        .margin(10)
        .x_label_area_size(42)
        .y_label_area_size(if rows.iter().any(|r| r.len() > 8) {
            150
        } else {
            64
        })
        .build_cartesian_2d(x0..x1, (0..n - 1).into_segmented())
        .map_err(err)?;
    ctx.configure_mesh()
        .disable_x_mesh()
        .disable_y_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .x_labels(40)
        .y_labels(n)
        .x_label_formatter(&|v| {
            // Decades only: the cells say where the settings are.
            let r = v.round();
            if (v - r).abs() < 1e-6 {
                format!("1e{}", r as i64)
            } else {
                String::new()
            }
        })
        .y_label_formatter(&|v| match v {
            SegmentValue::CenterOf(i) => rows.get(*i).cloned().unwrap_or_default(),
            _ => String::new(),
        })
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    let letter_style = TextStyle::from(("sans-serif", 13).into_font())
        .pos(Pos::new(HPos::Center, VPos::Center))
        .color(&BLACK);
    for &(row, x, class) in &p.cells {
        let lx = x.log10();
        let Some(&(c, lo, hi)) = cols.iter().find(|c| (c.0 - lx).abs() < 1e-9) else {
            continue;
        };
        let rect = Rectangle::new(
            [
                (lo, SegmentValue::Exact(row)),
                (hi, SegmentValue::Exact(row + 1)),
            ],
            color(class).filled(),
        );
        let border = Rectangle::new(
            [
                (lo, SegmentValue::Exact(row)),
                (hi, SegmentValue::Exact(row + 1)),
            ],
            WHITE.stroke_width(1),
        );
        ctx.draw_series([rect, border]).map_err(err)?;
        ctx.draw_series([Text::new(
            class.letter(),
            (c, SegmentValue::CenterOf(row)),
            letter_style.clone(),
        )])
        .map_err(err)?;
    }
    Ok(())
}

impl MapFigure {
    fn grid(&self) -> (usize, usize) {
        let cols = self.cols.clamp(1, self.panels.len().max(1));
        (self.panels.len().div_ceil(cols).max(1), cols)
    }

    /// The classes shown in the legend: every failure kind the maps can show today, and any
    /// other class that occurs.
    fn legend_height(&self, width: u32) -> u32 {
        let per_line = ((width.saturating_sub(20)) / LEGEND_SLOT).max(1) as usize;
        let lines = self.legend_classes().len().div_ceil(per_line) as u32;
        lines * LEGEND_LINE + 12
    }

    fn legend_classes(&self) -> Vec<Class> {
        Class::ALL
            .into_iter()
            .filter(|c| {
                !matches!(c, Class::Unchecked | Class::Failed(Failure::Other))
                    || self
                        .panels
                        .iter()
                        .any(|p| p.cells.iter().any(|x| x.2 == *c))
            })
            .collect()
    }
}

impl Figure for MapFigure {
    fn size(&self) -> (u32, u32) {
        let (r, c) = self.grid();
        let w = self.panel_size.0 * c as u32;
        (
            w,
            self.panel_size.1 * r as u32 + TITLE_H + self.legend_height(w),
        )
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static,
    {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing the map: {e:?}");
        area.fill(&WHITE).map_err(err)?;
        let (w, h) = area.dim_in_pixel();
        let (title, rest) = area.split_vertically(TITLE_H);
        let (body, legend) = rest.split_vertically(h - TITLE_H - self.legend_height(w));
        title
            .draw(&Text::new(
                self.title.clone(),
                (w as i32 / 2, TITLE_H as i32 / 2),
                TextStyle::from(("sans-serif", 20).into_font())
                    .pos(Pos::new(HPos::Center, VPos::Center)),
            ))
            .map_err(err)?;
        let (r, c) = self.grid();
        for (panel, sub) in self.panels.iter().zip(body.split_evenly((r, c))) {
            draw_panel(&sub, panel)?;
        }
        let classes = self.legend_classes();
        let per_line = ((w.saturating_sub(20)) / LEGEND_SLOT).max(1) as usize;
        for (k, class) in classes.into_iter().enumerate() {
            let x = 10 + (k % per_line) as i32 * LEGEND_SLOT as i32;
            let y = 6 + (k / per_line) as i32 * LEGEND_LINE as i32 + LEGEND_LINE as i32 / 2;
            legend
                .draw(&Rectangle::new(
                    [(x, y - 9), (x + 18, y + 9)],
                    color(class).filled(),
                ))
                .map_err(err)?;
            legend
                .draw(&Text::new(
                    class.letter(),
                    (x + 9, y),
                    TextStyle::from(("sans-serif", 13).into_font())
                        .pos(Pos::new(HPos::Center, VPos::Center)),
                ))
                .map_err(err)?;
            legend
                .draw(&Text::new(
                    class.legend(),
                    (x + 24, y),
                    TextStyle::from(("sans-serif", 14).into_font())
                        .pos(Pos::new(HPos::Left, VPos::Center)),
                ))
                .map_err(err)?;
        }
        area.present().map_err(err)?;
        Ok(())
    }
}

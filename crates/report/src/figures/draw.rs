//! Drawing, generic over the backend (PNG and SVG share it).

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::{DashedPathElement, MultiLineText, PathElement};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, ShapeStyle};

use super::plan::{clip_polyline, min_max, Panel, Plan};
use super::ticks::TickFormat;
use super::{
    AXIS_DESC_SIZE, CAPTION_SIZE, FAMILY, GRID_BOLD, GRID_LIGHT, LEGEND_SIZE, TICK_SIZE, TITLE_SIZE,
};

/// Candidate legend positions, in order of preference.
const LEGEND_POSITIONS: [SeriesLabelPosition; 6] = [
    SeriesLabelPosition::UpperLeft,
    SeriesLabelPosition::UpperRight,
    SeriesLabelPosition::LowerRight,
    SeriesLabelPosition::LowerLeft,
    SeriesLabelPosition::UpperMiddle,
    SeriesLabelPosition::LowerMiddle,
];

/// Legend geometry, mirroring plotters' own layout (see `SeriesLabelStyle::draw`).
const LEGEND_MARGIN: i32 = 10;
const LEGEND_SWATCH: i32 = 48;
/// Gap kept between the legend box and the data (px).
const LEGEND_CLEARANCE: i32 = 10;

/// Margins around each panel's plotting area (px).
const PANEL_MARGIN_RIGHT: u32 = 36;
const PANEL_MARGIN_TOP: u32 = 4;
const PANEL_MARGIN_BOTTOM: u32 = 6;
/// Height of the x tick-label area, and of the bottom one which also holds the time label.
const X_AREA: u32 = 36;
const X_AREA_BOTTOM: u32 = 76;
/// Maximum number of tick labels on the axes.
const X_TICKS: usize = 14;
const Y_TICKS: usize = 8;

/// A panel's final layout: where the caption and the chart go, the value range (with any
/// headroom made for the legend) and the legend position.
struct PanelLayout<DB: DrawingBackend> {
    caption_area: DrawingArea<DB, Shift>,
    chart_area: DrawingArea<DB, Shift>,
    y_range: (f64, f64),
    legend: SeriesLabelPosition,
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn text_style(size: u32, bold: bool) -> TextStyle<'static> {
    let style = if bold {
        FontStyle::Bold
    } else {
        FontStyle::Normal
    };
    (FAMILY, size, style).into_font().color(&BLACK)
}

fn build_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    x_range: (f64, f64),
    y_range: (f64, f64),
    bottom: bool,
    y_area: u32,
) -> Result<Chart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    ChartBuilder::on(area)
        .margin_top(PANEL_MARGIN_TOP)
        .margin_bottom(PANEL_MARGIN_BOTTOM)
        .margin_right(PANEL_MARGIN_RIGHT)
        .x_label_area_size(if bottom { X_AREA_BOTTOM } else { X_AREA })
        .y_label_area_size(y_area)
        .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)
}

pub(crate) fn render<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    plan: &Plan,
) -> Result<(), String> {
    let de = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(de)?;
    let (width, _) = root.dim_in_pixel();

    // Title.
    let body = if plan.title.is_empty() {
        root.margin(12, 0, 0, 0)
    } else {
        let style = text_style(TITLE_SIZE, true);
        let (_, th) = root.estimate_text_size(&plan.title, &style).map_err(de)?;
        let (title_area, body) = root.split_vertically(th as i32 + 30);
        title_area
            .draw_text(
                &plan.title,
                &style.pos(Pos::new(HPos::Center, VPos::Top)),
                (width as i32 / 2, 14),
            )
            .map_err(de)?;
        body
    };
    let body = body.margin(0, 8, 10, 0);

    // Three panels; the bottom one also holds the time-axis description.
    let (_, body_h) = body.dim_in_pixel();
    let extra_bottom = (X_AREA_BOTTOM - X_AREA) as i32;
    let panel_h = (body_h as i32 - extra_bottom) / 3;
    let areas = body.split_by_breakpoints([] as [i32; 0], [panel_h, 2 * panel_h]);
    let cap_style = text_style(CAPTION_SIZE, true);
    let tick_style = text_style(TICK_SIZE, false);
    let n_panels = plan.panels.len();

    // Pass 1: value ranges with room for the legends.
    let mut layouts = Vec::with_capacity(n_panels);
    for (i, (panel, area)) in plan.panels.iter().zip(areas.iter()).enumerate() {
        let bottom = i + 1 == n_panels;
        let (_, ch) = area
            .estimate_text_size(&panel.caption, &cap_style)
            .map_err(de)?;
        let (caption_area, chart_area) = area.split_vertically(ch as i32 + 10);
        let (y_range, legend) = fit_legend(&chart_area, plan.x_range, panel, bottom)?;
        layouts.push(PanelLayout {
            caption_area,
            chart_area,
            y_range,
            legend,
        });
    }

    // One label-area width for all panels, so that the plots line up.
    let mut max_label_w = 0;
    for l in &layouts {
        let fmt = TickFormat::new(l.y_range, Y_TICKS);
        let coord: RangedCoordf64 = (l.y_range.0..l.y_range.1).into();
        for v in coord.key_points(Y_TICKS) {
            let (w, _) = root
                .estimate_text_size(&fmt.format(v), &tick_style)
                .map_err(de)?;
            max_label_w = max_label_w.max(w);
        }
    }
    let y_area = 10 + AXIS_DESC_SIZE + 22 + max_label_w + 14;

    // Pass 2: draw.
    let x_fmt = TickFormat::new(plan.x_range, X_TICKS);
    for (i, (panel, layout)) in plan.panels.iter().zip(&layouts).enumerate() {
        let bottom = i + 1 == n_panels;
        // Caption centred over the plotting area.
        let (cw, _) = layout.caption_area.dim_in_pixel();
        let cx = (y_area as i32 + cw as i32 - PANEL_MARGIN_RIGHT as i32) / 2;
        layout
            .caption_area
            .draw_text(
                &panel.caption,
                &cap_style.pos(Pos::new(HPos::Center, VPos::Top)),
                (cx, 6),
            )
            .map_err(de)?;
        draw_panel(
            &layout.chart_area,
            plan.x_range,
            &x_fmt,
            panel,
            layout,
            bottom,
            y_area,
        )?;
    }
    Ok(())
}

/// The value range of `panel`, widened if needed so that the legend does not cover the data,
/// and the legend position that needs the least widening (the first in order of preference
/// among those that need none). Uses a provisional label-area width; the final one differs by
/// a few pixels at most, which the legend clearance absorbs.
fn fit_legend<DB: DrawingBackend>(
    chart_area: &DrawingArea<DB, Shift>,
    x_range: (f64, f64),
    panel: &Panel,
    bottom: bool,
) -> Result<((f64, f64), SeriesLabelPosition), String> {
    let de = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let provisional_y_area = 130;
    let (w, h) = legend_geometry(panel)?;
    let chart = build_chart(
        chart_area,
        x_range,
        panel.y_range,
        bottom,
        provisional_y_area,
    )
    .map_err(de)?;
    let (pw, ph) = chart.plotting_area().dim_in_pixel();
    let (pw, ph) = (f64::from(pw.max(1)), f64::from(ph.max(1)));
    let (lo, hi) = panel.y_range;
    let c = f64::from(LEGEND_CLEARANCE);
    // Fraction of the plot height taken by the legend box, its offset and clearance.
    let a = ((5.0 + f64::from(h) + c) / ph).min(0.6);
    let (w, x_span) = (f64::from(w), x_range.1 - x_range.0);
    let to_t = |px: f64| x_range.0 + px.clamp(0.0, pw) / pw * x_span;

    let mut best: Option<(f64, (f64, f64), SeriesLabelPosition)> = None;
    for pos in LEGEND_POSITIONS {
        let x0 = match pos {
            SeriesLabelPosition::UpperLeft | SeriesLabelPosition::LowerLeft => 5.0,
            SeriesLabelPosition::UpperRight | SeriesLabelPosition::LowerRight => pw - w - 5.0,
            _ => (pw - w) / 2.0,
        };
        let (t0, t1) = (to_t(x0 - c), to_t(x0 + w + c));
        // Extreme values of the data under the box's time span.
        let mut under: Option<(f64, f64)> = None;
        for s in &panel.series {
            for piece in &s.pieces {
                for p in clip_polyline(piece, (t0, t1), (f64::NEG_INFINITY, f64::INFINITY)) {
                    under = match (under, min_max(p.iter().map(|q| q.1))) {
                        (Some((l, h)), Some((pl, ph))) => Some((l.min(pl), h.max(ph))),
                        (u, None) => u,
                        (None, m) => m,
                    };
                }
            }
        }
        let upper = matches!(
            pos,
            SeriesLabelPosition::UpperLeft
                | SeriesLabelPosition::UpperRight
                | SeriesLabelPosition::UpperMiddle
        );
        // The smallest range keeping the data under the box outside the box's band:
        // (hi' - vmax) / (hi' - lo) >= a, resp. (vmin - lo') / (hi - lo') >= a.
        // Data off scale (clipped at the frame) under the box rule the position out: the
        // clipped line runs to the frame edge there.
        let range = match under {
            None => (lo, hi),
            Some((_, vmax)) if upper && vmax > hi => continue,
            Some((vmin, _)) if !upper && vmin < lo => continue,
            Some((_, vmax)) if upper => (lo, hi.max((vmax - a * lo) / (1.0 - a))),
            Some((vmin, _)) => (lo.min((vmin - a * hi) / (1.0 - a)), hi),
        };
        let growth = (range.1 - range.0) - (hi - lo);
        if !growth.is_finite() {
            continue;
        }
        if best.as_ref().is_none_or(|b| growth < b.0) {
            best = Some((growth, range, pos));
        }
    }
    Ok(match best {
        Some((_, range, pos)) => (range, pos),
        None => (panel.y_range, SeriesLabelPosition::UpperRight),
    })
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    x_range: (f64, f64),
    x_fmt: &TickFormat,
    panel: &Panel,
    layout: &PanelLayout<DB>,
    bottom: bool,
    y_area: u32,
) -> Result<(), String> {
    let de = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let y_fmt = TickFormat::new(layout.y_range, Y_TICKS);
    let mut chart = build_chart(area, x_range, layout.y_range, bottom, y_area).map_err(de)?;

    let x_label = |v: &f64| x_fmt.format(*v);
    let y_label = |v: &f64| y_fmt.format(*v);
    let mut mesh = chart.configure_mesh();
    mesh.x_labels(X_TICKS)
        .y_labels(Y_TICKS)
        .max_light_lines(4)
        .x_label_formatter(&x_label)
        .y_label_formatter(&y_label)
        .label_style(text_style(TICK_SIZE, false))
        .axis_desc_style(text_style(AXIS_DESC_SIZE, false))
        .y_desc(panel.y_desc.as_str())
        .bold_line_style(GRID_BOLD.stroke_width(1))
        .light_line_style(GRID_LIGHT.stroke_width(1))
        .axis_style(BLACK.stroke_width(1));
    if bottom {
        mesh.x_desc("time t (s)");
    }
    mesh.draw().map_err(de)?;

    if panel.zero_line {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(x_range.0, 0.0), (x_range.1, 0.0)],
                BLACK.mix(0.55).stroke_width(1),
            )))
            .map_err(de)?;
    }

    for s in &panel.series {
        let style: ShapeStyle = s.color.stroke_width(if s.dashed { 3 } else { 2 });
        // Clip to the frame: plotters itself does not clip paths to the plotting area.
        let mut visible: Vec<Vec<(f64, f64)>> = s
            .pieces
            .iter()
            .flat_map(|p| clip_polyline(p, x_range, layout.y_range))
            .collect();
        if visible.is_empty() {
            // Nothing in view: still list the series in the legend.
            visible.push(Vec::new());
        }
        let mut first = true;
        for piece in &visible {
            let anno = if s.dashed {
                chart
                    .draw_series(std::iter::once(DashedPathElement::new(
                        piece.iter().copied(),
                        14,
                        9,
                        style,
                    )))
                    .map_err(de)?
            } else {
                chart
                    .draw_series(std::iter::once(PathElement::new(piece.clone(), style)))
                    .map_err(de)?
            };
            if first {
                first = false;
                let dashed = s.dashed;
                anno.label(s.label.as_str()).legend(move |(x, y)| {
                    let pts = vec![(x, y), (x + LEGEND_SWATCH - 8, y)];
                    if dashed {
                        DashedPathElement::new(pts, 14, 9, style).into_dyn()
                    } else {
                        PathElement::new(pts, style).into_dyn()
                    }
                });
            }
        }
    }

    chart
        .configure_series_labels()
        .position(layout.legend.clone())
        .margin(LEGEND_MARGIN as u32)
        .legend_area_size(LEGEND_SWATCH as u32)
        .label_font(text_style(LEGEND_SIZE, false))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.35))
        .draw()
        .map_err(de)?;
    Ok(())
}

/// Size (px) of the legend box plotters will draw for `panel`.
fn legend_geometry(panel: &Panel) -> Result<(i32, i32), String> {
    let font = text_style(LEGEND_SIZE, false);
    let mut text = MultiLineText::<_, &str>::new((0, 0), &font);
    for s in &panel.series {
        text.push_line(s.label.as_str());
    }
    let (w, h) = text
        .estimate_dimension()
        .map_err(|e| format!("cannot lay out the legend: {e:?}"))?;
    Ok((w + LEGEND_SWATCH + 2 * LEGEND_MARGIN, h + 2 * LEGEND_MARGIN))
}

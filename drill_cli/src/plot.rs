//! PNG figures for `drill_sim scenario` and `drill_sim map`, drawn with plotters' bitmap backend.
//!
//! The text is DejaVu Sans, embedded from the `dejavu` crate so that a PNG needs no system
//! font; `$DRILL_SIM_FONT` names another TrueType file.

use crate::error::CliError;
use drill_core::sim::{Cell, MapGrid, ScenarioRun};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle};
use std::path::Path;
use std::sync::OnceLock;

const FONT: &str = "sans-serif";

/// Registers the font once per process.
pub fn ensure_font() -> Result<(), CliError> {
    static LOADED: OnceLock<Result<(), String>> = OnceLock::new();
    LOADED
        .get_or_init(|| {
            let bytes: &'static [u8] = match std::env::var_os("DRILL_SIM_FONT") {
                Some(path) => {
                    let bytes = std::fs::read(&path).map_err(|e| {
                        format!("DRILL_SIM_FONT={}: {e}", Path::new(&path).display())
                    })?;
                    Box::leak(bytes.into_boxed_slice())
                }
                None => dejavu::sans::regular(),
            };
            register_font(FONT, FontStyle::Normal, bytes)
                .map_err(|_| "the font is not a TrueType font plotters can read".to_string())
        })
        .clone()
        .map_err(CliError::Io)
}

fn draw_err<E: std::fmt::Debug>(path: &Path) -> impl Fn(E) -> CliError + '_ {
    move |e| CliError::Io(format!("drawing {}: {e:?}", path.display()))
}

/// Viridis, sampled at nine stops and interpolated linearly; `x` in [0, 1].
fn viridis(x: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let x = if x.is_finite() {
        x.clamp(0.0, 1.0)
    } else {
        1.0
    };
    let pos = x * (STOPS.len() - 1) as f64;
    let i = (pos.floor() as usize).min(STOPS.len() - 2);
    let f = pos - i as f64;
    let lerp = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

fn luminance(c: RGBColor) -> f64 {
    (0.299 * c.0 as f64 + 0.587 * c.1 as f64 + 0.114 * c.2 as f64) / 255.0
}

/// A number as an axis label: at most `digits` decimals, trailing zeros dropped.
fn short(v: f64, digits: usize) -> String {
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// What the map's axes and title say.
pub struct MapLabels {
    pub title: String,
    /// e.g. "bit-rock friction coefficient μ [-]" or "brake force [N]".
    pub y_label: String,
    pub rule: String,
}

/// Heatmap of severity over setpoint × second axis, one panel per WOB, with a colour bar and a
/// red frame on every stick-slip cell.
pub fn draw_map(
    path: &Path,
    grid: &MapGrid,
    cells: &[Cell],
    labels: &MapLabels,
) -> Result<(), CliError> {
    let panels = grid
        .wobs
        .iter()
        .map(|w| {
            if grid.wobs.len() > 1 {
                format!("WOB {} kN", short(w / 1e3, 3))
            } else {
                String::new()
            }
        })
        .collect();
    let heatmap = Heatmap {
        xs: grid.setpoints.clone(),
        x_label: "setpoint [rad/s]".into(),
        ys: grid.second_axis().to_vec(),
        panels,
        cells: cells
            .iter()
            .map(|c| (c.metrics.severity, c.stick_slip))
            .collect(),
    };
    draw_heatmap(path, &heatmap, labels)
}

/// What a severity heatmap shows: x (inner) × y × panels, one `(severity, stick_slip)` per
/// cell in that order.
pub struct Heatmap {
    pub xs: Vec<f64>,
    pub x_label: String,
    pub ys: Vec<f64>,
    /// One caption per panel (empty for a single panel).
    pub panels: Vec<String>,
    pub cells: Vec<(f64, bool)>,
}

/// Heatmap of severity, one panel per entry of `h.panels`, with a colour bar and a red frame on
/// every stick-slip cell.
pub fn draw_heatmap(path: &Path, h: &Heatmap, labels: &MapLabels) -> Result<(), CliError> {
    ensure_font()?;
    let err = draw_err(path);
    let nx = h.xs.len();
    let ys = &h.ys[..];
    let ny = ys.len();
    let panels = h.panels.len();
    let panel_h = (70 + 46 * ny as u32).clamp(300, 560);
    let width = (260 + 62 * nx as u32).clamp(760, 1500);
    let height = 70 + 50 + panel_h * panels as u32;
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let (top, rest) = root.split_vertically(60);
    top.draw(&Text::new(
        labels.title.clone(),
        (20, 12),
        (FONT, 22).into_font().color(&BLACK),
    ))
    .map_err(&err)?;
    top.draw(&Text::new(
        format!("red frame = stick-slip: {}", labels.rule),
        (20, 40),
        (FONT, 14).into_font().color(&RGBColor(180, 0, 0)),
    ))
    .map_err(&err)?;
    let (body, bar) = rest.split_horizontally(width - 130);
    let finite_max = h
        .cells
        .iter()
        .map(|c| c.0)
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    // A fixed floor so that a calm map does not look violent: colours are absolute up to 1.
    let vmax = finite_max.max(1.0);
    let panel_areas = body.split_evenly((panels, 1));
    for (k, area) in panel_areas.iter().enumerate() {
        let caption = h.panels[k].clone();
        let mut chart = ChartBuilder::on(area)
            .margin_left(10)
            .margin_right(10)
            .margin_top(if panels > 1 { 5 } else { 10 })
            .caption(caption, (FONT, 16))
            .x_label_area_size(55)
            .y_label_area_size(85)
            .build_cartesian_2d(
                (0..nx as i32 - 1).into_segmented(),
                (0..ny as i32 - 1).into_segmented(),
            )
            .map_err(&err)?;
        let sp = h.xs.clone();
        let yv = ys.to_vec();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .disable_y_mesh()
            .x_labels(nx)
            .y_labels(ny)
            .x_desc(h.x_label.clone())
            .y_desc(labels.y_label.clone())
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .x_label_formatter(&|v| match v {
                SegmentValue::CenterOf(i) => {
                    sp.get(*i as usize).map_or(String::new(), |v| short(*v, 2))
                }
                _ => String::new(),
            })
            .y_label_formatter(&|v| match v {
                SegmentValue::CenterOf(i) => {
                    yv.get(*i as usize).map_or(String::new(), |v| short(*v, 3))
                }
                _ => String::new(),
            })
            .draw()
            .map_err(&err)?;
        let per_panel = nx * ny;
        for (idx, &(sev, stick_slip)) in h.cells[k * per_panel..(k + 1) * per_panel]
            .iter()
            .enumerate()
        {
            let (ix, iy) = ((idx % nx) as i32, (idx / nx) as i32);
            let colour = viridis(sev / vmax);
            let cell = [
                (SegmentValue::Exact(ix), SegmentValue::Exact(iy)),
                (SegmentValue::Exact(ix + 1), SegmentValue::Exact(iy + 1)),
            ];
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    cell.clone(),
                    colour.filled(),
                )))
                .map_err(&err)?;
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    cell.clone(),
                    WHITE.stroke_width(1),
                )))
                .map_err(&err)?;
            let text_colour = if luminance(colour) > 0.5 {
                BLACK
            } else {
                WHITE
            };
            let label = if sev.is_finite() {
                format!("{sev:.2}")
            } else {
                "inf".into()
            };
            let (px0, py0) =
                chart.backend_coord(&(SegmentValue::Exact(ix), SegmentValue::Exact(iy + 1)));
            let (px1, py1) =
                chart.backend_coord(&(SegmentValue::Exact(ix + 1), SegmentValue::Exact(iy)));
            if stick_slip {
                for inset in 2..5 {
                    area.draw(&Rectangle::new(
                        [
                            (
                                px0 - area.get_base_pixel().0 + inset,
                                py0 - area.get_base_pixel().1 + inset,
                            ),
                            (
                                px1 - area.get_base_pixel().0 - inset,
                                py1 - area.get_base_pixel().1 - inset,
                            ),
                        ],
                        RGBColor(220, 20, 20).stroke_width(1),
                    ))
                    .map_err(&err)?;
                }
            }
            let size = if px1 - px0 >= 46 { 14 } else { 11 };
            let style = (FONT, size)
                .into_font()
                .color(&text_colour)
                .pos(Pos::new(HPos::Center, VPos::Center));
            area.draw(&Text::new(
                label,
                (
                    (px0 + px1) / 2 - area.get_base_pixel().0,
                    (py0 + py1) / 2 - area.get_base_pixel().1,
                ),
                style,
            ))
            .map_err(&err)?;
        }
    }
    draw_colour_bar(&bar, vmax, height).map_err(&err)?;
    root.present().map_err(&err)?;
    Ok(())
}

fn draw_colour_bar(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    vmax: f64,
    height: u32,
) -> Result<(), DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>> {
    let bar_h = (height as i32 - 140).clamp(150, 500);
    let mut chart = ChartBuilder::on(area)
        .margin_top(20)
        .margin_bottom((height as i32 - 60 - 20 - bar_h).max(10) as u32)
        .margin_left(5)
        .margin_right(10)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, 0.0..vmax)
        .map_err(|e| match e {
            DrawingAreaErrorKind::BackendError(b) => DrawingAreaErrorKind::BackendError(b),
            DrawingAreaErrorKind::SharingError => DrawingAreaErrorKind::SharingError,
            DrawingAreaErrorKind::LayoutError => DrawingAreaErrorKind::LayoutError,
        })?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_y_mesh()
        .disable_x_axis()
        .y_labels(6)
        .y_desc("severity SSI (max-min)/(2 mean) [-]")
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .draw()?;
    let n = 200;
    chart.draw_series((0..n).map(|i| {
        let a = vmax * i as f64 / n as f64;
        let b = vmax * (i + 1) as f64 / n as f64;
        Rectangle::new([(0.0, a), (1.0, b)], viridis((a + b) / 2.0 / vmax).filled())
    }))?;
    Ok(())
}

/// Keeps at most about `2 * buckets` points of (t, y), the min and max of each bucket, so that
/// peaks survive.
fn decimate(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    if points.len() <= 2 * buckets {
        return points.to_vec();
    }
    let per = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    for chunk in points.chunks(per) {
        let (mut lo, mut hi) = (chunk[0], chunk[0]);
        for &p in chunk {
            if p.1 < lo.1 {
                lo = p;
            }
            if p.1 > hi.1 {
                hi = p;
            }
        }
        if lo.0 <= hi.0 {
            out.push(lo);
            out.push(hi);
        } else {
            out.push(hi);
            out.push(lo);
        }
    }
    out
}

fn range_of(series: &[&[(f64, f64)]]) -> (f64, f64) {
    let (lo, hi) = series
        .iter()
        .flat_map(|s| s.iter())
        .filter(|p| p.1.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
            (l.min(p.1), h.max(p.1))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.06).max(1e-9 + hi.abs() * 0.02);
    (lo - pad, hi + pad)
}

/// The unit torques are plotted in, for their magnitude.
fn torque_unit(max_abs: f64) -> (f64, &'static str) {
    if max_abs >= 1e3 {
        (1e-3, "kN m")
    } else if max_abs < 1.0 {
        (1e3, "mN m")
    } else {
        (1.0, "N m")
    }
}

/// Three panels on one time axis: speeds with the setpoint, torques, and the load (WOB or brake
/// force); dashed lines mark the load steps and the start of the metrics window.
pub fn draw_scenario(path: &Path, run: &ScenarioRun, title: &str) -> Result<(), CliError> {
    ensure_font()?;
    let err = draw_err(path);
    let s = &run.samples;
    let t_end = run.spec.duration;
    let pick = |f: &dyn Fn(&drill_core::sim::Sample) -> f64| -> Vec<(f64, f64)> {
        decimate(&s.iter().map(|x| (x.t, f(x))).collect::<Vec<_>>(), 1500)
    };
    let w_bit = pick(&|x| x.omega_bit);
    let w_top = pick(&|x| x.omega_top);
    let max_torque = s
        .iter()
        .map(|x| {
            x.string_torque
                .abs()
                .max(x.motor_torque.abs())
                .max(x.tob.abs())
        })
        .fold(0.0, f64::max);
    let (tk, tunit) = torque_unit(max_torque);
    let string_t = pick(&|x| -x.string_torque * tk);
    let tob = pick(&|x| x.tob * tk);
    let motor = pick(&|x| x.motor_torque * tk);
    let braked = s.iter().any(|x| x.brake_force != 0.0);
    let (load, load_cmd, load_label) = if braked {
        (pick(&|x| x.brake_force), None, "brake force [N]")
    } else {
        (
            pick(&|x| x.wob / 1e3),
            Some(pick(&|x| x.wob_command / 1e3)),
            "WOB [kN]",
        )
    };

    let root = BitMapBackend::new(path, (1200, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let (top, body) = root.split_vertically(40);
    top.draw(&Text::new(
        title.to_string(),
        (20, 10),
        (FONT, 20).into_font().color(&BLACK),
    ))
    .map_err(&err)?;
    let (a1, rest) = body.split_vertically(380);
    let (a2, a3) = rest.split_vertically(280);
    let marks: Vec<(f64, &str)> = run
        .events
        .iter()
        .enumerate()
        .map(|(i, e)| (e.0, if i == 0 { "load" } else { "load step 2" }))
        .chain(std::iter::once((run.window_from, "metrics window →")))
        .collect();

    let panels: [(
        &DrawingArea<_, _>,
        String,
        Vec<(&str, &Vec<(f64, f64)>, RGBColor)>,
    ); 3] = [
        (
            &a1,
            "angular velocity [rad/s]".to_string(),
            vec![
                ("bit ω2", &w_bit, RGBColor(214, 39, 40)),
                ("top drive ω1", &w_top, RGBColor(31, 119, 180)),
            ],
        ),
        (
            &a2,
            format!("torque [{tunit}]"),
            vec![
                ("string torque −kφ", &string_t, RGBColor(148, 103, 189)),
                ("torque on bit", &tob, RGBColor(255, 127, 14)),
                ("motor torque", &motor, RGBColor(44, 160, 44)),
            ],
        ),
        (&a3, load_label.to_string(), {
            let mut v = Vec::new();
            if let Some(c) = &load_cmd {
                v.push(("commanded", c, RGBColor(160, 160, 160)));
            }
            v.push(("applied", &load, RGBColor(140, 86, 75)));
            v
        }),
    ];
    for (k, (area, ylabel, series)) in panels.iter().enumerate() {
        let slices: Vec<&[(f64, f64)]> = series.iter().map(|s| s.1.as_slice()).collect();
        let (mut lo, mut hi) = range_of(&slices);
        if k == 0 {
            lo = lo.min(-0.05 * run.spec.setpoint);
            hi = hi.max(1.1 * run.spec.setpoint);
        }
        // Headroom for the legend in the upper right corner.
        hi += 0.22 * (hi - lo);
        let mut chart = ChartBuilder::on(*area)
            .margin_left(15)
            .margin_right(25)
            .margin_top(8)
            .x_label_area_size(if k == 2 { 45 } else { 25 })
            .y_label_area_size(80)
            .build_cartesian_2d(0.0..t_end, lo..hi)
            .map_err(&err)?;
        let mut mesh = chart.configure_mesh();
        mesh.y_desc(ylabel.clone())
            .x_label_formatter(&|v| short(*v, 2))
            .y_label_formatter(&|v| short(*v, 3))
            .y_labels(if k == 0 { 10 } else { 6 })
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 15))
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(215, 215, 215));
        if k == 2 {
            mesh.x_desc("time [s]");
        }
        mesh.draw().map_err(&err)?;
        if k == 0 {
            chart
                .draw_series(LineSeries::new(
                    [(0.0, run.spec.setpoint), (t_end, run.spec.setpoint)],
                    BLACK.stroke_width(1),
                ))
                .map_err(&err)?
                .label("setpoint")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK));
        }
        for &(tm, what) in &marks {
            chart
                .draw_series(DashedLineSeries::new(
                    [(tm, lo), (tm, hi)],
                    6,
                    4,
                    RGBColor(120, 120, 120).stroke_width(1),
                ))
                .map_err(&err)?;
            if k == 0 {
                let (px, py) = chart.backend_coord(&(tm, hi));
                let base = area.get_base_pixel();
                area.draw(&Text::new(
                    what.to_string(),
                    (px - base.0 + 4, py - base.1 + 4),
                    (FONT, 13).into_font().color(&RGBColor(90, 90, 90)),
                ))
                .map_err(&err)?;
            }
        }
        for &(name, pts, colour) in series {
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))
                .map_err(&err)?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(200, 200, 200))
            .label_font((FONT, 13))
            .draw()
            .map_err(&err)?;
    }
    root.present().map_err(&err)?;
    Ok(())
}

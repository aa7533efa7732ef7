//! `spheroflow render`: the bed of a run drawn as a PNG, like the paper's Figs. 4 and 6(a): the
//! rods as capsules in depth order ([`capsules`]), coloured by orientation or vertical velocity
//! with a colour bar, one panel per moment side by side (a strip of a bubbling cycle is one
//! command), with no program outside this one.

pub mod capsules;
pub mod frames;

use crate::input::parse::read_scenario;
use crate::input::scenario::ShapeSpec;
use crate::output::plot::{FONT_FAMILY, font_registered, render as write_picture, scale_colour, tick};
use crate::output::sample::Sample;
use crate::run::run_folder::SCENARIO_FILE;
use anyhow::{Context, Result, bail};
use capsules::{Canvas, Capsule, View, line, paint};
use frames::Moments;
use glam::{DVec2, DVec3};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Height of a panel's picture of the bed (pixels).
const PANEL_HEIGHT: f64 = 900.0;
/// Widest panel picture (pixels).
const PANEL_WIDEST: f64 = 900.0;
/// Room around a panel's picture: axis labels left, caption above, ticks below (pixels).
const PANEL_FRAME: (u32, u32) = (110, 180);
/// Narrowest picture (pixels): room for the heading.
const MIN_WIDTH: u32 = 900;
/// Margin round a panel's chart (pixels).
const MARGIN: u32 = 10;
/// Width of the colour bar's column (pixels).
const BAR_WIDTH: u32 = 230;

/// What colours a rod.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Colouring {
    /// `|u_z|`: 0 lying, 1 standing.
    Orientation,
    /// The vertical velocity `v_z`, on a diverging scale symmetric about 0.
    Vz,
}

/// What to draw and where.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// The moments, one panel each.
    pub moments: Moments,
    /// The colouring.
    pub colouring: Colouring,
    /// The view.
    pub view: View,
    /// Highest z shown (m); `None`: a little above the highest rod drawn.
    pub top: Option<f64>,
    /// The PNG file; `None`: `RUN_DIR/render_<view>_<colouring>_t<time>.png`.
    pub out: Option<PathBuf>,
}

/// The diverging scale of `t ∈ [−1, 1]` (clamped): blue through light grey to red (the ends and
/// middle of Moreland's cool-warm map).
fn diverging(t: f64) -> [u8; 3] {
    let t = if t.is_finite() { t.clamp(-1.0, 1.0) } else { 0.0 };
    let (end, middle) = if t < 0.0 {
        ([59.0, 76.0, 192.0], [221.0, 221.0, 221.0])
    } else {
        ([180.0, 4.0, 38.0], [221.0, 221.0, 221.0])
    };
    let f = t.abs();
    [0, 1, 2].map(|c| (middle[c] + f * (end[c] - middle[c])).round() as u8)
}

impl Colouring {
    /// The colour bar's label.
    fn label(self) -> &'static str {
        match self {
            Self::Orientation => "|u_z| (0 lying, 1 standing)",
            Self::Vz => "v_z (m/s)",
        }
    }

    /// The value range of the bar: [0, 1] for the orientation; ±(the 98th percentile of |v_z|)
    /// over the panels for the velocity, at least 0.01 m/s.
    fn range(self, samples: &[Sample]) -> (f64, f64) {
        match self {
            Self::Orientation => (0.0, 1.0),
            Self::Vz => {
                let mut speeds: Vec<f32> = samples
                    .iter()
                    .flat_map(|s| s.particles.iter().map(|p| p.velocity.z.abs()))
                    .collect();
                speeds.sort_by(f32::total_cmp);
                let high = speeds.get((speeds.len() as f64 * 0.98) as usize).copied().unwrap_or(0.0);
                let m = f64::from(high).max(0.01);
                (-m, m)
            }
        }
    }

    /// A rod's colour.
    fn colour(self, axis: DVec3, velocity: DVec3, range: (f64, f64)) -> [u8; 3] {
        match self {
            Self::Orientation => {
                let c = scale_colour(axis.z.abs());
                [c.0, c.1, c.2]
            }
            Self::Vz => diverging(velocity.z / range.1),
        }
    }

    /// The bar's colour at `t ∈ [0, 1]` from bottom to top.
    fn bar(self, t: f64) -> RGBColor {
        let [r, g, b] = match self {
            Self::Orientation => {
                let c = scale_colour(t);
                [c.0, c.1, c.2]
            }
            Self::Vz => diverging(2.0 * t - 1.0),
        };
        RGBColor(r, g, b)
    }
}

/// The screen rectangle (m) the panels show: the box's corners under `view`, with z cut at `top`.
fn screen_extent(view: View, size: DVec3, top: f64) -> (DVec2, DVec2) {
    let mut low = DVec2::splat(f64::INFINITY);
    let mut high = DVec2::splat(f64::NEG_INFINITY);
    for k in 0..8 {
        let corner = DVec3::new(
            if k & 1 == 0 { 0.0 } else { size.x },
            if k & 2 == 0 { 0.0 } else { size.y },
            if k & 4 == 0 { 0.0 } else { top },
        );
        let (p, _) = view.project(corner);
        low = low.min(p);
        high = high.max(p);
    }
    (low, high)
}

/// Draw the bed of the run in `run` as `options` say; the PNG written.
pub fn render(run: &Path, options: &RenderOptions) -> Result<PathBuf> {
    if let Some(top) = options.top
        && !(top > 0.0 && top.is_finite())
    {
        bail!("--top {top}: the highest z shown must be a height > 0 (m)");
    }
    let scenario_file = run.join(SCENARIO_FILE);
    let scenario =
        read_scenario(&scenario_file).with_context(|| format!("{} is not a run folder (no readable {SCENARIO_FILE})", run.display()))?;
    let (length, diameter) = match scenario.particles.shape {
        ShapeSpec::Spherocylinder { length, diameter } => (length, diameter),
        ShapeSpec::Sphere { diameter } => (diameter, diameter),
    };
    let (radius, half) = (0.5 * diameter, 0.5 * (length - diameter));
    let size = scenario.domain.size;
    let samples = frames::read(run, &options.moments)?;
    let highest = samples
        .iter()
        .flat_map(|s| s.particles.iter().map(|p| f64::from(p.position.z)))
        .filter(|z| z.is_finite())
        .fold(0.0, f64::max);
    let top = options.top.unwrap_or(highest + length).max(length).min(size.z);
    let (low, high) = screen_extent(options.view, size, top);
    let extent = high - low;
    let scale = (PANEL_HEIGHT / extent.y).min(PANEL_WIDEST / extent.x);
    let picture = ((extent.x * scale).round() as u32, (extent.y * scale).round() as u32);
    let panel_width = picture.0 + PANEL_FRAME.0 + 20;
    // At least room for the heading.
    let width = (panel_width * samples.len() as u32 + BAR_WIDTH).max(MIN_WIDTH);
    let height = picture.1 + PANEL_FRAME.1;
    let range = options.colouring.range(&samples);
    let view_name = format!("{:?}", options.view).to_lowercase();
    let colour_name = format!("{:?}", options.colouring).to_lowercase();
    let out = options.out.clone().unwrap_or_else(|| {
        let first = samples.first().map_or(0.0, |s| s.time);
        let count = if samples.len() > 1 {
            format!("_{}", samples.len())
        } else {
            String::new()
        };
        run.join(format!("render_{view_name}_{colour_name}_t{first:.3}{count}.png"))
    });
    let title = format!(
        "{}: {} rods, {view_name} view, coloured by {}",
        run.file_name().unwrap_or_default().to_string_lossy(),
        samples.first().map_or(0, |s| s.particles.len()),
        options.colouring.label()
    );
    write_picture(&out, width, height, |rgb| {
        if !font_registered() {
            return Err("the embedded font cannot be read".into());
        }
        let mut pictures = Vec::new();
        {
            let root = BitMapBackend::with_buffer(rgb, (width, height)).into_drawing_area();
            let err = |e: DrawingAreaErrorKind<_>| e.to_string();
            root.fill(&WHITE).map_err(err)?;
            let root = root.titled(&title, (FONT_FAMILY, 26)).map_err(err)?;
            let (panels, bar) = root.split_horizontally(panel_width * samples.len() as u32);
            for (sample, area) in samples.iter().zip(panels.split_evenly((1, samples.len()))) {
                let area = area.titled(&format!("t = {:.3} s", sample.time), (FONT_FAMILY, 22)).map_err(err)?;
                // The plotting area (the panel less its margins and label areas) shows the
                // screen rectangle at one scale along both axes, so rods and ticks agree.
                let (x_labels, y_labels) = if options.view == View::Iso {
                    (0, 0)
                } else {
                    (50, PANEL_FRAME.0 - 20)
                };
                let (w, h) = area.dim_in_pixel();
                let plot = (
                    f64::from(w.saturating_sub(2 * MARGIN + y_labels)),
                    f64::from(h.saturating_sub(2 * MARGIN + x_labels)),
                );
                let scale = (plot.0 / extent.x).min(plot.1 / extent.y);
                let mut chart = ChartBuilder::on(&area)
                    .margin(MARGIN)
                    .x_label_area_size(x_labels)
                    .y_label_area_size(y_labels)
                    .build_cartesian_2d(low.x..low.x + plot.0 / scale, high.y - plot.1 / scale..high.y)
                    .map_err(err)?;
                if options.view != View::Iso {
                    let [right, up, _] = options.view.basis();
                    let axis_name = |v: DVec3| {
                        if v == DVec3::X {
                            "x (m)"
                        } else if v == DVec3::Y {
                            "y (m)"
                        } else {
                            "z (m)"
                        }
                    };
                    chart
                        .configure_mesh()
                        .disable_mesh()
                        .x_desc(axis_name(right))
                        .y_desc(axis_name(up))
                        .x_labels(3)
                        .y_labels(8)
                        .x_label_formatter(&|v| tick(*v, extent.x))
                        .y_label_formatter(&|v| tick(*v, extent.y))
                        .label_style((FONT_FAMILY, 16))
                        .axis_desc_style((FONT_FAMILY, 20))
                        .draw()
                        .map_err(err)?;
                }
                pictures.push((chart.plotting_area().get_pixel_range(), scale));
            }
            bar.draw(&Text::new(options.colouring.label().to_string(), (10, 30), (FONT_FAMILY, 18)))
                .map_err(err)?;
            let (bar_top, bar_bottom, steps) = (60, 60 + picture.1.min(600) as i32, 100);
            for s in 0..steps {
                let t = 1.0 - (f64::from(s) + 0.5) / f64::from(steps);
                let y0 = bar_top + (bar_bottom - bar_top) * s / steps;
                let y1 = bar_top + (bar_bottom - bar_top) * (s + 1) / steps;
                bar.draw(&Rectangle::new([(10, y0), (45, y1)], options.colouring.bar(t).filled()))
                    .map_err(err)?;
            }
            bar.draw(&Rectangle::new([(10, bar_top), (45, bar_bottom)], BLACK.stroke_width(1)))
                .map_err(err)?;
            for q in 0..=4 {
                let t = f64::from(q) / 4.0;
                let y = bar_bottom - (f64::from(bar_bottom - bar_top) * t) as i32;
                let v = range.0 + t * (range.1 - range.0);
                bar.draw(&Text::new(tick(v, range.1 - range.0), (52, y - 8), (FONT_FAMILY, 16)))
                    .map_err(err)?;
            }
            root.present().map_err(err)?;
        }
        for (sample, ((xs, ys), scale)) in samples.iter().zip(&pictures) {
            let canvas = Canvas {
                width: width as usize,
                origin: (f64::from(xs.start), f64::from(ys.start)),
                low,
                scale: *scale,
                clip: (
                    xs.start.max(0) as usize,
                    xs.end.max(0) as usize,
                    ys.start.max(0) as usize,
                    ys.end.max(0) as usize,
                ),
                top: high.y,
            };
            let mut rods: Vec<Capsule> = sample
                .particles
                .iter()
                .filter(|p| p.position.is_finite() && f64::from(p.position.z) <= top + length)
                .map(|p| {
                    let (centre, axis) = (p.position.as_dvec3(), p.axis.as_dvec3());
                    let (a, _) = options.view.project(centre - half * axis);
                    let (b, _) = options.view.project(centre + half * axis);
                    let (_, depth_centre) = options.view.project(centre);
                    Capsule {
                        a,
                        b,
                        depth: depth_centre,
                        colour: options.colouring.colour(axis, p.velocity.as_dvec3(), range),
                    }
                })
                .collect();
            paint(rgb, &canvas, &mut rods, radius);
            if options.view == View::Iso {
                for k in 0..12 {
                    let (axis, rest) = (k / 4, k % 4);
                    let corner = |t: f64| {
                        let mut c = [0.0; 3];
                        let extent = [size.x, size.y, top];
                        let others: Vec<usize> = (0..3).filter(|&a| a != axis).collect();
                        c[axis] = t * extent[axis];
                        c[others[0]] = if rest & 1 == 0 { 0.0 } else { extent[others[0]] };
                        c[others[1]] = if rest & 2 == 0 { 0.0 } else { extent[others[1]] };
                        options.view.project(DVec3::from(c)).0
                    };
                    line(rgb, &canvas, corner(0.0), corner(1.0), [120, 120, 120]);
                }
            }
        }
        Ok(())
    })?;
    Ok(out)
}

//! Line figures as PNG files: a family of curves `y(x)` on one pair of axes, with a title, a
//! subtitle, labelled axes and a legend beside the plot, drawn with `plotters` in memory and
//! written atomically. The text is set in DejaVu Sans, embedded in the binary
//! (`assets/fonts/DejaVuSans.ttf`, licence beside it), so no system font is needed.
//!
//! The y axis is chosen from the data: logarithmic when every value is positive and the curves'
//! peaks span more than a decade (a family over several Reynolds numbers usually does), linear
//! otherwise, unless the figure gives its range.
//!
//! Maps of cells ([`CellMaps`]): one panel per case side by side, each cell coloured by its
//! category or on a sequential colour scale, with a common legend or colour bar.

use crate::output::atomic::write_atomic;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Width of every figure (pixels).
pub const WIDTH: u32 = 1200;
/// Height of every figure (pixels).
pub const HEIGHT: u32 = 800;

/// The family name the embedded font is registered under, also the one `plotters` asks for by
/// default.
pub(crate) const FONT_FAMILY: &str = "sans-serif";
/// The embedded font: DejaVu Sans (Bitstream Vera licence, see `assets/fonts/LICENSE`).
const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// Width of the legend column at the right of the figure (pixels).
const LEGEND_WIDTH: u32 = 270;
/// Line width of the curves (pixels).
const STROKE: u32 = 3;
/// Ratio of the highest value to the bottom of a logarithmic axis, unless the lowest curve's
/// peak needs more: values below the bottom (the curves' dives to zero at the ends of their range)
/// are cut off.
const LOG_SPAN: f64 = 1e4;

/// Colours of the curves, in order, repeated beyond eight (the Okabe–Ito palette, distinct for
/// colour-blind readers, with black first).
const COLOURS: [RGBColor; 8] = [
    RGBColor(0, 0, 0),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(0, 114, 178),
    RGBColor(204, 121, 167),
    RGBColor(120, 120, 120),
];

/// Why a figure cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Drawing failed (for instance the embedded font could not be read).
    #[error("cannot draw {}: {message}", file.display())]
    Draw {
        /// The figure's file.
        file: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The picture could not be encoded as PNG.
    #[error("cannot encode {} as PNG", file.display())]
    Encode {
        /// The figure's file.
        file: PathBuf,
        /// The encoder's reason.
        source: png::EncodingError,
    },
    /// The file could not be written.
    #[error("cannot write {}", file.display())]
    Io {
        /// The figure's file.
        file: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

/// One curve of a family: its legend entry and its points in order of `x`. Points whose `y` is
/// not finite, or off a logarithmic axis, break the line there; a point between two breaks is
/// drawn as a dot.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// Legend entry.
    pub label: String,
    /// `(x, y)` points.
    pub points: Vec<(f64, f64)>,
}

/// A family of curves on one pair of axes.
#[derive(Clone, Debug, PartialEq)]
pub struct LineFamily {
    /// First line of the heading.
    pub title: String,
    /// Second, smaller line of the heading.
    pub subtitle: String,
    /// The x axis's quantity and unit, e.g. `α (°)`.
    pub x_label: String,
    /// The y axis's quantity and unit.
    pub y_label: String,
    /// The x axis's range `(start, end)`.
    pub x_range: (f64, f64),
    /// A linear y axis over this range instead of the one chosen from the data (for a signal
    /// whose variation matters more than its distance from zero).
    pub y_range: Option<(f64, f64)>,
    /// The curves, drawn and listed in order.
    pub curves: Vec<Curve>,
}

/// Register the embedded font with `plotters` once per process; false if it cannot be read.
pub(crate) fn font_registered() -> bool {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    *REGISTERED.get_or_init(|| plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT).is_ok())
}

/// The y axis of a family.
#[derive(Clone, Copy, Debug, PartialEq)]
enum YAxis {
    /// Linear from `.0` to `.1`.
    Linear(f64, f64),
    /// Logarithmic from `.0` to `.1`, whole decades.
    Log(f64, f64),
}

impl YAxis {
    /// Whether the axis shows `y`.
    fn shows(self, y: f64) -> bool {
        match self {
            Self::Linear(lo, hi) | Self::Log(lo, hi) => y.is_finite() && y >= lo && y <= hi,
        }
    }
}

/// A tick label for `v` on an axis whose labels differ by about `scale` (its span on a linear
/// axis, the value itself on a logarithmic one): four significant digits of `scale`, without
/// trailing zeros, and 0 for the rounding noise of a tick meant to be 0.
pub(crate) fn tick(v: f64, scale: f64) -> String {
    if v == 0.0 || v.abs() < 1e-9 * scale {
        return "0".into();
    }
    let digits = (3 - scale.log10().floor() as i32).max(0) as usize;
    let text = format!("{v:.digits$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// An 8-bit RGB picture of `width` × `height` pixels as PNG.
fn encode_png(rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>, png::EncodingError> {
    let mut encoded = Vec::new();
    let mut encoder = png::Encoder::new(&mut encoded, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(encoded)
}

/// Draw a `width` × `height` RGB picture with `draw` (on white) and write it to `file` as PNG,
/// atomically.
pub(crate) fn render(file: &Path, width: u32, height: u32, draw: impl FnOnce(&mut [u8]) -> Result<(), String>) -> Result<(), PlotError> {
    let mut rgb = vec![255u8; (width * height * 3) as usize];
    draw(&mut rgb).map_err(|message| PlotError::Draw {
        file: file.to_owned(),
        message,
    })?;
    let encoded = encode_png(&rgb, width, height).map_err(|source| PlotError::Encode {
        file: file.to_owned(),
        source,
    })?;
    write_atomic(file, &encoded).map_err(|source| PlotError::Io {
        file: file.to_owned(),
        source,
    })
}

impl LineFamily {
    /// The y axis that shows every curve: [`Self::y_range`] where given; else logarithmic over
    /// whole decades when no finite value is negative and the highest peak is more than ten
    /// times the lowest (down to [`LOG_SPAN`]
    /// below the top or a decade below the lowest peak, whichever is lower, but not below the
    /// lowest positive value); otherwise linear from min(0, lowest) to 5 % above the highest.
    fn y_axis(&self) -> YAxis {
        if let Some((lo, hi)) = self.y_range.filter(|r| r.0.is_finite() && r.1.is_finite() && r.1 > r.0) {
            return YAxis::Linear(lo, hi);
        }
        let curves: Vec<Vec<f64>> = self
            .curves
            .iter()
            .map(|c| c.points.iter().map(|p| p.1).filter(|y| y.is_finite()).collect::<Vec<_>>())
            .filter(|ys| !ys.is_empty())
            .collect();
        if curves.is_empty() {
            return YAxis::Linear(0.0, 1.0);
        }
        let peaks: Vec<f64> = curves
            .iter()
            .map(|ys| ys.iter().copied().fold(f64::NEG_INFINITY, f64::max))
            .collect();
        let highest = peaks.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let lowest_peak = peaks.iter().copied().fold(f64::INFINITY, f64::min);
        let lowest = curves.iter().flatten().copied().fold(f64::INFINITY, f64::min);
        if lowest >= 0.0 && lowest_peak > 0.0 && highest > 10.0 * lowest_peak {
            let lowest_positive = curves.iter().flatten().copied().filter(|&y| y > 0.0).fold(f64::INFINITY, f64::min);
            let decade = |y: f64, round: fn(f64) -> f64| 10f64.powf(round(y.log10()));
            // Down to a decade below the lowest peak, or LOG_SPAN below the top if that is lower.
            let bottom = lowest_positive.max((highest / LOG_SPAN).min(lowest_peak / 10.0));
            return YAxis::Log(decade(bottom, f64::floor), decade(highest, f64::ceil));
        }
        let (lo, hi) = (lowest.min(0.0), highest.max(0.0));
        let span = if hi > lo { hi - lo } else { 1.0 };
        YAxis::Linear(if lowest < 0.0 { lo - 0.05 * span } else { lo }, hi + 0.05 * span)
    }

    /// Draw the family as a [`WIDTH`] × [`HEIGHT`] PNG and write it to `file` atomically.
    pub fn write_png(&self, file: &Path) -> Result<(), PlotError> {
        render(file, WIDTH, HEIGHT, |rgb| self.draw(rgb))
    }

    /// Draw the figure into an RGB buffer of [`WIDTH`] × [`HEIGHT`] pixels.
    fn draw(&self, rgb: &mut [u8]) -> Result<(), String> {
        if !font_registered() {
            return Err("the embedded font cannot be read".into());
        }
        let root = BitMapBackend::with_buffer(rgb, (WIDTH, HEIGHT)).into_drawing_area();
        let text = |e: DrawingAreaErrorKind<_>| e.to_string();
        root.fill(&WHITE).map_err(text)?;
        let root = root.titled(&self.title, (FONT_FAMILY, 30)).map_err(text)?;
        let root = root.titled(&self.subtitle, (FONT_FAMILY, 20)).map_err(text)?;
        let (plot, legend) = root.split_horizontally(WIDTH - LEGEND_WIDTH);
        let x: RangedCoordf64 = (self.x_range.0..self.x_range.1).into();
        let axis = self.y_axis();
        match axis {
            YAxis::Linear(lo, hi) => self.draw_chart(&plot, x, lo..hi, axis),
            // A hair below the bottom decade, which `plotters` otherwise leaves without its tick
            // label (it lands a rounding error outside the range).
            YAxis::Log(lo, hi) => self.draw_chart(&plot, x, (lo * (1.0 - 1e-9)..hi).log_scale(), axis),
        }
        .map_err(text)?;
        self.draw_legend(&legend).map_err(text)?;
        root.present().map_err(text)
    }

    /// The axes, the grid and the curves on `area`, with the y coordinate `y` of the axis `axis`.
    fn draw_chart<DB: DrawingBackend, Y: AsRangedCoord<Value = f64>>(
        &self,
        area: &DrawingArea<DB, Shift>,
        x: RangedCoordf64,
        y: Y,
        axis: YAxis,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
    where
        Y::CoordDescType: ValueFormatter<f64>,
    {
        let mut chart = ChartBuilder::on(area)
            .margin_top(10)
            .margin_left(10)
            .margin_right(30)
            .margin_bottom(10)
            .x_label_area_size(70)
            .y_label_area_size(100)
            .build_cartesian_2d(x, y)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .x_labels(10)
            .y_labels(10)
            .x_label_formatter(&|v| tick(*v, self.x_range.1 - self.x_range.0))
            .y_label_formatter(&|v| match axis {
                YAxis::Linear(lo, hi) => tick(*v, hi - lo),
                YAxis::Log(..) => tick(*v, v.abs()),
            })
            .label_style((FONT_FAMILY, 20))
            .axis_desc_style((FONT_FAMILY, 24))
            .light_line_style(RGBColor(0, 0, 0).mix(0.05))
            .bold_line_style(RGBColor(0, 0, 0).mix(0.15))
            .draw()?;
        for (k, curve) in self.curves.iter().enumerate() {
            let style = COLOURS[k % COLOURS.len()].stroke_width(STROKE);
            // One line per run of consecutive points the axis shows, a dot for a point alone.
            for run in curve.points.split(|p| !axis.shows(p.1)) {
                match run {
                    [] => {}
                    [point] => {
                        chart.draw_series(std::iter::once(Circle::new(*point, 2 * STROKE, style.filled())))?;
                    }
                    _ => {
                        chart.draw_series(LineSeries::new(run.iter().copied(), style))?;
                    }
                }
            }
        }
        Ok(())
    }

    /// The legend: a line of each curve's colour and its label, one row per curve, on `area`.
    fn draw_legend<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let row = 32;
        for (k, curve) in self.curves.iter().enumerate() {
            let y = 30 + row * k as i32;
            let colour = COLOURS[k % COLOURS.len()];
            area.draw(&PathElement::new(vec![(0, y), (40, y)], colour.stroke_width(STROKE)))?;
            area.draw(&Text::new(
                curve.label.as_str(),
                (50, y),
                TextStyle::from((FONT_FAMILY, 20).into_font()).pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Left,
                    plotters::style::text_anchor::VPos::Center,
                )),
            ))?;
        }
        Ok(())
    }
}

/// Height of the plot area of a map panel used to size its width (pixels): the figure's height
/// less the headings, the panel's label and the x axis.
const MAP_PLOT_HEIGHT: f64 = 590.0;
/// Room a map panel takes beside its plot area: the y axis's labels and the margins (pixels).
const MAP_PANEL_FRAME: u32 = 115;
/// The narrowest and widest plot area of a map panel (pixels).
const MAP_PLOT_WIDTHS: (f64, f64) = (60.0, 700.0);

/// The sequential colour scale of value maps: viridis (perceptually uniform, readable in grey
/// and by colour-blind readers), by linear interpolation between five of its colours.
const SCALE_STOPS: [(u8, u8, u8); 5] = [(68, 1, 84), (59, 82, 139), (33, 145, 140), (94, 201, 98), (253, 231, 37)];

/// The colour of `t ∈ [0, 1]` on the value scale (clamped).
pub fn scale_colour(t: f64) -> RGBColor {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * (SCALE_STOPS.len() - 1) as f64;
    let k = (x.floor() as usize).min(SCALE_STOPS.len() - 2);
    let f = x - k as f64;
    let (a, b) = (SCALE_STOPS[k], SCALE_STOPS[k + 1]);
    let mix = |p: u8, q: u8| (f64::from(p) + f * (f64::from(q) - f64::from(p))).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// How the cells of a map are coloured.
#[derive(Clone, Debug, PartialEq)]
pub enum Shading {
    /// Named categories: a cell's value is the index of its category in this list (legend order).
    Categories(Vec<(String, RGBColor)>),
    /// Values on the colour scale [`scale_colour`] from `range.0` (dark) to `range.1` (light),
    /// with a colour bar labelled `label` (quantity and unit).
    Scale {
        /// The colour bar's quantity and unit.
        label: String,
        /// The values at the ends of the scale; values beyond take the end colours.
        range: (f64, f64),
    },
}

/// One panel of a map figure: a grid of cells over the plane.
#[derive(Clone, Debug, PartialEq)]
pub struct MapPanel {
    /// The panel's heading (the case's name).
    pub label: String,
    /// The cells' values, `i` (along the horizontal axis) fastest; `None` (or a category index
    /// out of the list, or a value that is not finite) is an empty cell, left white.
    pub cells: Vec<Option<f64>>,
}

/// Maps of cells over a plane, one panel per case side by side, with a common legend: the
/// preferred-orientation and angular-momentum maps. Cells are drawn square when the plane's
/// extent and the cell counts agree (as on the gas grid).
#[derive(Clone, Debug, PartialEq)]
pub struct CellMaps {
    /// First line of the heading.
    pub title: String,
    /// Second, smaller line of the heading.
    pub subtitle: String,
    /// The horizontal axis's quantity and unit.
    pub x_label: String,
    /// The vertical axis's quantity and unit.
    pub y_label: String,
    /// Number of cells along the horizontal and the vertical axis.
    pub dims: [usize; 2],
    /// The plane's extent along the horizontal and the vertical axis, from 0 (m).
    pub extent: (f64, f64),
    /// How values become colours, and the legend.
    pub shading: Shading,
    /// The panels, left to right.
    pub panels: Vec<MapPanel>,
}

impl CellMaps {
    /// Width of one panel (pixels): its plot area has the plane's aspect ratio at
    /// [`MAP_PLOT_HEIGHT`], within [`MAP_PLOT_WIDTHS`], plus the axis labels.
    fn panel_width(&self) -> u32 {
        let aspect = self.extent.0 / self.extent.1;
        let plot = if aspect.is_finite() {
            MAP_PLOT_HEIGHT * aspect
        } else {
            MAP_PLOT_WIDTHS.0
        };
        plot.clamp(MAP_PLOT_WIDTHS.0, MAP_PLOT_WIDTHS.1) as u32 + MAP_PANEL_FRAME
    }

    /// Width of the figure (pixels): the panels and the legend, at least [`WIDTH`] (room for
    /// the heading); its height is [`HEIGHT`].
    pub fn width(&self) -> u32 {
        (self.panel_width() * self.panels.len().max(1) as u32 + LEGEND_WIDTH).max(WIDTH)
    }

    /// Draw the maps as a [`Self::width`] × [`HEIGHT`] PNG and write it to `file` atomically.
    pub fn write_png(&self, file: &Path) -> Result<(), PlotError> {
        let width = self.width();
        render(file, width, HEIGHT, |rgb| self.draw(rgb, width))
    }

    /// The colour of a cell's value, `None` for an empty cell.
    fn colour(&self, value: Option<f64>) -> Option<RGBColor> {
        let v = value.filter(|v| v.is_finite())?;
        match &self.shading {
            Shading::Categories(names) => (v >= 0.0).then(|| names.get(v as usize).map(|c| c.1)).flatten(),
            Shading::Scale { range, .. } => {
                let span = range.1 - range.0;
                Some(scale_colour(if span > 0.0 { (v - range.0) / span } else { 0.5 }))
            }
        }
    }

    /// Draw the figure into an RGB buffer of `width` × [`HEIGHT`] pixels.
    fn draw(&self, rgb: &mut [u8], width: u32) -> Result<(), String> {
        if !font_registered() {
            return Err("the embedded font cannot be read".into());
        }
        let root = BitMapBackend::with_buffer(rgb, (width, HEIGHT)).into_drawing_area();
        let text = |e: DrawingAreaErrorKind<_>| e.to_string();
        root.fill(&WHITE).map_err(text)?;
        let root = root.titled(&self.title, (FONT_FAMILY, 30)).map_err(text)?;
        let root = root.titled(&self.subtitle, (FONT_FAMILY, 20)).map_err(text)?;
        let (plots, legend) = root.split_horizontally(self.panel_width() * self.panels.len() as u32);
        let panels = plots.split_evenly((1, self.panels.len().max(1)));
        for (panel, area) in self.panels.iter().zip(&panels) {
            self.draw_panel(panel, area).map_err(text)?;
        }
        self.draw_legend(&legend).map_err(text)?;
        root.present().map_err(text)
    }

    /// One panel: its heading, axes and cells on `area`.
    fn draw_panel<DB: DrawingBackend>(
        &self,
        panel: &MapPanel,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let (lx, lz) = self.extent;
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.label, (FONT_FAMILY, 22))
            .margin_top(5)
            .margin_left(5)
            .margin_right(15)
            .margin_bottom(10)
            .x_label_area_size(60)
            .y_label_area_size(90)
            .build_cartesian_2d(0.0..lx, 0.0..lz)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .x_labels(3)
            .y_labels(10)
            .x_label_formatter(&|v| tick(*v, lx))
            .y_label_formatter(&|v| tick(*v, lz))
            .label_style((FONT_FAMILY, 18))
            .axis_desc_style((FONT_FAMILY, 22))
            .draw()?;
        let [nx, nz] = self.dims;
        let (dx, dz) = (lx / nx as f64, lz / nz as f64);
        let cells = panel.cells.iter().enumerate().filter_map(|(c, &v)| {
            let colour = self.colour(v)?;
            let (i, k) = ((c % nx.max(1)) as f64, (c / nx.max(1)) as f64);
            Some(Rectangle::new(
                [(i * dx, k * dz), ((i + 1.0) * dx, (k + 1.0) * dz)],
                colour.filled(),
            ))
        });
        chart.draw_series(cells)?;
        // The plane's outline, so empty cells read as inside the box.
        chart.draw_series(std::iter::once(Rectangle::new([(0.0, 0.0), (lx, lz)], BLACK.stroke_width(1))))?;
        Ok(())
    }

    /// The legend: a swatch per category, or the colour bar with five tick labels.
    fn draw_legend<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let label = |s: &str, at: (i32, i32)| {
            Text::new(
                s.to_owned(),
                at,
                TextStyle::from((FONT_FAMILY, 20).into_font()).pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Left,
                    plotters::style::text_anchor::VPos::Center,
                )),
            )
        };
        match &self.shading {
            Shading::Categories(names) => {
                let rows = names
                    .iter()
                    .map(|(n, c)| (n.as_str(), Some(*c)))
                    .chain(std::iter::once(("empty", None)));
                for (k, (name, colour)) in rows.enumerate() {
                    let y = 40 + 36 * k as i32;
                    let corners = [(10, y - 12), (34, y + 12)];
                    if let Some(colour) = colour {
                        area.draw(&Rectangle::new(corners, colour.filled()))?;
                    }
                    area.draw(&Rectangle::new(corners, BLACK.stroke_width(1)))?;
                    area.draw(&label(name, (44, y)))?;
                }
            }
            Shading::Scale { label: name, range } => {
                area.draw(&label(name, (10, 30)))?;
                let (top, bottom, steps) = (70, 520, 100);
                for s in 0..steps {
                    let t = 1.0 - (s as f64 + 0.5) / steps as f64;
                    let y0 = top + (bottom - top) * s / steps;
                    let y1 = top + (bottom - top) * (s + 1) / steps;
                    area.draw(&Rectangle::new([(10, y0), (50, y1)], scale_colour(t).filled()))?;
                }
                area.draw(&Rectangle::new([(10, top), (50, bottom)], BLACK.stroke_width(1)))?;
                for q in 0..=4 {
                    let t = f64::from(q) / 4.0;
                    let y = bottom - ((bottom - top) as f64 * t) as i32;
                    let v = range.0 + t * (range.1 - range.0);
                    area.draw(&PathElement::new(vec![(50, y), (58, y)], BLACK.stroke_width(1)))?;
                    area.draw(&label(&tick(v, range.1 - range.0), (64, y)))?;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A family of `sin(x)` curves from 0 to π, scaled by each of `scales`.
    fn sines(scales: &[f64]) -> LineFamily {
        let curve = |s: f64| Curve {
            label: format!("× {s}"),
            points: (0..=180).map(|k| f64::from(k).to_radians()).map(|x| (x, s * x.sin())).collect(),
        };
        LineFamily {
            title: String::new(),
            subtitle: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            x_range: (0.0, std::f64::consts::PI),
            y_range: None,
            curves: scales.iter().map(|&s| curve(s)).collect(),
        }
    }

    /// The value scale runs from viridis's dark purple to its yellow, clamped beyond, and
    /// passes its middle colour halfway.
    #[test]
    fn value_scale() {
        assert_eq!(scale_colour(0.0), RGBColor(68, 1, 84));
        assert_eq!(scale_colour(-1.0), RGBColor(68, 1, 84));
        assert_eq!(scale_colour(0.5), RGBColor(33, 145, 140));
        assert_eq!(scale_colour(2.0), RGBColor(253, 231, 37));
        assert_eq!(scale_colour(f64::NAN), RGBColor(68, 1, 84));
    }

    /// Tick labels: the scale's four significant digits without trailing zeros, and 0 for a
    /// tick a rounding error off zero.
    #[test]
    fn tick_labels() {
        assert_eq!(tick(30.0, 90.0), "30");
        assert_eq!(tick(1.2, 1.7), "1.2");
        assert_eq!(tick(-0.05, 0.26), "-0.05");
        assert_eq!(tick(-5.551e-18, 0.26), "0");
        assert_eq!(tick(1e-4, 1e-4), "0.0001");
        assert_eq!(tick(100.0, 100.0), "100");
    }

    /// The y axis: linear from 0 to 5 % above the top for peaks within a decade, with 5 % below
    /// a negative bottom; logarithmic over whole decades for peaks 1 and 100, down to
    /// [`LOG_SPAN`] below the top, lower than a decade below the lower peak (the dives of the
    /// curves to sin π = 1e-16 are cut); linear for a family with nothing finite.
    #[test]
    fn y_axis_from_the_data() {
        assert_eq!(sines(&[1.0, 2.0]).y_axis(), YAxis::Linear(0.0, 2.1));
        let YAxis::Linear(lo, hi) = sines(&[1.0, -1.0]).y_axis() else {
            panic!("a negative curve gives a linear axis");
        };
        assert!((lo + 1.1).abs() < 1e-12 && (hi - 1.1).abs() < 1e-12, "{lo} {hi}");
        assert_eq!(sines(&[1.0, 100.0]).y_axis(), YAxis::Log(0.01, 100.0));
        assert_eq!(sines(&[1.0, 1000.0]).y_axis(), YAxis::Log(0.1, 1000.0));
        let mut zoomed = sines(&[1.0, 100.0]);
        zoomed.y_range = Some((0.5, 0.7));
        assert_eq!(zoomed.y_axis(), YAxis::Linear(0.5, 0.7));
        zoomed.y_range = Some((0.7, 0.5));
        assert_eq!(zoomed.y_axis(), YAxis::Log(0.01, 100.0), "an empty range is ignored");
        let mut nothing = sines(&[1.0]);
        nothing.curves[0].points.iter_mut().for_each(|p| p.1 = f64::NAN);
        assert_eq!(nothing.y_axis(), YAxis::Linear(0.0, 1.0));
    }
}

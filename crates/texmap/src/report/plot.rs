//! Scatter plots for reports: quality against cost, one labelled marker per filter.

use glam::Vec4;

use super::{draw_line, draw_text, fill_rect, text_height, text_width};
use crate::error::Result;
use crate::texture::{Image, Rgba};

/// One point of a [`Plot`]: data coordinates, a text label drawn beside it, a colour.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotPoint {
    /// Horizontal data coordinate (must be positive on a log axis).
    pub x: f64,
    /// Vertical data coordinate.
    pub y: f64,
    /// Text drawn beside the marker.
    pub label: String,
    /// Marker colour (linear RGBA).
    pub colour: Rgba,
}

/// A scatter plot: title, axis labels, an optional log₁₀ x axis with decade ticks, linear y
/// ticks at "nice" steps (1, 2 or 5 × 10ᵏ), and one labelled marker per point.
///
/// Axis ranges come from the points that can be drawn: points with a non-finite coordinate,
/// or `x ≤ 0` on a log axis, are left out (and do not widen the axes). Labels that would
/// overlap are nudged up or down, and drawn left of their marker near the right edge.
#[derive(Clone, Debug, PartialEq)]
pub struct Plot {
    /// Title, centred on top.
    pub title: String,
    /// Label of the x axis, under it.
    pub x_label: String,
    /// Label of the y axis, above it.
    pub y_label: String,
    /// Whether the x axis is log₁₀ (ticks at whole decades).
    pub log_x: bool,
    /// The points.
    pub points: Vec<PlotPoint>,
    /// Scale of the title, axis labels and tick labels (8 × scale pixels high); point labels
    /// are one step smaller. Default 2.
    pub text_scale: u32,
}

/// Default marker colour: a dark blue.
const MARKER: Rgba = Vec4::new(0.01, 0.08, 0.45, 1.0);
/// Light grey of the grid lines.
const GRID: Rgba = Vec4::new(0.78, 0.78, 0.78, 1.0);
/// Black.
const INK: Rgba = Vec4::new(0.0, 0.0, 0.0, 1.0);
/// Margin and spacing in pixels.
const GAP: u32 = 8;
/// Length of a tick mark in pixels.
const TICK: u32 = 5;

impl Plot {
    /// An empty plot with linear axes and text scale 2.
    pub fn new(title: impl Into<String>, x_label: impl Into<String>, y_label: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            log_x: false,
            points: Vec::new(),
            text_scale: 2,
        }
    }

    /// The same plot with a log₁₀ x axis.
    pub fn with_log_x(mut self) -> Self {
        self.log_x = true;
        self
    }

    /// Add a point in the default marker colour.
    pub fn point(&mut self, x: f64, y: f64, label: impl Into<String>) {
        self.points.push(PlotPoint { x, y, label: label.into(), colour: MARKER });
    }

    /// Where the plot area and data ranges fall in a `width × height` image.
    pub fn axes(&self, width: u32, height: u32) -> Axes {
        let s = self.text_scale.max(1);
        let line = text_height(s);
        let drawn: Vec<&PlotPoint> = self
            .points
            .iter()
            .filter(|p| p.x.is_finite() && p.y.is_finite() && (!self.log_x || p.x > 0.0))
            .collect();
        let (y_min, y_max) = nice_range(drawn.iter().map(|p| p.y));
        let (x_min, x_max) = if self.log_x {
            decade_range(drawn.iter().map(|p| p.x))
        } else {
            nice_range(drawn.iter().map(|p| p.x))
        };
        let mut axes = Axes {
            left: 0.0,
            top: 0.0,
            right: 1.0,
            bottom: 1.0,
            x_min,
            x_max,
            y_min,
            y_max,
            log_x: self.log_x,
        };
        // Margins: title and y label above, tick labels and x label below, y tick labels left.
        let y_labels = axes.y_ticks().iter().map(|(_, t)| text_width(t, s)).max().unwrap_or(0);
        let left = f64::from(GAP + y_labels + TICK + GAP);
        let top = f64::from(3 * GAP + 2 * line);
        // Right: room for half the last x tick label.
        let last_x = axes.x_ticks().last().map_or(0, |(_, t)| text_width(t, s) / 2);
        let right = f64::from(width) - f64::from(GAP + (GAP + 4 * s).max(last_x));
        let bottom = f64::from(height) - f64::from(3 * GAP + 2 * line + TICK);
        axes.left = left;
        axes.top = top;
        axes.right = right.max(left + 1.0);
        axes.bottom = bottom.max(top + 1.0);
        axes
    }

    /// The plot drawn into a new `width × height` image: white background, black axes.
    ///
    /// # Errors
    /// [`crate::Error::InvalidArgument`] naming `size` when the size is not a valid image size.
    pub fn draw(&self, width: u32, height: u32) -> Result<Image> {
        let mut image = Image::new(width, height, Vec4::ONE)?;
        let s = self.text_scale.max(1);
        let line = text_height(s);
        let axes = self.axes(width, height);
        let (left, top, right, bottom) =
            (axes.left as i64, axes.top as i64, axes.right as i64, axes.bottom as i64);

        // Grid and ticks: y.
        for (value, text) in axes.y_ticks() {
            let y = axes.y_to_pixel(value) as i64;
            draw_line(&mut image, (left, y), (right, y), GRID);
            draw_line(&mut image, (left - TICK as i64, y), (left, y), INK);
            let tx = (left - i64::from(TICK + GAP / 2 + text_width(&text, s))).max(0) as u32;
            draw_text(&mut image, tx, (y - i64::from(line / 2)).max(0) as u32, &text, s, INK);
        }
        // Grid and ticks: x, with unlabelled minor ticks at 2..9 × 10ᵏ on a log axis.
        for (value, text) in axes.x_ticks() {
            let x = axes.x_to_pixel(value) as i64;
            draw_line(&mut image, (x, top), (x, bottom), GRID);
            draw_line(&mut image, (x, bottom), (x, bottom + TICK as i64), INK);
            let tx = (x - i64::from(text_width(&text, s) / 2)).max(0) as u32;
            draw_text(&mut image, tx, (bottom as u32) + TICK + GAP / 2, &text, s, INK);
        }
        for value in axes.minor_x_ticks() {
            let x = axes.x_to_pixel(value) as i64;
            draw_line(&mut image, (x, bottom), (x, bottom + TICK as i64 / 2 + 1), INK);
        }
        draw_line(&mut image, (left, top), (left, bottom), INK);
        draw_line(&mut image, (left, bottom), (right, bottom), INK);

        // Title, axis labels.
        let centre = |text: &str, scale: u32| (width.saturating_sub(text_width(text, scale))) / 2;
        draw_text(&mut image, centre(&self.title, s), GAP, &self.title, s, INK);
        draw_text(&mut image, GAP, 2 * GAP + line, &self.y_label, s, INK);
        let x_label_y = (bottom as u32) + TICK + 2 * GAP + line;
        draw_text(&mut image, centre(&self.x_label, s), x_label_y, &self.x_label, s, INK);

        // Markers, then labels placed beside them without overlapping one another.
        let label_scale = s.saturating_sub(1).max(1);
        let radius = i64::from(s + 1);
        let mut placed: Vec<[i64; 4]> = Vec::new();
        let mut points: Vec<(f64, f64, &PlotPoint)> =
            self.points.iter().filter_map(|p| axes.to_pixel(p.x, p.y).map(|(x, y)| (x, y, p))).collect();
        points.sort_by(|a, b| a.1.total_cmp(&b.1));
        for &(x, y, p) in &points {
            let (x, y) = (x as i64, y as i64);
            let side = (2 * radius + 1) as u32;
            fill_rect(
                &mut image,
                (x - radius).max(0) as u32,
                (y - radius).max(0) as u32,
                side,
                side,
                p.colour,
            );
        }
        for &(x, y, p) in &points {
            let (x, y) = (x as i64, y as i64);
            let (tw, th) =
                (i64::from(text_width(&p.label, label_scale)), i64::from(text_height(label_scale)));
            let tx =
                if x + radius + 3 + tw <= i64::from(width) { x + radius + 3 } else { x - radius - 3 - tw };
            let rect = |dy: i64| [tx, y - th / 2 + dy, tx + tw, y - th / 2 + dy + th];
            let overlaps = |r: &[i64; 4]| {
                placed.iter().any(|q| r[0] < q[2] && q[0] < r[2] && r[1] < q[3] && q[1] < r[3])
            };
            let nudges = (0..=8i64).flat_map(|k| [k, -k]).map(|k| k * (th + 2));
            let chosen = nudges.map(rect).find(|r| !overlaps(r)).unwrap_or_else(|| rect(0));
            draw_text(
                &mut image,
                chosen[0].max(0) as u32,
                chosen[1].max(0) as u32,
                &p.label,
                label_scale,
                INK,
            );
            placed.push(chosen);
        }
        Ok(image)
    }
}

/// The plot area of a [`Plot`] in pixels and the data ranges it shows: the coordinate
/// transform.
///
/// Pixel coordinates are continuous (pixel `(i, j)` covers `[i, i+1) × [j, j+1)`); `left`,
/// `right` are where `x_min`, `x_max` fall, `bottom`, `top` where `y_min`, `y_max` fall (y
/// grows downward in the image).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axes {
    /// Pixel x of `x_min`.
    pub left: f64,
    /// Pixel y of `y_max`.
    pub top: f64,
    /// Pixel x of `x_max`.
    pub right: f64,
    /// Pixel y of `y_min`.
    pub bottom: f64,
    /// Smallest x shown (positive on a log axis).
    pub x_min: f64,
    /// Largest x shown.
    pub x_max: f64,
    /// Smallest y shown.
    pub y_min: f64,
    /// Largest y shown.
    pub y_max: f64,
    /// Whether x is log₁₀.
    pub log_x: bool,
}

impl Axes {
    /// The pixel position of data point `(x, y)`; `None` when it cannot be drawn (a
    /// non-finite coordinate, or `x ≤ 0` on a log axis). Points outside the ranges map
    /// outside the plot area.
    pub fn to_pixel(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        if !x.is_finite() || !y.is_finite() || (self.log_x && x <= 0.0) {
            return None;
        }
        Some((self.x_to_pixel(x), self.y_to_pixel(y)))
    }

    fn x_to_pixel(&self, x: f64) -> f64 {
        let (u, u0, u1) = if self.log_x {
            (x.log10(), self.x_min.log10(), self.x_max.log10())
        } else {
            (x, self.x_min, self.x_max)
        };
        self.left + (u - u0) / (u1 - u0) * (self.right - self.left)
    }

    fn y_to_pixel(&self, y: f64) -> f64 {
        self.bottom - (y - self.y_min) / (self.y_max - self.y_min) * (self.bottom - self.top)
    }

    /// Labelled x ticks: whole decades on a log axis (every other one past 8), nice steps
    /// otherwise.
    pub fn x_ticks(&self) -> Vec<(f64, String)> {
        if !self.log_x {
            return linear_ticks(self.x_min, self.x_max);
        }
        let (lo, hi) = (self.x_min.log10().round() as i32, self.x_max.log10().round() as i32);
        let every = if hi - lo > 8 { 2 } else { 1 };
        (lo..=hi).filter(|k| (k - lo) % every == 0).map(|k| (10f64.powi(k), format_decade(k))).collect()
    }

    /// Unlabelled minor x ticks: 2..9 × 10ᵏ on a log axis, none on a linear one.
    pub fn minor_x_ticks(&self) -> Vec<f64> {
        if !self.log_x {
            return Vec::new();
        }
        let (lo, hi) = (self.x_min.log10().round() as i32, self.x_max.log10().round() as i32);
        (lo..hi).flat_map(|k| (2..10).map(move |m| f64::from(m) * 10f64.powi(k))).collect()
    }

    /// Labelled y ticks at nice steps.
    pub fn y_ticks(&self) -> Vec<(f64, String)> {
        linear_ticks(self.y_min, self.y_max)
    }
}

/// The nice step (1, 2 or 5 × 10ᵏ) that cuts `span` into about five parts.
fn nice_step(span: f64) -> f64 {
    let raw = span / 5.0;
    let magnitude = 10f64.powf(raw.log10().floor());
    let f = raw / magnitude;
    magnitude
        * if f < 1.5 {
            1.0
        } else if f < 3.5 {
            2.0
        } else if f < 7.5 {
            5.0
        } else {
            10.0
        }
}

/// The data range of `values` widened to whole nice steps; `(0, 1)` without values, and a
/// range around the value when all are equal.
fn nice_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) =
        values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        return (0.0, 1.0);
    }
    if lo == hi {
        let d = (lo.abs() * 0.05).max(0.5);
        (lo, hi) = (lo - d, hi + d);
    }
    let step = nice_step(hi - lo);
    ((lo / step).floor() * step, (hi / step).ceil() * step)
}

/// The range of positive `values` widened to whole decades (at least one); `(1, 10)` without
/// values.
fn decade_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        return (1.0, 10.0);
    }
    let (a, mut b) = (lo.log10().floor(), hi.log10().ceil());
    if b <= a {
        b = a + 1.0;
    }
    (10f64.powf(a), 10f64.powf(b))
}

/// Ticks at the multiples of the nice step inside `[lo, hi]`.
fn linear_ticks(lo: f64, hi: f64) -> Vec<(f64, String)> {
    let step = nice_step(hi - lo);
    if !step.is_finite() || step <= 0.0 {
        return Vec::new();
    }
    let (first, last) = ((lo / step - 1e-9).ceil() as i64, (hi / step + 1e-9).floor() as i64);
    (first..=last).map(|k| k as f64 * step).map(|v| (v, format_number(v, step))).collect()
}

/// `v` with as many decimals as `step` needs (none for steps of 1 and more), no "-0".
fn format_number(v: f64, step: f64) -> String {
    let decimals = if step >= 1.0 || step <= 0.0 || !step.is_finite() {
        0
    } else {
        ((-step.log10()) - 1e-9).ceil().clamp(0.0, 6.0) as usize
    };
    let text = format!("{v:.decimals$}");
    if text.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        text.trim_start_matches('-').to_string()
    } else {
        text
    }
}

/// `10ᵏ` as plain digits for `-4 ≤ k ≤ 5`, as `1eK` beyond.
fn format_decade(k: i32) -> String {
    match k {
        0..=5 => format!("{}", 10u32.pow(k as u32)),
        -4..=-1 => format!("{:.*}", (-k) as usize, 10f64.powi(k)),
        _ => format!("1e{k}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn to_pixel_maps_known_axes() {
        let log = Axes {
            left: 10.0,
            top: 20.0,
            right: 110.0,
            bottom: 220.0,
            x_min: 1.0,
            x_max: 100.0,
            y_min: 0.0,
            y_max: 50.0,
            log_x: true,
        };
        // 10 is half way across two decades; 25 half way up.
        assert_eq!(log.to_pixel(10.0, 25.0), Some((60.0, 120.0)));
        assert_eq!(log.to_pixel(1.0, 50.0), Some((10.0, 20.0)));
        assert_eq!(log.to_pixel(0.0, 1.0), None);
        assert_eq!(log.to_pixel(f64::NAN, 1.0), None);
        assert_eq!(log.to_pixel(5.0, f64::INFINITY), None);
        let linear = Axes { log_x: false, x_min: 0.0, x_max: 10.0, ..log };
        assert_eq!(linear.to_pixel(2.5, 0.0), Some((35.0, 220.0)));
    }

    #[test]
    fn ticks_are_nice() {
        assert_eq!(nice_range([20.3, 47.9].into_iter()), (20.0, 50.0));
        let labels: Vec<String> = linear_ticks(20.0, 50.0).into_iter().map(|(_, t)| t).collect();
        assert_eq!(labels, ["20", "25", "30", "35", "40", "45", "50"]);
        let small: Vec<String> = linear_ticks(0.0, 0.1).into_iter().map(|(_, t)| t).collect();
        assert_eq!(small, ["0.00", "0.02", "0.04", "0.06", "0.08", "0.10"]);
        assert_eq!(decade_range([3.0, 450.0].into_iter()), (1.0, 1000.0));
        assert_eq!(decade_range([10.0].into_iter()), (10.0, 100.0));
        assert_eq!(format_decade(-2), "0.01");
        assert_eq!(format_decade(3), "1000");
        assert_eq!(format_decade(7), "1e7");
        assert_eq!(format_number(-0.0001, 0.5), "0.0");
        // Equal and missing values still give a usable range.
        let (lo, hi) = nice_range([7.0, 7.0].into_iter());
        assert!(lo < 7.0 && hi > 7.0);
        assert_eq!(nice_range(std::iter::empty()), (0.0, 1.0));
    }

    #[test]
    fn markers_land_where_the_axes_say() {
        let mut plot = Plot::new("quality vs cost", "texel reads per pixel", "PSNR (dB)").with_log_x();
        plot.point(4.0, 31.0, "bilinear");
        plot.point(51.0, 38.5, "ewa-mip");
        plot.point(51.0, 38.4, "ewa-mip twin");
        plot.point(f64::NAN, 10.0, "ignored");
        plot.point(-1.0, 10.0, "ignored too");
        let (w, h) = (640, 400);
        let image = plot.draw(w, h).unwrap();
        let axes = plot.axes(w, h);
        // The ignored points do not widen the ranges.
        assert_eq!((axes.x_min, axes.x_max), (1.0, 100.0));
        for p in &plot.points[..3] {
            let (x, y) = axes.to_pixel(p.x, p.y).unwrap();
            assert_eq!(image.get(x as u32, y as u32), MARKER, "{}", p.label);
        }
        assert!(image.texels().contains(&INK), "axes and text drawn");
    }

    #[test]
    fn degenerate_plots_draw() {
        let empty = Plot::new("", "", "");
        assert!(empty.draw(100, 80).is_ok());
        assert!(empty.draw(3, 2).is_ok(), "a plot area of nothing");
        let mut same = Plot::new("t", "x", "y").with_log_x();
        for k in 0..20 {
            same.point(5.0, 1.0, format!("p{k}"));
        }
        assert!(same.draw(300, 200).is_ok());
        let mut wide = Plot::new("t", "x", "y").with_log_x();
        wide.point(1e-3, 0.0, "a");
        wide.point(1e9, 1.0, "b");
        let labels = wide.axes(300, 200).x_ticks();
        assert!(labels.len() <= 7, "every other decade past 8: {labels:?}");
        assert!(empty.draw(0, 10).is_err());
    }
}

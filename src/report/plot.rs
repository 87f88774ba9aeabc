//! A small figure builder that writes standalone SVG text itself (no plotting crate).
//!
//! ```
//! use gtrack::report::{Figure, Style};
//! let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.05).collect();
//! let x: Vec<f64> = t.iter().map(|t| t.sin()).collect();
//! let lo: Vec<f64> = x.iter().map(|x| x - 0.1).collect();
//! let hi: Vec<f64> = x.iter().map(|x| x + 0.1).collect();
//! let svg = Figure::new("x(t)")
//!     .x_label("t [s]")
//!     .y_label("x [m]")
//!     .band("envelope", &t, &lo, &hi, Style::auto())
//!     .line("x", &t, &x, Style::auto())
//!     .to_svg()
//!     .unwrap();
//! assert!(svg.starts_with("<svg"));
//! ```
//!
//! What the output guarantees:
//!
//! * well-formed XML; every piece of caller text is escaped ([`super::escape_xml`]);
//! * a value is *plottable* when it is finite and |v| ≤ 10³⁰⁰; a non-plottable value breaks a
//!   line (one `<polyline>` per run of plottable points) or a band (one `<polygon>` per run),
//!   and is ignored by the axis ranges, so one diverging run cannot blank a figure;
//! * a line run longer than [`DECIMATE_ABOVE`] points is decimated by [`decimate_min_max`]
//!   into about one bucket per pixel column, keeping the first and last point of every bucket
//!   and its extreme points in both pixel coordinates, so every extreme value of a time series
//!   and every turning point of an x–y path is still drawn;
//! * fills (bands, boxes) are drawn below lines, lines below points; within a layer, in the
//!   order the series were added;
//! * colours come from the Okabe–Ito palette, which stays distinguishable under the common
//!   forms of colour blindness.
//!
//! ## Reference
//! Okabe, M. and Ito, K., *Color Universal Design (CUD): how to make figures and presentations
//! that are friendly to colorblind people*, 2008. Tick steps 1-2-5 follow Heckbert, P. S.,
//! *Nice numbers for graph labels*, Graphics Gems, 1990.

use super::{escape_xml, ReportError};
use std::fmt::Write;

/// Series with more plottable points than this (in one run) are decimated.
pub const DECIMATE_ABOVE: usize = 2000;
/// Box series with more boxes than this are merged (see [`Figure::boxes`]).
pub const MAX_BOXES: usize = 1000;
/// Largest magnitude treated as plottable.
const PLOT_MAX: f64 = 1e300;
const FONT_FAMILY: &str = "DejaVu Sans, Verdana, Arial, Helvetica, sans-serif";

/// An sRGB colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Color(pub u8, pub u8, pub u8);

impl Color {
    /// Black.
    pub const BLACK: Color = Color(0, 0, 0);
    /// Okabe–Ito blue.
    pub const BLUE: Color = Color(0x00, 0x72, 0xB2);
    /// Okabe–Ito vermillion.
    pub const VERMILLION: Color = Color(0xD5, 0x5E, 0x00);
    /// Okabe–Ito bluish green.
    pub const GREEN: Color = Color(0x00, 0x9E, 0x73);
    /// Okabe–Ito orange.
    pub const ORANGE: Color = Color(0xE6, 0x9F, 0x00);
    /// Okabe–Ito reddish purple.
    pub const PURPLE: Color = Color(0xCC, 0x79, 0xA7);
    /// Okabe–Ito sky blue.
    pub const SKY: Color = Color(0x56, 0xB4, 0xE9);
    /// Okabe–Ito yellow.
    pub const YELLOW: Color = Color(0xF0, 0xE4, 0x42);
    /// Mid grey.
    pub const GREY: Color = Color(0x80, 0x80, 0x80);

    /// The `i`-th colour of [`PALETTE`] (cyclic).
    pub fn palette(i: usize) -> Color {
        PALETTE[i % PALETTE.len()]
    }

    /// `#rrggbb`.
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

/// The automatic colour cycle: Okabe–Ito, most distinguishable first (yellow last: weak on
/// white).
pub const PALETTE: [Color; 8] = [
    Color::BLUE,
    Color::VERMILLION,
    Color::GREEN,
    Color::PURPLE,
    Color::ORANGE,
    Color::SKY,
    Color::BLACK,
    Color::YELLOW,
];

/// Stroke pattern of a line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Dash {
    /// Continuous.
    #[default]
    Solid,
    /// Long dashes.
    Dashed,
    /// Dots.
    Dotted,
    /// Dash, dot.
    DashDot,
}

impl Dash {
    fn array(self) -> Option<&'static str> {
        match self {
            Dash::Solid => None,
            Dash::Dashed => Some("7 4"),
            Dash::Dotted => Some("1.5 3"),
            Dash::DashDot => Some("7 3 1.5 3"),
        }
    }
}

/// How a series is drawn. Start from [`Style::auto`] (next palette colour) and refine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Style {
    /// Colour; `None` takes the next colour of [`PALETTE`].
    pub color: Option<Color>,
    /// Stroke width in px (lines, band outlines).
    pub width: f64,
    /// Stroke pattern.
    pub dash: Dash,
    /// Opacity: of the stroke for lines, of the fill for bands and boxes; `None` = 1 for
    /// lines and points, 0.22 for fills.
    pub opacity: Option<f64>,
    /// Marker radius in px (points).
    pub marker: f64,
}

impl Default for Style {
    fn default() -> Self {
        Style {
            color: None,
            width: 1.6,
            dash: Dash::Solid,
            opacity: None,
            marker: 2.5,
        }
    }
}

impl Style {
    /// Automatic colour, 1.6 px solid stroke.
    pub fn auto() -> Self {
        Self::default()
    }
    /// A fixed colour.
    pub fn color(mut self, c: Color) -> Self {
        self.color = Some(c);
        self
    }
    /// Stroke width in px.
    pub fn width(mut self, w: f64) -> Self {
        self.width = w;
        self
    }
    /// Dashed stroke.
    pub fn dashed(mut self) -> Self {
        self.dash = Dash::Dashed;
        self
    }
    /// Dotted stroke.
    pub fn dotted(mut self) -> Self {
        self.dash = Dash::Dotted;
        self
    }
    /// A given stroke pattern.
    pub fn dash(mut self, d: Dash) -> Self {
        self.dash = d;
        self
    }
    /// Stroke (lines) or fill (bands, boxes) opacity, clamped to [0, 1].
    pub fn opacity(mut self, a: f64) -> Self {
        self.opacity = Some(if a.is_nan() { 1.0 } else { a.clamp(0.0, 1.0) });
        self
    }
    /// Marker radius in px.
    pub fn marker(mut self, r: f64) -> Self {
        self.marker = r;
        self
    }
}

/// Where the legend goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum LegendPos {
    /// The inside corner that covers the fewest data points (ties: top right, top left,
    /// bottom right, bottom left).
    #[default]
    Auto,
    /// Inside, top right.
    TopRight,
    /// Inside, top left.
    TopLeft,
    /// Inside, bottom right.
    BottomRight,
    /// Inside, bottom left.
    BottomLeft,
    /// Outside the plot area, to the right (the plot area shrinks).
    Outside,
    /// No legend.
    Hidden,
}

#[derive(Clone, Debug)]
enum Kind {
    Line {
        x: Vec<f64>,
        y: Vec<f64>,
    },
    Points {
        x: Vec<f64>,
        y: Vec<f64>,
    },
    Band {
        x: Vec<f64>,
        lo: Vec<f64>,
        hi: Vec<f64>,
    },
    Boxes {
        x: [Vec<f64>; 2],
        y: [Vec<f64>; 2],
    },
}

#[derive(Clone, Debug)]
struct Series {
    name: String,
    kind: Kind,
    style: Style,
}

/// One plot: axes, ticks, grid, series, legend, title. Build with the chained methods, then
/// [`Figure::to_svg`].
#[derive(Clone, Debug)]
pub struct Figure {
    title: String,
    x_label: String,
    y_label: String,
    series: Vec<Series>,
    equal_aspect: bool,
    x_limits: Option<(f64, f64)>,
    y_limits: Option<(f64, f64)>,
    width: f64,
    height: f64,
    legend: LegendPos,
    grid: bool,
    mismatch: Option<(String, usize, usize)>,
}

fn plottable(v: f64) -> bool {
    v.is_finite() && v.abs() <= PLOT_MAX
}

impl Figure {
    /// An empty 640 × 440 px figure with a title.
    pub fn new(title: impl Into<String>) -> Self {
        Figure {
            title: title.into(),
            x_label: String::new(),
            y_label: String::new(),
            series: Vec::new(),
            equal_aspect: false,
            x_limits: None,
            y_limits: None,
            width: 640.0,
            height: 440.0,
            legend: LegendPos::Auto,
            grid: true,
            mismatch: None,
        }
    }

    /// Label of the horizontal axis.
    pub fn x_label(mut self, s: impl Into<String>) -> Self {
        self.x_label = s.into();
        self
    }

    /// Label of the vertical axis.
    pub fn y_label(mut self, s: impl Into<String>) -> Self {
        self.y_label = s.into();
        self
    }

    /// Size in px (when rendered alone; in a [`Grid`] the grid sets the panel size).
    pub fn size(mut self, width: f64, height: f64) -> Self {
        self.width = width.max(120.0);
        self.height = height.max(100.0);
        self
    }

    /// One data unit has the same length on both axes (for the x–y plane): the axis with the
    /// smaller extent is widened about its centre.
    pub fn equal_aspect(mut self) -> Self {
        self.equal_aspect = true;
        self
    }

    /// Fixes the horizontal range instead of fitting the data; series are clipped to it.
    pub fn x_limits(mut self, lo: f64, hi: f64) -> Self {
        self.x_limits = valid_limits(lo, hi);
        self
    }

    /// Fixes the vertical range instead of fitting the data; series are clipped to it.
    pub fn y_limits(mut self, lo: f64, hi: f64) -> Self {
        self.y_limits = valid_limits(lo, hi);
        self
    }

    /// Legend placement.
    pub fn legend(mut self, pos: LegendPos) -> Self {
        self.legend = pos;
        self
    }

    /// Turns the background grid on or off (default on).
    pub fn grid(mut self, on: bool) -> Self {
        self.grid = on;
        self
    }

    fn check(&mut self, name: &str, n: usize, others: &[usize]) {
        if self.mismatch.is_some() {
            return;
        }
        if let Some(&m) = others.iter().find(|&&m| m != n) {
            self.mismatch = Some((name.to_owned(), n, m));
        }
    }

    /// A polyline through (`xs[i]`, `ys[i]`); non-plottable points break it.
    pub fn line(mut self, name: impl Into<String>, xs: &[f64], ys: &[f64], style: Style) -> Self {
        let name = name.into();
        self.check(&name, xs.len(), &[ys.len()]);
        self.series.push(Series {
            name,
            kind: Kind::Line {
                x: xs.to_vec(),
                y: ys.to_vec(),
            },
            style,
        });
        self
    }

    /// Markers at (`xs[i]`, `ys[i]`); points falling on the same half-pixel are drawn once.
    #[doc(alias = "scatter")]
    pub fn points(mut self, name: impl Into<String>, xs: &[f64], ys: &[f64], style: Style) -> Self {
        let name = name.into();
        self.check(&name, xs.len(), &[ys.len()]);
        self.series.push(Series {
            name,
            kind: Kind::Points {
                x: xs.to_vec(),
                y: ys.to_vec(),
            },
            style,
        });
        self
    }

    /// A filled region between `lo` and `hi` over `xs` (an envelope [lo(t), hi(t)]): one
    /// polygon of 2·len vertices per run where x, lo and hi are all plottable. Long runs are
    /// decimated conservatively: each bucket is drawn at its minimum `lo` and maximum `hi`, so
    /// the drawn region contains the exact one.
    pub fn band(
        mut self,
        name: impl Into<String>,
        xs: &[f64],
        lo: &[f64],
        hi: &[f64],
        style: Style,
    ) -> Self {
        let name = name.into();
        self.check(&name, xs.len(), &[lo.len(), hi.len()]);
        self.series.push(Series {
            name,
            kind: Kind::Band {
                x: xs.to_vec(),
                lo: lo.to_vec(),
                hi: hi.to_vec(),
            },
            style,
        });
        self
    }

    /// The union of the boxes `[x_lo[i], x_hi[i]] × [y_lo[i], y_hi[i]]` (a position envelope in
    /// the x–y plane), filled as one path. More than [`MAX_BOXES`] boxes are merged in groups
    /// of consecutive boxes into their hull, so the drawn region contains the exact union.
    /// Boxes with a non-plottable bound are skipped.
    pub fn boxes(
        mut self,
        name: impl Into<String>,
        x_lo: &[f64],
        x_hi: &[f64],
        y_lo: &[f64],
        y_hi: &[f64],
        style: Style,
    ) -> Self {
        let name = name.into();
        self.check(&name, x_lo.len(), &[x_hi.len(), y_lo.len(), y_hi.len()]);
        self.series.push(Series {
            name,
            kind: Kind::Boxes {
                x: [x_lo.to_vec(), x_hi.to_vec()],
                y: [y_lo.to_vec(), y_hi.to_vec()],
            },
            style,
        });
        self
    }

    /// Standalone SVG document (`<svg xmlns=...>`, no XML declaration, white background).
    ///
    /// Fails with [`ReportError::LengthMismatch`] when the arrays of a series differ in length.
    pub fn to_svg(&self) -> Result<String, ReportError> {
        self.check_ok()?;
        let mut s = String::with_capacity(64 * 1024);
        svg_open(&mut s, self.width, self.height);
        self.render_into(&mut s, self.width, self.height, &self.id_base(0))?;
        s.push_str("</svg>\n");
        Ok(s)
    }

    fn check_ok(&self) -> Result<(), ReportError> {
        match &self.mismatch {
            Some((name, expected, got)) => Err(ReportError::LengthMismatch {
                what: "series",
                name: name.clone(),
                expected: *expected,
                got: *got,
            }),
            None => Ok(()),
        }
    }

    /// A short id, deterministic in the content, so figures embedded in one HTML page do not
    /// share clip-path ids (FNV-1a over title, sizes and series lengths and end points).
    fn id_base(&self, panel: usize) -> String {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |bytes: &[u8]| {
            for b in bytes {
                h ^= u64::from(*b);
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        };
        eat(self.title.as_bytes());
        eat(self.x_label.as_bytes());
        eat(self.y_label.as_bytes());
        eat(&self.width.to_bits().to_le_bytes());
        eat(&self.height.to_bits().to_le_bytes());
        for s in &self.series {
            eat(s.name.as_bytes());
            let v = match &s.kind {
                Kind::Line { x, y } | Kind::Points { x, y } => [x, y],
                Kind::Band { x, hi, .. } => [x, hi],
                Kind::Boxes { x, y } => [&x[0], &y[1]],
            };
            for a in v {
                eat(&a.len().to_le_bytes());
                for e in [a.first(), a.last()].into_iter().flatten() {
                    eat(&e.to_bits().to_le_bytes());
                }
            }
        }
        format!("f{h:016x}p{panel}")
    }

    fn data_ranges(&self) -> (Option<Span>, Option<Span>) {
        let mut rx = Range::default();
        let mut ry = Range::default();
        for s in &self.series {
            match &s.kind {
                Kind::Line { x, y } | Kind::Points { x, y } => {
                    for (&a, &b) in x.iter().zip(y) {
                        if plottable(a) && plottable(b) {
                            rx.add(a);
                            ry.add(b);
                        }
                    }
                }
                Kind::Band { x, lo, hi } => {
                    for ((&a, &l), &h) in x.iter().zip(lo).zip(hi) {
                        if plottable(a) && plottable(l) && plottable(h) {
                            rx.add(a);
                            ry.add(l);
                            ry.add(h);
                        }
                    }
                }
                Kind::Boxes { x, y } => {
                    for i in 0..x[0].len() {
                        let v = [x[0][i], x[1][i], y[0][i], y[1][i]];
                        if v.iter().all(|&e| plottable(e)) {
                            rx.add(v[0]);
                            rx.add(v[1]);
                            ry.add(v[2]);
                            ry.add(v[3]);
                        }
                    }
                }
            }
        }
        (rx.get(), ry.get())
    }

    /// Renders the panel body (no `<svg>` wrapper) into a `w` × `h` box at the origin.
    fn render_into(&self, s: &mut String, w: f64, h: f64, id: &str) -> Result<(), ReportError> {
        self.check_ok()?;
        let lay = self.layout(w, h);
        s.push_str("<g class=\"panel\">\n");
        self.write_header(s, w, h, id, &lay.map);
        if self.grid {
            write_grid(s, &lay);
        }
        let colors = self.colors();
        let occupied = self.write_series(s, &lay.map, &colors, id);
        write_frame_and_ticks(s, &lay);
        self.write_axis_labels(s, &lay);
        if !lay.entries.is_empty() && self.legend != LegendPos::Hidden {
            let (lx, ly) = self.legend_corner(&lay, &occupied);
            draw_legend(s, lx, ly, lay.legend_w, &lay.entries, &colors, &self.series);
        }
        s.push_str("</g>\n");
        Ok(())
    }

    /// Margins, axis ranges (padded data ranges unless limits are set; widened for an equal
    /// aspect), ticks and the legend's width.
    fn layout(&self, w: f64, h: f64) -> Layout {
        let entries = self.legend_entries();
        let legend_w = entries
            .iter()
            .map(|&k| text_width(&self.series[k].name, 12.0))
            .fold(0.0, f64::max)
            + 48.0;
        let outside = self.legend == LegendPos::Outside && !entries.is_empty();
        let left = if self.y_label.is_empty() { 58.0 } else { 74.0 };
        let top = if self.title.is_empty() { 14.0 } else { 36.0 };
        let bottom = if self.x_label.is_empty() { 32.0 } else { 50.0 };
        let right = if outside { legend_w + 24.0 } else { 18.0 };
        let pw = (w - left - right).max(20.0);
        let ph = (h - top - bottom).max(20.0);
        let (dx, dy) = self.data_ranges();
        let mut xr = self.x_limits.unwrap_or_else(|| padded(dx));
        let mut yr = self.y_limits.unwrap_or_else(|| padded(dy));
        if self.equal_aspect {
            let sx = pw / (xr.1 - xr.0);
            let sy = ph / (yr.1 - yr.0);
            if sx < sy {
                yr = widen(yr, ph / sx);
            } else {
                xr = widen(xr, pw / sy);
            }
        }
        let (_, xt, xl) = fitted_ticks(xr, pw, 60.0, |labels| {
            // Horizontal labels need room for their width plus a gap.
            labels
                .iter()
                .map(|l| text_width(l, 11.0))
                .fold(0.0, f64::max)
                + 14.0
        });
        let (_, yt, yl) = fitted_ticks(yr, ph, 45.0, |_| 24.0);
        let map = Map {
            x0: xr.0,
            x1: xr.1,
            y0: yr.0,
            y1: yr.1,
            left,
            top,
            pw,
            ph,
        };
        Layout {
            map,
            xt,
            xl,
            yt,
            yl,
            legend_w,
            outside,
            entries,
        }
    }

    /// Background, title and the plot area's clip path.
    fn write_header(&self, s: &mut String, w: f64, h: f64, id: &str, map: &Map) {
        let (left, top, pw, ph) = (map.left, map.top, map.pw, map.ph);
        let _ = writeln!(
            s,
            "<rect class=\"panel-bg\" x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"white\"/>",
            f1(w),
            f1(h)
        );
        if !self.title.is_empty() {
            let _ = writeln!(
                s,
                "<text class=\"title\" x=\"{}\" y=\"22\" text-anchor=\"middle\" \
                 font-size=\"15\" font-weight=\"bold\">{}</text>",
                f1(left + pw / 2.0),
                escape_xml(&self.title)
            );
        }
        let _ = writeln!(
            s,
            "<defs><clipPath id=\"{id}-clip\"><rect x=\"{}\" y=\"{}\" width=\"{}\" \
             height=\"{}\"/></clipPath></defs>",
            f1(left),
            f1(top),
            f1(pw),
            f1(ph)
        );
    }

    /// The series in layers (bands and boxes, then lines, then points), clipped to the plot
    /// area; returns the pixels they occupy (for the legend's placement).
    fn write_series(
        &self,
        s: &mut String,
        map: &Map,
        colors: &[Color],
        id: &str,
    ) -> Vec<(f64, f64)> {
        let mut occupied: Vec<(f64, f64)> = Vec::new();
        let _ = writeln!(s, "<g class=\"data\" clip-path=\"url(#{id}-clip)\">");
        for layer in 0..3 {
            for (k, se) in self.series.iter().enumerate() {
                let c = colors[k];
                match (&se.kind, layer) {
                    (Kind::Band { x, lo, hi }, 0) => {
                        draw_band(s, map, x, lo, hi, c, &se.style, &mut occupied)
                    }
                    (Kind::Boxes { x, y }, 0) => draw_boxes(s, map, x, y, c, &se.style),
                    (Kind::Line { x, y }, 1) => {
                        draw_line(s, map, x, y, c, &se.style, &mut occupied)
                    }
                    (Kind::Points { x, y }, 2) => {
                        draw_points(s, map, x, y, c, &se.style, &mut occupied)
                    }
                    _ => {}
                }
            }
        }
        s.push_str("</g>\n");
        occupied
    }

    /// The axis labels (the y label left of the widest tick label, at least 14 px in).
    fn write_axis_labels(&self, s: &mut String, lay: &Layout) {
        let (left, top, pw, ph) = (lay.map.left, lay.map.top, lay.map.pw, lay.map.ph);
        if !self.x_label.is_empty() {
            let _ = writeln!(
                s,
                "<text class=\"x-label\" x=\"{}\" y=\"{}\" text-anchor=\"middle\" \
                 font-size=\"13\">{}</text>",
                f1(left + pw / 2.0),
                f1(top + ph + 40.0),
                escape_xml(&self.x_label)
            );
        }
        if !self.y_label.is_empty() {
            let y_label_x = left
                - 8.0
                - lay
                    .yl
                    .iter()
                    .map(|l| text_width(l, 11.0))
                    .fold(0.0, f64::max)
                - 12.0;
            let (cx, cy) = (y_label_x.max(14.0), top + ph / 2.0);
            let _ = writeln!(
                s,
                "<text class=\"y-label\" x=\"{0}\" y=\"{1}\" text-anchor=\"middle\" \
                 font-size=\"13\" transform=\"rotate(-90 {0} {1})\">{2}</text>",
                f1(cx),
                f1(cy),
                escape_xml(&self.y_label)
            );
        }
    }

    /// Where the legend goes: right of the plot area (outside), the requested corner, or for
    /// `Auto` the corner covering the fewest plotted pixels (first corner on ties).
    fn legend_corner(&self, lay: &Layout, occupied: &[(f64, f64)]) -> (f64, f64) {
        let (left, top, pw, ph) = (lay.map.left, lay.map.top, lay.map.pw, lay.map.ph);
        let (lw, lh) = (lay.legend_w, legend_height(lay.entries.len()));
        if lay.outside {
            return (left + pw + 12.0, top);
        }
        let corners = [
            (left + pw - lw - 8.0, top + 8.0),
            (left + 8.0, top + 8.0),
            (left + pw - lw - 8.0, top + ph - lh - 8.0),
            (left + 8.0, top + ph - lh - 8.0),
        ];
        match self.legend {
            LegendPos::TopLeft => corners[1],
            LegendPos::BottomRight => corners[2],
            LegendPos::BottomLeft => corners[3],
            LegendPos::TopRight => corners[0],
            _ => {
                let count = |&(x, y): &(f64, f64)| {
                    occupied
                        .iter()
                        .filter(|p| p.0 >= x && p.0 <= x + lw && p.1 >= y && p.1 <= y + lh)
                        .count()
                };
                let mut best = corners[0];
                let mut best_n = count(&best);
                for c in &corners[1..] {
                    let n = count(c);
                    if n < best_n {
                        best = *c;
                        best_n = n;
                    }
                }
                best
            }
        }
    }

    fn colors(&self) -> Vec<Color> {
        let mut next = 0;
        self.series
            .iter()
            .map(|s| {
                s.style.color.unwrap_or_else(|| {
                    let c = Color::palette(next);
                    next += 1;
                    c
                })
            })
            .collect()
    }

    fn legend_entries(&self) -> Vec<usize> {
        if self.legend == LegendPos::Hidden {
            return Vec::new();
        }
        (0..self.series.len())
            .filter(|&k| !self.series[k].name.is_empty())
            .collect()
    }
}

/// The computed layout of one panel: the data-to-pixel map, the ticks inside the ranges with
/// their labels, and the legend's width and side.
struct Layout {
    map: Map,
    xt: Vec<f64>,
    xl: Vec<String>,
    yt: Vec<f64>,
    yl: Vec<String>,
    legend_w: f64,
    outside: bool,
    entries: Vec<usize>,
}

/// Grid lines at the ticks.
fn write_grid(s: &mut String, lay: &Layout) {
    let (map, top, left) = (&lay.map, lay.map.top, lay.map.left);
    s.push_str("<g class=\"grid\" stroke=\"#e3e3e3\" stroke-width=\"1\">\n");
    for &t in &lay.xt {
        let _ = writeln!(
            s,
            "<line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\"/>",
            f1(map.px(t)),
            f1(top),
            f1(top + map.ph)
        );
    }
    for &t in &lay.yt {
        let _ = writeln!(
            s,
            "<line x1=\"{1}\" y1=\"{0}\" x2=\"{2}\" y2=\"{0}\"/>",
            f1(map.py(t)),
            f1(left),
            f1(left + map.pw)
        );
    }
    s.push_str("</g>\n");
}

/// The frame of the plot area, the tick marks and the tick labels.
fn write_frame_and_ticks(s: &mut String, lay: &Layout) {
    let map = &lay.map;
    let (left, top, pw, ph) = (map.left, map.top, map.pw, map.ph);
    let _ = writeln!(
        s,
        "<rect class=\"frame\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" \
         stroke=\"#444\" stroke-width=\"1\"/>",
        f1(left),
        f1(top),
        f1(pw),
        f1(ph)
    );
    s.push_str("<g class=\"ticks\" stroke=\"#444\" stroke-width=\"1\">\n");
    for &t in &lay.xt {
        let _ = writeln!(
            s,
            "<line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\"/>",
            f1(map.px(t)),
            f1(top + ph),
            f1(top + ph + 5.0)
        );
    }
    for &t in &lay.yt {
        let _ = writeln!(
            s,
            "<line x1=\"{1}\" y1=\"{0}\" x2=\"{2}\" y2=\"{0}\"/>",
            f1(map.py(t)),
            f1(left - 5.0),
            f1(left)
        );
    }
    s.push_str("</g>\n<g class=\"tick-labels\" font-size=\"11\" fill=\"#222\">\n");
    for (&t, lab) in lay.xt.iter().zip(&lay.xl) {
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
            f1(map.px(t)),
            f1(top + ph + 18.0),
            lab
        );
    }
    for (&t, lab) in lay.yt.iter().zip(&lay.yl) {
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>",
            f1(left - 8.0),
            f1(map.py(t) + 4.0),
            lab
        );
    }
    s.push_str("</g>\n");
}

fn valid_limits(lo: f64, hi: f64) -> Option<(f64, f64)> {
    (plottable(lo) && plottable(hi) && lo < hi).then_some((lo, hi))
}

/// A closed range (lo, hi).
type Span = (f64, f64);

#[derive(Default)]
struct Range {
    lo: f64,
    hi: f64,
    any: bool,
}

impl Range {
    fn add(&mut self, v: f64) {
        if !self.any {
            self.lo = v;
            self.hi = v;
            self.any = true;
        } else {
            self.lo = self.lo.min(v);
            self.hi = self.hi.max(v);
        }
    }
    fn get(&self) -> Option<(f64, f64)> {
        self.any.then_some((self.lo, self.hi))
    }
}

/// Data range padded by 4 % per side; a degenerate range is widened to a visible one.
fn padded(r: Option<(f64, f64)>) -> (f64, f64) {
    let (lo, hi) = match r {
        None => return (0.0, 1.0),
        Some(r) => r,
    };
    let (lo, hi) = degenerate_widen(lo, hi);
    let pad = 0.04 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Widens a range that is empty or below the resolution of f64 around its middle.
fn degenerate_widen(lo: f64, hi: f64) -> (f64, f64) {
    let mid = 0.5 * lo + 0.5 * hi;
    if hi - lo <= mid.abs() * 1e-9 || hi - lo < 1e-200 {
        let d = if mid == 0.0 { 1.0 } else { mid.abs() * 0.05 };
        (mid - d, mid + d)
    } else {
        (lo, hi)
    }
}

fn widen(r: (f64, f64), span: f64) -> (f64, f64) {
    let mid = 0.5 * r.0 + 0.5 * r.1;
    (mid - span / 2.0, mid + span / 2.0)
}

struct Map {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    left: f64,
    top: f64,
    pw: f64,
    ph: f64,
}

impl Map {
    fn px(&self, x: f64) -> f64 {
        clamp_px(self.left + (x - self.x0) / (self.x1 - self.x0) * self.pw)
    }
    fn py(&self, y: f64) -> f64 {
        clamp_px(self.top + self.ph - (y - self.y0) / (self.y1 - self.y0) * self.ph)
    }
}

/// Keeps pixel coordinates of far-off points (with fixed limits) printable and finite.
fn clamp_px(v: f64) -> f64 {
    v.clamp(-1e6, 1e6)
}

/// Pixel coordinate with one decimal (0.1 px is below what any renderer shows), formatted
/// without allocation.
fn f1(v: f64) -> F1 {
    F1((v * 10.0).round() as i64)
}

/// A value in tenths, displayed as `12`, `-3.5`, `0`.
#[derive(Clone, Copy)]
struct F1(i64);

impl std::fmt::Display for F1 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let t = self.0;
        if t < 0 {
            f.write_str("-")?;
        }
        let a = t.unsigned_abs();
        write!(f, "{}", a / 10)?;
        if a % 10 != 0 {
            write!(f, ".{}", a % 10)?;
        }
        Ok(())
    }
}

/// Appends `tenths / 10` like [`F1`]'s Display, without the formatting machinery (hot loop).
fn push_tenths(s: &mut String, tenths: i64) {
    let mut buf = [0u8; 24];
    let mut i = buf.len();
    let a = tenths.unsigned_abs();
    let (mut int, frac) = (a / 10, a % 10);
    if frac != 0 {
        i -= 2;
        buf[i] = b'.';
        buf[i + 1] = b'0' + frac as u8;
    }
    loop {
        i -= 1;
        buf[i] = b'0' + (int % 10) as u8;
        int /= 10;
        if int == 0 {
            break;
        }
    }
    if tenths < 0 {
        i -= 1;
        buf[i] = b'-';
    }
    // Only ASCII digits, '.' and '-' were written.
    s.push_str(std::str::from_utf8(&buf[i..]).unwrap_or("0"));
}

fn push_pt(s: &mut String, x: f64, y: f64) {
    push_tenths(s, f1(x).0);
    s.push(',');
    push_tenths(s, f1(y).0);
    s.push(' ');
}

/// Runs of consecutive indices where `ok` holds.
fn runs(n: usize, ok: impl Fn(usize) -> bool) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = None;
    for i in 0..n {
        match (ok(i), start) {
            (true, None) => start = Some(i),
            (false, Some(s0)) => {
                out.push((s0, i));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s0) = start {
        out.push((s0, n));
    }
    out
}

/// Min/max-preserving decimation of the values `ys[i]` into `buckets` buckets of
/// consecutive indices: returns the kept indices, increasing, which are for every bucket its
/// first and last index and the indices of its minimum and maximum `ys` (first occurrence).
///
/// Guarantee: every bucket's minimum and maximum of `ys` is kept, so the decimated polyline
/// reaches every extreme of the original at the bucket's resolution; at most 4·`buckets`
/// indices are returned. Non-finite values should be split off before (they compare false).
///
/// ## Reference
/// The M4 aggregation of Jugel, U. et al., *M4: a visualization-oriented time series data
/// aggregation*, Proc. VLDB Endowment 7(10), 2014.
pub fn decimate_min_max(ys: &[f64], buckets: usize) -> Vec<usize> {
    let n = ys.len();
    let buckets = buckets.max(1);
    if n <= 4 * buckets {
        return (0..n).collect();
    }
    let mut out = Vec::with_capacity(4 * buckets);
    for b in 0..buckets {
        let a = b * n / buckets;
        let e = (b + 1) * n / buckets;
        if a >= e {
            continue;
        }
        let (mut imin, mut imax) = (a, a);
        for i in a..e {
            if ys[i] < ys[imin] {
                imin = i;
            }
            if ys[i] > ys[imax] {
                imax = i;
            }
        }
        let mut k = [a, imin, imax, e - 1];
        k.sort_unstable();
        for i in k {
            if out.last() != Some(&i) {
                out.push(i);
            }
        }
    }
    out
}

fn pixel_buckets(map: &Map) -> usize {
    (map.pw.round() as usize).max(50)
}

fn draw_line(
    s: &mut String,
    map: &Map,
    x: &[f64],
    y: &[f64],
    c: Color,
    st: &Style,
    occupied: &mut Vec<(f64, f64)>,
) {
    let n = x.len().min(y.len());
    let mut px = Vec::new();
    let mut py = Vec::new();
    for (a, b) in runs(n, |i| plottable(x[i]) && plottable(y[i])) {
        px.clear();
        py.clear();
        px.extend(x[a..b].iter().map(|&v| map.px(v)));
        py.extend(y[a..b].iter().map(|&v| map.py(v)));
        let keep: Vec<usize> = if b - a > DECIMATE_ABOVE {
            // Keep the extremes of both pixel coordinates, so time series and x–y paths
            // alike keep every turning point.
            let b = pixel_buckets(map);
            let mut k = decimate_min_max(&py, b);
            k.extend(decimate_min_max(&px, b));
            k.sort_unstable();
            k.dedup();
            k
        } else {
            (0..b - a).collect()
        };
        let _ = write!(
            s,
            "<polyline class=\"line\" fill=\"none\" stroke=\"{}\"",
            c.hex()
        );
        stroke_attrs(s, st);
        s.push_str(" points=\"");
        for &i in &keep {
            push_pt(s, px[i], py[i]);
        }
        if keep.len() == 1 {
            push_pt(s, px[keep[0]], py[keep[0]]);
        }
        if s.ends_with(' ') {
            s.pop();
        }
        s.push_str("\"/>\n");
        let stride = (keep.len() / 200).max(1);
        occupied.extend(keep.iter().step_by(stride).map(|&i| (px[i], py[i])));
    }
}

fn stroke_attrs(s: &mut String, st: &Style) {
    let _ = write!(
        s,
        " stroke-width=\"{}\" stroke-linejoin=\"round\" stroke-linecap=\"round\"",
        st.width
    );
    if let Some(d) = st.dash.array() {
        let _ = write!(s, " stroke-dasharray=\"{d}\"");
    }
    if let Some(a) = st.opacity {
        let _ = write!(s, " stroke-opacity=\"{a}\"");
    }
}

#[allow(clippy::too_many_arguments)]
fn draw_band(
    s: &mut String,
    map: &Map,
    x: &[f64],
    lo: &[f64],
    hi: &[f64],
    c: Color,
    st: &Style,
    occupied: &mut Vec<(f64, f64)>,
) {
    let n = x.len().min(lo.len()).min(hi.len());
    let op = st.opacity.unwrap_or(0.22);
    for (a, b) in runs(n, |i| {
        plottable(x[i]) && plottable(lo[i]) && plottable(hi[i])
    }) {
        // (x, lo, hi) per vertex pair, decimated conservatively if long.
        let mut v: Vec<(f64, f64, f64)> = Vec::new();
        if b - a > DECIMATE_ABOVE {
            let k = pixel_buckets(map);
            let m = b - a;
            for bk in 0..k {
                let i0 = a + bk * m / k;
                let i1 = a + (bk + 1) * m / k;
                if i0 >= i1 {
                    continue;
                }
                let l = lo[i0..i1].iter().fold(f64::INFINITY, |p, &q| p.min(q));
                let h = hi[i0..i1].iter().fold(f64::NEG_INFINITY, |p, &q| p.max(q));
                v.push((x[i0], l, h));
                if i1 - 1 > i0 {
                    v.push((x[i1 - 1], l, h));
                }
            }
        } else {
            v.extend((a..b).map(|i| (x[i], lo[i], hi[i])));
        }
        let _ = write!(
            s,
            "<polygon class=\"band\" fill=\"{0}\" fill-opacity=\"{op}\" stroke=\"{0}\" \
             stroke-opacity=\"0.55\" stroke-width=\"0.8\" stroke-linejoin=\"round\" points=\"",
            c.hex()
        );
        for &(xv, _, h) in &v {
            push_pt(s, map.px(xv), map.py(h));
        }
        for &(xv, l, _) in v.iter().rev() {
            push_pt(s, map.px(xv), map.py(l));
        }
        if s.ends_with(' ') {
            s.pop();
        }
        s.push_str("\"/>\n");
        let stride = (v.len() / 100).max(1);
        for &(xv, l, h) in v.iter().step_by(stride) {
            occupied.push((map.px(xv), map.py(l)));
            occupied.push((map.px(xv), map.py(h)));
            occupied.push((map.px(xv), map.py(0.5 * l + 0.5 * h)));
        }
    }
}

fn draw_boxes(
    s: &mut String,
    map: &Map,
    x: &[Vec<f64>; 2],
    y: &[Vec<f64>; 2],
    c: Color,
    st: &Style,
) {
    let n = x[0].len().min(x[1].len()).min(y[0].len()).min(y[1].len());
    let ok: Vec<usize> = (0..n)
        .filter(|&i| {
            [x[0][i], x[1][i], y[0][i], y[1][i]]
                .iter()
                .all(|&v| plottable(v))
        })
        .collect();
    if ok.is_empty() {
        return;
    }
    let group = ok.len().div_ceil(MAX_BOXES);
    let op = st.opacity.unwrap_or(0.22);
    let _ = write!(
        s,
        "<path class=\"boxes\" fill=\"{}\" fill-opacity=\"{op}\" stroke=\"none\" d=\"",
        c.hex()
    );
    for g in ok.chunks(group) {
        let mut bx = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for &i in g {
            bx[0] = bx[0].min(x[0][i].min(x[1][i]));
            bx[1] = bx[1].max(x[0][i].max(x[1][i]));
            bx[2] = bx[2].min(y[0][i].min(y[1][i]));
            bx[3] = bx[3].max(y[0][i].max(y[1][i]));
        }
        let (x0, x1) = (map.px(bx[0]), map.px(bx[1]));
        let (y0, y1) = (map.py(bx[3]), map.py(bx[2]));
        // At least 0.5 px so a very thin box still shows.
        let w = (x1 - x0).max(0.5);
        let h = (y1 - y0).max(0.5);
        let _ = write!(s, "M{} {}h{}v{}h{}z", f1(x0), f1(y0), f1(w), f1(h), f1(-w));
    }
    s.push_str("\"/>\n");
}

fn draw_points(
    s: &mut String,
    map: &Map,
    x: &[f64],
    y: &[f64],
    c: Color,
    st: &Style,
    occupied: &mut Vec<(f64, f64)>,
) {
    let n = x.len().min(y.len());
    let mut seen = std::collections::HashSet::new();
    let _ = writeln!(
        s,
        "<g class=\"points\" fill=\"{}\"{}>",
        c.hex(),
        match st.opacity {
            Some(a) => format!(" fill-opacity=\"{a}\""),
            None => String::new(),
        }
    );
    for i in 0..n {
        if !(plottable(x[i]) && plottable(y[i])) {
            continue;
        }
        let (px, py) = (map.px(x[i]), map.py(y[i]));
        if !seen.insert(((px * 2.0).round() as i64, (py * 2.0).round() as i64)) {
            continue;
        }
        let _ = writeln!(
            s,
            "<circle cx=\"{}\" cy=\"{}\" r=\"{}\"/>",
            f1(px),
            f1(py),
            st.marker
        );
        occupied.push((px, py));
    }
    s.push_str("</g>\n");
}

/// Approximate advance of `text` at `size` px in DejaVu Sans (0.58 em per character, a little
/// wide on purpose so text never overflows its box).
fn text_width(text: &str, size: f64) -> f64 {
    text.chars().count() as f64 * 0.58 * size
}

fn legend_height(n: usize) -> f64 {
    n as f64 * 18.0 + 8.0
}

fn draw_legend(
    s: &mut String,
    x: f64,
    y: f64,
    w: f64,
    entries: &[usize],
    colors: &[Color],
    series: &[Series],
) {
    let h = legend_height(entries.len());
    let _ = writeln!(
        s,
        "<g class=\"legend\" font-size=\"12\">\n<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" \
         fill=\"white\" fill-opacity=\"0.88\" stroke=\"#bbb\" stroke-width=\"1\" rx=\"3\"/>",
        f1(x),
        f1(y),
        f1(w),
        f1(h)
    );
    for (row, &k) in entries.iter().enumerate() {
        let se = &series[k];
        let c = colors[k];
        let cy = y + 13.0 + row as f64 * 18.0;
        let (x0, x1) = (x + 8.0, x + 32.0);
        match se.kind {
            Kind::Line { .. } => {
                let _ = write!(
                    s,
                    "<line x1=\"{0}\" y1=\"{2}\" x2=\"{1}\" y2=\"{2}\" stroke=\"{3}\"",
                    f1(x0),
                    f1(x1),
                    f1(cy),
                    c.hex()
                );
                stroke_attrs(s, &se.style);
                s.push_str("/>\n");
            }
            Kind::Points { .. } => {
                let _ = writeln!(
                    s,
                    "<circle cx=\"{}\" cy=\"{}\" r=\"{}\" fill=\"{}\"/>",
                    f1((x0 + x1) / 2.0),
                    f1(cy),
                    se.style.marker.max(2.5),
                    c.hex()
                );
            }
            Kind::Band { .. } | Kind::Boxes { .. } => {
                let _ = writeln!(
                    s,
                    "<rect x=\"{}\" y=\"{}\" width=\"24\" height=\"10\" fill=\"{2}\" \
                     fill-opacity=\"{3}\" stroke=\"{2}\" stroke-opacity=\"0.55\"/>",
                    f1(x0),
                    f1(cy - 5.0),
                    c.hex(),
                    se.style.opacity.unwrap_or(0.22).max(0.15)
                );
            }
        }
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\">{}</text>",
            f1(x1 + 6.0),
            f1(cy + 4.0),
            escape_xml(&se.name)
        );
    }
    s.push_str("</g>\n");
}

fn svg_open(s: &mut String, w: f64, h: f64) {
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"{0}\" height=\"{1}\" \
         viewBox=\"0 0 {0} {1}\" font-family=\"{FONT_FAMILY}\" font-size=\"12\">",
        f1(w),
        f1(h)
    );
    let _ = writeln!(
        s,
        "<rect class=\"background\" width=\"{}\" height=\"{}\" fill=\"white\"/>",
        f1(w),
        f1(h)
    );
}

/// Tick positions: `values` are consecutive multiples of `step`.
#[derive(Clone, Debug, PartialEq)]
pub struct Ticks {
    /// The step, of the form m·10^k with m ∈ {1, 2, 5}.
    pub step: f64,
    /// The tick values, increasing, equally spaced by `step`.
    pub values: Vec<f64>,
}

/// "Nice" ticks for the range [lo, hi] with about `target` intervals: the step is the
/// smallest m·10^k (m ∈ {1, 2, 5}) not below (hi − lo)/target, and the ticks are the multiples
/// of the step from the largest one ≤ lo to the smallest one ≥ hi.
///
/// Guarantee: `values[0] ≤ lo` and `values.last() ≥ hi` (the ticks cover the range), at least
/// two ticks, at most `target + 3`. The arguments may come in either order; a non-finite bound
/// gives the ticks of [0, 1]; a range empty at f64 resolution is widened about its middle.
///
/// ## Reference
/// Heckbert, P. S., *Nice numbers for graph labels*, Graphics Gems, Academic Press, 1990.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> Ticks {
    let (lo, hi) = if plottable(lo) && plottable(hi) {
        (lo.min(hi), lo.max(hi))
    } else {
        (0.0, 1.0)
    };
    let (wlo, whi) = degenerate_widen(lo, hi);
    let target = target.max(1) as f64;
    let raw = (whi - wlo) / target;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|&st| st >= raw * (1.0 - 1e-12))
        .unwrap_or(10.0 * mag);
    let mut i0 = (wlo / step).floor();
    let mut i1 = (whi / step).ceil();
    // Repair rounding of the division: the ends must cover the range.
    while i0 * step > lo {
        i0 -= 1.0;
    }
    while i1 * step < hi {
        i1 += 1.0;
    }
    let count = (i1 - i0) as usize + 1;
    let values = (0..count).map(|k| (i0 + k as f64) * step + 0.0).collect();
    Ticks { step, values }
}

/// Ticks for the axis range `r` of `len` px: about one per `spacing` px, made sparser until
/// the labels fit (`room` gives the px one label needs along the axis).
fn fitted_ticks(
    r: (f64, f64),
    len: f64,
    spacing: f64,
    room: impl Fn(&[String]) -> f64,
) -> (Ticks, Vec<f64>, Vec<String>) {
    let mut target = ((len / spacing).round() as usize).clamp(2, 15);
    loop {
        let t = nice_ticks(r.0, r.1, target);
        let inside = ticks_inside(&t, r);
        let labels = tick_labels(&inside, t.step);
        let px_per_tick = len * t.step / (r.1 - r.0);
        if target <= 2 || room(&labels) <= px_per_tick {
            return (t, inside, labels);
        }
        target -= 1;
    }
}

fn ticks_inside(t: &Ticks, r: (f64, f64)) -> Vec<f64> {
    let tol = 1e-9 * (r.1 - r.0);
    t.values
        .iter()
        .copied()
        .filter(|&v| v >= r.0 - tol && v <= r.1 + tol)
        .collect()
}

/// Labels for tick values spaced by `step`: fixed notation with just enough decimals for the
/// step, or scientific notation for very large or very small magnitudes; minus is U+2212.
pub fn tick_labels(values: &[f64], step: f64) -> Vec<String> {
    let maxabs = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let step_exp = step.abs().log10().floor() as i32;
    let sci = maxabs >= 1e6 || (step.abs() < 1e-4 && maxabs > 0.0);
    values
        .iter()
        .map(|&v| {
            let v = if (v / step).abs() < 1e-6 { 0.0 } else { v };
            let txt = if v == 0.0 {
                "0".to_owned()
            } else if sci {
                let e = if v == 0.0 {
                    0
                } else {
                    v.abs().log10().floor() as i32
                };
                let digits = (e - step_exp).clamp(0, 15) as usize;
                format!("{v:.digits$e}")
            } else {
                let digits = (-step_exp).max(0) as usize;
                format!("{v:.digits$}")
            };
            txt.replace('-', "\u{2212}")
        })
        .collect()
}

/// Several figures in a `rows` × `cols` grid, as one SVG. Cells are filled row by row with
/// [`Grid::push`], or set with [`Grid::set`]; empty cells stay blank.
#[derive(Clone, Debug)]
pub struct Grid {
    rows: usize,
    cols: usize,
    title: String,
    panel_w: f64,
    panel_h: f64,
    cells: Vec<Option<Figure>>,
    error: Option<(usize, usize)>,
}

impl Grid {
    /// An empty grid (at least 1 × 1) of 480 × 360 px panels.
    pub fn new(rows: usize, cols: usize) -> Self {
        let (rows, cols) = (rows.max(1), cols.max(1));
        Grid {
            rows,
            cols,
            title: String::new(),
            panel_w: 480.0,
            panel_h: 360.0,
            cells: vec![None; rows * cols],
            error: None,
        }
    }

    /// A title above all panels.
    pub fn title(mut self, s: impl Into<String>) -> Self {
        self.title = s.into();
        self
    }

    /// Size of each panel in px.
    pub fn panel_size(mut self, w: f64, h: f64) -> Self {
        self.panel_w = w.max(120.0);
        self.panel_h = h.max(100.0);
        self
    }

    /// Puts `fig` into the first empty cell (row by row); more figures than cells is an error
    /// reported by [`Grid::to_svg`].
    pub fn push(mut self, fig: Figure) -> Self {
        match self.cells.iter().position(Option::is_none) {
            Some(k) => self.cells[k] = Some(fig),
            None => {
                if self.error.is_none() {
                    self.error = Some((self.rows, 0));
                }
            }
        }
        self
    }

    /// Puts `fig` into cell (`row`, `col`), replacing what was there.
    pub fn set(mut self, row: usize, col: usize, fig: Figure) -> Self {
        if row < self.rows && col < self.cols {
            self.cells[row * self.cols + col] = Some(fig);
        } else if self.error.is_none() {
            self.error = Some((row, col));
        }
        self
    }

    /// The whole grid as one standalone SVG document.
    pub fn to_svg(&self) -> Result<String, ReportError> {
        if let Some((row, col)) = self.error {
            return Err(ReportError::GridCell {
                row,
                col,
                rows: self.rows,
                cols: self.cols,
            });
        }
        let top = if self.title.is_empty() { 0.0 } else { 34.0 };
        let w = self.panel_w * self.cols as f64;
        let h = self.panel_h * self.rows as f64 + top;
        let mut s = String::with_capacity(256 * 1024);
        svg_open(&mut s, w, h);
        if !self.title.is_empty() {
            let _ = writeln!(
                s,
                "<text class=\"grid-title\" x=\"{}\" y=\"24\" text-anchor=\"middle\" \
                 font-size=\"17\" font-weight=\"bold\">{}</text>",
                f1(w / 2.0),
                escape_xml(&self.title)
            );
        }
        for (k, cell) in self.cells.iter().enumerate() {
            if let Some(fig) = cell {
                let (r, c) = (k / self.cols, k % self.cols);
                let _ = writeln!(
                    s,
                    "<g transform=\"translate({} {})\">",
                    f1(c as f64 * self.panel_w),
                    f1(top + r as f64 * self.panel_h)
                );
                fig.render_into(&mut s, self.panel_w, self.panel_h, &fig.id_base(k))?;
                s.push_str("</g>\n");
            }
        }
        s.push_str("</svg>\n");
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]
        #[test]
        fn fast_tenths_match_display(t in -10_000_000i64..10_000_000) {
            let mut s = String::new();
            push_tenths(&mut s, t);
            prop_assert_eq!(&s, &F1(t).to_string());
            let back: f64 = s.parse().unwrap();
            prop_assert!((back * 10.0 - t as f64).abs() < 1e-6);
        }
    }

    #[test]
    fn tenths_edge_cases() {
        for (t, want) in [
            (0, "0"),
            (-5, "-0.5"),
            (10, "1"),
            (-1234, "-123.4"),
            (7, "0.7"),
        ] {
            let mut s = String::new();
            push_tenths(&mut s, t);
            assert_eq!(s, want);
        }
        assert_eq!(f1(-0.04).to_string(), "0");
        assert_eq!(f1(1e9).to_string(), "1000000000");
    }
}

//! Line charts of the sins toolkit — `sins plot` and the reports of
//! `cargo xtask` — drawn with plotters as PNG (with an embedded DejaVu
//! font, so no system font is needed) and SVG.
//!
//! A [`Chart`] is a title, axis labels, [`Series`] (lines, dashed lines or
//! markers), optional log axes, a shaded horizontal band (e.g. a NEES
//! interval) and shaded vertical spans (e.g. GNSS outages); [`save`] draws
//! charts side by side into `stem.png` and `stem.svg`, each written to a
//! temporary name and renamed.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
pub use plotters::style::RGBColor;

/// A chart could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct PlotError(String);

/// This crate's results.
pub type Result<T> = std::result::Result<T, PlotError>;

fn anyhow_like(e: impl std::fmt::Debug) -> PlotError {
    PlotError(format!("{e:?}"))
}

macro_rules! anyhow {
    ($($t:tt)*) => {
        PlotError(format!($($t)*))
    };
}

/// One curve or set of points.
pub struct Series {
    /// The legend's text.
    pub label: String,
    /// `(x, y)`; non-finite points (and non-positive ones on a log axis)
    /// are skipped.
    pub points: Vec<(f64, f64)>,
    /// Its colour.
    pub color: RGBColor,
    /// Markers only (e.g. the paper's table values), no line.
    pub markers: bool,
    /// A dashed line.
    pub dashed: bool,
    /// A shaded area between these points (the lower edge) and `points`
    /// (the upper edge), e.g. a confidence band, instead of a line.
    pub lower: Option<Vec<(f64, f64)>>,
}

impl Series {
    /// A solid line.
    #[must_use]
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Self {
            label: label.into(),
            points,
            color,
            markers: false,
            dashed: false,
            lower: None,
        }
    }
    /// A shaded area between `lower` and `upper` (same x values), drawn
    /// translucent in `color` below every line.
    #[must_use]
    pub fn area(
        label: impl Into<String>,
        lower: Vec<(f64, f64)>,
        upper: Vec<(f64, f64)>,
        color: RGBColor,
    ) -> Self {
        Self {
            lower: Some(lower),
            ..Self::line(label, upper, color)
        }
    }
    /// Dashed instead.
    #[must_use]
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
    /// Markers instead.
    #[must_use]
    pub fn markers(mut self) -> Self {
        self.markers = true;
        self
    }
}

/// A chart: title, axis labels, series, and log axes where asked.
pub struct Chart {
    /// Caption.
    pub title: String,
    /// The x axis's label.
    pub x_label: String,
    /// The y axis's label.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// A logarithmic x axis.
    pub log_x: bool,
    /// A logarithmic y axis.
    pub log_y: bool,
    /// A horizontal band `[lo, hi]` drawn shaded (e.g. NEES bounds).
    pub band: Option<(f64, f64, String)>,
    /// Intervals of x drawn shaded over the whole height (e.g. GNSS
    /// outages), with one legend label.
    pub vbands: Option<(Vec<(f64, f64)>, String)>,
    /// Where the legend goes (left side).
    pub legend: Legend,
}

impl Chart {
    /// A chart of `series` with linear axes, no band and the legend upper
    /// left; the methods below change what differs.
    #[must_use]
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        series: Vec<Series>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series,
            log_x: false,
            log_y: false,
            band: None,
            vbands: None,
            legend: Legend::Upper,
        }
    }
    /// A logarithmic x axis.
    #[must_use]
    pub fn log_x(mut self) -> Self {
        self.log_x = true;
        self
    }
    /// A logarithmic y axis.
    #[must_use]
    pub fn log_y(mut self) -> Self {
        self.log_y = true;
        self
    }
    /// The horizontal band `[lo, hi]`, shaded, with its legend label.
    #[must_use]
    pub fn band(mut self, lo: f64, hi: f64, label: impl Into<String>) -> Self {
        self.band = Some((lo, hi, label.into()));
        self
    }
    /// Intervals of x shaded over the whole height, with one legend label.
    #[must_use]
    pub fn vbands(mut self, spans: Vec<(f64, f64)>, label: impl Into<String>) -> Self {
        self.vbands = Some((spans, label.into()));
        self
    }
    /// The legend's position.
    #[must_use]
    pub fn legend(mut self, legend: Legend) -> Self {
        self.legend = legend;
        self
    }
}

/// Legend position, on the left side of the plot area.
#[derive(Clone, Copy)]
pub enum Legend {
    /// Upper left.
    Upper,
    /// Middle left.
    Middle,
    /// Lower left.
    Lower,
}

/// The palette, in order of use.
pub const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(90, 90, 90),
];

/// Registers the embedded DejaVu Sans as `sans-serif` (once per process,
/// before the first [`save`]).
pub fn register_font() -> Result<()> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
        .map_err(|_| anyhow!("the embedded DejaVu font did not load"))
}

fn range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if log {
        (lo / 1.3, hi * 1.3)
    } else {
        let pad = ((hi - lo) * 0.05).max(1e-12);
        (
            if lo >= 0.0 {
                0.0f64.max(lo - pad)
            } else {
                lo - pad
            },
            hi + pad,
        )
    }
}

macro_rules! draw_on {
    ($area:expr, $chart:expr, $xr:expr, $yr:expr, $ylim:expr) => {{
        let c: &Chart = $chart;
        let mut cc = ChartBuilder::on($area)
            .caption(&c.title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d($xr, $yr)
            .map_err(anyhow_like)?;
        cc.configure_mesh()
            .x_desc(&c.x_label)
            .y_desc(&c.y_label)
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .draw()
            .map_err(anyhow_like)?;
        if let Some((lo, hi, label)) = &c.band {
            let (x0, x1) = range(
                c.series.iter().flat_map(|s| s.points.iter().map(|p| p.0)),
                c.log_x,
            );
            let band = RGBAColor(44, 160, 44, 0.15);
            cc.draw_series(std::iter::once(Rectangle::new(
                [(x0, *lo), (x1, *hi)],
                band.filled(),
            )))
            .map_err(anyhow_like)?
            .label(label.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], band.filled()));
        }
        if let Some((spans, label)) = &c.vbands {
            let (y0, y1): (f64, f64) = $ylim;
            let shade = RGBAColor(255, 127, 14, 0.18);
            let mut first = true;
            for (a, b) in spans {
                let r = cc
                    .draw_series(std::iter::once(Rectangle::new(
                        [(*a, y0), (*b, y1)],
                        shade.filled(),
                    )))
                    .map_err(anyhow_like)?;
                if first {
                    r.label(label.clone()).legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 20, y + 5)], shade.filled())
                    });
                    first = false;
                }
            }
        }
        let keep = |(x, y): &(f64, f64)| {
            x.is_finite() && y.is_finite() && (!c.log_x || *x > 0.0) && (!c.log_y || *y > 0.0)
        };
        for s in c.series.iter().filter(|s| s.lower.is_some()) {
            let shade = s.color.mix(0.18);
            let mut poly: Vec<(f64, f64)> = s.points.iter().copied().filter(keep).collect();
            if let Some(lower) = &s.lower {
                poly.extend(lower.iter().rev().copied().filter(keep));
            }
            let a = cc
                .draw_series(std::iter::once(Polygon::new(poly, shade.filled())))
                .map_err(anyhow_like)?;
            if !s.label.is_empty() {
                a.label(s.label.clone()).legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 20, y + 5)], shade.filled())
                });
            }
        }
        for s in c.series.iter().filter(|s| s.lower.is_none()) {
            let color = s.color;
            let pts: Vec<(f64, f64)> = s.points.iter().copied().filter(keep).collect();
            // A series with an empty label draws without a legend entry.
            let labelled = !s.label.is_empty();
            if s.markers {
                let a = cc
                    .draw_series(pts.iter().map(|p| Circle::new(*p, 5, color.filled())))
                    .map_err(anyhow_like)?;
                if labelled {
                    a.label(s.label.clone())
                        .legend(move |(x, y)| Circle::new((x + 10, y), 5, color.filled()));
                }
            } else if s.dashed {
                let a = cc
                    .draw_series(DashedLineSeries::new(pts, 8, 5, color.stroke_width(2)))
                    .map_err(anyhow_like)?;
                if labelled {
                    // The legend's icon dashed too: two strokes with a gap.
                    a.label(s.label.clone()).legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (8, 0)], color.stroke_width(2))
                            + PathElement::new(vec![(13, 0), (21, 0)], color.stroke_width(2))
                    });
                }
            } else {
                let a = cc
                    .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                    .map_err(anyhow_like)?;
                if labelled {
                    a.label(s.label.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
                }
            }
        }
        cc.configure_series_labels()
            .position(match c.legend {
                Legend::Upper => SeriesLabelPosition::UpperLeft,
                Legend::Middle => SeriesLabelPosition::MiddleLeft,
                Legend::Lower => SeriesLabelPosition::LowerLeft,
            })
            .label_font(("sans-serif", 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(anyhow_like)?;
    }};
}

fn draw<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, c: &Chart) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let xs = range(
        c.series.iter().flat_map(|s| s.points.iter().map(|p| p.0)),
        c.log_x,
    );
    let mut ys = range(
        c.series
            .iter()
            .flat_map(|s| s.points.iter().chain(s.lower.iter().flatten()).map(|p| p.1)),
        c.log_y,
    );
    if let Some((lo, hi, _)) = &c.band {
        ys = (ys.0.min(*lo), ys.1.max(*hi));
    }
    match (c.log_x, c.log_y) {
        (false, false) => draw_on!(area, c, xs.0..xs.1, ys.0..ys.1, ys),
        (true, false) => draw_on!(area, c, (xs.0..xs.1).log_scale(), ys.0..ys.1, ys),
        (false, true) => draw_on!(area, c, xs.0..xs.1, (ys.0..ys.1).log_scale(), ys),
        (true, true) => draw_on!(
            area,
            c,
            (xs.0..xs.1).log_scale(),
            (ys.0..ys.1).log_scale(),
            ys
        ),
    }
    Ok(())
}

/// Draws the charts side by side into `stem.png` and `stem.svg`.
///
/// Both are drawn in a private directory beside them (created exclusively
/// under a name no one can guess, so a link planted in advance cannot
/// redirect the drawing) and renamed into place; a failure leaves any
/// previous figures as they were.
pub fn save(stem: &Path, charts: &[Chart]) -> Result<()> {
    let w = 900 * charts.len() as u32;
    let h = 560;
    let dir = stem
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = stem
        .file_name()
        .ok_or_else(|| anyhow!("{}: not a file name", stem.display()))?;
    let private = private_dir(dir)?;
    let result = (|| {
        for ext in ["png", "svg"] {
            let tmp = private.join(name).with_extension(ext);
            if ext == "png" {
                let root = BitMapBackend::new(&tmp, (w, h)).into_drawing_area();
                root.fill(&WHITE).map_err(anyhow_like)?;
                for (area, c) in root.split_evenly((1, charts.len())).iter().zip(charts) {
                    draw(area, c)?;
                }
                root.present().map_err(anyhow_like)?;
            } else {
                let root = SVGBackend::new(&tmp, (w, h)).into_drawing_area();
                root.fill(&WHITE).map_err(anyhow_like)?;
                for (area, c) in root.split_evenly((1, charts.len())).iter().zip(charts) {
                    draw(area, c)?;
                }
                root.present().map_err(anyhow_like)?;
            }
        }
        for ext in ["png", "svg"] {
            let path = stem.with_extension(ext);
            std::fs::rename(private.join(name).with_extension(ext), &path)
                .map_err(|e| anyhow!("{}: {e}", path.display()))?;
        }
        Ok(())
    })();
    let _ = std::fs::remove_dir_all(&private);
    result
}

/// A fresh directory in `dir`, created exclusively.
fn private_dir(dir: &Path) -> Result<std::path::PathBuf> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    std::fs::create_dir_all(dir).map_err(|e| anyhow!("{}: {e}", dir.display()))?;
    for _ in 0..16 {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let p = dir.join(format!(".plot.{}-{n}-{nanos:x}.tmp", std::process::id()));
        match std::fs::create_dir(&p) {
            Ok(()) => return Ok(p),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(anyhow!("{}: {e}", p.display())),
        }
    }
    Err(anyhow!(
        "{}: no fresh name for a private directory",
        dir.display()
    ))
}

//! Plots of fitness curves: the mean over runs of the per-generation average fitness, with a
//! 95% band, one colour per method, optionally with the paper's reference curves drawn dashed.
//!
//! The same drawing code renders SVG (a string, no fonts needed at render time: the viewer
//! draws the text) and PNG (rasterised by plotters; its text uses the system's sans-serif font
//! through fontconfig, on Debian `fonts-dejavu-core`).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

/// Width and height of the curve plots, in pixels.
pub const PLOT_SIZE: (u32, u32) = (1000, 620);

/// Label of the x axis.
pub const X_LABEL: &str = "generation";
/// Label of the y axis: the fitness is the ground-plane distance covered in one trial.
pub const Y_LABEL: &str = "distance per 15 s trial (m)";

/// What can go wrong when plotting.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Nothing to draw.
    #[error("nothing to plot: {0}")]
    Empty(String),
    /// The drawing backend failed (e.g. no font for the PNG text).
    #[error("drawing the plot failed: {0}")]
    Draw(String),
    /// Writing the file failed.
    #[error("writing {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
}

/// One method's curve: `mean[g]` at generation g (or at `x[g]`) with the band
/// `lo[g] ..= hi[g]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CurveSeries {
    /// Legend label (the method name).
    pub label: String,
    /// x positions (e.g. evaluations done at each generation); `None`: 0, 1, 2, … (generations).
    pub x: Option<Vec<f64>>,
    /// Mean over runs, one value per generation from 0.
    pub mean: Vec<f64>,
    /// Lower edge of the band (same length as `mean`).
    pub lo: Vec<f64>,
    /// Upper edge of the band (same length as `mean`).
    pub hi: Vec<f64>,
}

/// A reference curve given at a few generations (drawn dashed with markers).
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceCurve {
    /// Legend label.
    pub label: String,
    /// Index into the series list whose colour it takes, if any.
    pub colour_of: Option<usize>,
    /// (generation, value) points.
    pub points: Vec<(f64, f64)>,
}

/// The generations at which SCOPE-reference.md §6 gives the paper's mean curves.
pub const PAPER_GENERATIONS: [u32; 8] = [0, 100, 250, 500, 1000, 2000, 3000, 5000];
/// The paper's SCOPE curve: mean over 500 runs of the per-generation average fitness (m per
/// 15 s trial) at [`PAPER_GENERATIONS`], recomputed from the authors' raw logs
/// (SCOPE-reference.md §6, row "SCOPE").
pub const PAPER_SCOPE_CURVE: [f64; 8] = [0.78, 2.68, 6.18, 9.07, 10.92, 12.48, 13.33, 14.24];
/// The paper's raw-input baseline curve at [`PAPER_GENERATIONS`] (SCOPE-reference.md §6, row
/// "baseline").
pub const PAPER_BASELINE_CURVE: [f64; 8] = [0.78, 3.84, 5.99, 7.38, 8.66, 10.19, 11.05, 11.88];

/// The paper's curve for a method folder name: `scope` → the SCOPE row, `raw` → the baseline
/// row, anything else → `None`.
pub fn paper_curve(method: &str) -> Option<(&'static str, [f64; 8])> {
    match method {
        "scope" => Some(("SCOPE (paper)", PAPER_SCOPE_CURVE)),
        "raw" => Some(("baseline (paper)", PAPER_BASELINE_CURVE)),
        _ => None,
    }
}

/// The palette: Tableau's ten, readable on white and for most colour-blind readers.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
    RGBColor(127, 127, 127),
];

/// Colour of series `i`: the palette's, repeating every ten series (the repeats are dashed, see
/// [`is_dashed`], so twenty series stay distinct).
pub fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Whether series `i` is drawn dashed: the second pass through the palette (series 10–19), so
/// that no two of the first twenty series look alike.
pub fn is_dashed(i: usize) -> bool {
    (i / PALETTE.len()) % 2 == 1
}

/// With more series than this the 95% bands are not drawn (they would hide each other).
pub const MAX_BANDS: usize = 4;

/// Renders the curve plot as an SVG document (x axis: generations).
pub fn curves_svg(
    title: &str,
    series: &[CurveSeries],
    reference: &[ReferenceCurve],
) -> Result<String, PlotError> {
    curves_svg_with(title, X_LABEL, series, reference)
}

/// Renders the curve plot as an SVG document with the x axis labelled `x_label`.
pub fn curves_svg_with(
    title: &str,
    x_label: &str,
    series: &[CurveSeries],
    reference: &[ReferenceCurve],
) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, PLOT_SIZE).into_drawing_area();
        draw_curves(&root, title, (x_label, Y_LABEL), series, reference)?;
        root.present().map_err(|e| PlotError::Draw(e.to_string()))?;
    }
    Ok(svg)
}

/// Renders the curve plot as a PNG file at `path`, atomically ([`write_png_atomic`]).
pub fn write_curves_png(
    path: &Path,
    title: &str,
    series: &[CurveSeries],
    reference: &[ReferenceCurve],
) -> Result<(), PlotError> {
    write_curves_png_with(path, title, X_LABEL, series, reference)
}

/// [`write_curves_png`] with the x axis labelled `x_label`.
pub fn write_curves_png_with(
    path: &Path,
    title: &str,
    x_label: &str,
    series: &[CurveSeries],
    reference: &[ReferenceCurve],
) -> Result<(), PlotError> {
    write_curves_png_axes(path, title, (x_label, Y_LABEL), series, reference)
}

/// The curve plot with both axes labelled (`(x, y)`), as an SVG document.
pub fn curves_svg_axes(
    title: &str,
    axes: (&str, &str),
    series: &[CurveSeries],
    reference: &[ReferenceCurve],
) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, PLOT_SIZE).into_drawing_area();
        draw_curves(&root, title, axes, series, reference)?;
        root.present().map_err(|e| PlotError::Draw(e.to_string()))?;
    }
    Ok(svg)
}

/// The curve plot with both axes labelled (`(x, y)`), as a PNG at `path`, atomically.
pub fn write_curves_png_axes(
    path: &Path,
    title: &str,
    axes: (&str, &str),
    series: &[CurveSeries],
    reference: &[ReferenceCurve],
) -> Result<(), PlotError> {
    write_png_atomic(path, PLOT_SIZE, |root| {
        draw_curves(root, title, axes, series, reference)
    })
}

/// A PNG of `size` pixels drawn by `draw` and written to `path` atomically: drawn to a
/// temporary sibling (`.<stem>.tmp.png`; the backend picks the format from the extension),
/// then renamed over `path`, so a reader sees the old picture or the new one, never half of
/// one. The temporary file is removed on error.
pub fn write_png_atomic(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), PlotError>,
) -> Result<(), PlotError> {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{stem}.tmp.png"));
    let result = (|| {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        draw(&root)?;
        root.present().map_err(|e| PlotError::Draw(e.to_string()))?;
        drop(root);
        std::fs::rename(&tmp, path).map_err(|source| PlotError::Io {
            path: path.display().to_string(),
            source,
        })
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Draws title, axes, bands, mean lines, dashed reference curves and the legend.
fn draw_curves<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    (x_label, y_label): (&str, &str),
    series: &[CurveSeries],
    reference: &[ReferenceCurve],
) -> Result<(), PlotError> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| PlotError::Draw(e.to_string());
    let xs = |s: &CurveSeries| -> Vec<f64> {
        match &s.x {
            Some(x) if x.len() == s.mean.len() => x.clone(),
            _ => (0..s.mean.len()).map(|g| g as f64).collect(),
        }
    };
    let x_max = series
        .iter()
        .map(|s| xs(s).last().copied().unwrap_or(0.0))
        .fold(None, |a: Option<f64>, x| Some(a.map_or(x, |a| a.max(x))))
        .ok_or_else(|| PlotError::Empty("no curves".into()))?
        .max(1.0);
    // The y range covers every band and every reference point within the x range.
    let ref_in_range = reference
        .iter()
        .flat_map(|r| r.points.iter())
        .filter(|p| p.0 <= x_max);
    let ys = series
        .iter()
        .flat_map(|s| s.lo.iter().chain(&s.hi).chain(&s.mean))
        .copied()
        .chain(ref_in_range.map(|p| p.1))
        .filter(|y| y.is_finite());
    let (y_min, y_max) = ys.fold((0.0f64, f64::NEG_INFINITY), |(lo, hi), y| {
        (lo.min(y), hi.max(y))
    });
    if !y_max.is_finite() {
        return Err(PlotError::Empty("no finite values".into()));
    }
    let pad = ((y_max - y_min) * 0.05).max(if y_max <= 2.0 { 0.01 } else { 0.1 });
    let (y_lo, y_hi) = (if y_min < 0.0 { y_min - pad } else { 0.0 }, y_max + pad);

    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 22))
        .margin(16)
        .margin_right(28)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..x_max, y_lo..y_hi)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| {
            if y_hi <= 2.0 {
                format!("{y:.2}")
            } else {
                format!("{y:.1}")
            }
        })
        .axis_desc_style(("sans-serif", 18))
        .label_style(("sans-serif", 15))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(err)?;

    let bands = series.len() <= MAX_BANDS;
    for (i, s) in series.iter().enumerate() {
        let c = colour(i);
        let x = xs(s);
        if bands && s.lo.len() == s.mean.len() && s.hi.len() == s.mean.len() && s.mean.len() > 1 {
            // The band as one closed polygon: upper edge forward, lower edge back.
            let upper = s.hi.iter().enumerate().map(|(g, &y)| (x[g], y));
            let lower = s.lo.iter().enumerate().rev().map(|(g, &y)| (x[g], y));
            let poly: Vec<(f64, f64)> = upper.chain(lower).filter(|p| p.1.is_finite()).collect();
            chart
                .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.18).filled())))
                .map_err(err)?;
        }
        let line: Vec<(f64, f64)> = s.mean.iter().enumerate().map(|(g, &y)| (x[g], y)).collect();
        let label = if bands {
            format!("{} (mean, 95% CI band)", s.label)
        } else {
            s.label.clone()
        };
        let style = c.stroke_width(2);
        if is_dashed(i) {
            chart
                .draw_series(DashedLineSeries::new(line, 10, 6, style))
                .map_err(err)?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 10, y)], c.stroke_width(2))
                });
        } else {
            chart
                .draw_series(LineSeries::new(line, style))
                .map_err(err)?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(2))
                });
        }
    }
    for (k, r) in reference.iter().enumerate() {
        let c = r
            .colour_of
            .map(colour)
            .unwrap_or_else(|| colour(series.len() + k));
        let pts: Vec<(f64, f64)> = r.points.iter().copied().filter(|p| p.0 <= x_max).collect();
        if pts.is_empty() {
            continue;
        }
        let style = c.stroke_width(2);
        chart
            .draw_series(DashedLineSeries::new(pts.clone(), 8, 5, style))
            .map_err(err)?
            .label(r.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 9, y)], c.stroke_width(2)));
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
            .map_err(err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(190, 190, 190))
        .label_font(("sans-serif", 15))
        .draw()
        .map_err(err)?;
    Ok(())
}

/// One row of a forest plot: an arm's estimate (e.g. the difference in medians vs the control)
/// and its confidence interval.
#[derive(Debug, Clone, PartialEq)]
pub struct ForestRow {
    /// The arm.
    pub label: String,
    /// The point estimate.
    pub estimate: f64,
    /// Lower end of the interval.
    pub lo: f64,
    /// Upper end of the interval.
    pub hi: f64,
    /// Drawn filled (significant after the multiple-comparison adjustment) or hollow.
    pub significant: bool,
}

/// Renders a forest plot (one row per arm, a vertical line at 0) as an SVG document.
pub fn forest_svg(title: &str, x_label: &str, rows: &[ForestRow]) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let size = forest_size(rows.len());
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        draw_forest(&root, title, x_label, rows)?;
        root.present().map_err(|e| PlotError::Draw(e.to_string()))?;
    }
    Ok(svg)
}

/// Renders a forest plot as a PNG at `path`, atomically.
pub fn write_forest_png(
    path: &Path,
    title: &str,
    x_label: &str,
    rows: &[ForestRow],
) -> Result<(), PlotError> {
    write_png_atomic(path, forest_size(rows.len()), |root| {
        draw_forest(root, title, x_label, rows)
    })
}

fn forest_size(rows: usize) -> (u32, u32) {
    (900, 140 + 34 * rows.max(1) as u32)
}

fn draw_forest<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    rows: &[ForestRow],
) -> Result<(), PlotError> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| PlotError::Draw(e.to_string());
    if rows.is_empty() {
        return Err(PlotError::Empty("no arms to compare".into()));
    }
    let vals = rows
        .iter()
        .flat_map(|r| [r.lo, r.hi, r.estimate])
        .filter(|v| v.is_finite());
    let (lo, hi) = vals.fold((0.0f64, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    let pad = ((hi - lo) * 0.08).max(0.05);
    let n = rows.len();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 20))
        .margin(14)
        .margin_right(28)
        .x_label_area_size(44)
        .y_label_area_size(190)
        .build_cartesian_2d((lo - pad)..(hi + pad), (0..n).into_segmented())
        .map_err(err)?;
    // Row k from the top is segment n − 1 − k.
    let labels: Vec<String> = rows.iter().rev().map(|r| r.label.clone()).collect();
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_labels(n)
        .y_label_formatter(&|y| match y {
            SegmentValue::CenterOf(k) => labels.get(*k).cloned().unwrap_or_default(),
            _ => String::new(),
        })
        .x_label_formatter(&|x| format!("{x:.2}"))
        .disable_y_mesh()
        .axis_desc_style(("sans-serif", 16))
        .label_style(("sans-serif", 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(0.0, SegmentValue::Exact(0)), (0.0, SegmentValue::Last)],
            BLACK.stroke_width(1),
        )))
        .map_err(err)?;
    for (k, r) in rows.iter().enumerate() {
        let y = || SegmentValue::CenterOf(n - 1 - k);
        let c = if r.significant {
            colour(0)
        } else {
            RGBColor(120, 120, 120)
        };
        if r.lo.is_finite() && r.hi.is_finite() {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(r.lo, y()), (r.hi, y())],
                    c.stroke_width(2),
                )))
                .map_err(err)?;
        }
        if r.estimate.is_finite() {
            let marker = if r.significant {
                Circle::new((r.estimate, y()), 5, c.filled())
            } else {
                Circle::new((r.estimate, y()), 5, c.stroke_width(2))
            };
            chart.draw_series(std::iter::once(marker)).map_err(err)?;
        }
    }
    Ok(())
}

/// The colour of a value in [0, 1.2] on the heatmap's scale: red (0) through yellow (0.6) to
/// green (1, unaffected) and blue (above 1); grey for no value.
pub fn heat_colour(v: Option<f64>) -> RGBColor {
    let Some(v) = v.filter(|x| x.is_finite()) else {
        return RGBColor(220, 220, 220);
    };
    let lerp = |a: (f64, f64, f64), b: (f64, f64, f64), t: f64| {
        let t = t.clamp(0.0, 1.0);
        RGBColor(
            (a.0 + (b.0 - a.0) * t) as u8,
            (a.1 + (b.1 - a.1) * t) as u8,
            (a.2 + (b.2 - a.2) * t) as u8,
        )
    };
    let (red, yellow, green, blue) = (
        (215.0, 48.0, 39.0),
        (254.0, 224.0, 139.0),
        (26.0, 152.0, 80.0),
        (69.0, 117.0, 180.0),
    );
    if v < 0.6 {
        lerp(red, yellow, v / 0.6)
    } else if v <= 1.0 {
        lerp(yellow, green, (v - 0.6) / 0.4)
    } else {
        lerp(green, blue, (v - 1.0) / 0.2)
    }
}

/// A heatmap of `values[row][col]` (rows × columns, labelled), each cell coloured by
/// [`heat_colour`] and printed to two decimals, as a PNG at `path`, atomically.
pub fn write_heatmap_png(
    path: &Path,
    title: &str,
    rows: &[String],
    cols: &[String],
    values: &[Vec<Option<f64>>],
) -> Result<(), PlotError> {
    if rows.is_empty() || cols.is_empty() {
        return Err(PlotError::Empty("no cells for the heatmap".into()));
    }
    let (cw, ch) = (64u32, 34u32);
    let left = 12 + 9 * rows.iter().map(|r| r.len()).max().unwrap_or(4) as u32;
    let top = 60 + 7 * cols.iter().map(|c| c.len()).max().unwrap_or(4) as u32;
    let size = (
        left + cw * cols.len() as u32 + 20,
        top + ch * rows.len() as u32 + 20,
    );
    write_png_atomic(path, size, |root| {
        let err = |e: DrawingAreaErrorKind<_>| PlotError::Draw(e.to_string());
        root.fill(&WHITE).map_err(err)?;
        root.draw(&Text::new(title, (10, 10), ("sans-serif", 18)))
            .map_err(err)?;
        for (j, c) in cols.iter().enumerate() {
            let x = (left + cw * j as u32 + cw / 2) as i32;
            let style = ("sans-serif", 13)
                .into_font()
                .transform(FontTransform::Rotate270)
                .color(&BLACK);
            root.draw(&Text::new(c.as_str(), (x - 6, top as i32 - 6), style))
                .map_err(err)?;
        }
        for (i, r) in rows.iter().enumerate() {
            let y = (top + ch * i as u32) as i32;
            root.draw(&Text::new(r.as_str(), (8, y + 10), ("sans-serif", 14)))
                .map_err(err)?;
            for j in 0..cols.len() {
                let v = values.get(i).and_then(|row| row.get(j)).copied().flatten();
                let x = (left + cw * j as u32) as i32;
                root.draw(&Rectangle::new(
                    [(x, y), (x + cw as i32 - 2, y + ch as i32 - 2)],
                    heat_colour(v).filled(),
                ))
                .map_err(err)?;
                let label = v.map_or("–".to_string(), |x| format!("{x:.2}"));
                root.draw(&Text::new(label, (x + 14, y + 10), ("sans-serif", 13)))
                    .map_err(err)?;
            }
        }
        Ok(())
    })
}

/// A gait map laid out flat: `values[y · width + x]` (None: an empty cell), with a darker line
/// every `block.0` columns and `block.1` rows (the outer dimensions of a nested layout).
#[derive(Debug, Clone, PartialEq)]
pub struct MapImage {
    /// Cells across.
    pub width: usize,
    /// Cells down.
    pub height: usize,
    /// Row-major values.
    pub values: Vec<Option<f64>>,
    /// Cells per outer block (columns, rows).
    pub block: (usize, usize),
    /// What the x axis nests (e.g. "RP ▸ RA ▸ LM").
    pub x_label: String,
    /// What the y axis nests.
    pub y_label: String,
}

/// Piecewise-linear colour map through `stops` (evenly spaced), `t` in [0, 1] (a non-finite
/// `t` is 0).
pub fn colour_map(stops: &[(u8, u8, u8)], t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (stops.len() - 1) as f64;
    let i = (s.floor() as usize).min(stops.len() - 2);
    let f = s - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + f * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (stops[i], stops[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Viridis, sampled at 9 points (sequential: low = dark purple, high = yellow).
pub const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 45, 123),
    (59, 82, 139),
    (44, 114, 142),
    (33, 145, 140),
    (40, 174, 128),
    (94, 201, 98),
    (173, 220, 48),
    (253, 231, 37),
];

/// The colour of `t` in [0, 1] on [`VIRIDIS`] (dark purple → teal → yellow).
pub fn map_colour(t: f64) -> RGBColor {
    colour_map(&VIRIDIS, t)
}

/// A gait map as a PNG at `path`, atomically: one square per cell coloured by its value
/// between the map's minimum and maximum ([`map_colour`]), empty cells white, with a colour
/// bar.
pub fn write_map_png(path: &Path, title: &str, map: &MapImage) -> Result<(), PlotError> {
    if map.width == 0 || map.height == 0 || map.values.len() != map.width * map.height {
        return Err(PlotError::Empty("no cells for the map".into()));
    }
    let filled: Vec<f64> = map
        .values
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    if filled.is_empty() {
        return Err(PlotError::Empty("the map has no elite".into()));
    }
    let lo = filled.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = filled.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // Cells of at least 4 px, the whole map about 750 px wide.
    let px = ((750 / map.width.max(map.height)) as u32).clamp(4, 60);
    let (left, top) = (60u32, 56u32);
    let (w, h) = (px * map.width as u32, px * map.height as u32);
    let size = (left + w + 130, top + h + 50);
    write_png_atomic(path, size, |root| {
        let err = |e: DrawingAreaErrorKind<_>| PlotError::Draw(e.to_string());
        root.fill(&WHITE).map_err(err)?;
        root.draw(&Text::new(title, (10, 10), ("sans-serif", 18)))
            .map_err(err)?;
        let (l, t) = (left as i32, top as i32);
        root.draw(&Rectangle::new(
            [(l - 1, t - 1), (l + w as i32, t + h as i32)],
            RGBColor(200, 200, 200).filled(),
        ))
        .map_err(err)?;
        for y in 0..map.height {
            for x in 0..map.width {
                let v = map.values[y * map.width + x];
                let c = match v {
                    Some(v) if v.is_finite() => {
                        map_colour(if hi > lo { (v - lo) / (hi - lo) } else { 1.0 })
                    }
                    _ => WHITE,
                };
                let (x0, y0) = (l + (x as u32 * px) as i32, t + (y as u32 * px) as i32);
                root.draw(&Rectangle::new(
                    [(x0, y0), (x0 + px as i32 - 1, y0 + px as i32 - 1)],
                    c.filled(),
                ))
                .map_err(err)?;
            }
        }
        let dark = RGBColor(90, 90, 90);
        if map.block.0 > 0 && map.block.0 < map.width {
            for x in (0..=map.width).step_by(map.block.0) {
                let xx = l + (x as u32 * px) as i32 - 1;
                root.draw(&PathElement::new(vec![(xx, t), (xx, t + h as i32)], dark))
                    .map_err(err)?;
            }
        }
        if map.block.1 > 0 && map.block.1 < map.height {
            for y in (0..=map.height).step_by(map.block.1) {
                let yy = t + (y as u32 * px) as i32 - 1;
                root.draw(&PathElement::new(vec![(l, yy), (l + w as i32, yy)], dark))
                    .map_err(err)?;
            }
        }
        root.draw(&Text::new(
            map.x_label.as_str(),
            (l, t + h as i32 + 12),
            ("sans-serif", 14),
        ))
        .map_err(err)?;
        let style = ("sans-serif", 14)
            .into_font()
            .transform(FontTransform::Rotate270)
            .color(&BLACK);
        root.draw(&Text::new(
            map.y_label.as_str(),
            (l - 40, t + h as i32),
            style,
        ))
        .map_err(err)?;
        // The colour bar: hi at the top, lo at the bottom.
        let (bx, bh) = (l + w as i32 + 24, h.max(100) as i32);
        for k in 0..bh {
            let c = map_colour(1.0 - k as f64 / (bh - 1).max(1) as f64);
            root.draw(&PathElement::new(vec![(bx, t + k), (bx + 18, t + k)], c))
                .map_err(err)?;
        }
        for (v, y) in [(hi, t), (lo, t + bh - 12)] {
            root.draw(&Text::new(
                format!("{v:.2} m"),
                (bx + 24, y),
                ("sans-serif", 13),
            ))
            .map_err(err)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn demo() -> Vec<CurveSeries> {
        let mean: Vec<f64> = (0..50).map(|g| (g as f64).sqrt()).collect();
        vec![CurveSeries {
            label: "scope".into(),
            x: None,
            lo: mean.iter().map(|m| m - 0.5).collect(),
            hi: mean.iter().map(|m| m + 0.5).collect(),
            mean,
        }]
    }

    #[test]
    fn svg_has_labels_and_legend() {
        let reference = vec![ReferenceCurve {
            label: "SCOPE (paper)".into(),
            colour_of: Some(0),
            points: vec![(0.0, 0.78), (100.0, 2.68)],
        }];
        let svg = curves_svg("test", &demo(), &reference).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..40]);
        for text in [
            X_LABEL,
            Y_LABEL,
            "scope (mean, 95% CI band)",
            "SCOPE (paper)",
        ] {
            assert!(svg.contains(text), "missing {text:?}");
        }
    }

    #[test]
    fn twenty_series_are_distinct_and_the_forest_names_every_arm() {
        let styles: Vec<(RGBColor, bool)> = (0..20).map(|i| (colour(i), is_dashed(i))).collect();
        for i in 0..20 {
            for j in 0..i {
                assert_ne!(styles[i], styles[j], "series {i} and {j} look alike");
            }
        }
        let rows: Vec<ForestRow> = (0..15)
            .map(|k| ForestRow {
                label: format!("arm-{k}"),
                estimate: k as f64 - 7.0,
                lo: k as f64 - 8.0,
                hi: k as f64 - 6.0,
                significant: k % 2 == 0,
            })
            .collect();
        let svg = forest_svg("forest", "difference in medians (m)", &rows).unwrap();
        for k in 0..15 {
            assert!(svg.contains(&format!("arm-{k}\n")), "arm-{k} missing");
        }
        let many: Vec<CurveSeries> = (0..15)
            .map(|k| CurveSeries {
                label: format!("arm-{k}"),
                x: Some((0..10).map(|g| (100 + 2 * g) as f64).collect()),
                mean: (0..10).map(|g| g as f64 + k as f64).collect(),
                ..CurveSeries::default()
            })
            .collect();
        let svg = curves_svg_with("t", "evaluations", &many, &[]).unwrap();
        assert!(svg.contains("evaluations") && svg.contains("arm-14"));
    }

    #[test]
    fn empty_input_is_an_error_not_a_panic() {
        assert!(matches!(
            curves_svg("t", &[], &[]),
            Err(PlotError::Empty(_))
        ));
    }

    #[test]
    fn the_map_scale_runs_from_purple_to_yellow_and_a_map_draws() {
        assert_eq!(map_colour(0.0), RGBColor(68, 1, 84));
        assert_eq!(map_colour(1.0), RGBColor(253, 231, 37));
        assert_eq!(map_colour(0.5), RGBColor(33, 145, 140));
        let tmp = tempfile::tempdir().unwrap();
        let p = tmp.path().join("map.png");
        let map = MapImage {
            width: 4,
            height: 2,
            values: vec![
                Some(1.0),
                None,
                Some(2.0),
                None,
                None,
                Some(0.5),
                None,
                None,
            ],
            block: (2, 1),
            x_label: "a ▸ b".into(),
            y_label: "c".into(),
        };
        match write_map_png(&p, "t", &map) {
            Ok(()) => assert!(std::fs::metadata(&p).unwrap().len() > 100),
            // A machine without a system font cannot draw the text; nothing else may fail.
            Err(PlotError::Draw(e)) => eprintln!("no font: {e}"),
            Err(e) => panic!("{e}"),
        }
        let empty = MapImage {
            values: vec![None; 8],
            ..map
        };
        assert!(matches!(
            write_map_png(&p, "t", &empty),
            Err(PlotError::Empty(_))
        ));
    }

    #[test]
    fn the_heat_scale_runs_red_to_green_to_blue_and_grey_for_nothing() {
        assert_eq!(heat_colour(Some(0.0)), RGBColor(215, 48, 39));
        assert_eq!(heat_colour(Some(1.0)), RGBColor(26, 152, 80));
        assert_eq!(heat_colour(Some(5.0)), RGBColor(69, 117, 180));
        assert_eq!(heat_colour(None), RGBColor(220, 220, 220));
        assert_eq!(heat_colour(Some(f64::NAN)), RGBColor(220, 220, 220));
        // Monotone in green from 0 to 1.
        let g = |v| heat_colour(Some(v)).1;
        assert!(g(0.0) < g(0.3) && g(0.3) < g(0.6));
    }
}

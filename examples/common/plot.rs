//! Line plots of per-step diagnostics (energy, Newton iterations) as PNG,
//! drawn by plotters into an RGB buffer and encoded with `png` (ergon's own
//! PNG dependency: plotters' encoder would bring in the `image` crate).
//! Text needs a TrueType font: DejaVu Sans from the system (Debian package
//! `fonts-dejavu-core`); without it the plots have no text.

use plotters::prelude::*;
use std::io::BufWriter;
use std::path::Path;

/// Plot size in pixels.
const SIZE: (u32, u32) = (640, 400);

const FONT_PATHS: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
];

/// Registers DejaVu Sans once; false (and one warning) when the system has
/// none, in which case plots are drawn without text.
fn register_font() -> bool {
    static ONCE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ONCE.get_or_init(|| {
        let registered = FONT_PATHS
            .iter()
            .find_map(|p| std::fs::read(p).ok())
            .is_some_and(|bytes| {
                let bytes: &'static [u8] = Box::leak(bytes.into());
                plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok()
            });
        if !registered {
            log::warn!("no usable DejaVuSans.ttf (fonts-dejavu-core): plots without text");
        }
        registered
    })
}

/// Plots each `(name, points)` series against a shared x axis into a PNG.
pub fn plot_series(
    path: &Path,
    title: &str,
    x_label: &str,
    series: &[(&str, Vec<(f64, f64)>)],
) -> Result<(), String> {
    let text = register_font();
    let finite = |v: f64| v.is_finite();
    let pts = || {
        series
            .iter()
            .flat_map(|(_, s)| s.iter())
            .filter(|p| finite(p.0) && finite(p.1))
    };
    let (x0, x1) = pts().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (y0, y1) = pts().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    if x0 > x1 {
        return Err("nothing to plot".into());
    }
    let pad = ((y1 - y0) * 0.05).max(1e-12);
    let mut rgb = vec![0u8; 3 * (SIZE.0 * SIZE.1) as usize];
    draw(
        &mut rgb,
        title,
        x_label,
        series,
        text,
        (x0, x1),
        (y0 - pad, y1 + pad),
    )?;
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut encoder = png::Encoder::new(BufWriter::new(file), SIZE.0, SIZE.1);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let png_err = |e: png::EncodingError| format!("{}: {e}", path.display());
    let mut writer = encoder.write_header().map_err(png_err)?;
    writer.write_image_data(&rgb).map_err(png_err)?;
    // The closing chunk and the flush, with their errors (a drop ignores them).
    writer.finish().map_err(png_err)
}

/// Draws the plot into `rgb` (8-bit RGB, `SIZE`).
fn draw(
    rgb: &mut [u8],
    title: &str,
    x_label: &str,
    series: &[(&str, Vec<(f64, f64)>)],
    text: bool,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Result<(), String> {
    let root = BitMapBackend::with_buffer(rgb, SIZE).into_drawing_area();
    let err = |e: DrawingAreaErrorKind<_>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let mut builder = ChartBuilder::on(&root);
    builder.margin(12);
    if text {
        builder
            .caption(title, ("sans-serif", 22))
            .x_label_area_size(36)
            .y_label_area_size(70);
    }
    let mut chart = builder
        .build_cartesian_2d(x0..x1.max(x0 + 1e-12), y0..y1)
        .map_err(err)?;
    if text {
        chart
            .configure_mesh()
            .x_desc(x_label)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(err)?;
    } else {
        chart
            .configure_mesh()
            .x_labels(0)
            .y_labels(0)
            .draw()
            .map_err(err)?;
    }
    for (i, (name, s)) in series.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(s.iter().copied(), color.stroke_width(2)))
            .map_err(err)?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
    }
    if text {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(err)?;
    }
    root.present().map_err(err)
}

//! A chart of the kind the sins reports draw: an RMS with its 95 % band
//! shaded, a dashed σ, a shaded interval of time (an outage) and a
//! horizontal band (a tolerance), written as PNG and SVG.
//!
//! ```sh
//! cargo run --release -p sins-plot --example band            # into the temporary directory
//! cargo run --release -p sins-plot --example band -- OUT/fig # OUT/fig.png, OUT/fig.svg
//! ```

use std::path::PathBuf;

use sins_plot::{COLORS, Chart, Series};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let stem = std::env::args_os().nth(1).map_or_else(
        || std::env::temp_dir().join("sins-plot-band"),
        PathBuf::from,
    );
    // A position RMS over 50 realisations that grows like √t, the band
    // of that estimate (about ±1.96/√(2·50) of it), and the σ a filter
    // claims.
    let t: Vec<f64> = (0..=200).map(|k| f64::from(k) * 0.5).collect();
    let rms: Vec<(f64, f64)> = t
        .iter()
        .map(|&t| (t, 0.3 * t.sqrt() * (1.0 + 0.05 * (0.7 * t).sin())))
        .collect();
    let half = 1.96 / (2.0_f64 * 50.0).sqrt();
    let lower = rms.iter().map(|&(t, r)| (t, r * (1.0 - half))).collect();
    let upper = rms.iter().map(|&(t, r)| (t, r * (1.0 + half))).collect();
    let sigma = t.iter().map(|&t| (t, 0.3 * t.sqrt())).collect();
    let chart = Chart::new(
        "a position RMS with its band",
        "t, s",
        "m",
        vec![
            Series::area("95 % band", lower, upper, COLORS[0]),
            Series::line("RMS", rms, COLORS[0]),
            Series::line("the filter's σ", sigma, COLORS[4]).dashed(),
        ],
    )
    .band(0.5, 1.0, "a tolerance")
    .vbands(vec![(40.0, 55.0)], "an outage");
    sins_plot::register_font()?;
    sins_plot::save(&stem, &[chart])?;
    println!("wrote {0}.png and {0}.svg", stem.display());
    Ok(())
}

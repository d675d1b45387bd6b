//! PNG figures (plotters, bitmap backend). Text uses DejaVu Sans Mono, vendored under
//! `crates/cli/assets/` (Bitstream Vera licence, see LICENSE-DejaVu.txt) and registered
//! from bytes because plotters' `ab_glyph` backend has no system font lookup.
use std::path::Path;

use anyhow::{anyhow, Result};
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSansMono.ttf");

fn ensure_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// One panel: title, y label, named series over a common time axis.
pub struct Panel<'a> {
    pub title: String,
    pub ylabel: &'a str,
    pub series: Vec<(String, &'a [f64])>,
    /// Optional horizontal reference lines (value, label).
    pub hlines: Vec<(f64, String)>,
}

/// Draw panels stacked vertically into one PNG.
pub fn plot_panels(path: &Path, t: &[f64], panels: &[Panel]) -> Result<()> {
    ensure_font();
    let h = 300 * panels.len() as u32;
    let w = 1000u32;
    let mut buf = vec![255u8; (w * h * 3) as usize];
    draw(&mut buf, w, h, t, panels)?;
    super::png::write_rgb(path, w, h, &buf)?;
    Ok(())
}

fn draw(buf: &mut [u8], w: u32, h: u32, t: &[f64], panels: &[Panel]) -> Result<()> {
    let root = BitMapBackend::with_buffer(buf, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let areas = root.split_evenly((panels.len(), 1));
    let (t0, t1) = (t.first().copied().unwrap_or(0.0), t.last().copied().unwrap_or(1.0).max(1e-9));
    for (area, p) in areas.iter().zip(panels) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for (_, s) in &p.series {
            for &y in s.iter() {
                if y.is_finite() {
                    lo = lo.min(y);
                    hi = hi.max(y);
                }
            }
        }
        for (y, _) in &p.hlines {
            lo = lo.min(*y);
            hi = hi.max(*y);
        }
        if !lo.is_finite() {
            lo = -1.0;
            hi = 1.0;
        }
        let pad = ((hi - lo) * 0.05).max(1e-9);
        let mut chart = ChartBuilder::on(area)
            .caption(&p.title, ("sans-serif", 18))
            .margin(8)
            .x_label_area_size(35)
            .y_label_area_size(70)
            .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))
            .map_err(|e| anyhow!("{e}"))?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc(p.ylabel)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
        for (k, (name, s)) in p.series.iter().enumerate() {
            let c = COLORS[k % COLORS.len()];
            let pts = decimate(t, s, 4000);
            chart
                .draw_series(LineSeries::new(pts, c.stroke_width(1)))
                .map_err(|e| anyhow!("{e}"))?
                .label(name.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
        }
        for (y, name) in &p.hlines {
            let y = *y;
            chart
                .draw_series(LineSeries::new(vec![(t0, y), (t1, y)], BLACK.mix(0.5).stroke_width(1)))
                .map_err(|e| anyhow!("{e}"))?
                .label(name.clone())
                .legend(move |(x, yy)| PathElement::new(vec![(x, yy), (x + 18, yy)], BLACK.mix(0.5)));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK.mix(0.3))
            .label_font(("sans-serif", 13))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
    }
    root.present().map_err(|e| anyhow!("{e}"))?;
    Ok(())
}

/// Keep at most ~`max` points, preserving each bucket's min and max so that switching
/// signals (τ') keep their envelope.
fn decimate(t: &[f64], y: &[f64], max: usize) -> Vec<(f64, f64)> {
    let n = t.len().min(y.len());
    if n <= max {
        return (0..n).filter(|&i| y[i].is_finite()).map(|i| (t[i], y[i])).collect();
    }
    let b = n.div_ceil(max / 2);
    let mut out = Vec::with_capacity(max + 2);
    let mut i = 0;
    while i < n {
        let j = (i + b).min(n);
        let (mut imin, mut imax) = (i, i);
        for k in i..j {
            if y[k] < y[imin] {
                imin = k;
            }
            if y[k] > y[imax] {
                imax = k;
            }
        }
        let (a, c) = if imin < imax { (imin, imax) } else { (imax, imin) };
        out.push((t[a], y[a]));
        if c != a {
            out.push((t[c], y[c]));
        }
        i = j;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimate_keeps_envelope() {
        let t: Vec<f64> = (0..10000).map(|i| i as f64).collect();
        let y: Vec<f64> = (0..10000).map(|i| if i % 2 == 0 { 1.0 } else { -1.0 }).collect();
        let d = decimate(&t, &y, 100);
        assert!(d.len() <= 102);
        assert!(d.iter().any(|p| p.1 == 1.0) && d.iter().any(|p| p.1 == -1.0));
    }
}

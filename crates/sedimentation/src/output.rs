//! Files a run writes: LAMMPS `dump custom` trajectories (OVITO, MDAnalysis and LAMMPS's own
//! tools read them), the settling records as CSV, and the gradation plot as SVG.

use std::io::Write;
use std::path::Path;

use dpd_core::{Domain, Particles};
use plotters::prelude::*;

use crate::error::{Result, SedimentationError};
use crate::gradation::Gradation;

/// Appends one frame of the particles with `species` (by index) in LAMMPS `dump custom`
/// format, columns `id type x y z vx vy vz radius`; LAMMPS ids and types are 1-based (id + 1,
/// species + 1). Returns the bytes written.
pub fn append_dump_frame(
    path: &Path,
    step: u64,
    domain: &Domain,
    particles: &Particles,
    include: impl Fn(u16) -> bool,
) -> Result<u64> {
    let rows: Vec<usize> = (0..particles.len() as u32)
        .filter_map(|id| particles.index_of(id))
        .filter(|&i| include(particles.species()[i].0))
        .collect();
    let (lo, hi) = (domain.lo(), domain.hi());
    let flag = |axis: usize| if domain.is_periodic(axis) { "pp" } else { "ff" };
    let mut text = format!(
        "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS {} {} {}\n{} {}\n{} {}\n{} {}\n\
         ITEM: ATOMS id type x y z vx vy vz radius\n",
        rows.len(),
        flag(0),
        flag(1),
        flag(2),
        lo.x,
        hi.x,
        lo.y,
        hi.y,
        lo.z,
        hi.z
    );
    for i in rows {
        // Positions are wrapped into the box only at neighbour rebuilds; readers expect them in.
        let (x, v) = (domain.wrap(particles.positions()[i]), particles.velocities()[i]);
        text += &format!(
            "{} {} {:.6} {:.6} {:.6} {:.6} {:.6} {:.6} {:.6}\n",
            particles.ids()[i] + 1,
            particles.species()[i].0 + 1,
            x.x,
            x.y,
            x.z,
            v.x,
            v.y,
            v.z,
            particles.radii()[i]
        );
    }
    let mut file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| SedimentationError::io(path, e))?;
    file.write_all(text.as_bytes()).map_err(|e| SedimentationError::io(path, e))?;
    Ok(text.len() as u64)
}

/// Writes `text` to `path`.
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|e| SedimentationError::io(path, e))
}

/// The gradation as an SVG chart in the style of the seed's Fig. 11: each species' volume
/// fraction of the solids against the layer (1 = bottom).
pub fn gradation_svg(gradation: &Gradation, title: &str) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (640, 420)).into_drawing_area();
        let fail = |e: &dyn std::fmt::Display| SedimentationError::Io {
            path: "gradation.svg".into(),
            source: std::io::Error::other(e.to_string()),
        };
        root.fill(&WHITE).map_err(|e| fail(&e))?;
        let layers = gradation.layers.len().max(1);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(52)
            .build_cartesian_2d(0.5f64..layers as f64 + 0.5, 0.0f64..1.0)
            .map_err(|e| fail(&e))?;
        chart
            .configure_mesh()
            .x_desc("layer (1 = bottom)")
            .y_desc("volume fraction of solids")
            .x_labels(layers)
            .x_label_formatter(&|x| format!("{:.0}", x))
            .draw()
            .map_err(|e| fail(&e))?;
        let colours = [RED, BLUE, GREEN, MAGENTA, CYAN, BLACK];
        for (s, name) in gradation.species.iter().enumerate() {
            let colour = colours[s % colours.len()];
            let points: Vec<(f64, f64)> =
                gradation.layers.iter().enumerate().map(|(k, l)| ((k + 1) as f64, l.fractions[s])).collect();
            chart
                .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))
                .map_err(|e| fail(&e))?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2)));
            chart.draw_series(points.iter().map(|&p| Circle::new(p, 4, colour.filled()))).map_err(|e| fail(&e))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| fail(&e))?;
        root.present().map_err(|e| fail(&e))?;
    }
    Ok(svg)
}

//! The gradation of a dried bed: the bed cut into equal horizontal layers from the floor to its
//! highest grain top, the exact volume of every species in every layer (each sphere cut by the
//! layer planes, caps included), the species' volume fractions of the solids per layer, and the
//! mixture density ρ^M = Σ φ_s ρ_s with the corrected Eq. 22 as a cross-check,
//! φ_1 = (ρ^M − ρ_2) / (ρ_1 − ρ_2) for two species.
//!
//! ```
//! use sedimentation::gradation::slab_volume;
//! // A unit sphere centred at z = 0: the slab [-1, 0] holds half of it, [0, 0.5] a frustum.
//! let half = slab_volume(0.0, 1.0, -1.0, 0.0);
//! assert!((half - 2.0 / 3.0 * std::f64::consts::PI).abs() < 1e-12);
//! assert!((slab_volume(0.0, 1.0, 0.0, 0.5) - std::f64::consts::PI * (0.5 - 0.125 / 3.0)).abs() < 1e-12);
//! ```

use serde::Serialize;

/// Volume of the part of the sphere (centre height `z`, radius `r`) between the planes
/// `lo` ≤ height ≤ `hi`: ∫ π (r² − (h − z)²) dh over the overlap.
pub fn slab_volume(z: f64, r: f64, lo: f64, hi: f64) -> f64 {
    let a = (lo - z).max(-r);
    let b = (hi - z).min(r);
    if b <= a {
        return 0.0;
    }
    std::f64::consts::PI * (r * r * (b - a) - (b.powi(3) - a.powi(3)) / 3.0)
}

/// One layer of the bed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Layer {
    /// Bottom and top heights in DPD lengths.
    pub bounds: (f64, f64),
    /// Volume of each species in the layer (DPD units).
    pub volumes: Vec<f64>,
    /// Each species' fraction of the layer's solid volume.
    pub fractions: Vec<f64>,
    /// Solid volume over layer volume (the packing fraction).
    pub packing: f64,
    /// Σ φ_s ρ_s in kg/m³.
    pub mixture_density: f64,
    /// Eq. 22 (corrected) applied to the mixture density: the first species' fraction it
    /// gives back (two species only; equals `fractions[0]` up to rounding).
    pub eq22_first_fraction: Option<f64>,
}

/// The whole gradation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gradation {
    /// Species names.
    pub species: Vec<String>,
    /// Layers, bottom first.
    pub layers: Vec<Layer>,
    /// Height of the bed (highest grain top).
    pub bed_height: f64,
    /// Each species' fraction of all solid volume, summed over the grains.
    pub overall_fractions: Vec<f64>,
    /// Each species' fraction of the solid volume summed over the layers (must equal
    /// `overall_fractions`: the layers' mass balance).
    pub layer_weighted_fractions: Vec<f64>,
}

/// Cuts the bed of `grains` (centre height, radius, species index) into `layers` equal layers;
/// `densities` are the species' physical densities in kg/m³.
pub fn gradation(grains: &[(f64, f64, usize)], layers: usize, names: &[String], densities: &[f64]) -> Gradation {
    let n = names.len();
    let bed_height = grains.iter().map(|&(z, r, _)| z + r).fold(0.0, f64::max);
    let base = grains.iter().map(|&(z, r, _)| z - r).fold(0.0, f64::min);
    let thickness = (bed_height - base) / layers.max(1) as f64;
    let mut overall = vec![0.0; n];
    for &(_, r, s) in grains {
        overall[s] += 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    }
    let layers: Vec<Layer> = (0..layers.max(1))
        .map(|k| {
            let (lo, hi) = (base + k as f64 * thickness, base + (k + 1) as f64 * thickness);
            let mut volumes = vec![0.0; n];
            for &(z, r, s) in grains {
                volumes[s] += slab_volume(z, r, lo, hi);
            }
            let solid: f64 = volumes.iter().sum();
            let fractions: Vec<f64> = volumes.iter().map(|v| if solid > 0.0 { v / solid } else { 0.0 }).collect();
            let mixture_density = fractions.iter().zip(densities).map(|(f, d)| f * d).sum();
            let eq22_first_fraction = (n == 2 && solid > 0.0 && densities[0] != densities[1])
                .then(|| (mixture_density - densities[1]) / (densities[0] - densities[1]));
            Layer { bounds: (lo, hi), volumes, fractions, packing: 0.0, mixture_density, eq22_first_fraction }
        })
        .collect();
    let total_layers: f64 = layers.iter().map(|l| l.volumes.iter().sum::<f64>()).sum();
    let layer_weighted_fractions = (0..n)
        .map(|s| if total_layers > 0.0 { layers.iter().map(|l| l.volumes[s]).sum::<f64>() / total_layers } else { 0.0 })
        .collect();
    let total: f64 = overall.iter().sum();
    Gradation {
        species: names.to_vec(),
        layers,
        bed_height,
        overall_fractions: overall.iter().map(|v| if total > 0.0 { v / total } else { 0.0 }).collect(),
        layer_weighted_fractions,
    }
}

impl Gradation {
    /// Sets each layer's packing fraction for a cross-section of `area`.
    pub fn with_area(mut self, area: f64) -> Self {
        for l in &mut self.layers {
            l.packing = l.volumes.iter().sum::<f64>() / (area * (l.bounds.1 - l.bounds.0));
        }
        self
    }

    /// The first species' fraction in the bottom layer minus that in the top layer (the
    /// gradation strength).
    pub fn strength(&self) -> f64 {
        match (self.layers.first(), self.layers.last()) {
            (Some(b), Some(t)) => {
                b.fractions.first().copied().unwrap_or(0.0) - t.fractions.first().copied().unwrap_or(0.0)
            }
            _ => 0.0,
        }
    }

    /// The layers as CSV: layer, bottom, top, per species volume and fraction, packing,
    /// mixture density, Eq. 22 check.
    pub fn to_csv(&self) -> String {
        let mut out = String::from("layer,bottom,top");
        for name in &self.species {
            out += &format!(",{name}_volume,{name}_fraction");
        }
        out += ",packing,mixture_density_kg_m3,eq22_first_fraction\n";
        for (k, l) in self.layers.iter().enumerate() {
            out += &format!("{},{:.6},{:.6}", k + 1, l.bounds.0, l.bounds.1);
            for (v, f) in l.volumes.iter().zip(&l.fractions) {
                out += &format!(",{v:.6},{f:.6}");
            }
            let eq22 = l.eq22_first_fraction.map(|f| format!("{f:.6}")).unwrap_or_default();
            out += &format!(",{:.6},{:.3},{eq22}\n", l.packing, l.mixture_density);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layers_sum_to_the_sphere_volume() {
        let v = |r: f64| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        for (z, r) in [(0.3, 1.0), (2.5, 0.7), (-0.1, 2.0)] {
            let cuts = [-5.0, -0.4, 0.0, 0.25, 1.1, 2.9, 10.0];
            let sum: f64 = cuts.windows(2).map(|w| slab_volume(z, r, w[0], w[1])).sum();
            assert!((sum - v(r)).abs() < 1e-12 * v(r));
        }
        // A cap of height h: π h² (3r − h) / 3.
        let (r, h) = (1.5, 0.4);
        assert!((slab_volume(0.0, r, r - h, 9.0) - std::f64::consts::PI * h * h * (3.0 * r - h) / 3.0).abs() < 1e-12);
    }

    #[test]
    fn a_two_species_bed_balances_and_eq22_inverts() {
        let grains = [(1.0, 1.0, 0), (1.0, 1.0, 1), (2.6, 0.6, 1), (3.0, 1.0, 0), (4.2, 0.5, 1)];
        let names = vec!["Al".to_string(), "HDPE".to_string()];
        let g = gradation(&grains, 5, &names, &[2700.0, 950.0]);
        assert!((g.bed_height - 4.7).abs() < 1e-12);
        for s in 0..2 {
            assert!((g.layer_weighted_fractions[s] - g.overall_fractions[s]).abs() < 1e-12);
        }
        for l in &g.layers {
            assert!((l.eq22_first_fraction.unwrap() - l.fractions[0]).abs() < 1e-12);
            assert!((l.fractions.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        // A bed of one Al grain over three HDPE grains of the same size: 25 % Al overall, and the
        // seed's 1.3875 g/cm³ for a layer holding the whole bed.
        let even = [(1.0, 1.0, 0), (3.0, 1.0, 1), (5.0, 1.0, 1), (7.0, 1.0, 1)];
        let g = gradation(&even, 1, &names, &[2700.0, 950.0]);
        assert!((g.overall_fractions[0] - 0.25).abs() < 1e-12);
        assert!((g.layers[0].mixture_density - 1387.5).abs() < 1e-9);
    }
}

//! Linked cells: particles binned into cells at least as wide as the search radius, so every
//! partner of a particle lies in its own or an adjacent cell.

use super::{ChannelSpec, Groups, PairList};
use crate::domain::Domain;
use crate::particles::Species;
use crate::Vec3;

/// A reusable cell grid. [`CellList::build`] bins the partner group of a channel and scans the
/// 27-cell (or, within one group, 13 + 1 half) stencil of every row particle.
#[derive(Debug, Clone, Default)]
pub struct CellList {
    dims: [usize; 3],
    inverse_cell: Vec3,
    cell_start: Vec<u32>,
    members: Vec<u32>,
    member_positions: Vec<Vec3>,
    cell_of: Vec<u32>,
    slot_of: Vec<u32>,
    offsets: Vec<[i32; 3]>,
    neighbour_cells: Vec<(usize, Vec3)>,
}

const NOT_BINNED: u32 = u32::MAX;

impl CellList {
    /// An empty grid.
    pub fn new() -> Self {
        Self::default()
    }

    /// Bins the particles accepted by `keep` into cells of edge at least `cell_size`; afterwards
    /// [`CellList::order`] lists them cell by cell.
    pub fn bin(&mut self, positions: &[Vec3], domain: &Domain, cell_size: f64, keep: impl Fn(usize) -> bool) {
        let len = domain.lengths();
        for k in 0..3 {
            // Cap the cell count so a tiny radius in a huge box cannot exhaust memory.
            let m = ((len[k] / cell_size).floor() as usize).clamp(1, 1 << 10);
            self.dims[k] = m;
            self.inverse_cell[k] = m as f64 / len[k];
        }
        let cells = self.dims[0] * self.dims[1] * self.dims[2];
        let n = positions.len();
        self.cell_of.clear();
        self.cell_of.resize(n, NOT_BINNED);
        self.cell_start.clear();
        self.cell_start.resize(cells + 1, 0);
        for (i, &x) in positions.iter().enumerate() {
            if keep(i) {
                let c = self.cell_index(self.cell_coords(domain, domain.wrap(x)));
                self.cell_of[i] = c as u32;
                self.cell_start[c + 1] += 1;
            }
        }
        for c in 0..cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        let binned = self.cell_start[cells] as usize;
        self.members.clear();
        self.members.resize(binned, 0);
        self.member_positions.clear();
        self.member_positions.resize(binned, Vec3::ZERO);
        self.slot_of.clear();
        self.slot_of.resize(n, NOT_BINNED);
        let mut fill = self.cell_start[..cells].to_vec();
        for (i, &c) in self.cell_of.iter().enumerate() {
            if c != NOT_BINNED {
                let slot = fill[c as usize] as usize;
                fill[c as usize] += 1;
                self.members[slot] = i as u32;
                self.member_positions[slot] = domain.wrap(positions[i]);
                self.slot_of[i] = slot as u32;
            }
        }
    }

    /// The binned particles, cell by cell (a locality-improving storage order).
    pub fn order(&self) -> &[u32] {
        &self.members
    }

    /// Builds the list of pairs of `spec` closer than `radius` (the Verlet list passes
    /// cutoff + skin). Positions may lie outside the periodic box: they are wrapped for binning.
    pub fn build(
        &mut self,
        positions: &[Vec3],
        species: &[Species],
        domain: &Domain,
        spec: &ChannelSpec,
        radius: f64,
        out: &mut PairList,
    ) {
        self.bin(positions, domain, radius, |i| spec.in_second(species[i]));
        let within = matches!(spec.groups, Groups::Within(_));
        // The half stencil and the per-cell image shifts need at least three cells along every
        // periodic axis, so that the offsets -1 and +1 reach different cells. Otherwise scan each
        // neighbouring cell once, keep j > i, and take the minimum image of every candidate.
        let degenerate = (0..3).any(|k| domain.is_periodic(k) && self.dims[k] < 3);
        let half = within && !degenerate;
        self.make_stencil(domain, half);
        let r2 = radius * radius;
        let n = positions.len();
        let mut neighbours = std::mem::take(&mut self.neighbour_cells);
        let mut cached_cell = usize::MAX;
        out.begin(n);
        for i in 0..n {
            if spec.in_first(species[i]) {
                let xi = domain.wrap(positions[i]);
                let ci = self.cell_coords(domain, xi);
                let cell = self.cell_index(ci);
                if cell != cached_cell {
                    self.neighbours_of(domain, ci, &mut neighbours);
                    cached_cell = cell;
                }
                for &(c, shift) in &neighbours {
                    let mut first = self.cell_start[c] as usize;
                    let last = self.cell_start[c + 1] as usize;
                    if half && c == cell {
                        first = self.slot_of[i] as usize + 1;
                    }
                    // Branch-free compaction: write every candidate, advance only on a hit.
                    let partners = out.partners_mut();
                    let base = partners.len();
                    partners.resize(base + (last - first), 0);
                    let buffer = &mut partners[base..];
                    let mut hits = 0;
                    for slot in first..last {
                        let mut d = self.member_positions[slot] + shift - xi;
                        if degenerate {
                            d = domain.minimum_image(d);
                        }
                        let j = self.members[slot];
                        buffer[hits] = j;
                        let keep = (d.length_squared() < r2) & (half | !within | (j as usize > i));
                        hits += keep as usize;
                    }
                    partners.truncate(base + hits);
                }
            }
            out.end_row();
        }
        out.finish();
        self.neighbour_cells = neighbours;
    }

    fn make_stencil(&mut self, domain: &Domain, half: bool) {
        self.offsets.clear();
        let range = |k: usize| -> Vec<i32> {
            if domain.is_periodic(k) && self.dims[k] < 3 {
                (0..self.dims[k] as i32).collect()
            } else {
                vec![-1, 0, 1]
            }
        };
        let (rx, ry, rz) = (range(0), range(1), range(2));
        for &dz in &rz {
            for &dy in &ry {
                for &dx in &rx {
                    let forward = dz > 0 || (dz == 0 && (dy > 0 || (dy == 0 && dx >= 0)));
                    if !half || forward {
                        self.offsets.push([dx, dy, dz]);
                    }
                }
            }
        }
    }

    /// The stencil cells of cell `c` with the image shift to add to their members' positions.
    fn neighbours_of(&self, domain: &Domain, c: [usize; 3], out: &mut Vec<(usize, Vec3)>) {
        out.clear();
        let len = domain.lengths();
        'offsets: for o in &self.offsets {
            let mut n = [0usize; 3];
            let mut shift = Vec3::ZERO;
            for k in 0..3 {
                let m = self.dims[k] as i32;
                let mut v = c[k] as i32 + o[k];
                if v < 0 || v >= m {
                    if !domain.is_periodic(k) {
                        continue 'offsets;
                    }
                    // Wrapped: the member is seen through the image on this side.
                    let wraps = v.div_euclid(m);
                    v -= wraps * m;
                    if self.dims[k] >= 3 {
                        shift[k] = wraps as f64 * len[k];
                    }
                }
                n[k] = v as usize;
            }
            out.push((self.cell_index(n), shift));
        }
    }

    /// Cell coordinates of a wrapped position.
    #[inline(always)]
    fn cell_coords(&self, domain: &Domain, x: Vec3) -> [usize; 3] {
        let u = (x - domain.lo()) * self.inverse_cell;
        let mut c = [0usize; 3];
        for k in 0..3 {
            c[k] = (u[k].max(0.0) as usize).min(self.dims[k] - 1);
        }
        c
    }

    #[inline(always)]
    fn cell_index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }
}

//! Checkpoints of the settling stage: the particles, the DEM contact histories and the
//! workflow's own records, as `MAGIC`, a format version, a checksum and a postcard payload.
//! A checkpoint is written to a temporary file and renamed, so a crash never leaves half a
//! file; reading one checks magic, version and checksum before decoding, so a foreign, old or
//! damaged file is refused with an error, never loaded as garbage.
//!
//! A run continues from each checkpoint exactly as a resumed run does (the simulation is
//! rebuilt from the checkpoint's contents), so a resumed trajectory is bitwise the uninterrupted
//! one.

use std::path::Path;

use dem_contact::{ContactHistory, DemKernel};
use dpd_core::{HistoryEntry, PairField, ParticleInit, Particles, PlaneWalls, Species, Vec3};
use integrator::Simulation;
use serde::{Deserialize, Serialize};

use crate::error::{Result, SedimentationError};

/// First bytes of every checkpoint.
pub const MAGIC: &[u8; 8] = b"DPDEMCKP";
/// Format version; bumped whenever the payload changes.
pub const VERSION: u32 = 3;

/// One particle's state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ParticleState {
    /// Species index.
    pub species: u16,
    /// Position.
    pub position: Vec3,
    /// Velocity.
    pub velocity: Vec3,
    /// Mass.
    pub mass: f64,
    /// Radius.
    pub radius: f64,
    /// Moment of inertia (0: does not rotate).
    pub inertia: f64,
    /// Held in place ([`dpd_core::ParticleInit::fixed`]).
    pub fixed: bool,
    /// Angular velocity.
    pub angular_velocity: Vec3,
}

/// The state of a simulation at a step: particles in id order and DEM histories.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulationState {
    /// The step.
    pub step: u64,
    /// Species count of the particle storage.
    pub species_count: u16,
    /// Particles, by stable id.
    pub particles: Vec<ParticleState>,
    /// Grain-grain contacts.
    pub contacts: Vec<HistoryEntry<ContactHistory>>,
    /// Grain-wall contacts.
    pub wall_contacts: Vec<HistoryEntry<ContactHistory>>,
}

impl SimulationState {
    /// Captures `sim`.
    pub fn capture(sim: &Simulation) -> Self {
        let p = sim.particles();
        let particles = (0..p.len() as u32)
            .filter_map(|id| p.index_of(id))
            .map(|i| {
                let inv_inertia = p.inverse_inertias().get(i).copied().unwrap_or(0.0);
                ParticleState {
                    species: p.species()[i].0,
                    position: p.positions()[i],
                    velocity: p.velocities()[i],
                    mass: p.masses()[i],
                    radius: p.radii()[i],
                    inertia: if inv_inertia > 0.0 { 1.0 / inv_inertia } else { 0.0 },
                    fixed: p.is_fixed(i),
                    angular_velocity: p.angular_velocities().get(i).copied().unwrap_or(Vec3::ZERO),
                }
            })
            .collect();
        let contacts = sim.field::<PairField<DemKernel>>().map(|f| f.history().1).unwrap_or_default();
        let wall_contacts = sim.field::<PlaneWalls<DemKernel>>().map(|f| f.history().1).unwrap_or_default();
        Self { step: sim.step(), species_count: p.species_count(), particles, contacts, wall_contacts }
    }

    /// The particles, pushed in id order (so ids are those captured).
    pub fn particles(&self) -> Result<Particles> {
        let mut p = Particles::new(self.species_count)?;
        for s in &self.particles {
            let init = ParticleInit::new(Species(s.species), s.position)
                .velocity(s.velocity)
                .mass(s.mass)
                .radius(s.radius)
                .inertia(s.inertia)
                .angular_velocity(s.angular_velocity);
            p.push(if s.fixed { init.fixed() } else { init })?;
        }
        Ok(p)
    }

    /// Restores the DEM histories into `sim` (built from [`SimulationState::particles`] with
    /// `start_step(self.step)`).
    pub fn restore_histories(&self, sim: &mut Simulation) {
        // A field on the inner steps of r-RESPA counts them: its step is not the run's.
        let step = sim.field_step::<PairField<DemKernel>>();
        if let (Some(f), Some(step)) = (sim.field_mut::<PairField<DemKernel>>(), step) {
            f.restore_history(step, &self.contacts);
        }
        let step = sim.field_step::<PlaneWalls<DemKernel>>();
        if let (Some(f), Some(step)) = (sim.field_mut::<PlaneWalls<DemKernel>>(), step) {
            f.restore_history(step, &self.wall_contacts);
        }
    }
}

/// FNV-1a 64 of `bytes`.
fn checksum(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}

/// Encodes `payload` with magic, version and checksum.
pub fn encode<T: Serialize>(payload: &T) -> Result<Vec<u8>> {
    let body = postcard::to_stdvec(payload)
        .map_err(|e| SedimentationError::Checkpoint { path: "(memory)".into(), problem: e.to_string() })?;
    let mut out = Vec::with_capacity(body.len() + 20);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&checksum(&body).to_le_bytes());
    out.extend_from_slice(&body);
    Ok(out)
}

/// Decodes bytes written by [`encode`]; `path` names them in errors.
pub fn decode<T: for<'de> Deserialize<'de>>(bytes: &[u8], path: &str) -> Result<T> {
    let fail = |problem: String| SedimentationError::Checkpoint { path: path.into(), problem };
    if bytes.len() < 20 || &bytes[..8] != MAGIC {
        return Err(fail("not a dpdem checkpoint (magic bytes missing)".into()));
    }
    let version = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
    if version != VERSION {
        return Err(fail(format!("format version {version}, this build reads version {VERSION}")));
    }
    let mut sum = [0u8; 8];
    sum.copy_from_slice(&bytes[12..20]);
    if u64::from_le_bytes(sum) != checksum(&bytes[20..]) {
        return Err(fail("checksum mismatch: the file is damaged or truncated".into()));
    }
    postcard::from_bytes(&bytes[20..]).map_err(|e| fail(format!("cannot decode: {e}")))
}

/// Writes `bytes` to `path` through a temporary file and a rename.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).map_err(|e| SedimentationError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| SedimentationError::io(path, e))
}

/// Reads and decodes the checkpoint at `path`.
pub fn read<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T> {
    let bytes = std::fs::read(path).map_err(|e| SedimentationError::io(path, e))?;
    decode(&bytes, &path.display().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn foreign_old_and_damaged_files_are_refused() {
        let bytes = encode(&(1u64, vec![2.5f64, -1.0])).unwrap();
        let back: (u64, Vec<f64>) = decode(&bytes, "t").unwrap();
        assert_eq!(back, (1, vec![2.5, -1.0]));
        let message = |b: &[u8]| decode::<(u64, Vec<f64>)>(b, "t").unwrap_err().to_string();
        assert!(message(b"PK\x03\x04 a zip file, not ours").contains("magic"));
        let mut old = bytes.clone();
        old[8] = 0;
        assert!(message(&old).contains("version 0"));
        let mut flipped = bytes.clone();
        *flipped.last_mut().unwrap() ^= 0x40;
        assert!(message(&flipped).contains("checksum"));
        assert!(message(&bytes[..bytes.len() - 3]).contains("checksum"));
    }

    #[test]
    fn a_captured_state_keeps_fixed_grains_fixed() {
        let mut p = Particles::new(1).unwrap();
        let grain = |z: f64| ParticleInit::new(Species(0), Vec3::new(5.0, 5.0, z)).radius(1.0).mass(4.0);
        p.push(grain(2.0).fixed()).unwrap();
        p.push(grain(6.0).velocity(Vec3::new(0.0, 0.0, -1.0))).unwrap();
        let domain = dpd_core::Domain::periodic_cube(10.0).unwrap();
        let gravity = dpd_core::Gravity::new(-Vec3::Z, dpd_core::SpeciesSet::ALL).unwrap();
        let mut sim = Simulation::builder(p, domain).time_step(0.01).seed(1).force(gravity).build().unwrap();
        sim.run(10).unwrap();
        let state: SimulationState = decode(&encode(&SimulationState::capture(&sim)).unwrap(), "t").unwrap();
        let back = state.particles().unwrap();
        let (fixed, mobile) = (back.index_of(0).unwrap(), back.index_of(1).unwrap());
        assert!(back.is_fixed(fixed) && !back.is_fixed(mobile));
        assert_eq!(back.positions()[fixed], Vec3::new(5.0, 5.0, 2.0));
        assert_eq!(back.velocities()[mobile], sim.particles().velocities()[sim.particles().index_of(1).unwrap()]);
    }
}

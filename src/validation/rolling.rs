//! A sphere on a floor under gravity: sliding into rolling, and rolling or sliding down an
//! incline (gravity tilted), against the exact rigid-body results (PHYSICS §2.1).

use dem_contact::spring_dashpot::{collision_time, normal_damping, sphere_mass};
use dem_contact::{ContactLaw, DemKernel};
use dpd_core::error::{require_non_negative, require_positive};
use dpd_core::{Boundary, Domain, Gravity, ParticleInit, Particles, Plane, PlaneWalls, Species, SpeciesSet, Vec3};
use integrator::Simulation;

use super::collision::{DENSITY, RADIUS, STIFFNESS};
use super::ExperimentError;

/// A sphere resting on a floor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereOnFloor {
    /// Coulomb friction coefficient μ.
    pub friction: f64,
    /// Gravitational acceleration g.
    pub gravity: f64,
    /// Restitution e_n of the sphere-floor contact (sets C_n, and C_t = C_n / 2).
    pub restitution: f64,
    /// Δt = t_c / this, t_c of the sphere-floor contact.
    pub steps_per_contact: f64,
}

impl SphereOnFloor {
    /// μ = `friction`, g = 1, e_n = 0.5, Δt = t_c / 50.
    ///
    /// The rigid-body results hold when the contact time is much shorter than the slide: here
    /// t_c ≈ 0.1 against 2v₀/(7μg) ≥ 0.48 for μ ≤ 0.6 and v₀ = 1. With g = 9.81 the slide is
    /// as short as t_c and the tangential spring-dashpot's own relaxation (C_t/k_t ≈ t_c/4)
    /// visibly delays the stick.
    pub fn new(friction: f64) -> Self {
        Self { friction, gravity: 1.0, restitution: 0.5, steps_per_contact: 50.0 }
    }

    fn mass(&self) -> dpd_core::Result<f64> {
        sphere_mass(RADIUS, DENSITY)
    }

    /// t_c of the sphere-floor contact (m_eff = m).
    pub fn contact_time(&self) -> dpd_core::Result<f64> {
        let m = self.mass()?;
        collision_time(STIFFNESS, normal_damping(self.restitution, m, STIFFNESS)?, m)
    }

    /// A simulation of the sphere starting at `velocity` at its equilibrium overlap under
    /// `gravity` (a vector; its component along −z presses on the floor).
    fn simulation(&self, gravity: Vec3, velocity: Vec3) -> Result<Simulation, ExperimentError> {
        require_non_negative("friction", self.friction)?;
        require_positive("gravity", self.gravity)?;
        let m = self.mass()?;
        let law = ContactLaw::new(STIFFNESS, self.restitution, self.friction)?;
        let kernel = DemKernel::new(2)?
            .with_grains(Species(0), DENSITY, RADIUS, RADIUS)?
            .with_wall(Species(1))?
            .with_law_for_all(law)?
            .with_min_steps_per_contact(self.steps_per_contact.min(50.0))?;
        let resting = RADIUS - m * (-gravity.z) / STIFFNESS;
        let mut particles = Particles::new(1)?;
        particles.push(
            ParticleInit::new(Species(0), Vec3::new(10.0, 50.0, resting)).radius(RADIUS).mass(m).velocity(velocity),
        )?;
        let domain = Domain::new(Vec3::ZERO, Vec3::new(1.0e6, 100.0, 100.0), [Boundary::Closed; 3])?;
        let dt = self.contact_time()? / require_positive("steps per contact", self.steps_per_contact)?;
        Ok(Simulation::builder(particles, domain)
            .time_step(dt)
            .seed(0)
            .force(PlaneWalls::new(kernel, Species(1), vec![Plane::floor(0.0)?])?)
            .force(Gravity::new(gravity, SpeciesSet::of(&[Species(0)]))?)
            .build()?)
    }
}

/// Velocity of the sphere's lowest point along x: v_x − l ω_y with lever l = R − δ/2.
fn slip(sim: &Simulation) -> f64 {
    let p = sim.particles();
    let lever = RADIUS - 0.5 * (RADIUS - p.positions()[0].z);
    p.velocities()[0].x - lever * p.angular_velocities()[0].y
}

/// What sliding into rolling gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollingOutcome {
    /// Launch speed v₀ (sliding, no spin).
    pub v0: f64,
    /// Speed once rolling and settled.
    pub v_final: f64,
    /// v_final / v₀ (theory 5/7).
    pub ratio: f64,
    /// Time until the contact point stops slipping (slip velocity zero, interpolated).
    pub slide_time: f64,
    /// 2 v₀ / (7 μ g).
    pub slide_time_theory: f64,
    /// Fraction of the kinetic energy (translation + rotation) lost (theory 2/7).
    pub energy_loss: f64,
}

/// Launches the sphere sliding at `v0` without spin and follows it until it rolls.
pub fn slide(setup: &SphereOnFloor, v0: f64) -> Result<RollingOutcome, ExperimentError> {
    require_positive("v0", v0)?;
    require_positive("friction", setup.friction)?;
    let mut sim = setup.simulation(-setup.gravity * Vec3::Z, v0 * Vec3::X)?;
    let theory = 2.0 * v0 / (7.0 * setup.friction * setup.gravity);
    let energy0 = sim.particles().kinetic_energy();
    let dt = sim.scheme().dt();
    let settle = 100.0 * setup.contact_time()?;
    let steps = ((2.0 * theory + settle) / dt).ceil() as u64;
    let mut slide_time = None;
    let mut before = slip(&sim);
    for _ in 0..steps {
        sim.advance()?;
        let now = slip(&sim);
        if slide_time.is_none() && now <= 0.0 {
            slide_time = Some(sim.time() - dt * now / (now - before));
        }
        before = now;
    }
    let slide_time = slide_time.ok_or(ExperimentError::Unfinished { what: "slide", steps })?;
    let p = sim.particles();
    let v_final = p.velocities()[0].x;
    let energy = p.kinetic_energy() + p.rotational_energy();
    Ok(RollingOutcome {
        v0,
        v_final,
        ratio: v_final / v0,
        slide_time,
        slide_time_theory: theory,
        energy_loss: (energy0 - energy) / energy0,
    })
}

/// What the incline gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InclineOutcome {
    /// Whether theory says it rolls without slipping (tan θ ≤ 7μ/2).
    pub rolls_theory: bool,
    /// Measured acceleration down the slope (over the second half of the run).
    pub acceleration: f64,
    /// 5/7 g sin θ when rolling, g (sin θ − μ cos θ) when sliding.
    pub acceleration_theory: f64,
    /// Slip velocity over sphere velocity at the end (≈ 0 when rolling).
    pub slip_fraction: f64,
}

/// Releases the sphere at rest on a slope of `angle` radians (gravity tilted by `angle`) for
/// `contact_times` collision times.
pub fn incline(setup: &SphereOnFloor, angle: f64, contact_times: f64) -> Result<InclineOutcome, ExperimentError> {
    if !(angle > 0.0 && angle < std::f64::consts::FRAC_PI_2) {
        return Err(
            dpd_core::CoreError::OutOfRange { field: "incline angle", value: angle, allowed: "in (0, π/2)" }.into()
        );
    }
    let g = setup.gravity;
    let (sin, cos) = angle.sin_cos();
    let mut sim = setup.simulation(Vec3::new(g * sin, 0.0, -g * cos), Vec3::ZERO)?;
    let steps = (require_positive("contact times", contact_times)? * setup.steps_per_contact).ceil() as u64;
    sim.run(steps / 2)?;
    let (t0, v0) = (sim.time(), sim.particles().velocities()[0].x);
    sim.run(steps - steps / 2)?;
    let (t1, v1) = (sim.time(), sim.particles().velocities()[0].x);
    let rolls_theory = angle.tan() <= 3.5 * setup.friction;
    Ok(InclineOutcome {
        rolls_theory,
        acceleration: (v1 - v0) / (t1 - t0),
        acceleration_theory: if rolls_theory { 5.0 / 7.0 * g * sin } else { g * (sin - setup.friction * cos) },
        slip_fraction: slip(&sim) / v1,
    })
}

//! The modified velocity-Verlet scheme of Groot & Warren (J. Chem. Phys. 107, 4423, 1997).

use dpd_core::error::{require_positive, CoreError, Result};

/// One step of length Δt:
///
/// ```text
/// r  <- r + Δt v + ½ Δt² f/m
/// ṽ  <- v + λ Δt f/m            (predicted velocity the new forces are evaluated with)
/// f  <- f(r, ṽ)
/// v  <- v + ½ Δt (f_old + f)/m
/// ```
///
/// λ = 0.5 is plain velocity-Verlet (LAMMPS `fix nve` with `pair dpd`); λ = 0.65 is Groot &
/// Warren's choice, which keeps k_BT close to its target at larger Δt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityVerlet {
    dt: f64,
    lambda: f64,
}

impl VelocityVerlet {
    /// A scheme with time step `dt` (> 0) and `lambda` in [0, 1].
    pub fn new(dt: f64, lambda: f64) -> Result<Self> {
        require_positive("dt", dt)?;
        if !(0.0..=1.0).contains(&lambda) {
            return Err(CoreError::OutOfRange { field: "lambda", value: lambda, allowed: "in [0, 1]" });
        }
        Ok(Self { dt, lambda })
    }

    /// The time step.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// λ.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// Whether the predicted velocity differs from the half-kicked one (λ ≠ ½).
    pub(crate) fn needs_prediction(&self) -> bool {
        self.lambda != 0.5
    }
}

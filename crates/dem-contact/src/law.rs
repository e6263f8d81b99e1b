//! The parameters of one species pair's contact law.

use dpd_core::error::{require_non_negative, require_positive, Result};

use crate::spring_dashpot::damping_ratio;

/// How the normal dashpot is set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NormalDamping {
    /// From a restitution coefficient e_n in (0, 1]: C_n = 2ζ√(m_eff k_n) with each contact's
    /// own effective mass (corrected seed Eq. 15), so every pair rebounds with e_n.
    Restitution(f64),
    /// A fixed C_n ≥ 0 (force per velocity) for every contact.
    Coefficient(f64),
    /// C_n = γ_n m_eff with a rate γ_n ≥ 0 (per time): LAMMPS `gran/hooke` and
    /// `gran/hooke/history`'s `gamma_n`.
    MassProportional(f64),
}

/// The linear spring-dashpot law of one species pair (seed Eqs. 12-17).
///
/// Normal force (k_n δ − C_n v_n) n, tangential trial force −k_t ξ − C_t v_t truncated at
/// μ |F_n|. Defaults follow the seed and LAMMPS `gran/hooke/history`: k_t = 2/7 k_n and
/// C_t = C_n / 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLaw {
    pub(crate) normal_stiffness: f64,
    pub(crate) normal_damping: NormalDamping,
    /// ζ when damping is set by restitution.
    pub(crate) damping_ratio: f64,
    pub(crate) friction: f64,
    pub(crate) tangential_stiffness: f64,
    /// Some(C_t) if set explicitly; None = half of each contact's C_n.
    pub(crate) tangential_damping: Option<f64>,
}

impl ContactLaw {
    /// A law with stiffness k_n > 0, restitution e_n in (0, 1] and friction coefficient μ ≥ 0.
    ///
    /// ```
    /// use dem_contact::ContactLaw;
    /// let law = ContactLaw::new(1.0e5, 0.5, 0.3).unwrap();
    /// assert!((law.tangential_stiffness() - 2.0 / 7.0 * 1.0e5).abs() < 1e-9); // k_t = 2/7 k_n
    /// assert!(ContactLaw::new(1.0e5, 1.5, 0.3).is_err()); // e_n outside (0, 1]
    /// ```
    pub fn new(normal_stiffness: f64, restitution: f64, friction: f64) -> Result<Self> {
        let zeta = damping_ratio(restitution)?;
        Self::build(normal_stiffness, NormalDamping::Restitution(restitution), zeta, friction)
    }

    /// A law with a fixed normal damping C_n ≥ 0 instead of a restitution.
    pub fn with_damping_coefficient(normal_stiffness: f64, normal_damping: f64, friction: f64) -> Result<Self> {
        require_non_negative("normal damping C_n", normal_damping)?;
        Self::build(normal_stiffness, NormalDamping::Coefficient(normal_damping), 0.0, friction)
    }

    /// A law with normal damping C_n = γ_n m_eff of each contact (rate `damping_rate` = γ_n ≥ 0,
    /// per time), as LAMMPS `gran/hooke/history`: `pair_style gran/hooke/history k_n NULL γ_n
    /// NULL μ 1` is `ContactLaw::with_damping_rate(k_n, γ_n, μ)` (k_t = 2/7 k_n, C_t = C_n / 2);
    /// its damping flag 0 (no tangential damping) adds `.with_tangential_damping(0.0)`.
    ///
    /// ```
    /// use dem_contact::ContactLaw;
    /// let law = ContactLaw::with_damping_rate(2.0e5, 50.0, 0.5).unwrap();
    /// assert_eq!(law.normal_damping_for(0.25), 12.5); // γ_n m_eff
    /// ```
    pub fn with_damping_rate(normal_stiffness: f64, damping_rate: f64, friction: f64) -> Result<Self> {
        require_non_negative("normal damping rate gamma_n", damping_rate)?;
        Self::build(normal_stiffness, NormalDamping::MassProportional(damping_rate), 0.0, friction)
    }

    fn build(normal_stiffness: f64, normal_damping: NormalDamping, damping_ratio: f64, friction: f64) -> Result<Self> {
        require_positive("normal stiffness k_n", normal_stiffness)?;
        require_non_negative("friction coefficient mu", friction)?;
        Ok(Self {
            normal_stiffness,
            normal_damping,
            damping_ratio,
            friction,
            tangential_stiffness: 2.0 / 7.0 * normal_stiffness,
            tangential_damping: None,
        })
    }

    /// Sets k_t > 0 (default 2/7 k_n).
    pub fn with_tangential_stiffness(mut self, k_t: f64) -> Result<Self> {
        self.tangential_stiffness = require_positive("tangential stiffness k_t", k_t)?;
        Ok(self)
    }

    /// Sets a fixed C_t ≥ 0 (default C_n / 2 of each contact).
    pub fn with_tangential_damping(mut self, c_t: f64) -> Result<Self> {
        self.tangential_damping = Some(require_non_negative("tangential damping C_t", c_t)?);
        Ok(self)
    }

    /// k_n.
    pub fn normal_stiffness(&self) -> f64 {
        self.normal_stiffness
    }

    /// How C_n is set.
    pub fn normal_damping(&self) -> NormalDamping {
        self.normal_damping
    }

    /// μ.
    pub fn friction(&self) -> f64 {
        self.friction
    }

    /// k_t.
    pub fn tangential_stiffness(&self) -> f64 {
        self.tangential_stiffness
    }

    /// C_n of a contact with effective mass `effective_mass`.
    #[inline(always)]
    pub fn normal_damping_for(&self, effective_mass: f64) -> f64 {
        match self.normal_damping {
            NormalDamping::Restitution(_) => 2.0 * self.damping_ratio * (effective_mass * self.normal_stiffness).sqrt(),
            NormalDamping::Coefficient(c) => c,
            NormalDamping::MassProportional(rate) => rate * effective_mass,
        }
    }

    /// C_t of a contact whose normal damping is `normal_damping`.
    #[inline(always)]
    pub fn tangential_damping_for(&self, normal_damping: f64) -> f64 {
        self.tangential_damping.unwrap_or(0.5 * normal_damping)
    }
}

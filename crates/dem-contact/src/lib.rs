//! # dem-contact
//!
//! The solid grains' contact mechanics of dpdem (seed §2.2, Eqs. 11-18, with the corrections of
//! `docs/physics.md`). This crate is reserved and holds no code yet; it will hold:
//!
//! * a linear spring-dashpot contact law as a `dpd_core::PairKernel`: normal k_n δ n - C_n v_n,
//!   tangential -k_t ξ - C_t v_t with the accumulated displacement ξ kept per contact, Coulomb
//!   truncation |F_t| <= μ|F_n|, and torques from each sphere's own lever arm;
//! * C_n from the restitution coefficient (corrected Eq. 15), the collision time (corrected
//!   Eq. 18) and the stable time step t_c / 50;
//! * contact history keyed by stable ids, surviving list rebuilds, re-sorting and restarts;
//! * plane walls for grains using the same contact law.

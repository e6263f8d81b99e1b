//! # dem-contact
//!
//! The solid grains' contact mechanics of dpdem (seed §2.2, Eqs. 11-18, with the corrections of
//! `docs/physics.md`). Present so far:
//!
//! * [`spring_dashpot`]: the linear spring-dashpot's parameters from physical choices: the normal
//!   damping C_n from a restitution coefficient (corrected Eq. 15) with the pair's effective mass,
//!   the collision time (corrected Eq. 18), the restitution a force clamped at zero really gives,
//!   and the stable time step t_c / 50 for a set of grains.
//!
//! Still to come (the DEM issue): the contact law as a `dpd_core::PairKernel` with tangential
//! history ξ kept per contact, Coulomb truncation and torques; contact history keyed by stable
//! ids; plane walls using the same law.

pub mod spring_dashpot;

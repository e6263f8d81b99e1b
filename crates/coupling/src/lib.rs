//! # coupling
//!
//! The solid-liquid coupling of dpdem: the reduced rough-sphere model of Yang & Yin (Phys.
//! Rev. E 90, 033311, 2014) used by the seed paper (§2.3.1, Eqs. 19-21). This crate is reserved
//! and holds no code yet; it will hold:
//!
//! * the solid-fluid DPD force with a per-solid cutoff r_cut = 1.249 r_S + 0.369 and a strong
//!   repulsion a_SL >= a_min from the fitted Eqs. 19 and 21 (reconstructed in `docs/physics.md`);
//! * walls that keep the fluid in a closed column;
//! * gravity with the net buoyant weight on solids, and body forces for Poiseuille flow.

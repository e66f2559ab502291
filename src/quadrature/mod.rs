//! Quadrature rules, one per file.
//!
//! * [`gauss_legendre`]: the n-point Gauss–Legendre rule on [−1, 1] and its composite form
//!   on [a, b] (equal panels).
//! * [`adaptive`]: adaptive bisection with the 16-point Gauss–Legendre rule, for a pair of
//!   integrands (the ray-optics efficiencies).
//! * [`tanh_sinh`]: the double-exponential rule on [0, π/2], for end-point singularities.
//! * [`gauss_kronrod`]: the 7–15 Gauss–Kronrod pair, the error-estimating rule of the χ²
//!   test's adaptive cubature.
//! * [`trapezoid`]: the trapezoid rule (a cell of it, and the weights on a uniform grid), for
//!   integrals of sampled or piecewise-linear functions.

pub mod adaptive;
pub mod gauss_kronrod;
pub mod gauss_legendre;
pub mod tanh_sinh;
pub mod trapezoid;

pub use gauss_legendre::gauss_legendre;

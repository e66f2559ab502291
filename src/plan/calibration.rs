//! The calibration run and the cost model: every admitted candidate is run once on a few
//! wavelengths through the model study ([`ModelStudy`]), which measures its time and its
//! errors against the converged Mie reference; the full cost is predicted from that time.

use crate::error::Result;
use crate::speed_accuracy::models::{ModelStudy, ModelStudyResult, Setting};

use super::candidates::Candidate;
use super::scene::SceneSpec;

/// The wavelengths of the chosen table and of the reference: 380–780 nm every 20 nm, the
/// model study's (its docs explain why 20 nm).
pub const FULL_WAVELENGTHS: (f64, f64, f64) = (380.0, 780.0, 20.0);
/// The angular step of the full evaluation, degrees (the study's; fine enough for the
/// reference after the sun's disc, see the study's docs).
pub const FULL_STEP_DEG: f64 = 0.01;

/// How the planner measures: the wavelengths, angular step and reference radii of the
/// calibration run.
/// [`Calibration::for_scene`] is the default.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Calibration {
    /// Wavelengths of the calibration run, nm.
    pub wavelengths_nm: Vec<f64>,
    /// Angular step, degrees.
    pub step_deg: f64,
    /// Radii of the calibration's Mie reference.
    pub reference_radii: usize,
}

impl Calibration {
    /// A coarse calibration for tests: 3 wavelengths, 0.02°, a 32-radius reference.
    pub fn quick() -> Self {
        Self {
            wavelengths_nm: vec![450.0, 550.0, 650.0],
            step_deg: 0.02,
            reference_radii: 32,
        }
    }

    /// The full job's wavelengths.
    pub fn full_wavelengths() -> Vec<f64> {
        let (a, b, s) = FULL_WAVELENGTHS;
        let n = ((b - a) / s).round() as usize;
        (0..=n).map(|i| a + s * i as f64).collect()
    }

    /// The study of `scene` with these settings and `points`.
    pub(super) fn study(&self, scene: &SceneSpec, points: &[Candidate]) -> ModelStudy {
        let (lo, hi) = scene.scene.window_deg();
        ModelStudy {
            median_radius_um: scene.radius_um,
            rel_spread: scene.rel_spread,
            wavelengths_nm: self.wavelengths_nm.clone(),
            eval_deg: (lo - 1.0, hi + 1.0),
            step_deg: self.step_deg,
            phase_window_deg: (lo, hi),
            colour_window_deg: (lo, hi),
            reference_radii: self.reference_radii,
            check_reference: false,
            points: points
                .iter()
                .map(|c| Setting::Analytic {
                    family: c.model,
                    radii: c.radii,
                    orders: c.orders,
                })
                .collect(),
            ..ModelStudy::default()
        }
    }

    /// The factor from this calibration's time to the full job's: the cost of every model
    /// is proportional to the wavelengths and the angles it is evaluated at (the model
    /// study's docs: every wavelength costs about the same).
    pub fn cost_factor(&self, scene: &SceneSpec) -> f64 {
        let (lo, hi) = scene.scene.window_deg();
        let span = hi - lo + 2.0;
        let full_angles = span / FULL_STEP_DEG + 1.0;
        let cal_angles = span / self.step_deg + 1.0;
        (Self::full_wavelengths().len() as f64 / self.wavelengths_nm.len() as f64)
            * (full_angles / cal_angles)
    }

    /// Runs the calibration: the reference and each candidate, timed and scored.
    pub(super) fn run(
        &self,
        scene: &SceneSpec,
        points: &[Candidate],
        progress: &dyn Fn(&str),
    ) -> Result<ModelStudyResult> {
        self.study(scene, points).run(progress)
    }
}

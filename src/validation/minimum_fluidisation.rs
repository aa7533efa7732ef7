//! The minimum fluidisation velocity from a velocity sweep: the pressure drop of the bed at each
//! step of the inflow, stepped up and then down, and `U_mf` read off the curve by the usual
//! construction, against the paper's measured value and the Ergun and Wen–Yu estimates.
//!
//! **The curve.** Each run of the sweep holds one inflow velocity `U`; its point is the time mean
//! of `Δp − ρ_f g H` from `from` to its end (the log's `pressure_drop_Pa` less the gas column).
//! The runs are listed in the order they were made: the up branch runs to the highest `U`, the
//! down branch from it.
//!
//! **The construction.** On each branch the packed-bed points (`Δp < 0.85 W`, `W` the buoyant
//! weight per area `N (ρ_p − ρ_f) V g / A`, at velocities below the branch's lowest fluidised
//! one, `Δp ≥ 0.9 W`) are fitted by least squares with Ergun's form
//! `Δp = a U + b U²` (through the origin; `Δp = a U` with one point); the plateau is the mean of
//! the fluidised points (`Δp ≥ 0.9 W`), or `W` without any; `U_mf` is where the fit reaches the
//! plateau. The down branch is the one reported (the bed packs reproducibly as the flow falls);
//! the up branch's value beside it shows any hysteresis.
//!
//! **Estimates.** With `d_v` the volume-equivalent diameter, `φ` Wadell's sphericity and
//! `Ar = ρ_f (ρ_p − ρ_f) g d_v³ / μ²`:
//! - Wen & Yu (1966): `Re_mf = √(33.7² + 0.0408 Ar) − 33.7`, `U_mf = Re_mf μ / (ρ_f d_v)`;
//! - Ergun (1952) at the bed's packed voidage `ε` (from the first run's bed: `1 − N V / (A h)`,
//!   `h` the 99th percentile of the centre heights plus a rod's half width):
//!   `1.75 Re² / (φ ε³) + 150 (1 − ε) Re / (φ² ε³) = Ar`, `U_mf = Re μ / (ρ_f d_v)`.

use super::finished_run::FinishedRun;
use super::outcome::CheckOutcome;
use crate::analysis::time_series::bed_height;
use crate::output::plot::{Curve, LineFamily};
use crate::output::sample::Sample;
use anyhow::{Result, bail};
use serde::Deserialize;

/// `MinimumFluidisation((runs: [...], from: 0.3, reference: 1.7, tolerance: 0.2, source: "..."))`
/// in a case's `checks`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MinimumFluidisation {
    /// The runs of the sweep, in the order they were made.
    pub runs: Vec<String>,
    /// Start of each run's averaging window (s, from the run's own start).
    pub from: f64,
    /// The reference `U_mf` (m/s).
    pub reference: f64,
    /// Largest relative difference of the measured `U_mf` from the reference.
    pub tolerance: f64,
    /// Where the reference comes from.
    pub source: String,
}

/// `U_mf` of one branch by the construction of the module doc: the fit of the packed points
/// `(U, Δp)` reaching the plateau, or `None` without a packed point.
pub fn construction(points: &[(f64, f64)], weight: f64) -> Option<f64> {
    let fluidised: Vec<f64> = points.iter().filter(|p| p.1 >= 0.9 * weight).map(|p| p.1).collect();
    // The packed branch lies below the lowest velocity at which the bed is fluidised: a
    // fluidised point whose short mean happens to fall below 85 % of the weight is not packed.
    let onset = points
        .iter()
        .filter(|p| p.1 >= 0.9 * weight)
        .map(|p| p.0)
        .fold(f64::INFINITY, f64::min);
    let packed: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| p.0 > 0.0 && p.0 < onset && p.1 < 0.85 * weight)
        .collect();
    let plateau = if fluidised.is_empty() {
        weight
    } else {
        fluidised.iter().sum::<f64>() / fluidised.len() as f64
    };
    let (a, b) = match packed.len() {
        0 => return None,
        1 => (packed[0].1 / packed[0].0, 0.0),
        _ => {
            // Normal equations of Δp = a U + b U².
            let s = |k: i32| packed.iter().map(|p| p.0.powi(k)).sum::<f64>();
            let t = |k: i32| packed.iter().map(|p| p.1 * p.0.powi(k)).sum::<f64>();
            let (s2, s3, s4, t1, t2) = (s(2), s(3), s(4), t(1), t(2));
            let det = s2 * s4 - s3 * s3;
            if det.abs() <= 1e-12 * s2 * s4 {
                (t1 / s2, 0.0)
            } else {
                ((t1 * s4 - t2 * s3) / det, (s2 * t2 - s3 * t1) / det)
            }
        }
    };
    if b.abs() < 1e-12 * a.abs() {
        return (a > 0.0).then(|| plateau / a);
    }
    let discriminant = a * a + 4.0 * b * plateau;
    if discriminant < 0.0 {
        return None;
    }
    let root = (-a + discriminant.sqrt()) / (2.0 * b);
    (root > 0.0).then_some(root)
}

/// The Archimedes number `Ar = ρ_f (ρ_p − ρ_f) g d³ / μ²`.
fn archimedes(d: f64, rho_p: f64, rho_f: f64, mu: f64, g: f64) -> f64 {
    rho_f * (rho_p - rho_f) * g * d.powi(3) / (mu * mu)
}

/// Wen & Yu's `U_mf` (m/s) for particles of volume-equivalent diameter `d` (m) and density
/// `rho_p`, in gas of density `rho_f` and viscosity `mu`, under gravity `g`.
pub fn wen_yu(d: f64, rho_p: f64, rho_f: f64, mu: f64, g: f64) -> f64 {
    let ar = archimedes(d, rho_p, rho_f, mu, g);
    let re = (33.7f64.powi(2) + 0.0408 * ar).sqrt() - 33.7;
    re * mu / (rho_f * d)
}

/// Ergun's `U_mf` (m/s) at voidage `voidage` and sphericity `phi`, the positive root of
/// `1.75 Re² / (φ ε³) + 150 (1 − ε) Re / (φ² ε³) = Ar`.
pub fn ergun(d: f64, phi: f64, voidage: f64, rho_p: f64, rho_f: f64, mu: f64, g: f64) -> f64 {
    let ar = archimedes(d, rho_p, rho_f, mu, g);
    let e3 = voidage.powi(3);
    let (qa, qb) = (1.75 / (phi * e3), 150.0 * (1.0 - voidage) / (phi * phi * e3));
    let re = (-qb + (qb * qb + 4.0 * qa * ar).sqrt()) / (2.0 * qa);
    re * mu / (rho_f * d)
}

impl MinimumFluidisation {
    /// The sweep's curve and `U_mf` against the reference, with the estimates beside it.
    pub fn evaluate(&self, runs: &[&FinishedRun]) -> Result<CheckOutcome> {
        let Some(first) = runs.first() else {
            bail!("a sweep needs runs");
        };
        let Some(gas) = first.plan.gas.as_ref() else {
            bail!("run {} has no gas", first.name);
        };
        let scenario = &first.plan.scenario;
        let (g, size) = (scenario.gravity.length(), scenario.domain.size);
        let (rho_p, rho_f, mu) = (scenario.particles.density, gas.settings.density, gas.settings.viscosity);
        let shape = first.plan.shape;
        let mut state = first.final_state()?;
        let n = state.particle_count() as f64;
        let weight = first.buoyant_weight_per_area(state.particle_count())?;
        let height = bed_height(&Sample::of(&mut state, None)).unwrap_or(0.0) + shape.radius;
        let voidage = 1.0 - n * shape.volume() / (size.x * size.y * height);
        let mut points = Vec::with_capacity(runs.len());
        for run in runs {
            let Some(gas) = run.plan.gas.as_ref() else {
                bail!("run {} has no gas", run.name);
            };
            let window: Vec<f64> = run
                .bed_pressure_drop()?
                .into_iter()
                .filter(|p| p.0 >= self.from)
                .map(|p| p.1)
                .collect();
            if window.is_empty() {
                bail!("run {} has no log rows after t = {} s: run it longer", run.name, self.from);
            }
            points.push((gas.settings.inflow_velocity, window.iter().sum::<f64>() / window.len() as f64));
        }
        let top = points
            .iter()
            .enumerate()
            .fold(0, |best, (k, p)| if p.0 > points[best].0 { k } else { best });
        let (up, down) = (&points[..=top], &points[top..]);
        let (u_up, u_down) = (construction(up, weight), construction(down, weight));
        let Some(measured) = u_down.or(u_up) else {
            bail!("no packed-bed point (Δp < 85 % of the weight, {weight:.1} Pa) on either branch: add lower velocities");
        };
        let d = shape.volume_equivalent_diameter();
        let (wen_yu, ergun) = (
            wen_yu(d, rho_p, rho_f, mu, g),
            ergun(d, shape.sphericity(), voidage, rho_p, rho_f, mu, g),
        );
        let difference = (measured - self.reference) / self.reference;
        let branch = |points: &[(f64, f64)], label: &str| Curve {
            label: label.into(),
            points: points.to_vec(),
        };
        let u_max = points.iter().map(|p| p.0).fold(0.0, f64::max);
        let figure = LineFamily {
            title: "Pressure drop against the inflow velocity".into(),
            subtitle: format!(
                "U_mf {measured:.3} m/s (down branch); paper {} m/s; Ergun {ergun:.2}, Wen–Yu {wen_yu:.2} m/s",
                self.reference
            ),
            x_label: "U (m/s)".into(),
            y_label: "Δp − ρ_f g H (Pa)".into(),
            x_range: (0.0, 1.05 * u_max),
            y_range: None,
            curves: vec![
                branch(up, "velocity stepped up"),
                branch(down, "velocity stepped down"),
                Curve {
                    label: "N (ρ_p − ρ_f) V g / A".into(),
                    points: vec![(0.0, weight), (1.05 * u_max, weight)],
                },
                Curve {
                    label: "U_mf".into(),
                    points: vec![(measured, 0.0), (measured, weight)],
                },
            ],
        };
        let show = |u: Option<f64>| u.map_or("none (no packed point)".to_string(), |u| format!("{u:.3} m/s"));
        Ok(CheckOutcome {
            quantity: "minimum fluidisation velocity U_mf".into(),
            run: format!("{} … {}", runs[0].name, runs[runs.len() - 1].name),
            measured: format!("{measured:.3} m/s"),
            reference: format!("{} m/s", self.reference),
            tolerance: format!("{:.0} %", 100.0 * self.tolerance),
            pass: difference.abs() <= self.tolerance,
            source: self.source.clone(),
            notes: vec![
                format!(
                    "up branch {}, down branch {} (hysteresis: their difference)",
                    show(u_up),
                    show(u_down)
                ),
                format!(
                    "Ergun {ergun:.3} m/s at the packed voidage {voidage:.3} and sphericity {:.3}; Wen–Yu {wen_yu:.3} m/s (d_v = {:.2} mm)",
                    shape.sphericity(),
                    1e3 * d
                ),
                format!(
                    "points (U m/s, Δp Pa): {}",
                    points
                        .iter()
                        .map(|p| format!("({:.2}, {:.0})", p.0, p.1))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                format!(
                    "buoyant weight per area {weight:.1} Pa; relative difference {:+.1} %",
                    100.0 * difference
                ),
            ],
            figures: vec![("sweep".into(), figure)],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on an Ergun curve `Δp = 400 U + 100 U²` below its crossing of a plateau of
    /// 1 000 Pa, and on the plateau above: the construction returns the crossing,
    /// `U = (−400 + √(400² + 4·100·1000)) / 200 = 1.7417 m/s`, to round-off.
    #[test]
    fn construction_finds_the_crossing() {
        let weight = 1000.0;
        let packed = [0.3, 0.6, 0.9, 1.2].map(|u: f64| (u, 400.0 * u + 100.0 * u * u));
        let mut points: Vec<(f64, f64)> = packed.to_vec();
        points.extend([(2.0, 1000.0), (2.5, 1000.0)]);
        let expected = (-400.0 + (400.0f64 * 400.0 + 4.0 * 100.0 * 1000.0).sqrt()) / 200.0;
        let u = construction(&points, weight).unwrap();
        assert!((u - expected).abs() < 1e-9, "{u} against {expected}");
        assert_eq!(construction(&[(2.0, 1000.0)], weight), None, "no packed point");
        // A fluidised point whose short mean dips (2.2 m/s at 700 Pa, above the onset at 2 m/s)
        // is not taken for a packed one.
        points.push((2.2, 700.0));
        assert!((construction(&points, weight).unwrap() - expected).abs() < 1e-9);
    }

    /// Wen–Yu and Ergun agree with hand-worked values for 1 mm glass beads in air
    /// (ρ_p = 2500, ρ_f = 1.2, μ = 1.8e-5, g = 9.81): Ar = 90 789.7, Re_mf = √(1135.69 + 3704.22)
    /// − 33.7 = 35.869, U_mf = 0.5380 m/s; Ergun at ε = 0.4, φ = 1: 27.344 Re² + 1406.25 Re = Ar,
    /// Re = 37.385, U_mf = 0.5608 m/s.
    #[test]
    fn estimates_match_hand_worked_values() {
        let u = wen_yu(1e-3, 2500.0, 1.2, 1.8e-5, 9.81);
        assert!((u - 0.5380).abs() < 1e-4, "{u}");
        let e = ergun(1e-3, 1.0, 0.4, 2500.0, 1.2, 1.8e-5, 9.81);
        assert!((e - 0.5608).abs() < 1e-4, "{e}");
    }
}

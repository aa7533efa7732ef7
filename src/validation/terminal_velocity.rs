//! One rod in a rising gas: its terminal slip against the drag closure's force balance, and its
//! turn broadside under the pitching torque.
//!
//! **Terminal slip.** A rod that no longer accelerates carries its buoyant weight on the drag
//! alone: `½ C_D(Re, α) ρ_f (π/4) d_v² w² = (ρ_p − ρ_f) V |g|` in clear gas (`ε_f = 1`, so the
//! Di Felice factor is 1), with `w` the slip speed along the vertical and `C_D` Hölzer &
//! Sommerfeld's (2008) at the rod's incidence `α`. The reference `w` solves this balance by
//! bisection (the drag grows with `w` at every incidence); the measured `w` is the slip
//! `u_f − v_p` the rod feels at the end of its run, read as the drag reads it. The buoyancy
//! `ρ_f V |g|` is the textbook one, so a run whose pressure force misses the gas column's weight
//! fails. The rod's residual acceleration over the last 0.2 s is reported beside it, as the
//! share of the weight it leaves unbalanced.
//!
//! **Broadside.** The pitching torque of a rod at incidence turns its axis across the slip, to
//! `α = 90°`, the stable orientation of the Zastawny and Sanjeevi fits. Nothing but the weak
//! rotational drag damps the turn, so the rod swings about broadside as a pendulum whose
//! restoring torque is the fit's: with `θ = 90° − α` signed (the axis' angle to the horizontal),
//! `I_t θ'' = −T(θ)`, `T = ½ C_T(Re, α) ρ_f (π/8) d_v³ w²`. The check measures the swing's centre
//! (the time mean of `θ` over whole swings, 0 when the rod turned broadside) and its period
//! (from the zero crossings of `θ`), and compares the period with that of the undamped swing of
//! the same amplitude `A` under the fit's torque at the rod's slip:
//! `P = 4 ∫₀^A dθ / √(2 (V(A) − V(θ)) / I_t)`, `V(θ) = ∫₀^θ T` ([`swing_period`]).

use super::finished_run::FinishedRun;
use super::outcome::CheckOutcome;
use crate::output::plot::{Curve, LineFamily};
use crate::output::sample::Sample;
use anyhow::{Context, Result, bail};
use glam::DVec3;
use serde::Deserialize;
use spheroflow_systems::drag_closure::{DragOptions, GasProperties, drag, incidence_angle};
use spheroflow_systems::gas_fields::GasFields;
use spheroflow_systems::hydrodynamics::{Coupling, LocalGas};
use spheroflow_systems::shape::Shape;

/// Time over which the residual acceleration is measured at the end of a run (s).
const SETTLING_WINDOW: f64 = 0.2;

/// `TerminalVelocity((run: "...", particle: 0, tolerance: 0.005, source: "..."))` in a case's `checks`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerminalVelocity {
    /// The run.
    pub run: String,
    /// Index of the rod in the run.
    #[serde(default)]
    pub particle: usize,
    /// Largest relative difference of the measured slip from the reference.
    pub tolerance: f64,
    /// Where the reference comes from.
    pub source: String,
}

/// `Broadside((run: "...", particle: 0, from: 1.0, tolerance: 0.05, centre_tolerance_deg: 1.0, source: "..."))`
/// in a case's `checks`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Broadside {
    /// The run (with a pitching torque).
    pub run: String,
    /// Index of the rod in the run.
    #[serde(default)]
    pub particle: usize,
    /// Start of the window of swings measured (s).
    pub from: f64,
    /// Largest relative difference of the swing's period from the fit's.
    pub tolerance: f64,
    /// Largest distance of the swing's centre from broadside (degrees).
    pub centre_tolerance_deg: f64,
    /// Where the reference comes from.
    pub source: String,
}

/// Period (s) of the undamped swing of amplitude `amplitude` (rad) of a body of moment of inertia
/// `inertia` under the restoring torque `torque(θ)` (N m, odd in θ and positive for θ > 0):
/// `P = 4 ∫₀^A dθ / √(2 (V(A) − V(θ)) / I)`, `V(θ) = ∫₀^θ T`, evaluated with `θ = A sin φ`
/// (which removes the end-point singularity) by the midpoint rule over φ, and `V` by Simpson's
/// rule on each sub-interval.
pub fn swing_period(torque: impl Fn(f64) -> f64, inertia: f64, amplitude: f64) -> f64 {
    const STEPS: usize = 4000;
    let potential = |theta: f64| {
        let n = 64;
        let h = theta / n as f64;
        (0..n)
            .map(|i| {
                let a = i as f64 * h;
                h / 6.0 * (torque(a) + 4.0 * torque(a + 0.5 * h) + torque(a + h))
            })
            .sum::<f64>()
    };
    let top = potential(amplitude);
    let dphi = std::f64::consts::FRAC_PI_2 / STEPS as f64;
    4.0 * (0..STEPS)
        .map(|i| {
            let phi = (i as f64 + 0.5) * dphi;
            let theta = amplitude * phi.sin();
            amplitude * phi.cos() * dphi / (2.0 * (top - potential(theta)) / inertia).sqrt()
        })
        .sum::<f64>()
}

/// The swings of a signal `θ(t)` about zero.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Swings {
    /// Mean period (s).
    period: f64,
    /// Mean of the half swings' peaks `|θ|`.
    amplitude: f64,
    /// Time mean of `θ` over the whole swings.
    centre: f64,
    /// Growth rate of the swing (1/s): `ln(last / first) / Δt` of the peak-to-peak heights of the
    /// first and the last whole swing, `Δt` between their middles.
    growth: f64,
}

/// The swings of `θ(t)` after `from`: zero crossings by linear interpolation, kept to an odd
/// number `n` (whole swings: a swing centred off zero has unequal halves); the period
/// `2 (t_last − t_first) / (n − 1)`; the peaks `|θ|` between consecutive crossings; the centre,
/// the time mean of `θ` from the first to the last crossing. `None` with fewer than three
/// crossings.
fn swings(theta: &[(f64, f64)], from: f64) -> Option<Swings> {
    let window: Vec<(f64, f64)> = theta.iter().copied().filter(|p| p.0 >= from).collect();
    let mut crossings = Vec::new();
    for (i, pair) in window.windows(2).enumerate() {
        let ((t0, a), (t1, b)) = (pair[0], pair[1]);
        if a.signum() != b.signum() && a != b {
            crossings.push((i, t0 + (t1 - t0) * a / (a - b)));
        }
    }
    if crossings.len() % 2 == 0 {
        crossings.pop();
    }
    if crossings.len() < 3 {
        return None;
    }
    let n = crossings.len();
    let period = 2.0 * (crossings[n - 1].1 - crossings[0].1) / (n - 1) as f64;
    let peaks: Vec<(f64, f64)> = crossings
        .windows(2)
        .map(|c| {
            window[c[0].0..=c[1].0]
                .iter()
                .map(|p| (p.0, p.1.abs()))
                .fold((0.0, 0.0), |best, p| if p.1 > best.1 { p } else { best })
        })
        .collect();
    let amplitude = peaks.iter().map(|p| p.1).sum::<f64>() / peaks.len() as f64;
    // Peak to peak over the first and the last whole swing: one peak each side, so a swing
    // centred off zero does not look like growth.
    let m = peaks.len();
    let (first, last) = (peaks[0].1 + peaks[1].1, peaks[m - 2].1 + peaks[m - 1].1);
    let span = 0.5 * (peaks[m - 2].0 + peaks[m - 1].0 - peaks[0].0 - peaks[1].0);
    let inside = &window[crossings[0].0..=crossings[n - 1].0];
    let centre =
        inside.windows(2).map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0)).sum::<f64>() / (inside[inside.len() - 1].0 - inside[0].0);
    Some(Swings {
        period,
        amplitude,
        centre,
        growth: if span > 0.0 { (last / first).ln() / span } else { 0.0 },
    })
}

/// The slip speed `w` at which the drag on a rod of `shape` with unit `axis`, in clear gas
/// rising along `up`, carries `weight` (N): the root of `F_D(w up) · up = weight`.
pub fn terminal_slip(shape: &Shape, gas: &GasProperties, options: &DragOptions, axis: DVec3, up: DVec3, weight: f64) -> f64 {
    let lift = |w: f64| drag(shape, gas, options, axis, w * up, 1.0).force.dot(up);
    let (mut low, mut high) = (0.0, 1.0);
    while lift(high) < weight {
        high *= 2.0;
    }
    for _ in 0..200 {
        let middle = 0.5 * (low + high);
        if lift(middle) < weight {
            low = middle;
        } else {
            high = middle;
        }
    }
    0.5 * (low + high)
}

/// What the end of a single-rod run shows.
struct RodState {
    axis: DVec3,
    slip: DVec3,
    up: DVec3,
    weight: f64,
}

fn rod_state(run: &FinishedRun, particle: usize) -> Result<RodState> {
    let gas = run.plan.gas.as_ref().with_context(|| format!("run {} has no gas", run.name))?;
    let mut sim = run.final_state()?;
    let snapshot = sim.snapshot();
    let Some(rod) = snapshot.get(particle) else {
        bail!(
            "run {} has {} particles; the check reads particle {particle}",
            run.name,
            snapshot.len()
        );
    };
    let fields = sim.resource::<GasFields>().context("the final state has no gas")?;
    let coupling = sim.resource::<Coupling>().context("the final state has no coupling")?;
    let (local, _) = LocalGas::read(fields, coupling.interpolation, &rod.pose, &rod.velocity);
    let g = run.plan.scenario.gravity;
    let up = -g.normalize_or_zero();
    if up == DVec3::ZERO {
        bail!("run {} has no gravity: there is no terminal velocity", run.name);
    }
    let properties = gas.settings.properties();
    let weight = (run.plan.scenario.particles.density - properties.density) * run.plan.shape.volume() * g.length();
    Ok(RodState {
        axis: rod.pose.axis(),
        slip: local.slip,
        up,
        weight,
    })
}

/// Each sample's time and the rod's velocity along `up` and incidence to `up` (degrees).
fn history(samples: &[Sample], particle: usize, up: DVec3) -> Vec<(f64, f64, f64)> {
    samples
        .iter()
        .filter_map(|s| {
            let p = s.particles.get(particle)?;
            let axis = p.axis.as_dvec3();
            Some((s.time, p.velocity.as_dvec3().dot(up), incidence_angle(axis, up).to_degrees()))
        })
        .collect()
}

/// The share of the weight the rod's acceleration over the last [`SETTLING_WINDOW`] leaves
/// unbalanced: `|Δv| / (Δt g')` with `g' = (1 − ρ_f/ρ_p) |g|`.
fn residual_imbalance(history: &[(f64, f64, f64)], buoyant_gravity: f64) -> Option<f64> {
    let &(t1, v1, _) = history.last()?;
    let &(t0, v0, _) = history.iter().rev().find(|h| h.0 <= t1 - SETTLING_WINDOW)?;
    Some(((v1 - v0) / (t1 - t0)).abs() / buoyant_gravity)
}

fn figure(title: &str, subtitle: String, y_label: &str, points: Vec<(f64, f64)>, label: &str) -> LineFamily {
    let end = points.last().map_or(1.0, |p| p.0);
    LineFamily {
        title: title.into(),
        subtitle,
        x_label: "t (s)".into(),
        y_label: y_label.into(),
        x_range: (0.0, end.max(f64::MIN_POSITIVE)),
        y_range: None,
        curves: vec![Curve {
            label: label.into(),
            points,
        }],
    }
}

impl TerminalVelocity {
    /// Compare the rod's final slip with the force balance at its incidence.
    pub fn evaluate(&self, run: &FinishedRun) -> Result<CheckOutcome> {
        let rod = rod_state(run, self.particle)?;
        let gas = run.plan.gas.as_ref().with_context(|| format!("run {} has no gas", run.name))?;
        let reference = terminal_slip(
            &run.plan.shape,
            &gas.settings.properties(),
            &gas.coupling.drag,
            rod.axis,
            rod.up,
            rod.weight,
        );
        let measured = rod.slip.dot(rod.up);
        let sideways = (rod.slip - measured * rod.up).length();
        let alpha = incidence_angle(rod.axis, rod.up).to_degrees();
        let error = (measured - reference) / reference;
        let mut notes = vec![
            format!("incidence α = {alpha:.2}° (axis against the vertical)"),
            format!("sideways slip {sideways:.2e} m/s"),
            format!("buoyant weight {:.4e} N", rod.weight),
            format!("relative difference {error:+.2e}"),
        ];
        let mut figures = Vec::new();
        if let Ok(samples) = run.samples() {
            let history = history(&samples, self.particle, rod.up);
            let density = run.plan.scenario.particles.density;
            let fluid = run.plan.gas.as_ref().map_or(0.0, |g| g.settings.density);
            let buoyant_gravity = (1.0 - fluid / density) * run.plan.scenario.gravity.length();
            if let Some(share) = residual_imbalance(&history, buoyant_gravity) {
                notes.push(format!(
                    "residual acceleration over the last {SETTLING_WINDOW} s: {share:.1e} of the buoyant weight"
                ));
            }
            figures.push((
                format!("{}_velocity", run.name),
                figure(
                    "Rod velocity in the rising gas",
                    format!(
                        "run {}, α = {alpha:.0}°; terminal slip {measured:.4} m/s, closure {:.4} m/s",
                        run.name, reference
                    ),
                    "v_z (m/s)",
                    history.iter().map(|h| (h.0, h.1)).collect(),
                    "rod",
                ),
            ));
        }
        Ok(CheckOutcome {
            quantity: format!("terminal slip at α = {alpha:.1}°"),
            run: run.name.clone(),
            measured: format!("{measured:.5} m/s"),
            reference: format!("{:.5} m/s", reference),
            tolerance: format!("{:.2} %", 100.0 * self.tolerance),
            pass: error.abs() <= self.tolerance,
            source: self.source.clone(),
            notes,
            figures,
        })
    }
}

impl Broadside {
    /// Compare the rod's swing about broadside with the pendulum of the torque fit.
    pub fn evaluate(&self, run: &FinishedRun) -> Result<CheckOutcome> {
        let rod = rod_state(run, self.particle)?;
        let Some(gas) = run.plan.gas.as_ref() else {
            bail!("run {} has no gas", run.name);
        };
        let Some(model) = gas.forces.pitching_torque else {
            bail!(
                "run {} has no pitching torque (gas.forces.pitching_torque) to turn the rod",
                run.name
            );
        };
        let samples = run.samples()?;
        let theta: Vec<(f64, f64)> = samples
            .iter()
            .filter_map(|s| Some((s.time, f64::from(s.particles.get(self.particle)?.axis.dot(rod.up.as_vec3())).asin())))
            .collect();
        let Some(Swings {
            period,
            amplitude,
            centre,
            growth,
        }) = swings(&theta, self.from)
        else {
            bail!(
                "run {}: the rod crosses broadside fewer than three times after t = {} s (sample more often, or run longer)",
                run.name,
                self.from
            );
        };
        // The gas at the rod is steady, so its slip follows the rod's velocity:
        // w(t) = w_end + v_end − v(t); the torque scales with w², so its root mean square
        // over the window sets the pendulum.
        let end_slip = rod.slip.dot(rod.up);
        let velocity: Vec<f64> = history(&samples, self.particle, rod.up)
            .iter()
            .filter(|h| h.0 >= self.from)
            .map(|h| h.1)
            .collect();
        let end_velocity = velocity.last().copied().unwrap_or_default();
        let slips: Vec<f64> = velocity.iter().map(|v| end_slip + end_velocity - v).collect();
        let slip = (slips.iter().map(|w| w * w).sum::<f64>() / slips.len() as f64).sqrt();
        let (low, high) = slips
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &w| (l.min(w), h.max(w)));
        let properties = gas.settings.properties();
        let horizontal = rod.up.any_orthonormal_vector();
        let torque = |theta: f64| {
            let axis = theta.cos() * horizontal + theta.sin() * rod.up;
            model
                .torque(&run.plan.shape, &properties, gas.coupling.drag.reynolds, axis, slip * rod.up, 1.0)
                .length()
        };
        let reference = swing_period(torque, run.plan.mass.transverse, amplitude);
        let difference = (period - reference) / reference;
        let figure = figure(
            "Rod swinging about broadside under the pitching torque",
            format!("run {}: θ = 90° − α, the axis against the horizontal", run.name),
            "θ (°)",
            theta.iter().map(|p| (p.0, p.1.to_degrees())).collect(),
            "rod",
        );
        Ok(CheckOutcome {
            quantity: format!("swing about broadside from {} s: period, centre", self.from),
            run: run.name.clone(),
            measured: format!("{:.2} ms, {:+.2}°", 1e3 * period, centre.to_degrees()),
            reference: format!("{:.2} ms, 0°", 1e3 * reference),
            tolerance: format!("{:.0} %, {}°", 100.0 * self.tolerance, self.centre_tolerance_deg),
            pass: difference.abs() <= self.tolerance && centre.to_degrees().abs() <= self.centre_tolerance_deg,
            source: self.source.clone(),
            notes: vec![
                format!(
                    "mean amplitude {:.2}°, growing by {:+.3} per second",
                    amplitude.to_degrees(),
                    growth
                ),
                format!("period relative difference {:+.2} %", 100.0 * difference),
                format!("slip over the window {low:.3} to {high:.3} m/s, root mean square {slip:.4} m/s"),
            ],
            figures: vec![(format!("{}_swing", run.name), figure)],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bisection returns the slip whose drag carries the weight: a sphere's drag at the
    /// returned slip equals the weight to the bisection's resolution, and is below it 1 % slower.
    #[test]
    fn terminal_slip_balances_the_weight() {
        let shape = Shape::from_length_and_diameter(0.003, 0.003);
        let gas = GasProperties {
            density: 1.2,
            viscosity: 1.8e-5,
        };
        let options = DragOptions::default();
        let weight = 1.0e-4;
        let w = terminal_slip(&shape, &gas, &options, DVec3::Z, DVec3::Z, weight);
        let force = |w: f64| drag(&shape, &gas, &options, DVec3::Z, w * DVec3::Z, 1.0).force.z;
        assert!((force(w) - weight).abs() < 1e-12 * weight, "{} against {weight}", force(w));
        assert!(force(0.99 * w) < weight);
    }

    /// A linear restoring torque `k θ` swings harmonically, `P = 2π √(I/k)` at any amplitude;
    /// the pendulum torque `k sin θ` at amplitude 90° has `P = 2π √(I/k) · 1.180341` (the
    /// complete elliptic integral `2 K(sin 45°) / π`, Abramowitz & Stegun Table 17.1).
    #[test]
    fn swing_period_matches_the_harmonic_and_the_pendulum() {
        let (inertia, k): (f64, f64) = (2.0e-9, 3.0e-5);
        let harmonic = std::f64::consts::TAU * (inertia / k).sqrt();
        let linear = swing_period(|t| k * t, inertia, 0.3);
        assert!((linear / harmonic - 1.0).abs() < 1e-6, "{linear} against {harmonic}");
        let pendulum = swing_period(|t| k * t.sin(), inertia, std::f64::consts::FRAC_PI_2);
        assert!((pendulum / harmonic / 1.180341 - 1.0).abs() < 1e-5, "{}", pendulum / harmonic);
    }

    /// A sampled sine of period 0.07 s, amplitude 0.1 rad and centre 0.01 rad gives back its
    /// period to the sampling's resolution, its centre, as amplitude the mean of its peaks from
    /// zero (0.11 and 0.09 in turn), and no growth (peak to peak, both swings measure 0.2 to the
    /// sampling's resolution).
    #[test]
    fn swings_of_a_sine() {
        let theta: Vec<(f64, f64)> = (0..3000)
            .map(|i| {
                let t = i as f64 * 1e-3;
                (t, 0.01 + 0.1 * (std::f64::consts::TAU * t / 0.07).sin())
            })
            .collect();
        let s = swings(&theta, 0.5).expect("it crosses");
        assert!((s.period / 0.07 - 1.0).abs() < 1e-3, "{s:?}");
        assert!((s.amplitude - 0.1).abs() < 0.002, "{s:?}");
        assert!((s.centre - 0.01).abs() < 0.001, "{s:?}");
        assert!(s.growth.abs() < 1e-3, "{s:?}");
    }
}

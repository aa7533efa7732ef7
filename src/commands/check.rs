//! `spheroflow check`: the resolved scenario, the systems of the step in order, derived numbers,
//! and with `--ranks N` how the bed would be split over N processes.

use crate::input::validate::RunPlan;
use crate::run::simulation::{SetupError, Simulation};
use crate::run::warm_start::WarmStartRecord;
use glam::DVec3;
use spheroflow_systems::schedule::{Cadence, Phase, Switch};
use std::fmt::Write as _;

/// The report `spheroflow check` prints for a plan whose simulation has been built.
pub fn report(sim: &Simulation) -> String {
    let plan: &RunPlan = &sim.plan;
    let mut s = String::new();
    let _ = writeln!(s, "# scenario {} (resolved, defaults filled in)", plan.file.display());
    s.push_str(&ron::ser::to_string_pretty(&plan.scenario, ron::ser::PrettyConfig::default()).unwrap_or_default());
    s.push_str("\n\n# step schedule (systems in the order they run)\n");
    let order = sim.system_order();
    for phase in Phase::ORDER {
        let in_phase: Vec<(&String, Cadence)> = sim
            .catalog
            .entries
            .iter()
            .filter(|(p, _, _)| *p == phase)
            .map(|(_, n, c)| (n, *c))
            .collect();
        let _ = writeln!(s, "{phase:?}:");
        if in_phase.is_empty() {
            s.push_str("    (no system: off)\n");
        }
        for name in &order {
            if let Some((_, cadence)) = in_phase.iter().find(|(n, _)| *n == name) {
                let when = if *cadence == Cadence::CouplingSteps {
                    "   (coupling steps only)"
                } else {
                    ""
                };
                let set = match sim.catalog.switches.iter().find(|(n, _)| n == name) {
                    Some((_, switch)) => format!("   [set {}: {}]", switch.set.0, switch_on(switch, plan)),
                    None => String::new(),
                };
                let _ = writeln!(s, "    {name}{when}{set}");
            }
        }
    }
    let shape = &plan.shape;
    let law = &plan.laws.particle;
    s.push_str("\n# derived numbers\n");
    let _ = writeln!(
        s,
        "particle length L            {:.6e} m (aspect ratio {:.3})",
        shape.length(),
        shape.aspect_ratio()
    );
    let _ = writeln!(s, "particle volume V            {:.6e} m³", shape.volume());
    let _ = writeln!(s, "particle mass m              {:.6e} kg", plan.mass.mass);
    let _ = writeln!(
        s,
        "inertia I_t, I_a             {:.6e}, {:.6e} kg m²",
        plan.mass.transverse, plan.mass.axial
    );
    let _ = writeln!(s, "volume-equivalent d_v        {:.6e} m", shape.volume_equivalent_diameter());
    let _ = writeln!(s, "sphericity Φ                 {:.6}", shape.sphericity());
    let _ = writeln!(
        s,
        "damping ratio ζ (particle)   {:.6} (e = {})",
        law.damping_ratio, plan.scenario.contact.restitution
    );
    let _ = writeln!(s, "tangential stiffness k_t     {:.6e} N/m", law.tangential_stiffness);
    let _ = writeln!(s, "collision time (particle)    {:.6e} s", plan.collision_time());
    let _ = writeln!(s, "collision time (wall)        {:.6e} s", plan.wall_collision_time());
    let _ = writeln!(s, "DEM steps per collision      {:.2}", plan.steps_per_collision());
    let _ = writeln!(s, "DEM steps to end_time        {}", plan.steps);
    if let Some(warm) = WarmStartRecord::of_plan(plan) {
        let _ = writeln!(
            s,
            "warm start                   the state of {} at t = {} s: steps from {} on",
            warm.state.display(),
            warm.time,
            (warm.time / plan.scenario.time_step).round()
        );
    }
    if let Some(gas) = &plan.gas {
        let settings = &gas.settings;
        let inflow_reynolds = settings.density * settings.inflow_velocity * shape.volume_equivalent_diameter() / settings.viscosity;
        let _ = writeln!(
            s,
            "Re at the inflow velocity    {inflow_reynolds:.4e} (ρ_f V_f d_v / μ_f, a particle at rest)"
        );
        for (key, model) in gas.forces.active() {
            let on = match gas.forces.from.get(key) {
                Some(t) => format!("; on from t = {t} s"),
                None => String::new(),
            };
            let _ = writeln!(s, "{:<29}{}{on}", format!("gas.forces.{key}"), model.describe());
        }
        let fits = gas
            .forces
            .active()
            .into_iter()
            .filter_map(|(key, model)| model.fitted_range().map(|r| (key, r)));
        for (key, range) in fits {
            let name = format!("{} fit", fit_name(key));
            let verdict = if range.contains(inflow_reynolds) {
                "inside"
            } else {
                "extrapolated"
            };
            let _ = writeln!(
                s,
                "{name:<29}{}, fitted for {} ≤ Re ≤ {} (at the inflow Re: {verdict})",
                range.source, range.low, range.high
            );
        }
    }
    if let Some(sampling) = plan.sampling {
        let _ = writeln!(
            s,
            "samples (samples.bin)        {}, every {} steps from step {} (t = {} s)",
            plan.steps.saturating_sub(sampling.first_step) / sampling.every + 1,
            sampling.every,
            sampling.first_step,
            sampling.first_step as f64 * plan.scenario.time_step
        );
    }
    s
}

/// How `check` names the fit of the force model `key` (`pitching_torque` → `pitching-torque`).
fn fit_name(key: &str) -> String {
    key.replace('_', "-")
}

/// When a force model's set is on: from the start, or from its step (and the time of that step).
fn switch_on(switch: &Switch, plan: &RunPlan) -> String {
    match switch.from_step {
        None => "always on".into(),
        Some(step) => format!("on from step {step}, t = {} s", step as f64 * plan.scenario.time_step),
    }
}

/// The section `spheroflow check --ranks N` adds: how the bed would be split over `ranks`
/// processes ([`Simulation::split_of`]), the blocks and their widths, the reach and how many
/// particles each process would own and hold as ghosts at the start (when the scenario's
/// particles can be made here: `positions`). A split that leaves a block thinner than the reach
/// is refused with the numbers.
pub fn decomposition_report(plan: &RunPlan, ranks: usize, positions: Option<&[DVec3]>) -> Result<String, SetupError> {
    let (split, reach) = Simulation::split_of(plan, ranks)?;
    let [px, py] = split.blocks();
    let width = split.block_width();
    let mut s = format!("\n# decomposition over {ranks} processes\n");
    let _ = writeln!(
        s,
        "blocks in x–y                {px} × {py} (z whole), each {:.4e} × {:.4e} m",
        width.x, width.y
    );
    let _ = writeln!(
        s,
        "ghost reach                  {reach:.4e} m (L + 3 skin: the largest a neighbour build lists)"
    );
    match positions {
        Some(positions) => {
            let _ = writeln!(s, "process   owned   ghosts   (at the start, {} particles)", positions.len());
            for rank in 0..ranks {
                let owned = positions.iter().filter(|&&p| split.owner(p) == rank).count();
                let near = positions.iter().filter(|&&p| split.is_within_reach(rank, p, reach)).count();
                let _ = writeln!(s, "{rank:>7} {owned:>7} {:>8}", near - owned);
            }
        }
        None => s.push_str("(the particles are made at the run's start: counts per process are not known here)\n"),
    }
    Ok(s)
}

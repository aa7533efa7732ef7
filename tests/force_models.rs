//! The registry of force models (`spheroflow_systems::ForceModels`) against what users read and
//! write: the scenario reference lists every model, in the registry's order, and each row's first
//! `Some(...)` form is a scenario value that runs, with `check` naming the model's systems, each
//! model's set and when it is on.

#[path = "common/column.rs"]
mod column;
#[path = "common/step_order.rs"]
mod step_order;

use column::{PAPER_ROD, column, simulation};
use spheroflow::commands::check::report;
use spheroflow_systems::ForceModels;
use std::path::Path;
use step_order::{inserted_after, step_systems};

/// The rows of the `ForceModels` table of `scenarios/README.md`: each model's key and its type
/// column.
fn reference_rows() -> Vec<(String, String)> {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios").join("README.md")).unwrap();
    let start = text
        .find("`ForceModels` (key `gas.forces`")
        .expect("the reference has a ForceModels section");
    text[start..]
        .lines()
        .skip_while(|l| !l.starts_with("| field |"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|row| {
            let cells: Vec<&str> = row.split(" | ").collect();
            (
                cells[0].trim_start_matches("| ").trim_matches('`').to_string(),
                cells[1].to_string(),
            )
        })
        .collect()
}

/// The reference's table names exactly the registry's models, in its order (the order their
/// systems run): a model added to the registry and not documented, or documented and gone, fails.
#[test]
fn reference_lists_every_model_in_order() {
    let keys: Vec<String> = reference_rows().into_iter().map(|(key, _)| key).collect();
    assert_eq!(keys, ForceModels::KEYS);
}

/// Each optional model's first documented form, `Some((closure: ...))`, set under `gas.forces`,
/// makes a scenario that validates and builds, whose `check` prints the model's line.
#[test]
fn each_documented_form_runs() {
    for (key, types) in reference_rows().into_iter().skip(1) {
        let start = types.find("`Some(").unwrap_or_else(|| panic!("row {key} gives no Some(...) form"));
        let form = &types[start + 1..];
        let form = &form[..form.find('`').unwrap()];
        let particle = "ExplicitParticle(position: (0.0225, 0.0225, 0.06))";
        let sim = simulation(&column(PAPER_ROD, particle, 1.0, &format!("forces: ({key}: {form})"), ""), 1);
        let check = report(&sim);
        assert!(check.contains(&format!("gas.forces.{key}")), "{key}: {check}");
    }
}

/// A model switched on at a time (`gas.forces.from`) is in its set with that start, and `check`
/// says so beside the model and beside each of its systems; the drag's set is always on.
#[test]
fn check_prints_each_set_and_when_it_is_on() {
    let particle = "ExplicitParticle(position: (0.0225, 0.0225, 0.06))";
    let forces = r#"forces: (pitching_torque: Some((closure: Sanjeevi(()))), from: {"pitching_torque": 0.002})"#;
    let check = report(&simulation(&column(PAPER_ROD, particle, 1.0, forces, ""), 1));
    for line in [
        "compute_drag   (coupling steps only)   [set drag: always on]",
        "compute_pitching_torque   (coupling steps only)   [set pitching_torque: on from step 200, t = 0.002 s]",
        "gas.forces.pitching_torque   pitching torque, Sanjeevi et al. (2018); on from t = 0.002 s",
    ] {
        assert!(check.contains(line), "{line}\n{check}");
    }
}

/// Every model on at once: the step runs the drag, then each model's system in the registry's
/// order (the order `ForceModels::KEYS` gives), and nothing else moves.
#[test]
fn models_run_in_the_registry_order() {
    let particle = "ExplicitParticle(position: (0.0225, 0.0225, 0.06))";
    let every = "forces: (magnus_lift: Some((closure: RubinowKeller)), rotational_torque: Some((closure: Stokes)), \
        pitching_torque: Some((closure: Zastawny(()))), lift: Some((closure: Sanjeevi(()))))";
    let order = |forces: &str| step_systems(&simulation(&column(PAPER_ROD, particle, 1.0, forces, ""), 1));
    let models = [
        "compute_lift",
        "compute_pitching_torque",
        "compute_rotational_torque",
        "compute_magnus_lift",
    ];
    assert_eq!(
        ForceModels::KEYS,
        ["drag", "lift", "pitching_torque", "rotational_torque", "magnus_lift"]
    );
    assert_eq!(order(every), inserted_after(&order(""), "compute_drag", &models));
}

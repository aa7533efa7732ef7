//! `--set KEY=VALUE` of `run`, `check` and `bench`: a scenario key changed from the command line
//! by its dotted path, as a study's case changes it. The run must record the scenario as run, equal
//! to the file's with exactly those fields changed; bad keys and values are refused before anything
//! is written, naming the key.

use spheroflow::input::parse::parse_scenario;
use spheroflow::input::scenario::Scenario;
use spheroflow_systems::lift::{LiftClosure, LiftModel};
use spheroflow_systems::lift_torque_closure::ZastawnyLift;
use std::path::Path;
use std::process::Command;

/// 20 rods in a 2 × 2 × 4-cell column with gas, 0.001 s.
const SCENARIO: &str = r#"
Scenario(
    domain: DomainSpec(size: (0.03, 0.03, 0.06)),
    particles: ParticleSpec(
        shape: Spherocylinder(length: 0.012, diameter: 0.003),
        density: 1395.0,
        creation: RandomInsertion(count: 20, seed: 3),
    ),
    contact: ContactSpec(restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    wall_contact: ContactSpec(restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    time_step: 1.0e-5,
    end_time: 0.001,
    gas: Some(GasSpec(cell_size: 0.015, inflow_velocity: 1.0)),
)
"#;

fn spheroflow(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_spheroflow"))
        .args(args)
        .output()
        .expect("spheroflow starts");
    (out.status.success(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn run_records_the_scenario_with_the_keys_set() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("base.ron");
    std::fs::write(&file, SCENARIO).unwrap();
    let out = dir.path().join("out");
    let (ok, stderr) = spheroflow(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "1",
        "--set",
        "gas.forces.lift=Some((closure: Zastawny(())))",
        "--set",
        "gas.forces.drag.reynolds=Superficial",
        "--set",
        "end_time=0.0005",
    ]);
    assert!(ok, "{stderr}");
    let ran = std::fs::read_to_string(out.join("scenario.ron")).unwrap();
    let ran: Scenario = parse_scenario(&ran, Path::new("scenario.ron")).unwrap();
    let mut expected = parse_scenario(SCENARIO, Path::new("base.ron")).unwrap();
    let gas = expected.gas.as_mut().unwrap();
    gas.forces.lift = Some(LiftModel {
        closure: LiftClosure::Zastawny(ZastawnyLift::default()),
        voidage_factor: false,
    });
    gas.forces.drag.reynolds = spheroflow_systems::drag_closure::ReynoldsConvention::Superficial;
    expected.end_time = 0.0005;
    assert_eq!(ran, expected);
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let last_time: f64 = log.lines().last().unwrap().split(',').nth(1).unwrap().parse().unwrap();
    assert!((last_time - 0.0005).abs() < 1e-12, "the run ended at {last_time} s");
}

#[test]
fn bad_keys_are_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("base.ron");
    std::fs::write(&file, SCENARIO).unwrap();
    let out = dir.path().join("out");
    let cases: [(&[&str], &str); 7] = [
        (&["--set", "gas.lfit=Some(Zastawny(()))"], "`gas` has no field `lfit`"),
        (
            &["--set", "gas.lift=Some(Zastawny(()))"],
            "`gas.lift` has moved to `gas.forces.lift`, the fit as its `closure`",
        ),
        (&["--set", "gas.lift"], "expected KEY=VALUE"),
        (&["--set", "end_time=1", "--set", "end_time=2"], "`end_time`: is set twice"),
        (&["--set", "gas.forces.lift=Some((closure: Zastawy(())))"], "does not fit there"),
        (&["--set", "time_step=-1e-5"], "time_step = -0.00001: must be a finite number > 0"),
        (&["--set", "end_time=0.1, time_step: 1.0"], "is not one RON value"),
    ];
    for (args, wanted) in cases {
        for command in ["run", "check"] {
            let mut all = vec![command, file.to_str().unwrap()];
            if command == "run" {
                all.extend(["--out", out.to_str().unwrap()]);
            }
            all.extend(args);
            let (ok, stderr) = spheroflow(&all);
            assert!(!ok, "{all:?} was accepted");
            assert!(!stderr.contains("panicked"), "{all:?} panicked: {stderr}");
            assert!(stderr.contains(wanted), "{all:?}: wanted {wanted:?} in {stderr}");
            assert!(!out.exists(), "{all:?} wrote {}", out.display());
        }
    }
}

/// Two rods listed one by one, falling in a box without gas, 0.0005 s.
const LISTED: &str = r#"
Scenario(
    domain: DomainSpec(size: (0.03, 0.03, 0.06)),
    particles: ParticleSpec(
        shape: Spherocylinder(length: 0.012, diameter: 0.003),
        density: 1395.0,
        creation: Explicit(particles: [
            ExplicitParticle(position: (0.015, 0.015, 0.01)),
            ExplicitParticle(position: (0.015, 0.015, 0.03)),
        ]),
    ),
    contact: ContactSpec(restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    wall_contact: ContactSpec(restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    time_step: 1.0e-5,
    end_time: 0.0005,
)
"#;

/// A list element is addressed by its index: the run records exactly that element changed, and
/// `--resume` with the file as it is names the element the run differs in.
#[test]
fn a_list_element_is_set_by_its_index_and_named_by_resume() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("listed.ron");
    std::fs::write(&file, LISTED).unwrap();
    let out = dir.path().join("out");
    let (file, out_arg) = (file.to_str().unwrap(), out.to_str().unwrap());
    let key = "particles.creation.particles[1].velocity";
    let set = format!("{key}=(0.0, 0.0, -1.0)");
    let (ok, stderr) = spheroflow(&["run", file, "--out", out_arg, "--threads", "1", "--set", &set]);
    assert!(ok, "{stderr}");
    let ran: Scenario = parse_scenario(
        &std::fs::read_to_string(out.join("scenario.ron")).unwrap(),
        Path::new("scenario.ron"),
    )
    .unwrap();
    let mut expected = parse_scenario(LISTED, Path::new("listed.ron")).unwrap();
    let spheroflow::input::scenario::CreationSpec::Explicit { particles } = &mut expected.particles.creation else {
        panic!("the scenario lists its particles");
    };
    particles[1].velocity = glam::DVec3::new(0.0, 0.0, -1.0);
    assert_eq!(ran, expected);

    let (ok, stderr) = spheroflow(&["run", file, "--threads", "1", "--resume", out_arg]);
    assert!(!ok, "a run of another scenario was continued");
    assert!(
        stderr.contains(&format!("(it differs in {key}[2])")),
        "only the z component differs: {stderr}"
    );

    let (ok, stderr) = spheroflow(&["check", file, "--set", "particles.creation.particles[2].velocity=(0.0, 0.0, 1.0)"]);
    assert!(!ok, "a third element of two was set");
    assert!(
        stderr.contains("`particles.creation.particles` has 2 element(s), so it has no `[2]`"),
        "{stderr}"
    );
}

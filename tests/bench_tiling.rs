//! `spheroflow bench --tile-x N` measures a bed N times wider: N side-by-side copies of the
//! checkpoint's particles in a box N times wider, and a gas grid N times wider at the same cell
//! size, so that the gas work grows with the bed and every rod lies over a cell of the grid.
//! Checked through the command line on a bed of 40 rods, as a user runs it.

#[path = "common/cli.rs"]
mod cli;

use cli::spheroflow;

const BED: &str = r#"
Scenario(
    domain: DomainSpec(size: (0.03, 0.03, 0.06)),
    particles: ParticleSpec(
        shape: Spherocylinder(length: 0.012, diameter: 0.003),
        density: 1395.0,
        creation: RandomInsertion(count: 40, seed: 5),
    ),
    contact: ContactSpec(restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    wall_contact: ContactSpec(restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    time_step: 1.0e-5,
    end_time: 0.001,
    gas: Some(GasSpec(cell_size: 0.015, inflow_velocity: 0.5)),
)
"#;

/// The report's line of a quantity, e.g. `gas cells`.
fn line<'a>(report: &'a str, name: &str) -> &'a str {
    report
        .lines()
        .find(|l| l.starts_with(name))
        .unwrap_or_else(|| panic!("no `{name}` in\n{report}"))
}

#[test]
fn a_tiled_bed_has_a_gas_grid_as_wide_as_its_box() {
    let dir = tempfile::tempdir().unwrap();
    let bed = dir.path().join("bed.ron");
    std::fs::write(&bed, BED).unwrap();
    let out = dir.path().join("out");
    let (ok, _, stderr) = spheroflow(&["run", bed.to_str().unwrap(), "--out", out.to_str().unwrap(), "--threads", "1"]);
    assert!(ok, "run failed: {stderr}");
    let follow = dir.path().join("follow.ron");
    std::fs::write(
        &follow,
        BED.replace("RandomInsertion(count: 40, seed: 5)", "Checkpoint(path: \"out/final.ckpt\")"),
    )
    .unwrap();

    let bench = |tile: &str| {
        let (ok, stdout, stderr) = spheroflow(&[
            "bench",
            follow.to_str().unwrap(),
            "--tile-x",
            tile,
            "--warmup",
            "2",
            "--steps",
            "10",
            "--repeats",
            "1",
            "--threads",
            "1",
        ]);
        assert!(ok, "bench --tile-x {tile} failed: {stderr}");
        stdout
    };
    // The 3 cm box holds 2 × 2 × 4 cells of 1.5 cm; three copies side by side hold 6 × 2 × 4.
    let one = bench("1");
    assert!(line(&one, "particles").ends_with(" 40"), "{one}");
    assert!(line(&one, "gas cells").contains("2 × 2 × 4 (16)"), "{one}");
    let three = bench("3");
    assert!(line(&three, "particles").ends_with(" 120"), "{three}");
    assert!(line(&three, "gas cells").contains("6 × 2 × 4 (48)"), "{three}");
}

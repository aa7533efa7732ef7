//! What a run leaves behind: the resolved scenario, the CSV log, VTK frames tied together by a
//! ParaView collection, and a checkpoint that a second run starts from with the same state.
//! Checked on a short run of 40 rods through the command line, as a user runs it.

#[path = "common/cli.rs"]
mod cli;

use cli::spheroflow;
use spheroflow::output::vtk_read::VtkFile;
use spheroflow::run::checkpoint::Checkpoint;
use std::path::Path;

const SCENARIO: &str = r#"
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
    end_time: 0.02,
    output: OutputSpec(vtk_interval: Some(0.005), log_interval: 0.001),
)
"#;

/// Values in the `DataArray` named `name` of a VTK XML file.
fn data_array(vtp: &VtkFile, name: &str) -> Vec<f64> {
    vtp.array(name).unwrap_or_else(|e| panic!("{e:#}"))
}

#[test]
fn a_run_writes_whole_readable_outputs_and_a_checkpoint_to_resume_from() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("small.ron");
    std::fs::write(&scenario, SCENARIO).unwrap();
    let out = dir.path().join("out");
    let (ok, stdout, stderr) = spheroflow(&["run", scenario.to_str().unwrap(), "--out", out.to_str().unwrap(), "--threads", "2"]);
    assert!(ok, "run failed: {stderr}");
    assert!(stdout.contains("ran 2000 steps"), "{stdout}");

    // No temporary file is left behind.
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");

    // The log: header plus one line per 1 ms (20 lines), each with every column.
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let lines: Vec<&str> = log.lines().collect();
    assert_eq!(lines.len(), 21, "{log}");
    let columns = lines[0].split(',').count();
    assert!(lines.iter().all(|l| l.split(',').count() == columns));

    // The collection lists frames at t = 0, 5, 10, 15, 20 ms, and each exists with 40 points and
    // 3 components per point in every vector array; axes are unit vectors.
    let pvd = std::fs::read_to_string(out.join("particles.pvd")).unwrap();
    let frames: Vec<&str> = pvd.split("file=\"").skip(1).map(|s| &s[..s.find('"').unwrap()]).collect();
    assert_eq!(frames.len(), 5, "{pvd}");
    for frame in &frames {
        let vtp = VtkFile::read(&out.join(frame)).unwrap();
        assert!(vtp.xml().contains("NumberOfPoints=\"40\""));
        for name in [
            "position",
            "axis",
            "velocity",
            "angular_velocity",
            "force_contact",
            "torque_contact",
            "force_drag",
            "force_pressure",
            "force_lift",
            "torque_hydro",
        ] {
            assert_eq!(data_array(&vtp, name).len(), 120, "{frame}: {name}");
        }
        let axis = data_array(&vtp, "axis");
        assert!(
            axis.chunks(3)
                .all(|u| ((u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) - 1.0).abs() < 1e-12)
        );
        assert!(std::fs::read(out.join(frame)).unwrap().trim_ascii_end().ends_with(b"</VTKFile>"));
    }

    // The resolved scenario parses again, and the checkpoint holds the final state.
    let resolved = out.join("scenario.ron");
    assert!(spheroflow(&["check", resolved.to_str().unwrap()]).0);
    let checkpoint = Checkpoint::read(&out.join("final.ckpt")).unwrap();
    assert_eq!(checkpoint.particles.len(), 40);
    assert_eq!(checkpoint.step, 2000);

    // A second scenario starts from that checkpoint: its first frame is the checkpoint's state.
    let follow = dir.path().join("follow.ron");
    let text = SCENARIO
        .replace("RandomInsertion(count: 40, seed: 5)", "Checkpoint(path: \"out/final.ckpt\")")
        .replace("end_time: 0.02", "end_time: 0.001");
    std::fs::write(&follow, text).unwrap();
    let out2 = dir.path().join("out2");
    let (ok, _, stderr) = spheroflow(&["run", follow.to_str().unwrap(), "--out", out2.to_str().unwrap()]);
    assert!(ok, "{stderr}");
    let first = VtkFile::read(&out2.join("particles_00000000.vtp")).unwrap();
    let positions = data_array(&first, "position");
    for (p, record) in positions.chunks(3).zip(&checkpoint.particles) {
        // The frame holds the f64s themselves (appended binary), so equality is exact.
        assert_eq!(p, record.position.to_array());
    }
}

/// `spheroflow check` lists the phases in order with the systems that run in them.
#[test]
fn check_prints_the_schedule_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("small.ron");
    std::fs::write(&scenario, SCENARIO).unwrap();
    let (ok, stdout, stderr) = spheroflow(&["check", scenario.to_str().unwrap()]);
    assert!(ok, "{stderr}");
    let order = [
        "gather_particles",
        "integrate_first_half",
        "update_neighbours",
        "compute_contacts",
        "integrate_second_half",
        "advance_clock",
    ];
    let positions: Vec<usize> = order
        .iter()
        .map(|s| stdout.find(s).unwrap_or_else(|| panic!("{s} missing")))
        .collect();
    assert!(positions.windows(2).all(|w| w[0] < w[1]), "{stdout}");
    assert!(stdout.contains("DEM steps per collision      23.14"), "{stdout}");
    assert!(Path::new(&scenario).exists());
}

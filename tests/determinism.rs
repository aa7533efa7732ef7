//! Determinism: the same scenario and seed give bit-identical states whatever the thread count.
//! Forces are summed per particle in list order, never by racing threads, so the hash of every
//! position, orientation, velocity and angular momentum must match exactly (no tolerance).

use spheroflow::parse::parse_scenario;
use spheroflow::simulation::Simulation;
use spheroflow::validate::validate;
use std::path::Path;

const SCENARIO: &str = r#"
Scenario(
    domain: DomainSpec(size: (0.04, 0.04, 0.12)),
    particles: ParticleSpec(
        shape: Spherocylinder(length: 0.012, diameter: 0.003),
        density: 1395.0,
        creation: RandomInsertion(count: 400, seed: 11),
    ),
    contact: ContactSpec(restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    wall_contact: ContactSpec(restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    time_step: 1.0e-5,
    end_time: 0.03,
)
"#;

fn final_hash(threads: usize) -> (u64, u64) {
    let path = Path::new("determinism.ron");
    let plan = validate(parse_scenario(SCENARIO, path).unwrap(), path).unwrap();
    let steps = plan.steps;
    let mut sim = Simulation::new(plan, threads).unwrap();
    for _ in 0..steps {
        sim.step();
    }
    let builds = sim.world.resource::<spheroflow_systems::neighbours::NeighbourList>().builds;
    (sim.state_hash(), builds)
}

#[test]
fn one_and_two_threads_give_bit_identical_states() {
    let (one, builds) = final_hash(1);
    let (two, _) = final_hash(2);
    // The run must exercise list rebuilds and contacts, or the comparison proves little.
    assert!(builds > 10, "only {builds} neighbour builds");
    assert_eq!(one, two, "1 thread: {one:016x}, 2 threads: {two:016x}");
    let (three, _) = final_hash(3);
    assert_eq!(one, three, "1 thread: {one:016x}, 3 threads: {three:016x}");
}

//! Bounded fuzzing of the input path: mutated scenario text, mutated checkpoints, mutated study
//! files and hostile `--set` keys must each be accepted or refused with a message, never panic;
//! loading a study, refused or not, writes nothing.
//!
//! Each case starts from a valid input (the bad-input control, the README's settling scenario, a
//! gas scenario with every gas key, explicit particles, the mini study) and applies one to three
//! mutations: delete a span, insert hostile text or random bytes, replace a number by a hostile
//! one (0, −1, 1e300, −1e−300, NaN, inf, integers past `u64`), swap an identifier for another
//! field or variant name, duplicate or drop a line, truncate at a byte; half the scenario cases
//! only replace numbers, so that most of them still parse and reach `validate`. The mutant is
//! written to a file and read as `spheroflow check` and `run` read it:
//! - an error names the file, and a refusal lists at least one value with a reason;
//! - a checkpoint's payload is mutated behind a header made to match it (length and CRC), so
//!   that the decoder and the checks of `validate` see hostile particles and histories;
//! - a scenario that validates is built (`Simulation::new`, which inserts the particles) and
//!   stepped twice, when it is small enough to do so quickly (at most [`MAX_STEPPED_PARTICLES`]
//!   particles and [`MAX_STEPPED_GAS_CELLS`] gas cells: a larger grid with a hostile pressure
//!   tolerance takes seconds per step): whatever `validate` lets through must run without a panic.
//!
//! The bound: the RNG is proptest's ChaCha with a fixed seed and no failure persistence, so CI
//! runs the same cases every time and a failure reproduces. 4 000 scenario mutants, 1 000
//! checkpoint mutants, 600 study mutants and 3 000 key settings take about 20 s in the test
//! profile (opt-level 3) on two shared cores, building and stepping the valid mutants being most
//! of it; that leaves room under a minute on a slower CI machine. Shrinking is capped (500 iterations, 30 s) so that a failure is
//! reported in bounded time as well.

#[path = "common/checkpoint_file.rs"]
mod checkpoint_file;

use checkpoint_file::{CHECKPOINT_HEADER, checkpoint_file};
use proptest::prelude::*;
use proptest::sample::{Index, select};
use proptest::test_runner::{Config, RngAlgorithm, RngSeed};
use spheroflow::commands::study::Study;
use spheroflow::input::error::ScenarioError;
use spheroflow::input::key_settings::{KeySettings, set_keys};
use spheroflow::input::parse::{parse_scenario, read_scenario};
use spheroflow::input::scenario::CreationSpec;
use spheroflow::input::validate::{RunPlan, validate};
use spheroflow::run::checkpoint::{Checkpoint, FORMAT_VERSION};
use spheroflow::run::simulation::Simulation;
use std::path::{Path, PathBuf};
use std::sync::LazyLock;

/// Most particles a valid mutant may have to be built and stepped.
const MAX_STEPPED_PARTICLES: usize = 5_000;
/// Most gas cells a valid mutant may have to be built and stepped.
const MAX_STEPPED_GAS_CELLS: usize = 20_000;

/// A gas scenario with every gas key written out: `case_tiny.ron` with inserted particles.
const GAS_SEED: &str = r#"Scenario(
    domain: DomainSpec(size: (0.045, 0.045, 0.18)),
    particles: ParticleSpec(
        shape: Spherocylinder(length: 0.012, diameter: 0.003),
        density: 1395.0,
        creation: RandomInsertion(count: 60, seed: 7, region: Some(RegionSpec(min: (0.0, 0.0, 0.0), max: (0.045, 0.045, 0.09)))),
    ),
    contact: ContactSpec(normal_stiffness: 1.0e4, tangential_stiffness: Some(2.0e3), restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    wall_contact: ContactSpec(normal_stiffness: 1.0e4, restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    rolling: Epsd2,
    normal_damping: ExactRestitution,
    gravity: (0.0, 0.0, -9.81),
    time_step: 1.0e-5,
    end_time: 0.05,
    neighbour_skin: 5.0e-4,
    output: OutputSpec(vtk_interval: Some(0.01), log_interval: 0.001, sampling: Some(SamplingSpec(interval: 0.002, start: 0.01))),
    gas: Some(GasSpec(
        cell_size: 0.015,
        inflow_velocity: 2.89,
        density: 1.2,
        viscosity: 1.8e-5,
        time_step: 1.0e-4,
        coupling: TwoWay,
        void_fraction: SatellitePoints(points: 100),
        void_floor: 0.3,
        forces: (
            drag: DragOptions(reynolds: Particle, lengthwise: Exact),
            lift: Some((closure: Zastawny(()), voidage_factor: true)),
            pitching_torque: Some((closure: Sanjeevi(()))),
            rotational_torque: Some((closure: Stokes)),
            magnus_lift: Some((closure: OesterleBuiDinh)),
        ),
        pressure_tolerance: 1.0e-8,
        turbulence: KEpsilon,
        k_epsilon: KEpsilonSpec(c_mu: 0.09, log_law_e: 9.8, inflow_intensity: 0.05, inflow_length_scale: Some(0.003)),
    )),
)
"#;

/// Explicit particles, a sphere shape, a frozen bed and early stopping.
const EXPLICIT_SEED: &str = r#"Scenario(
    domain: DomainSpec(size: (0.02, 0.02, 0.05)),
    particles: ParticleSpec(
        shape: Sphere(diameter: 0.003),
        density: 2500.0,
        creation: Explicit(particles: [
            ExplicitParticle(position: (0.01, 0.01, 0.01), axis: (1.0, 0.0, 0.0), velocity: (0.0, 0.0, -1.0), angular_velocity: (0.0, 5.0, 0.0)),
            ExplicitParticle(position: (0.01, 0.01, 0.02)),
        ]),
    ),
    contact: ContactSpec(normal_stiffness: 1.0e5, restitution: 1.0, friction: 0.0),
    wall_contact: ContactSpec(restitution: 0.9, friction: 0.3, rolling_friction: 0.1),
    rolling: Cdt,
    normal_damping: LogarithmicDecrement,
    time_step: 1.0e-6,
    end_time: 1.0e-4,
    stop_when_at_rest: Some(1.0e-3),
    motion: Frozen,
)
"#;

/// The scenarios the mutants start from.
const SCENARIO_SEEDS: [&str; 4] = [
    include_str!("bad_input/control_valid.ron"),
    include_str!("../scenarios/settle_small.ron"),
    GAS_SEED,
    EXPLICIT_SEED,
];

/// Numbers (and a few other values) put in place of a number.
const HOSTILE_NUMBERS: &[&str] = &[
    "0",
    "0.0",
    "-0.0",
    "-1",
    "-1.0",
    "1",
    "2",
    "1e300",
    "-1e300",
    "1e-300",
    "-1e-300",
    "5e-324",
    "1.7976931348623157e308",
    "1e309",
    "1e-9",
    "1e12",
    "NaN",
    "inf",
    "-inf",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "18446744073709551616",
    "99999999999999999999999999",
    "1_000",
    "0x10",
    "1.",
    ".5",
    "1e",
    "--1",
    "()",
    "\"1.0\"",
    "true",
    "None",
    "Some(1.0)",
    "(1e300, 1e300, 1e300)",
    "(0.0, 0.0, 0.0)",
    "[]",
];

/// Text inserted at a random place.
const HOSTILE_FRAGMENTS: &[&str] = &[
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    ",",
    ":",
    "\"",
    "\\",
    "//",
    "/*",
    "*/",
    "r#\"",
    "'",
    "\n",
    "\r",
    "\t",
    "\u{0}",
    "é",
    "\u{feff}",
    "😀",
    ", extra: 1.0",
    ", time_step: 1.0e-5",
    "Some(",
    "None",
    "((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((",
    "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[",
];

/// Names an identifier is swapped for: every field and variant of a scenario, and some that are
/// none.
const NAMES: &[&str] = &[
    "Scenario",
    "domain",
    "DomainSpec",
    "size",
    "particles",
    "ParticleSpec",
    "shape",
    "Spherocylinder",
    "Sphere",
    "length",
    "diameter",
    "density",
    "creation",
    "RandomInsertion",
    "count",
    "region",
    "RegionSpec",
    "min",
    "max",
    "seed",
    "Checkpoint",
    "path",
    "Explicit",
    "ExplicitParticle",
    "position",
    "axis",
    "velocity",
    "angular_velocity",
    "contact",
    "wall_contact",
    "ContactSpec",
    "normal_stiffness",
    "tangential_stiffness",
    "restitution",
    "friction",
    "rolling_friction",
    "rolling",
    "Epsd2",
    "Cdt",
    "normal_damping",
    "ExactRestitution",
    "LogarithmicDecrement",
    "gravity",
    "time_step",
    "end_time",
    "neighbour_skin",
    "stop_when_at_rest",
    "output",
    "OutputSpec",
    "vtk_interval",
    "log_interval",
    "sampling",
    "SamplingSpec",
    "interval",
    "start",
    "motion",
    "Free",
    "Frozen",
    "gas",
    "GasSpec",
    "cell_size",
    "inflow_velocity",
    "viscosity",
    "coupling",
    "TwoWay",
    "OneWay",
    "void_fraction",
    "SatellitePoints",
    "points",
    "CentreCell",
    "void_floor",
    "drag",
    "DragOptions",
    "reynolds",
    "Particle",
    "Superficial",
    "lengthwise",
    "Exact",
    "Crosswise",
    "lift",
    "torque",
    "Zastawny",
    "Sanjeevi",
    "rotational_torque",
    "Stokes",
    "PowerLaw",
    "forces",
    "closure",
    "voidage_factor",
    "pitching_torque",
    "magnus_lift",
    "OesterleBuiDinh",
    "RubinowKeller",
    "pressure_tolerance",
    "turbulence",
    "KEpsilon",
    "Laminar",
    "k_epsilon",
    "KEpsilonSpec",
    "c_mu",
    "log_law_e",
    "inflow_intensity",
    "inflow_length_scale",
    "Some",
    "None",
    "true",
    "false",
    "NaN",
    "inf",
    "Study",
    "bed",
    "base",
    "cases",
    "Case",
    "name",
    "set",
    "x",
    "_",
];

/// One change to a text.
#[derive(Clone, Debug)]
enum Mutation {
    /// Remove up to `len` bytes from a place.
    Delete(Index, usize),
    /// Insert bytes at a place.
    Insert(Index, Vec<u8>),
    /// Replace one of the numbers by another value.
    Number(Index, &'static str),
    /// Replace one of the identifiers by another name.
    Ident(Index, &'static str),
    /// Write one line twice.
    DuplicateLine(Index),
    /// Remove one line.
    DropLine(Index),
    /// Cut the text at a byte.
    Truncate(Index),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let bytes = prop_oneof![
        select(HOSTILE_FRAGMENTS).prop_map(|s| s.as_bytes().to_vec()),
        select(HOSTILE_NUMBERS).prop_map(|s| s.as_bytes().to_vec()),
        select(NAMES).prop_map(|s| s.as_bytes().to_vec()),
        proptest::collection::vec(any::<u8>(), 1..8),
        "\\PC{1,6}".prop_map(String::into_bytes),
    ];
    prop_oneof![
        2 => (any::<Index>(), 1..64usize).prop_map(|(at, len)| Mutation::Delete(at, len)),
        2 => (any::<Index>(), bytes).prop_map(|(at, b)| Mutation::Insert(at, b)),
        4 => (any::<Index>(), select(HOSTILE_NUMBERS)).prop_map(|(at, v)| Mutation::Number(at, v)),
        2 => (any::<Index>(), select(NAMES)).prop_map(|(at, n)| Mutation::Ident(at, n)),
        1 => any::<Index>().prop_map(Mutation::DuplicateLine),
        1 => any::<Index>().prop_map(Mutation::DropLine),
        1 => any::<Index>().prop_map(Mutation::Truncate),
    ]
}

/// Byte ranges of the numbers in `text`: a digit not inside a word, with the sign before it and
/// the digits, point, exponent and `_` after it.
fn numbers(text: &[u8]) -> Vec<std::ops::Range<usize>> {
    let word = |b: u8| b.is_ascii_alphanumeric() || b == b'_';
    let mut found = Vec::new();
    let mut k = 0;
    while k < text.len() {
        if text[k].is_ascii_digit() && (k == 0 || !word(text[k - 1])) {
            let start = if k > 0 && text[k - 1] == b'-' { k - 1 } else { k };
            let mut end = k;
            while end < text.len()
                && (text[end].is_ascii_digit()
                    || matches!(text[end], b'.' | b'e' | b'E' | b'_')
                    || (matches!(text[end], b'+' | b'-') && matches!(text[end - 1], b'e' | b'E')))
            {
                end += 1;
            }
            found.push(start..end);
            k = end;
        } else {
            k += 1;
        }
    }
    found
}

/// Byte ranges of the identifiers in `text`.
fn identifiers(text: &[u8]) -> Vec<std::ops::Range<usize>> {
    let mut found = Vec::new();
    let mut k = 0;
    while k < text.len() {
        if (text[k].is_ascii_alphabetic() || text[k] == b'_') && (k == 0 || !text[k - 1].is_ascii_alphanumeric()) {
            let start = k;
            while k < text.len() && (text[k].is_ascii_alphanumeric() || text[k] == b'_') {
                k += 1;
            }
            found.push(start..k);
        } else {
            k += 1;
        }
    }
    found
}

/// Byte ranges of the lines of `text`, each with its newline.
fn lines(text: &[u8]) -> Vec<std::ops::Range<usize>> {
    let mut found = Vec::new();
    let mut start = 0;
    for (k, &b) in text.iter().enumerate() {
        if b == b'\n' {
            found.push(start..k + 1);
            start = k + 1;
        }
    }
    if start < text.len() {
        found.push(start..text.len());
    }
    found
}

/// `text` with one range replaced.
fn splice(text: &mut Vec<u8>, range: std::ops::Range<usize>, with: &[u8]) {
    text.splice(range, with.iter().copied());
}

impl Mutation {
    fn apply(&self, text: &mut Vec<u8>) {
        let at = |i: &Index, len: usize| i.index(len + 1);
        let pick = |i: &Index, ranges: Vec<std::ops::Range<usize>>| (!ranges.is_empty()).then(|| ranges[i.index(ranges.len())].clone());
        match self {
            Self::Delete(i, len) => {
                let start = at(i, text.len());
                let end = (start + len).min(text.len());
                splice(text, start..end, b"");
            }
            Self::Insert(i, bytes) => {
                let k = at(i, text.len());
                splice(text, k..k, bytes);
            }
            Self::Number(i, value) => {
                if let Some(r) = pick(i, numbers(text)) {
                    splice(text, r, value.as_bytes());
                }
            }
            Self::Ident(i, name) => {
                if let Some(r) = pick(i, identifiers(text)) {
                    splice(text, r, name.as_bytes());
                }
            }
            Self::DuplicateLine(i) => {
                if let Some(r) = pick(i, lines(text)) {
                    let line = text[r.clone()].to_vec();
                    splice(text, r.start..r.start, &line);
                }
            }
            Self::DropLine(i) => {
                if let Some(r) = pick(i, lines(text)) {
                    splice(text, r, b"");
                }
            }
            Self::Truncate(i) => {
                let k = at(i, text.len());
                text.truncate(k);
            }
        }
    }
}

/// `seed` with `mutations` applied in order.
fn mutant(seed: &str, mutations: &[Mutation]) -> Vec<u8> {
    let mut text = seed.as_bytes().to_vec();
    for m in mutations {
        m.apply(&mut text);
    }
    text
}

/// The fixed, reproducible configuration of a fuzz test of `cases` cases.
fn config(cases: u32) -> Config {
    Config {
        cases,
        failure_persistence: None,
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(0x5348_4650_5a5a),
        max_shrink_iters: 500,
        max_shrink_time: 30_000,
        ..Config::default()
    }
}

/// An error of the scenario at `path` names the file, and a refusal says what and why.
fn assert_explains(err: &ScenarioError, path: &Path) {
    let shown = err.to_string();
    assert!(
        shown.contains(&path.display().to_string()),
        "the message does not name the file: {shown}"
    );
    if let ScenarioError::Invalid { problems, .. } = err {
        assert!(!problems.is_empty(), "a refusal lists no value: {shown}");
        for p in problems {
            assert!(
                !p.field.is_empty() && !p.value.is_empty() && !p.reason.is_empty(),
                "a refused value lacks its field, value or reason: {shown}"
            );
        }
    }
}

/// Particles the plan creates, when it says how many without a file.
fn particle_count(plan: &RunPlan) -> Option<usize> {
    match &plan.scenario.particles.creation {
        CreationSpec::RandomInsertion { count, .. } => Some(*count),
        CreationSpec::Explicit { particles } => Some(particles.len()),
        CreationSpec::Checkpoint { .. } | CreationSpec::WarmStart { .. } => plan.checkpoint.as_ref().map(|c| c.particles.len()),
    }
}

/// A plan that validated is built and stepped twice when it is small enough; an insertion that
/// cannot place every particle is an error, not a panic.
fn build_and_step(plan: RunPlan) {
    let cells = plan.gas.as_ref().map_or(0, |g| g.grid.dims.iter().product::<usize>());
    if particle_count(&plan).is_none_or(|n| n > MAX_STEPPED_PARTICLES) || cells > MAX_STEPPED_GAS_CELLS {
        return;
    }
    if let Ok(mut sim) = Simulation::new(plan, 1) {
        assert!(
            spheroflow::commands::check::report(&sim).contains("steps"),
            "the check report is empty"
        );
        // A warm start begins at its checkpoint's step.
        let start = sim.step_count();
        sim.step();
        sim.step();
        assert_eq!(sim.step_count(), start + 2);
    }
}

/// Read, validate and, when valid and small, build and step the scenario bytes `text`, as a file
/// in `dir`.
fn exercise_scenario(dir: &Path, text: &[u8]) {
    let path = dir.join("fuzzed.ron");
    std::fs::write(&path, text).unwrap();
    match read_scenario(&path).and_then(|s| validate(s, &path)) {
        Err(e) => assert_explains(&e, &path),
        Ok(plan) => build_and_step(plan),
    }
}

/// What a fuzz scenario case is: a seed and one to three mutations of any kind, or one to four
/// numbers replaced (which mostly keeps the text a scenario, so that `validate` and the run
/// see the hostile values rather than the parser).
fn scenario_case() -> impl Strategy<Value = (usize, Vec<Mutation>)> {
    let number = (any::<Index>(), select(HOSTILE_NUMBERS)).prop_map(|(at, v)| Mutation::Number(at, v));
    (
        0..SCENARIO_SEEDS.len(),
        prop_oneof![
            proptest::collection::vec(mutation(), 1..=3),
            proptest::collection::vec(number, 1..=4)
        ],
    )
}

/// The seeds are valid: a mutant departs from a scenario that runs.
#[test]
fn the_scenario_seeds_are_valid() {
    for (k, seed) in SCENARIO_SEEDS.iter().enumerate() {
        let path = PathBuf::from(format!("seed_{k}.ron"));
        let plan = parse_scenario(seed, &path)
            .and_then(|s| validate(s, &path))
            .unwrap_or_else(|e| panic!("seed {k} is refused: {e}"));
        assert!(
            particle_count(&plan).is_some_and(|n| n <= MAX_STEPPED_PARTICLES),
            "seed {k} is too big to step"
        );
    }
}

/// Hand-picked extremes the random mutants are unlikely to combine: each is a seed with some
/// text replaced, and must still parse (so that it tests `validate` and the run, not the parser).
const EXTREMES: &[(usize, &[(&str, &str)])] = &[
    (
        0,
        &[
            ("length: 0.012, diameter: 0.003", "length: 1e200, diameter: 1e200"),
            ("(0.06, 0.06, 0.40)", "(1e201, 1e201, 1e201)"),
        ],
    ),
    (0, &[("length: 0.012, diameter: 0.003", "length: 1e-100, diameter: 1e-100")]),
    (0, &[("density: 1395.0", "density: 1e300")]),
    (0, &[("density: 1395.0", "density: 5e-324")]),
    (0, &[("normal_stiffness: 1.0e4", "normal_stiffness: 5e-324")]),
    (0, &[("time_step: 1.0e-5", "time_step: 1e-300")]),
    (0, &[("end_time: 1.0e-3", "end_time: 1e300")]),
    (0, &[("(0.06, 0.06, 0.40)", "(0.003, 0.003, 0.003)"), ("count: 100", "count: 1")]),
    (
        0,
        &[("(0.06, 0.06, 0.40)", "(7000.0, 7000.0, 7000.0)"), ("count: 100", "count: 5000")],
    ),
    (2, &[("gravity: (0.0, 0.0, -9.81)", "gravity: (1e300, -1e300, -1e300)")]),
    (2, &[("inflow_velocity: 2.89", "inflow_velocity: 1e300")]),
    (2, &[("density: 1.2", "density: 1e300"), ("viscosity: 1.8e-5", "viscosity: 5e-324")]),
    (2, &[("density: 1.2", "density: 5e-324"), ("viscosity: 1.8e-5", "viscosity: 1e300")]),
    (
        2,
        &[
            ("cell_size: 0.015", "cell_size: 0.045"),
            ("(0.045, 0.045, 0.18)", "(0.045, 0.045, 0.045)"),
            ("max: (0.045, 0.045, 0.09)", "max: (0.045, 0.045, 0.045)"),
            ("count: 60", "count: 5"),
        ],
    ),
    (
        2,
        &[
            ("void_floor: 0.3", "void_floor: 5e-324"),
            ("pressure_tolerance: 1.0e-8", "pressure_tolerance: 5e-324"),
        ],
    ),
    (
        2,
        &[
            ("inflow_intensity: 0.05", "inflow_intensity: 0.999999"),
            ("inflow_length_scale: Some(0.003)", "inflow_length_scale: Some(5e-324)"),
        ],
    ),
    (2, &[("c_mu: 0.09", "c_mu: 1e300"), ("log_law_e: 9.8", "log_law_e: 1e300")]),
    (
        2,
        &[(
            "Zastawny(())",
            "Zastawny((b: [1e300, 1e300, 1e300, 1e300, 1e300, 1e300, 1e300, 1e300, 1e300, 1e300]))",
        )],
    ),
    (2, &[("Stokes", "PowerLaw((r: [1e300, -1e300, 1e300, -1e300]))")]),
    (2, &[("time_step: 1.0e-4", "time_step: 1e300")]),
    (2, &[("points: 100", "points: 10000")]),
    (
        3,
        &[
            ("velocity: (0.0, 0.0, -1.0)", "velocity: (1e300, -1e300, 1e300)"),
            ("angular_velocity: (0.0, 5.0, 0.0)", "angular_velocity: (1e300, 1e300, 1e300)"),
        ],
    ),
    (3, &[("axis: (1.0, 0.0, 0.0)", "axis: (5e-324, 0.0, 0.0)")]),
    (3, &[("axis: (1.0, 0.0, 0.0)", "axis: (1e-300, 1e-300, 1e-300)")]),
    (3, &[("restitution: 1.0, friction: 0.0", "restitution: 5e-324, friction: 1e300")]),
    (
        3,
        &[
            ("stop_when_at_rest: Some(1.0e-3)", "stop_when_at_rest: Some(1e300)"),
            ("Frozen", "Free"),
        ],
    ),
];

/// The extremes are accepted or refused with a message, and those accepted run two steps,
/// without a panic.
#[test]
fn extreme_values_do_not_panic() {
    let dir = tempfile::tempdir().unwrap();
    for (k, (seed, replacements)) in EXTREMES.iter().enumerate() {
        let mut text = SCENARIO_SEEDS[*seed].to_string();
        for (from, to) in *replacements {
            assert!(text.contains(from), "extreme {k}: seed {seed} has no `{from}`");
            text = text.replacen(from, to, 1);
        }
        let path = dir.path().join(format!("extreme_{k}.ron"));
        parse_scenario(&text, &path).unwrap_or_else(|e| panic!("extreme {k} does not parse: {e}"));
        exercise_scenario(dir.path(), text.as_bytes());
    }
}

proptest! {
    #![proptest_config(config(4000))]

    /// Mutated scenario text is read, refused with a message naming the file, or validated and
    /// run for two steps, without a panic.
    #[test]
    fn mutated_scenarios_do_not_panic((seed, mutations) in scenario_case()) {
        let dir = tempfile::tempdir().unwrap();
        exercise_scenario(dir.path(), &mutant(SCENARIO_SEEDS[seed], &mutations));
    }
}

/// The control scenario started from the checkpoint `bed.ckpt` next to it.
static CHECKPOINT_SCENARIO: LazyLock<String> =
    LazyLock::new(|| SCENARIO_SEEDS[0].replacen("RandomInsertion(count: 100, seed: 1)", "Checkpoint(path: \"bed.ckpt\")", 1));

/// A real checkpoint: 60 of the control's rods inserted in a layer 15 mm thick and stepped
/// 0.05 s, until they lie on the floor and on each other, so that it holds contact histories.
static CHECKPOINT: LazyLock<Vec<u8>> = LazyLock::new(|| {
    let dir = tempfile::tempdir().unwrap();
    let plan = checkpoint_plan(dir.path());
    let mut sim = Simulation::new(plan, 1).expect("the checkpoint's world is built");
    for _ in 0..5000 {
        sim.step();
    }
    let file = dir.path().join("bed.ckpt");
    sim.checkpoint().write(&file).expect("the checkpoint is written");
    std::fs::read(file).unwrap()
});

/// The scenario that writes [`CHECKPOINT`] (60 rods in a 15 mm layer), run to 0.1 s so that a
/// run continued from the checkpoint has steps left.
fn checkpoint_plan(dir: &Path) -> RunPlan {
    let path = dir.join("control.ron");
    let text = SCENARIO_SEEDS[0]
        .replace("(0.06, 0.06, 0.40)", "(0.06, 0.06, 0.015)")
        .replace("count: 100", "count: 60");
    let mut scenario = parse_scenario(&text, &path).expect("the checkpoint's scenario parses");
    scenario.end_time = 0.1;
    validate(scenario, &path).expect("the checkpoint's scenario is valid")
}

/// One change to a checkpoint's payload.
#[derive(Clone, Debug)]
enum PayloadMutation {
    /// Set one byte.
    Set(Index, u8),
    /// Remove up to `len` bytes from a place.
    Delete(Index, usize),
    /// Insert bytes at a place.
    Insert(Index, Vec<u8>),
}

fn payload_mutation() -> impl Strategy<Value = PayloadMutation> {
    prop_oneof![
        4 => (any::<Index>(), any::<u8>()).prop_map(|(at, b)| PayloadMutation::Set(at, b)),
        1 => (any::<Index>(), 1..16usize).prop_map(|(at, len)| PayloadMutation::Delete(at, len)),
        1 => (any::<Index>(), proptest::collection::vec(any::<u8>(), 1..16)).prop_map(|(at, b)| PayloadMutation::Insert(at, b)),
    ]
}

/// The seeds are valid: the checkpoint scenario with the real checkpoint runs, and the checkpoint
/// holds contact histories for the mutants to corrupt.
#[test]
fn the_checkpoint_seed_is_valid() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bed.ckpt"), &*CHECKPOINT).unwrap();
    let path = dir.path().join("from_checkpoint.ron");
    let plan = parse_scenario(&CHECKPOINT_SCENARIO, &path)
        .and_then(|s| validate(s, &path))
        .unwrap_or_else(|e| panic!("the checkpoint seed is refused: {e}"));
    let checkpoint = plan.checkpoint.as_ref().expect("the plan holds the checkpoint");
    assert_eq!(checkpoint.particles.len(), 60);
    assert!(
        !checkpoint.pair_history.is_empty() && !checkpoint.wall_history.is_empty(),
        "no contact histories"
    );
}

proptest! {
    #![proptest_config(config(1000))]

    /// A checkpoint whose payload is mutated behind a valid header (length and CRC recomputed) is
    /// decoded or refused, and one accepted starts a run of two steps, without a panic: a new run
    /// from its particles, and the run that wrote it continued from it (`--resume`).
    #[test]
    fn mutated_checkpoints_do_not_panic(mutations in proptest::collection::vec(payload_mutation(), 1..=3)) {
        let mut payload = CHECKPOINT[CHECKPOINT_HEADER..].to_vec();
        for m in &mutations {
            match m {
                PayloadMutation::Set(at, b) => {
                    let k = at.index(payload.len());
                    payload[k] = *b;
                }
                PayloadMutation::Delete(at, len) => {
                    let k = at.index(payload.len());
                    payload.drain(k..(k + len).min(payload.len()));
                }
                PayloadMutation::Insert(at, bytes) => {
                    let k = at.index(payload.len() + 1);
                    payload.splice(k..k, bytes.iter().copied());
                }
            }
        }
        let dir = tempfile::tempdir().unwrap();
        // Behind a header that matches it, so that the decoder and the checks after it see the
        // mutated bytes instead of a checksum mismatch.
        std::fs::write(dir.path().join("bed.ckpt"), checkpoint_file(FORMAT_VERSION, &payload)).unwrap();
        exercise_scenario(dir.path(), CHECKPOINT_SCENARIO.as_bytes());
        let file = dir.path().join("bed.ckpt");
        if let Ok(checkpoint) = Checkpoint::read(&file)
            && let Ok(mut sim) = Simulation::resume(checkpoint_plan(dir.path()), checkpoint, &file, 1)
        {
            sim.step();
            sim.step();
        }
    }
}

/// The study file the study mutants start from, with its bed and base next to it.
const STUDY_SEED: &str = r#"// mini study
Study(
    bed: "bed.ron",
    base: "base.ron",
    cases: [
        Case(name: "Drag"),
        Case(name: "L_Zast", set: {"gas.forces.lift": "Some((closure: Zastawny(()), voidage_factor: true))"}),
        Case(name: "T_Sanj", set: {"gas.forces.pitching_torque": "Some((closure: Sanjeevi(())))", "time_step": "2.0e-5", "gas.forces.drag.reynolds": "Superficial"}),
        Case(name: "Fine-grid_2", set: {"gas.cell_size": "0.0075", "output.sampling": "Some(SamplingSpec(interval: 0.001))"}),
    ],
)
"#;

proptest! {
    #![proptest_config(config(600))]

    /// Mutated study text is loaded or refused without a panic, and loading writes nothing: the
    /// output folder is still absent afterwards.
    #[test]
    fn mutated_studies_do_not_panic_or_write(mutations in proptest::collection::vec(mutation(), 1..=3)) {
        let dir = tempfile::tempdir().unwrap();
        std::fs::copy(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/study/bed_mini.ron"), dir.path().join("bed.ron")).unwrap();
        std::fs::copy(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/study/case_mini.ron"), dir.path().join("base.ron")).unwrap();
        let file = dir.path().join("study.ron");
        std::fs::write(&file, mutant(STUDY_SEED, &mutations)).unwrap();
        let out = dir.path().join("out");
        if let Err(e) = Study::load(&file, &out) {
            prop_assert!(e.to_string().contains(&file.display().to_string()), "the message does not name the study: {}", e);
        }
        prop_assert!(!out.exists(), "loading the study wrote {}", out.display());
    }
}

/// A dotted key of one to four names.
fn key() -> impl Strategy<Value = String> {
    prop_oneof![
        proptest::collection::vec(select(NAMES), 1..=4).prop_map(|names| names.join(".")),
        "[a-z_.]{0,12}",
        select(&["", ".", "..", "gas.", ".gas", "gas..lift", "gas.lift.", "particles.shape.length"][..]).prop_map(String::from),
    ]
}

/// A RON value for a key: hostile numbers and fragments, names, and mutated real values.
fn value() -> impl Strategy<Value = String> {
    let real = select(
        &[
            "Some(Zastawny(()))",
            "Some(GasSpec(cell_size: 0.015, inflow_velocity: 2.89))",
            "(0.03, 0.03, 0.09)",
            "0.46",
            "\"x\"",
            "r#\"a\"#",
        ][..],
    );
    prop_oneof![
        select(HOSTILE_NUMBERS).prop_map(String::from),
        select(HOSTILE_FRAGMENTS).prop_map(String::from),
        select(NAMES).prop_map(String::from),
        (real, proptest::collection::vec(mutation(), 0..=2)).prop_map(|(v, m)| String::from_utf8_lossy(&mutant(v, &m)).into_owned()),
    ]
}

proptest! {
    #![proptest_config(config(3000))]

    /// Hostile keys and values set on a gas scenario (`--set` and the cases of a study) are set
    /// or refused by name without a panic, and the result is validated as any scenario.
    #[test]
    fn hostile_keys_do_not_panic(keys in proptest::collection::vec((key(), value()), 1..=2)) {
        let path = Path::new("gas_seed.ron");
        let base = parse_scenario(GAS_SEED, path).expect("the gas seed parses");
        match set_keys(&base, &KeySettings(keys.clone())) {
            Err(e) => prop_assert!(keys.iter().any(|(k, _)| *k == e.key), "the error names another key: {}", e),
            Ok(scenario) => {
                if let Err(e) = validate(scenario, path) {
                    assert_explains(&e, path);
                }
            }
        }
    }
}

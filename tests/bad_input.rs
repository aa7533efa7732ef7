//! Hostile and bad input: every scenario in `tests/bad_input/` (one small file per case, each
//! departing from `control_valid.ron` in one place) must be refused with its own specific message
//! and a non-zero exit, never a panic.
//!
//! Each case is checked at two layers:
//! - the library: `read_scenario` + `validate` return the right `ScenarioError` variant; syntax
//!   errors carry the file, the `line:column` and the message, and the `(in field ...)` note where
//!   the field is told by position only (not for errors that already name the field: unknown,
//!   missing or duplicate fields); refused values carry the dotted field (`particles.density`),
//!   the value and the limit;
//! - the binary: `spheroflow check FILE` and `spheroflow run FILE --out DIR` exit non-zero, print
//!   the expected text on stderr, each OS reason exactly once, and do not panic; `run` leaves no
//!   partial output (DIR does not exist afterwards).
//!
//! A checkpoint the particles are created from is read and checked by `validate` itself: a
//! missing, garbage, truncated or mismatched checkpoint is a refused `particles.creation.path`
//! whose reason is the checkpoint's error, so `check` refuses it as well as `run`. Those cases are
//! copied into a temporary folder next to the file they name.
//!
//! Tests marked `#[ignore = "..."]` are known defects of the program (input accepted, vague or
//! misleading message): they state the behaviour the program should have and pass once it does.

use glam::DVec3;
use spheroflow::input::error::ScenarioError;
use spheroflow::input::parse::read_scenario;
use spheroflow::input::validate::{RunPlan, validate};
use spheroflow::run::checkpoint::{Checkpoint, FORMAT_VERSION, OLDEST_READ_VERSION};
use spheroflow::run::simulation::Simulation;
use spheroflow_systems::shape::Shape;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus};
use std::sync::LazyLock;

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

/// A file of `tests/bad_input/`.
fn case_file(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests").join("bad_input").join(name)
}

/// Read and validate a scenario, as `spheroflow check` does before building the world.
fn load(path: &Path) -> Result<RunPlan, ScenarioError> {
    validate(read_scenario(path)?, path)
}

/// The error a file must give at the library layer.
fn refusal_of(path: &Path) -> ScenarioError {
    match load(path) {
        Ok(_) => panic!("{} was accepted by read_scenario + validate", path.display()),
        Err(e) => e,
    }
}

/// Exit status and stderr of one `spheroflow` invocation.
struct Outcome {
    status: ExitStatus,
    stderr: String,
}

impl Outcome {
    fn of(command: &mut Command) -> Self {
        let out = command.output().expect("spheroflow starts");
        Self {
            status: out.status,
            stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        }
    }

    /// Exited with a non-zero code (not killed by a signal), without a panic.
    fn assert_refused(&self) {
        assert!(!self.stderr.contains("panicked"), "spheroflow panicked:\n{}", self.stderr);
        assert!(
            matches!(self.status.code(), Some(c) if c != 0),
            "spheroflow did not refuse the input ({}); stderr:\n{}",
            self.status,
            self.stderr
        );
    }

    /// Exited with success.
    fn assert_accepted(&self) {
        assert!(
            self.status.success(),
            "spheroflow refused the input ({}); stderr:\n{}",
            self.status,
            self.stderr
        );
    }

    fn assert_says(&self, text: &str) {
        assert!(self.stderr.contains(text), "stderr lacks {text:?}:\n{}", self.stderr);
    }

    /// `text` appears exactly once on stderr.
    fn assert_says_once(&self, text: &str) {
        assert_eq!(
            self.stderr.matches(text).count(),
            1,
            "stderr does not hold {text:?} exactly once:\n{}",
            self.stderr
        );
    }
}

/// `spheroflow check FILE`.
fn check_cmd(scenario: &Path) -> Outcome {
    Outcome::of(Command::new(env!("CARGO_BIN_EXE_spheroflow")).arg("check").arg(scenario))
}

/// `spheroflow run FILE --out DIR --threads 1`.
fn run_cmd(scenario: &Path, out: &Path) -> Outcome {
    Outcome::of(
        Command::new(env!("CARGO_BIN_EXE_spheroflow"))
            .arg("run")
            .arg(scenario)
            .arg("--out")
            .arg(out)
            .args(["--threads", "1"]),
    )
}

/// Whether `text` holds `FILE:LINE:COLUMN:` with numbers for LINE and COLUMN.
fn has_position(text: &str, file: &Path) -> bool {
    let prefix = format!("{}:", file.display());
    text.match_indices(&prefix).any(|(k, _)| {
        let rest = &text[k + prefix.len()..];
        let mut parts = rest.splitn(3, ':');
        let number = |s: Option<&str>| s.is_some_and(|s| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()));
        number(parts.next()) && number(parts.next()) && parts.next().is_some()
    })
}

/// One value a scenario must have refused.
struct Refusal<'a> {
    /// Dotted field.
    field: &'a str,
    /// The value as printed (`None`: not checked).
    value: Option<&'a str>,
    /// Text the reason must contain (the limit).
    says: &'a [&'a str],
}

const fn refused<'a>(field: &'a str, value: &'a str, says: &'a [&'a str]) -> Refusal<'a> {
    Refusal {
        field,
        value: Some(value),
        says,
    }
}

/// The message of a syntax error.
enum Text<'a> {
    /// Exactly this (messages the program writes itself).
    Is(&'a str),
    /// Holding every one of these (messages of the RON parser).
    Has(&'a [&'a str]),
}

/// The `(in field ...)` note of a syntax error.
enum Note<'a> {
    /// Not checked.
    Unchecked,
    /// No note: the message names the field itself, or there is none to tell.
    Absent,
    /// The error is noted as sitting in this field.
    In(&'a str),
}

/// What a bad file must produce.
enum Expect<'a> {
    /// `ScenarioError::Syntax` at `at` (line, column; `None`: any position) with this message
    /// and note.
    Syntax {
        at: Option<(usize, usize)>,
        message: Text<'a>,
        note: Note<'a>,
    },
    /// `ScenarioError::Invalid` refusing exactly these values.
    Invalid(&'a [Refusal<'a>]),
}

/// Library layer: `read_scenario` + `validate` of the file `tests/bad_input/<name>` give the
/// expected error.
fn check_library(name: &str, expect: &Expect) {
    check_library_at(&case_file(name), expect);
}

/// Library layer: `read_scenario` + `validate` of `path` give the expected error.
fn check_library_at(path: &Path, expect: &Expect) {
    let name = path.file_name().unwrap().to_string_lossy();
    let err = refusal_of(path);
    let shown = err.to_string();
    match (expect, &err) {
        (
            Expect::Syntax { at, message: text, note },
            ScenarioError::Syntax {
                file,
                line,
                column,
                message,
                field: named,
            },
        ) => {
            assert_eq!(file, path, "{shown}");
            assert!(*line >= 1 && *column >= 1, "{name}: position {line}:{column} is not 1-based");
            if let Some(at) = at {
                assert_eq!((*line, *column), *at, "{name}: position of the error: {shown}");
            }
            assert!(
                shown.starts_with(&format!("{}:{line}:{column}: {message}", path.display())),
                "{shown}"
            );
            match text {
                Text::Is(s) => assert_eq!(message, s, "{name}: message of {shown}"),
                Text::Has(says) => {
                    for s in *says {
                        assert!(message.contains(s), "{name}: message lacks {s:?}: {shown}");
                    }
                }
            }
            match note {
                Note::Unchecked => {}
                Note::Absent => {
                    assert_eq!(named.as_deref(), None, "{name}: field noted by {shown}");
                    assert!(!shown.contains("(in field"), "{name}: {shown}");
                }
                Note::In(f) => {
                    assert_eq!(named.as_deref(), Some(*f), "{name}: field noted by {shown}");
                    assert!(shown.ends_with(&format!(" (in field `{f}`)")), "{shown}");
                }
            }
        }
        (Expect::Invalid(refusals), ScenarioError::Invalid { file, problems }) => {
            assert_eq!(file, path, "{shown}");
            assert_eq!(
                problems.len(),
                refusals.len(),
                "{name}: refused {} values, expected {}:\n{shown}",
                problems.len(),
                refusals.len()
            );
            for r in *refusals {
                let p = problems
                    .iter()
                    .find(|p| p.field == r.field)
                    .unwrap_or_else(|| panic!("{name}: `{}` is not refused:\n{shown}", r.field));
                if let Some(v) = r.value {
                    assert_eq!(p.value, v, "{name}: value of `{}`", r.field);
                }
                for s in r.says {
                    assert!(p.reason.contains(s), "{name}: reason for `{}` lacks {s:?}: {}", r.field, p.reason);
                }
                assert!(shown.contains(&format!("  - {} = {}: ", p.field, p.value)), "{shown}");
            }
        }
        _ => panic!("{name}: wrong kind of error: {err:?}"),
    }
}

/// Binary layer: `spheroflow check tests/bad_input/<name>` and `spheroflow run` refuse with the
/// expected text on stderr, and `run` leaves no output folder behind.
fn check_binary(name: &str, expect: &Expect) {
    let path = case_file(name);
    assert_refusal_printed(&check_cmd(&path), &path, expect);
    assert_run_refuses(&path, expect);
}

/// `spheroflow run` on `path` into a fresh folder refuses with the expected text and leaves no
/// partial output: the folder it was given does not exist afterwards.
fn assert_run_refuses(path: &Path, expect: &Expect) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    assert_refusal_printed(&run_cmd(path, &out), path, expect);
    assert!(!out.exists(), "run wrote {} for the refused {}", out.display(), path.display());
}

/// `out`, of `spheroflow check` or `run` on `path`, is a refusal with the expected text.
fn assert_refusal_printed(out: &Outcome, path: &Path, expect: &Expect) {
    out.assert_refused();
    out.assert_says(&path.display().to_string());
    match expect {
        Expect::Syntax { at, message, note } => {
            let position = match at {
                Some((line, column)) => format!("{}:{line}:{column}: ", path.display()),
                None => {
                    assert!(has_position(&out.stderr, path), "stderr lacks FILE:LINE:COLUMN:\n{}", out.stderr);
                    String::new()
                }
            };
            match message {
                Text::Is(s) => out.assert_says_once(&format!("{position}{s}")),
                Text::Has(says) => {
                    out.assert_says(&position);
                    for s in *says {
                        out.assert_says(s);
                    }
                }
            }
            match note {
                Note::Unchecked => {}
                Note::Absent => assert!(!out.stderr.contains("(in field"), "stderr notes a field:\n{}", out.stderr),
                Note::In(f) => out.assert_says_once(&format!(" (in field `{f}`)")),
            }
        }
        Expect::Invalid(refusals) => {
            out.assert_says("refused before the run");
            let listed = out.stderr.lines().filter(|l| l.starts_with("  - ")).count();
            assert_eq!(listed, refusals.len(), "refused values listed:\n{}", out.stderr);
            for r in *refusals {
                match r.value {
                    Some(v) => out.assert_says(&format!("  - {} = {v}: ", r.field)),
                    None => out.assert_says(&format!("  - {} = ", r.field)),
                }
                for s in r.says {
                    out.assert_says(s);
                }
            }
        }
    }
}

/// One module per file `tests/bad_input/<name>.ron`, with a `library` and a `binary` test.
macro_rules! bad_input {
    ($($(#[doc = $doc:literal])* $name:ident $([ignore = $why:literal])? => $expect:expr;)*) => {$(
        $(#[doc = $doc])*
        mod $name {
            use super::*;

            #[test]
            $(#[ignore = $why])?
            fn library() {
                check_library(concat!(stringify!($name), ".ron"), &$expect);
            }

            #[test]
            $(#[ignore = $why])?
            fn binary() {
                check_binary(concat!(stringify!($name), ".ron"), &$expect);
            }
        }
    )*};
}

// ---------------------------------------------------------------------------------------------
// The control: every case departs from it in one place, so each refusal is that case's own.
// ---------------------------------------------------------------------------------------------

#[test]
fn control_valid_is_accepted() {
    let path = case_file("control_valid.ron");
    load(&path).unwrap_or_else(|e| panic!("the control is refused: {e}"));
    check_cmd(&path).assert_accepted();
}

// ---------------------------------------------------------------------------------------------
// Syntax: malformed, truncated, wrongly typed, unknown or missing fields
// ---------------------------------------------------------------------------------------------

/// The message of a file that stops with one bracket open where the parser wants more.
const ENDS_EARLY: &str = "the file ends with 1 bracket(s) still open (Unexpected end of RON): is it truncated?";

/// The message of a file with nothing but white space in it.
const EMPTY: &str = "the file is empty; a scenario starts with `Scenario(`";

bad_input! {
    /// The closing `)` of `Scenario` is missing.
    unclosed_paren => Expect::Syntax { at: Some((12, 22)), message: Text::Is(ENDS_EARLY), note: Note::Unchecked };
    /// The file stops after a complete field.
    truncated_between_fields => Expect::Syntax { at: Some((10, 115)), message: Text::Is(ENDS_EARLY), note: Note::Unchecked };
    /// The file stops inside `density: 13`.
    truncated_mid_number
        => Expect::Syntax { at: Some((6, 18)), message: Text::Is("the file ends with 2 bracket(s) still open (Expected comma): is it truncated?"), note: Note::Absent };
    /// The file stops inside the name `normal_stiff`.
    truncated_mid_name
        => Expect::Syntax { at: Some((9, 26)), message: Text::Has(&["the file ends with 2 bracket(s) still open (Unexpected field named `normal_stiff`", "): is it truncated?"]), note: Note::Absent };
    /// `density: "1395.0"`.
    wrong_type_string_for_number => Expect::Syntax { at: Some((6, 17)), message: Text::Has(&["Expected float"]), note: Note::In("density") };
    /// `count: 100.5`.
    wrong_type_float_for_integer
        => Expect::Syntax { at: Some((7, 45)), message: Text::Is("expected a whole number, found a decimal point"), note: Note::In("count") };
    /// `densty: 1395.0`: the message names the field, so there is no `(in field ...)` note (it
    /// used to name the field before it, `shape`).
    unknown_field_typo => Expect::Syntax {
        at: Some((6, 9)),
        message: Text::Has(&["Unexpected field named `densty` in `ParticleSpec`", "`density`"]),
        note: Note::Absent,
    };
    /// No `time_step`: the message names the field, so there is no `(in field ...)` note (it
    /// used to name the last field present, `end_time`).
    missing_time_step => Expect::Syntax {
        at: Some((12, 1)),
        message: Text::Has(&["missing field named `time_step` in `Scenario`"]),
        note: Note::Absent,
    };
    /// `shape: Cube(edge: 0.003)`.
    unknown_shape_variant => Expect::Syntax {
        at: Some((5, 16)),
        message: Text::Has(&["Unexpected variant named `Cube` in enum `ShapeSpec`", "`Spherocylinder`", "`Sphere`"]),
        note: Note::In("shape"),
    };
    /// A file of zero bytes.
    empty_file => Expect::Syntax { at: Some((1, 1)), message: Text::Is(EMPTY), note: Note::Absent };
    /// A file of spaces, tabs and newlines only.
    whitespace_only_file => Expect::Syntax { at: Some((1, 1)), message: Text::Is(EMPTY), note: Note::Absent };
    /// `RandomInsertion(..., regoin: Some(...))`: the region is misspelt.
    unknown_field_in_creation => Expect::Syntax {
        at: Some((7, 56)),
        message: Text::Has(&["Unexpected field named `regoin` in `RandomInsertion`", "`count`", "`region`", "`seed`"]),
        note: Note::Absent,
    };
    /// `Spherocylinder(length: 0.012, diameter: 0.003, radius: 0.0015)`.
    unknown_field_in_shape => Expect::Syntax {
        at: Some((5, 63)),
        message: Text::Has(&["Unexpected field named `radius` in `Spherocylinder`", "`length`", "`diameter`"]),
        note: Note::Absent,
    };
}

/// A scenario path that does not exist.
mod missing_scenario_file {
    use super::*;

    fn path() -> PathBuf {
        case_file("does_not_exist.ron")
    }

    #[test]
    fn library() {
        let err = refusal_of(&path());
        assert_eq!(
            err.to_string(),
            format!("cannot read {}", path().display()),
            "the reason is the source's"
        );
        match err {
            ScenarioError::Io { file, source } => {
                assert_eq!(file, path());
                assert_eq!(source.kind(), std::io::ErrorKind::NotFound);
            }
            e => panic!("wrong kind of error: {e:?}"),
        }
    }

    #[test]
    fn binary() {
        let out = check_cmd(&path());
        out.assert_refused();
        out.assert_says(&format!("cannot read {}: No such file or directory", path().display()));
    }

    #[test]
    fn reason_printed_once() {
        let out = check_cmd(&path());
        out.assert_says_once("No such file or directory");
    }
}

/// A scenario that is not UTF-8 text (written by the test).
mod not_utf8_scenario {
    use super::*;

    fn write(dir: &Path) -> PathBuf {
        let path = dir.join("binary.ron");
        std::fs::write(&path, [0xff, 0xfe, 0x00, 0x9f, 0x80, b'(', 0xc3]).unwrap();
        path
    }

    #[test]
    fn library() {
        let dir = tempfile::tempdir().unwrap();
        let path = write(dir.path());
        let err = refusal_of(&path);
        assert_eq!(
            err.to_string(),
            format!("cannot read {}", path.display()),
            "the reason is the source's"
        );
        match err {
            ScenarioError::Io { file, source } => {
                assert_eq!(file, path);
                assert_eq!(source.kind(), std::io::ErrorKind::InvalidData);
            }
            e => panic!("wrong kind of error: {e:?}"),
        }
    }

    #[test]
    fn binary() {
        let dir = tempfile::tempdir().unwrap();
        let path = write(dir.path());
        let out = check_cmd(&path);
        out.assert_refused();
        out.assert_says(&format!("cannot read {}: stream did not contain valid UTF-8", path.display()));
        out.assert_says_once("stream did not contain valid UTF-8");
    }
}

/// An explicit list of 10 001 particles (written by the test: the file is 700 kB), one more than
/// may be listed by hand, since validation checks every pair of them for overlap. Refused on its
/// length alone, before any pair is checked.
mod explicit_too_many {
    use super::*;

    fn write(dir: &Path) -> PathBuf {
        let path = dir.join("explicit_too_many.ron");
        let control = std::fs::read_to_string(case_file("control_valid.ron")).unwrap();
        let list = "ExplicitParticle(position: (0.03, 0.03, 0.2)), ".repeat(10_001);
        let text = control.replacen("RandomInsertion(count: 100, seed: 1)", &format!("Explicit(particles: [{list}])"), 1);
        assert!(
            text.contains("Explicit(particles: ["),
            "the control has no RandomInsertion to replace"
        );
        std::fs::write(&path, text).unwrap();
        path
    }

    const EXPECT: Expect = Expect::Invalid(&[refused(
        "particles.creation.particles",
        "10001 particles",
        &["at most 10000 particles may be listed by hand"],
    )]);

    #[test]
    fn library() {
        let dir = tempfile::tempdir().unwrap();
        check_library_at(&write(dir.path()), &EXPECT);
    }

    #[test]
    fn binary() {
        let dir = tempfile::tempdir().unwrap();
        let path = write(dir.path());
        assert_refusal_printed(&check_cmd(&path), &path, &EXPECT);
        assert_run_refuses(&path, &EXPECT);
    }
}

// ---------------------------------------------------------------------------------------------
// Values outside their physical or numerical limits
// ---------------------------------------------------------------------------------------------

/// The axis `(1e300, 1e300, 0)` as the program prints it.
static OVERFLOWING_AXIS: LazyLock<String> = LazyLock::new(|| DVec3::new(1e300, 1e300, 0.0).to_string());

bad_input! {
    /// `density: -1395.0`.
    negative_density => Expect::Invalid(&[refused("particles.density", "-1395", &["> 0"])]);
    /// `density: NaN`.
    nan_density => Expect::Invalid(&[refused("particles.density", "NaN", &["finite", "> 0"])]);
    /// `Spherocylinder(length: 0.012, diameter: 0.0)`.
    zero_diameter => Expect::Invalid(&[refused("particles.shape.diameter", "0", &["> 0"])]);
    /// `Sphere(diameter: 0.0)`: refused on its diameter only, not on a `length` it does not have.
    sphere_zero_diameter => Expect::Invalid(&[refused("particles.shape.diameter", "0", &["> 0"])]);
    /// `length: 0.002` with `diameter: 0.003`.
    length_below_diameter => Expect::Invalid(&[refused("particles.shape.length", "0.002", &["below the diameter 0.003"])]);
    /// `size: (-0.06, 0.06, 0.40)`.
    negative_domain_size => Expect::Invalid(&[refused("domain.size", "[-0.06, 0.06, 0.4]", &["every component", "> 0"])]);
    /// `time_step: 0.0`.
    zero_time_step => Expect::Invalid(&[refused("time_step", "0", &["> 0"])]);
    /// `time_step: -1.0e-5`.
    negative_time_step => Expect::Invalid(&[refused("time_step", "-0.00001", &["> 0"])]);
    /// `end_time: 1.0e-6` with `time_step: 1.0e-5`.
    end_time_below_time_step => Expect::Invalid(&[refused("end_time", "0.000001", &["shorter than one time step (0.00001 s)"])]);
    /// `contact.restitution: 0.0`.
    restitution_zero => Expect::Invalid(&[refused("contact.restitution", "0", &["(0, 1]"])]);
    /// `contact.restitution: 1.5`.
    restitution_above_one => Expect::Invalid(&[refused("contact.restitution", "1.5", &["(0, 1]"])]);
    /// `contact.friction: -0.1`.
    negative_friction => Expect::Invalid(&[refused("contact.friction", "-0.1", &["≥ 0"])]);
    /// `contact.rolling_friction: -0.46`.
    negative_rolling_friction => Expect::Invalid(&[refused("contact.rolling_friction", "-0.46", &["≥ 0"])]);
    /// `contact.normal_stiffness: -1.0e4`.
    negative_normal_stiffness => Expect::Invalid(&[refused("contact.normal_stiffness", "-10000", &["> 0"])]);
    /// `time_step: 1.0e-4` with k_n = 1e4 N/m: 2.31 steps per collision of 2.314e-4 s.
    time_step_too_large => Expect::Invalid(&[refused(
        "time_step",
        "0.0001",
        &["2.31 steps per collision", "collision time 2.314e-4 s", "at least 10 are needed", "time_step ≤ 2.314e-5 s"],
    )]);
    /// 10 000 rods in a 6 × 6 × 40 cm box: 54 % solids, where 25 % (4629 rods) is the limit.
    too_many_particles => Expect::Invalid(&[refused(
        "particles.creation.count",
        "10000",
        &["10000 particles fill 54.0 % of the insertion region (1.440e-3 m³)", "at most 25 %", "at most 4629 particles fit"],
    )]);
    /// Region up to z = 0.5 m in a box 0.4 m tall.
    region_outside_box => Expect::Invalid(&[refused(
        "particles.creation.region",
        "[0, 0, 0.3] .. [0.06, 0.06, 0.5]",
        &["must lie inside the box [0, 0, 0] .. [0.06, 0.06, 0.4]"],
    )]);
    /// Region 1 mm thick at the floor: no centre in it is 1.5 mm (a radius) from the floor.
    region_too_thin => Expect::Invalid(&[refused(
        "particles.creation.region",
        "[0, 0, 0] .. [0.06, 0.06, 0.001]",
        &["no centre in it keeps the particle inside the box along z: centres must lie in [0.0015, 0.3985]"],
    )]);
    /// A 2 mm box for 3 mm × 12 mm rods: narrower than their diameter (and 100 of them cannot fit
    /// either).
    box_smaller_than_particle => Expect::Invalid(&[
        refused("domain.size", "[0.002, 0.002, 0.002]", &["at least one particle diameter (0.003 m) in every direction"]),
        refused("particles.creation.count", "100", &["at most 0 particles fit"]),
    ]);
    /// An explicit particle centred at x = 0.1 m in a box 0.06 m wide.
    explicit_outside_box => Expect::Invalid(&[refused(
        "particles.creation.particles[0].position",
        "[0.1, 0.03, 0.2]",
        &["wholly inside the box [0, 0, 0] .. [0.06, 0.06, 0.4]"],
    )]);
    /// An explicit vertical particle centred 1 mm under the lid: its cap pokes through.
    explicit_sticking_out => Expect::Invalid(&[refused(
        "particles.creation.particles[0].position",
        "[0.03, 0.03, 0.399]",
        &["wholly inside the box [0, 0, 0] .. [0.06, 0.06, 0.4]"],
    )]);
    /// `axis: (0.0, 0.0, 0.0)`.
    explicit_zero_axis => Expect::Invalid(&[refused("particles.creation.particles[0].axis", "[0, 0, 0]", &["non-zero"])]);
    /// `axis: (1e300, 1e300, 0)` is finite, but its length overflows: it cannot be normalised.
    explicit_overflowing_axis => Expect::Invalid(&[refused(
        "particles.creation.particles[0].axis",
        &OVERFLOWING_AXIS,
        &["must be a non-zero vector of finite length"],
    )]);
    /// Two explicit particles at the same centre with the same axis: they overlap by a whole
    /// width, 3 mm, where 1 % of it (0.03 mm) is allowed.
    explicit_overlapping => Expect::Invalid(&[refused(
        "particles.creation.particles[1]",
        "[0.03, 0.03, 0.2]",
        &["overlaps particle 0 by 3.000e-3 m", "more than 1 % of their width (3.000e-5 m)"],
    )]);
    /// A gas (valid in every other key) whose k–ε constant is `c_mu: -0.09`.
    k_epsilon_negative_c_mu => Expect::Invalid(&[refused("gas.k_epsilon.c_mu", "-0.09", &["must be a finite number > 0"])]);
    /// A gas (valid in every other key) whose log-law constant `E = 0.05` makes `ln(E y⁺)`
    /// negative above the viscous sublayer.
    k_epsilon_log_law_e_too_small => Expect::Invalid(&[refused("gas.k_epsilon.log_law_e", "0.05", &["must be a finite number > 0.0891"])]);
    /// A gas (valid in every other key) whose inflow turbulence intensity is `1.5`.
    k_epsilon_intensity_above_one => Expect::Invalid(&[refused("gas.k_epsilon.inflow_intensity", "1.5", &["must lie in (0, 1)"])]);
    /// A Zastawny lift fit whose first coefficient is `NaN`.
    lift_nan_coefficient => Expect::Invalid(&[refused("gas.forces.lift.closure coefficient 1", "NaN", &["must be a finite number"])]);
    /// `lift_voidage: true`, the Di Felice factor's place before the force models moved into
    /// `gas.forces`: refused, naming where it is now.
    moved_lift_voidage => Expect::Syntax {
        at: None,
        message: Text::Has(&["lift_voidage", "`gas.lift_voidage` has moved to `gas.forces.lift`, as its `voidage_factor`"]),
        note: Note::Absent,
    };
    /// A start time for the lift, which is `None`.
    switch_of_a_model_that_is_off => Expect::Invalid(&[refused(
        "gas.forces.from.lift",
        "0.0005",
        &["`gas.forces.lift` is `None`: set it to switch it on at this time"],
    )]);
    /// The pitching torque switched on after the run's end.
    switch_after_the_end => Expect::Invalid(&[refused(
        "gas.forces.from.pitching_torque",
        "0.002",
        &["is not before end_time = 0.001 s: the model would never be on"],
    )]);
    /// A power-law rotational torque whose third coefficient is `NaN`.
    rotational_torque_nan_coefficient => Expect::Invalid(&[refused(
        "gas.forces.rotational_torque.closure coefficient 3",
        "NaN",
        &["must be a finite number"],
    )]);
    /// `output.sampling` every 0 s.
    sampling_interval_zero => Expect::Invalid(&[refused("output.sampling.interval", "0", &["must be a finite number > 0"])]);
    /// A sampling interval of 2.5 DEM steps: samples must fall on steps.
    sampling_interval_not_whole_steps => Expect::Invalid(&[refused(
        "output.sampling.interval",
        "0.000025",
        &["must be a whole number of DEM steps (0.00001 s): it is 2.5", "of them"],
    )]);
    /// A checkpoint every 0 s.
    checkpoint_interval_zero => Expect::Invalid(&[refused("output.checkpoint_interval", "0", &["must be a finite number > 0"])]);
    /// A checkpoint every tenth of a time step would be a checkpoint at every step.
    checkpoint_interval_below_time_step => Expect::Invalid(&[refused(
        "output.checkpoint_interval",
        "0.000001",
        &["shorter than one time step (0.00001 s)"],
    )]);
    /// A log line every tenth of a time step would be a line at every step.
    log_interval_below_time_step => Expect::Invalid(&[refused(
        "output.log_interval",
        "0.000001",
        &["shorter than one time step (0.00001 s)"],
    )]);
    /// A frame every tenth of a time step would be a frame at every step, filling the disk.
    vtk_interval_below_time_step => Expect::Invalid(&[refused(
        "output.vtk_interval",
        "0.000001",
        &["shorter than one time step (0.00001 s)"],
    )]);
    /// Sampling from a negative time.
    sampling_start_negative => Expect::Invalid(&[refused("output.sampling.start", "-0.1", &["must be a finite number ≥ 0"])]);
    /// Sampling from after the end of the run.
    sampling_start_after_end => Expect::Invalid(&[refused("output.sampling.start", "0.002", &["must be before end_time (0.001 s)"])]);
    /// Sampling from the end of the run itself.
    sampling_start_at_end => Expect::Invalid(&[refused("output.sampling.start", "0.001", &["must be before end_time (0.001 s)"])]);
    /// `density: 0.0`.
    zero_density => Expect::Invalid(&[refused("particles.density", "0", &["must be a finite number > 0"])]);
    /// Gas cells of 0.025 m in a box 0.06 m wide: 2.4 cells across.
    gas_cell_size_not_dividing_box => Expect::Invalid(&[refused(
        "gas.cell_size",
        "0.025",
        &["must divide the box [0.06, 0.06, 0.4] m in every direction"],
    )]);
    /// Gas cells of 0.01 m (6 × 6 × 40, dividing the box) for rods 12 mm long.
    gas_cell_smaller_than_particle => Expect::Invalid(&[refused(
        "gas.cell_size",
        "0.01",
        &["cells smaller than the particle length (0.012 m)"],
    )]);
    /// Van Leer convection at a gas step whose inflow Courant number, 3 m/s × 4 ms / 0.02 m = 0.6,
    /// is above the scheme's bound of ½ (Harten's condition, `convection.rs`).
    gas_step_above_van_leer_bound => Expect::Invalid(&[refused(
        "gas.time_step",
        "0.004",
        &[
            "gives the inflow alone a Courant number V_f Δt/h = 0.600 (3 m/s through 0.02 m cells)",
            "above 0.5, the bound of VanLeer convection",
            "use gas.time_step ≤ 3.333e-3 s",
        ],
    )]);
    /// 12 mm cells in a 12 m cube: a billion gas cells, which would be allocated at the start of
    /// the run.
    too_many_gas_cells => Expect::Invalid(&[refused(
        "gas.cell_size",
        "0.012",
        &["gives 1000 × 1000 × 1000 = 1e9 gas cells", "at most 1e7 are allowed"],
    )]);
    /// A billion satellite points per particle, each particle's points allocated at the start.
    too_many_satellite_points => Expect::Invalid(&[refused(
        "gas.void_fraction.points",
        "1000000000",
        &["must be at least 1 and at most 10000"],
    )]);
    /// A box 100 km on each edge: over eight million rod lengths.
    box_too_large => Expect::Invalid(&[refused(
        "domain.size",
        "[100000, 100000, 100000]",
        &["the box may be at most 1e6 particle lengths (12000 m) along every edge"],
    )]);
    /// Rods 1e200 m long and wide, in a box big enough for them: their mass overflows to
    /// infinity (and to NaN in the sum of its parts): no force could move them.
    particle_mass_infinite => Expect::Invalid(&[refused(
        "particles.density",
        "1395",
        &["with particles 1e200 m long and 1e200 m wide gives a mass of NaN kg", "must be a finite number > 0 with a finite inverse"],
    )]);
    /// `end_time: 1.0e12` with steps of 1e-5 s: 1e17 steps, past the 2⁵³ a step count is exact to.
    end_time_too_many_steps => Expect::Invalid(&[refused(
        "end_time",
        "1000000000000",
        &["time steps of 0.00001 s", "at most 2^53 (9.007199254740992e15) are allowed"],
    )]);
    /// 10¹¹ rods in a 100 m cube: under 1 % solids, so they would fit, but their state alone is
    /// terabytes.
    count_above_limit => Expect::Invalid(&[refused(
        "particles.creation.count",
        "100000000000",
        &["at most 10000000 particles can be created"],
    )]);
}

bad_input! {
    /// `SamplingSpec(intervall: ...)`: the message names the misspelt key and the right ones.
    sampling_unknown_field => Expect::Syntax {
        at: Some((13, 52)),
        message: Text::Has(&["Unexpected field named `intervall` in `SamplingSpec`", "`interval`", "`start`"]),
        note: Note::Absent,
    };
}

/// `run` refuses the thin region too, before the world is built (no insertion is tried).
#[test]
fn region_too_thin_run_refuses_before_the_run() {
    let out_dir = tempfile::tempdir().unwrap();
    let path = case_file("region_too_thin.ron");
    let out = run_cmd(&path, out_dir.path());
    assert_refusal_printed(
        &out,
        &path,
        &Expect::Invalid(&[refused(
            "particles.creation.region",
            "[0, 0, 0] .. [0.06, 0.06, 0.001]",
            &["no centre in it keeps the particle inside the box along z: centres must lie in [0.0015, 0.3985]"],
        )]),
    );
    assert!(!out.stderr.contains("random insertion"), "{}", out.stderr);
}

/// The box need only be one particle *diameter* in every direction: an 8 mm tall box, thinner
/// than the 12 mm rods are long but wider than they are thick, is accepted (tilted rods fit).
#[test]
fn box_thinner_than_rod_length_is_accepted() {
    let path = case_file("box_thinner_than_rod_length.ron");
    let plan = load(&path).unwrap_or_else(|e| panic!("refused: {e}"));
    assert_eq!(plan.domain.max, DVec3::new(0.06, 0.06, 0.008));
    assert!(plan.domain.max.z < 0.012 && plan.domain.max.z > 0.003);
    check_cmd(&path).assert_accepted();
    let mut sim = Simulation::new(plan, 1).unwrap_or_else(|e| panic!("the world is not built: {e}"));
    assert_eq!(sim.particle_count(), 10);
}

// ---------------------------------------------------------------------------------------------
// Creation from a checkpoint: `validate` reads and checks the file
// ---------------------------------------------------------------------------------------------

/// A checkpoint case copied into a fresh temporary folder, next to the file it names.
struct CheckpointCase {
    dir: tempfile::TempDir,
    scenario: PathBuf,
    checkpoint: PathBuf,
}

impl CheckpointCase {
    /// Copy `tests/bad_input/<name>.ron` into a temporary folder; `checkpoint` is the file the
    /// scenario names (not created here).
    fn new(name: &str, checkpoint: &str) -> Self {
        let dir = tempfile::tempdir().unwrap();
        let scenario = dir.path().join(format!("{name}.ron"));
        std::fs::copy(case_file(&format!("{name}.ron")), &scenario).unwrap();
        let text = std::fs::read_to_string(&scenario).unwrap();
        assert!(
            text.contains(&format!("Checkpoint(path: \"{checkpoint}\")")),
            "{name}.ron names another file"
        );
        let checkpoint = dir.path().join(checkpoint);
        Self { dir, scenario, checkpoint }
    }

    /// A real checkpoint of the control scenario (100 rods of 1395 kg/m³, freshly inserted).
    fn real_checkpoint() -> Vec<u8> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("control.ckpt");
        let plan = load(&case_file("control_valid.ron")).expect("the control is valid");
        let mut sim = Simulation::new(plan, 1).expect("the control's world is built");
        sim.checkpoint().write(&path).expect("the checkpoint is written");
        std::fs::read(&path).unwrap()
    }

    /// `validate`, `spheroflow check` and `spheroflow run` refuse exactly one value,
    /// `particles.creation.path = <value>`, with a reason holding every `says`, and `run`
    /// leaves no output.
    fn check(&self, value: &str, says: &[&str]) {
        let expect = Expect::Invalid(&[refused("particles.creation.path", value, says)]);
        check_library_at(&self.scenario, &expect);
        assert_refusal_printed(&check_cmd(&self.scenario), &self.scenario, &expect);
        assert_run_refuses(&self.scenario, &expect);
    }

    /// `spheroflow run` into a folder of the case.
    fn run(&self) -> Outcome {
        run_cmd(&self.scenario, &self.dir.path().join("out"))
    }
}

/// Checkpoints fall on the nearest whole step: the default interval (0.1 s) is accepted with a
/// time step it is not a whole number of (6 666.67 steps of 1.5e-5 s), as with any interval of
/// at least one step.
#[test]
fn the_default_checkpoint_interval_fits_any_time_step() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("odd_time_step.ron");
    let text = std::fs::read_to_string(case_file("control_valid.ron")).unwrap();
    assert!(text.contains("time_step: 1.0e-5"));
    std::fs::write(&path, text.replace("time_step: 1.0e-5", "time_step: 1.5e-5")).unwrap();
    let plan = load(&path).unwrap_or_else(|e| panic!("refused: {e}"));
    assert_eq!(plan.scenario.output.checkpoint_interval, Some(0.1));
}

/// The checkpoint control: the scenario of `checkpoint_other_density.ron` with the checkpoint's
/// own density is accepted, and the plan carries the checkpoint as read.
#[test]
fn checkpoint_control_is_accepted() {
    let case = CheckpointCase::new("checkpoint_other_density", "written.ckpt");
    let text = std::fs::read_to_string(&case.scenario).unwrap();
    assert!(text.contains("density: 2000.0,"));
    std::fs::write(&case.scenario, text.replace("density: 2000.0,", "density: 1395.0,")).unwrap();
    std::fs::write(&case.checkpoint, CheckpointCase::real_checkpoint()).unwrap();
    let plan = load(&case.scenario).unwrap_or_else(|e| panic!("the checkpoint control is refused: {e}"));
    let written = Checkpoint::read(&case.checkpoint).expect("the checkpoint reads back");
    assert_eq!(plan.checkpoint.as_ref(), Some(&written), "the plan's checkpoint");
    assert_eq!(written.particles.len(), 100);
    check_cmd(&case.scenario).assert_accepted();
}

mod checkpoint_missing {
    use super::*;

    fn case() -> CheckpointCase {
        CheckpointCase::new("checkpoint_missing", "missing.ckpt")
    }

    /// `validate` and `check` refuse it, with the OS reason.
    #[test]
    fn validate_and_check_refuse() {
        let case = case();
        case.check(
            "missing.ckpt",
            &[&format!("checkpoint {}: No such file or directory", case.checkpoint.display())],
        );
    }

    #[test]
    fn reason_printed_once() {
        let case = case();
        check_cmd(&case.scenario).assert_says_once("No such file or directory");
        case.run().assert_says_once("No such file or directory");
    }

    /// `run` refuses it before the run, as `check` does.
    #[test]
    fn run_refuses() {
        let case = case();
        let out = case.run();
        assert_refusal_printed(
            &out,
            &case.scenario,
            &Expect::Invalid(&[refused(
                "particles.creation.path",
                "missing.ckpt",
                &[&format!("checkpoint {}: No such file or directory", case.checkpoint.display())],
            )]),
        );
        assert!(!case.dir.path().join("out").exists(), "run wrote output for a refused scenario");
    }
}

mod checkpoint_garbage {
    use super::*;

    #[test]
    fn validate_and_check_refuse() {
        let case = CheckpointCase::new("checkpoint_garbage", "garbage.ckpt");
        let garbage: Vec<u8> = b"this is not a checkpoint\n"
            .iter()
            .copied()
            .chain((0..=255u8).rev())
            .cycle()
            .take(4096)
            .collect();
        std::fs::write(&case.checkpoint, garbage).unwrap();
        case.check(
            "garbage.ckpt",
            &[&format!(
                "checkpoint {}: not a spheroflow checkpoint (bad magic bytes)",
                case.checkpoint.display()
            )],
        );
    }
}

mod checkpoint_truncated {
    use super::*;

    #[test]
    fn validate_and_check_refuse() {
        let case = CheckpointCase::new("checkpoint_truncated", "truncated.ckpt");
        let bytes = CheckpointCase::real_checkpoint();
        std::fs::write(&case.checkpoint, &bytes[..bytes.len() - 100]).unwrap();
        let payload = bytes.len() - CHECKPOINT_HEADER;
        case.check(
            "truncated.ckpt",
            &[&format!(
                "checkpoint {}: truncated: {} payload bytes, header says {payload}",
                case.checkpoint.display(),
                payload - 100
            )],
        );
    }
}

mod checkpoint_other_density {
    use super::*;

    #[test]
    fn validate_and_check_refuse() {
        let case = CheckpointCase::new("checkpoint_other_density", "written.ckpt");
        std::fs::write(&case.checkpoint, CheckpointCase::real_checkpoint()).unwrap();
        case.check("written.ckpt", &["its density is 1395 kg/m³, the scenario's 2000 kg/m³"]);
    }
}

mod checkpoint_other_shape {
    use super::*;

    #[test]
    fn validate_and_check_refuse() {
        let case = CheckpointCase::new("checkpoint_other_shape", "written.ckpt");
        std::fs::write(&case.checkpoint, CheckpointCase::real_checkpoint()).unwrap();
        let shape = |length| format!("{:?}", Shape::from_length_and_diameter(length, 0.003));
        case.check(
            "written.ckpt",
            &[&format!("its particles are {}, the scenario's are {}", shape(0.012), shape(0.009))],
        );
    }
}

/// Bytes of the checkpoint header: magic (8), format version (u32), payload length (u64), CRC-32
/// (u32). Only this layout is relied on here, not the payload's.
const CHECKPOINT_HEADER: usize = 8 + 4 + 8 + 4;

mod checkpoint_other_version {
    use super::*;

    /// The right magic bytes, then format version 999 and junk: refused by its version, which the
    /// message names with the ones this build reads.
    #[test]
    fn validate_and_check_refuse() {
        let case = CheckpointCase::new("checkpoint_other_version", "other_version.ckpt");
        let mut bytes = b"SPHFCKPT".to_vec();
        bytes.extend_from_slice(&999u32.to_le_bytes());
        bytes.extend((0..200u32).map(|k| (k * 37 % 251) as u8));
        std::fs::write(&case.checkpoint, bytes).unwrap();
        case.check(
            "other_version.ckpt",
            &[&format!(
                "checkpoint {}: format version 999, this build reads versions {OLDEST_READ_VERSION} to {FORMAT_VERSION}",
                case.checkpoint.display()
            )],
        );
    }
}

mod checkpoint_corrupted {
    use super::*;

    /// A real checkpoint with one payload byte flipped, its header (and so its length) intact:
    /// the CRC catches it.
    #[test]
    fn validate_and_check_refuse() {
        let case = CheckpointCase::new("checkpoint_corrupted", "corrupted.ckpt");
        let mut bytes = CheckpointCase::real_checkpoint();
        let payload = bytes.len() - CHECKPOINT_HEADER;
        assert_eq!(
            u64::from_le_bytes(bytes[12..20].try_into().unwrap()),
            payload as u64,
            "the header's length is the payload's"
        );
        bytes[CHECKPOINT_HEADER + payload / 2] ^= 0x10;
        std::fs::write(&case.checkpoint, bytes).unwrap();
        case.check(
            "corrupted.ckpt",
            &[&format!(
                "checkpoint {}: checksum mismatch: the file is corrupted",
                case.checkpoint.display()
            )],
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Limits of the stability guards (`guards`)
// ---------------------------------------------------------------------------------------------

bad_input! {
    /// An overlap limit of 150 % of the width: an overlap beyond the width is two rods inside
    /// each other, no limit of a contact.
    guards_overlap_above_one => Expect::Invalid(&[refused("guards.max_overlap", "1.5", &["must lie in (0, 1]", "over the particle width"])]);
    /// An overlap limit of 0: every touching contact would stop the run.
    guards_overlap_zero => Expect::Invalid(&[refused("guards.max_overlap", "0", &["must lie in (0, 1]"])]);
    /// A negative Courant limit.
    guards_cfl_negative => Expect::Invalid(&[refused("guards.max_cfl", "-1", &["must be a finite number > 0"])]);
    /// A Courant limit that is not a number (every comparison with it is false).
    guards_cfl_nan => Expect::Invalid(&[refused("guards.max_cfl", "NaN", &["must be a finite number > 0"])]);
    /// `GuardSpec(max_overlapp: ...)`: the message names the misspelt key and the right ones.
    guards_unknown_field => Expect::Syntax {
        at: Some((13, 23)),
        message: Text::Has(&["Unexpected field named `max_overlapp` in `GuardSpec`", "`max_overlap`", "`max_cfl`", "`stop_on_unconverged_pressure`"]),
        note: Note::Absent,
    };
}

bad_input! {
    /// A tangential dashpot 1.5 times the normal one: beyond LIGGGHTS' `tangential_damping on`.
    tangential_damping_above_one => Expect::Invalid(&[refused("tangential_damping", "1.5", &["must lie in [0, 1]"])]);
    /// The wall functions' switch at y* = 500, above the log layer.
    k_epsilon_y_star_out_of_range => Expect::Invalid(&[refused("gas.k_epsilon.y_star_laminar", "500", &["must lie in [1, 300]"])]);
    /// A floor of k above the inflow's own k, `3/2 (0.05 × 1 m/s)² = 3.75e-3 m²/s²`.
    k_epsilon_k_floor_above_inflow => Expect::Invalid(&[refused(
        "gas.k_epsilon.k_floor",
        "1",
        &["must be below the inflow's k_in = 3/2 (I V_f)² = 3.7500e-3 m²/s²"],
    )]);
    /// A pressure solve allowed no iteration.
    gas_pressure_iterations_zero => Expect::Invalid(&[refused(
        "gas.pressure_max_iterations",
        "0",
        &["must be at least 1 and at most 1000000"],
    )]);
}

/// The contact and solver keys at the edges of their ranges are accepted and reach the laws and
/// the gas settings as written; the control has their defaults (η_t/η_n = 1, LIGGGHTS' reduced
/// rolling radius, 10 000 pressure iterations, y* = 11.225, floors 1e-10 and 1e-12).
#[test]
fn solver_keys_at_their_limits_are_accepted() {
    use spheroflow_systems::contact_law::RollingRadius;
    let path = case_file("solver_keys_at_their_limits.ron");
    let plan = load(&path).unwrap_or_else(|e| panic!("refused: {e}"));
    for law in [plan.laws.particle, plan.laws.wall] {
        assert_eq!((law.tangential_damping_ratio, law.rolling_radius), (0.0, RollingRadius::Harmonic));
    }
    let gas = plan.gas.as_ref().expect("a gas");
    assert_eq!(gas.settings.pressure_max_iterations, 1);
    let constants = gas.k_epsilon.expect("k–ε").constants;
    assert_eq!(
        (constants.y_star_laminar, constants.k_floor, constants.epsilon_floor),
        (300.0, 3.7e-3, 1e-4)
    );
    check_cmd(&path).assert_accepted();
    let control = load(&case_file("control_valid.ron")).expect("the control is valid");
    let law = control.laws.particle;
    assert_eq!((law.tangential_damping_ratio, law.rolling_radius), (1.0, RollingRadius::Reduced));
}

/// The guard limits at the edges of their ranges (an overlap limit of the whole width, a
/// Courant limit of 0.5, no stop on an unconverged pressure solve) are accepted and reach the
/// plan as written; the keys left out of `GuardSpec(...)` take their defaults.
#[test]
fn guards_at_the_limits_are_accepted() {
    let path = case_file("guards_at_the_limits.ron");
    let plan = load(&path).unwrap_or_else(|e| panic!("refused: {e}"));
    let guards = plan.scenario.guards;
    assert_eq!(
        (guards.max_overlap, guards.max_cfl, guards.stop_on_unconverged_pressure),
        (1.0, 0.5, false)
    );
    check_cmd(&path).assert_accepted();
    let control = load(&case_file("control_valid.ron")).expect("the control is valid");
    assert_eq!(control.scenario.guards, spheroflow_systems::stability::GuardSpec::default());
}

/// `check --ranks N` for a count that would cut the box into blocks thinner than the contact
/// reach (L + 3 skin) is refused, naming the file, the split closest to working and both widths:
/// 25 processes cut the README's 0.06 m box into 5 × 5 blocks 12 mm wide, under the paper rod's
/// 13.5 mm. No process count is refused silently, and 0 processes is refused too.
#[test]
fn a_process_count_too_large_for_the_box_is_refused_with_the_numbers() {
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/settle_small.ron");
    let check_ranks = |n: &str| {
        Outcome::of(
            Command::new(env!("CARGO_BIN_EXE_spheroflow"))
                .arg("check")
                .arg(&scenario)
                .args(["--ranks", n]),
        )
    };
    let refused = check_ranks("25");
    refused.assert_refused();
    refused.assert_says(&scenario.display().to_string());
    refused.assert_says("25 processes cannot split this box: the best split, 5 × 5 blocks");
    refused.assert_says("1.2000e-2 m wide, thinner than the contact reach 1.3500e-2 m");
    check_ranks("0").assert_refused();
    check_ranks("4").assert_accepted();
}

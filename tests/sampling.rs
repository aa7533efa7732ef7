//! Sampling during a run (`output.sampling`), the sample file `samples.bin` and `spheroflow
//! analyze`:
//!
//! - a short run of 30 rods with gas samples at exactly the scenario's steps, and the samples read
//!   back are bit for bit the `Sample::take` of a run driven step by step with the same plan (one
//!   thread each, so both do the same arithmetic in the same order: no tolerance);
//! - a fresh run replaces the `samples.bin` of an earlier run in its folder, and a run without
//!   sampling removes it;
//! - the file format, on a file written by `SampleWriter` with made-up samples: a file cut at every
//!   byte inside its last record reads every record before it and reports the cut as a warning; a
//!   byte flipped in a record with records after it is a CRC error naming that record, on opening
//!   and while streaming; bad magic, another version, a truncated or corrupt header are errors
//!   that say so; the writer refuses samples that do not fit the file;
//! - `spheroflow analyze`: the summary of the samples in the window, and clear errors for a folder
//!   without samples, a window outside the sampled time or reversed, and a corrupt file.

use glam::Vec3;
use spheroflow::input::parse::parse_scenario;
use spheroflow::input::validate::{RunPlan, validate};
use spheroflow::output::sample::{ParticleSample, Sample};
use spheroflow::output::sample_file::{HEADER_BYTES, SAMPLES_FILE, SampleFileError, SampleHeader, SampleReader, SampleWriter};
use spheroflow::run::run_folder::ANALYSIS_DIR;
use spheroflow::run::simulation::Simulation;
use std::path::Path;
use std::process::Command;

const DT: f64 = 1e-5;
const END: f64 = 0.02;
const INTERVAL: f64 = 0.002;
const START: f64 = 0.01;

/// 30 rods falling through a rising gas; samples every 0.002 s from 0.01 s to the end at 0.02 s.
fn gas_scenario() -> String {
    format!(
        r#"
Scenario(
    domain: DomainSpec(size: (0.045, 0.045, 0.09)),
    particles: ParticleSpec(
        shape: Spherocylinder(length: 0.012, diameter: 0.003),
        density: 1395.0,
        creation: RandomInsertion(count: 30, seed: 3),
    ),
    contact: ContactSpec(restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    wall_contact: ContactSpec(restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    time_step: {DT:e},
    end_time: {END},
    output: OutputSpec(sampling: Some(SamplingSpec(interval: {INTERVAL}, start: {START}))),
    gas: Some(GasSpec(cell_size: 0.015, inflow_velocity: 1.0)),
)
"#
    )
}

fn plan_of(text: &str) -> RunPlan {
    let path = Path::new("sampling.ron");
    validate(parse_scenario(text, path).expect("the scenario parses"), path).expect("the scenario is valid")
}

/// Every number of a sample as bits, so equality is bit equality (−0 ≠ +0, NaN = NaN).
fn bits(s: &Sample) -> (u64, Option<u64>, Vec<[u32; 12]>) {
    let particles = s
        .particles
        .iter()
        .map(|p| {
            let v = [p.position, p.axis, p.velocity, p.angular_momentum];
            std::array::from_fn(|k| v[k / 3][k % 3].to_bits())
        })
        .collect();
    (s.time.to_bits(), s.pressure_drop.map(f64::to_bits), particles)
}

fn spheroflow(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_spheroflow"))
        .args(args)
        .output()
        .expect("spheroflow starts");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    );
    assert!(!stderr.contains("panicked"), "spheroflow panicked:\n{stderr}");
    assert!(out.status.code().is_some(), "spheroflow was killed: {}", out.status);
    (out.status.success(), stdout, stderr)
}

/// `spheroflow analyze DIR ARGS...` must fail with `says` on stderr.
fn analyze_refuses(dir: &Path, args: &[&str], says: &str) {
    let mut all = vec!["analyze", dir.to_str().unwrap()];
    all.extend_from_slice(args);
    let (ok, _, stderr) = spheroflow(&all);
    assert!(!ok, "analyze {args:?} succeeded");
    assert!(stderr.contains(says), "analyze {args:?}: stderr lacks {says:?}:\n{stderr}");
}

#[test]
fn a_run_samples_at_its_steps_and_the_file_holds_the_samples_of_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join(SAMPLES_FILE), b"samples of an earlier run").unwrap();
    spheroflow::run::run_loop::run(plan_of(&gas_scenario()), &out, 1, false).expect("the run succeeds");

    // The same plan, stepped by hand, sampled at steps 1000, 1200, …, 2000.
    let (first, every) = ((START / DT).round() as u64, (INTERVAL / DT).round() as u64);
    let plan = plan_of(&gas_scenario());
    let steps = plan.steps;
    let mut sim = Simulation::new(plan, 1).unwrap();
    let mut expected = Vec::new();
    for _ in 0..steps {
        sim.step();
        let k = sim.step_count();
        if k >= first && (k - first).is_multiple_of(every) {
            expected.push(Sample::take(&mut sim));
        }
    }
    assert_eq!(expected.len(), 6, "0.01 to 0.02 s every 0.002 s is 6 samples");

    let reader = SampleReader::open(&out.join(SAMPLES_FILE)).expect("the run's samples.bin reads (the old file was replaced)");
    assert_eq!(
        *reader.header(),
        SampleHeader {
            particle_count: 30,
            time_step: DT,
            interval: every as f64 * DT,
            start: first as f64 * DT,
        }
    );
    let times: Vec<f64> = (0..6).map(|j| (first + j * every) as f64 * DT).collect();
    assert_eq!(reader.times(), times, "sample times are the sampling steps times the time step");
    assert_eq!(reader.incomplete_tail(), None);
    let read: Vec<Sample> = reader.samples(0..6).unwrap().collect::<Result<_, _>>().unwrap();
    assert!(
        read.iter().all(|s| s.pressure_drop.is_some()),
        "a run with gas records its pressure drop"
    );
    for (r, e) in read.iter().zip(&expected) {
        assert_eq!(bits(r), bits(e), "sample at t = {} s", e.time);
    }

    // The run made the analyses as it sampled (gas on: the gas grid). Redone afterwards from the
    // sample file they must be the same numbers: byte for byte, since both see the same
    // single-precision samples in the same order.
    let analysis = out.join(ANALYSIS_DIR);
    let during: Vec<(String, Vec<u8>)> = csv_files(&analysis);
    assert!(
        during.len() >= 6,
        "the run wrote its analyses: {:?}",
        during.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for (name, _) in &during {
        std::fs::remove_file(analysis.join(name)).unwrap();
    }
    let (ok, stdout, stderr) = spheroflow(&["analyze", out.to_str().unwrap()]);
    assert!(ok, "analyze failed: {stderr}");
    assert!(stdout.contains("analysed 6 samples from t = 0.01"), "{stdout}");
    assert_eq!(
        csv_files(&analysis),
        during,
        "the analyses from the file differ from those made during the run"
    );

    // The window from 0.012 to 0.016 s: three samples in the time series, each with its time,
    // bed height (nearest-rank 99th percentile of the 30 centre heights: the 30th, the highest)
    // and pressure drop, printed in full (shortest round-trip form).
    let (ok, stdout, stderr) = spheroflow(&["analyze", out.to_str().unwrap(), "--from", "0.012", "--to", "0.016"]);
    assert!(ok, "analyze failed: {stderr}");
    assert!(stdout.contains("analysed 3 samples from t = 0.012"), "{stdout}");
    let series = std::fs::read_to_string(analysis.join("time_series.csv")).unwrap();
    let lines: Vec<&str> = series.lines().collect();
    assert_eq!(lines[0], "time_s,bed_height_m,pressure_drop_pa");
    assert_eq!(lines.len(), 4, "{series}");
    for (line, sample) in lines[1..].iter().zip(&expected[1..4]) {
        let highest = sample.particles.iter().map(|p| p.position.z).fold(f32::MIN, f32::max);
        let want = format!("{},{},{}", sample.time, f64::from(highest), sample.pressure_drop.unwrap());
        assert_eq!(*line, want);
    }

    // Blocks of two samples' length: the six samples make three blocks of two each, and since
    // the blocks hold equal counts and cover the window, the mean over the blocks of each block's
    // mean Δp is the whole window's mean Δp.
    let (ok, _, stderr) = spheroflow(&["analyze", out.to_str().unwrap(), "--block", &(2.0 * INTERVAL).to_string()]);
    assert!(ok, "analyze --block failed: {stderr}");
    let column = |text: &str, name: &str| -> Vec<f64> {
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let k = header.iter().position(|h| *h == name).unwrap();
        lines.map(|l| l.split(',').nth(k).unwrap().parse().unwrap()).collect()
    };
    let blocks = std::fs::read_to_string(analysis.join("blocks.csv")).unwrap();
    assert_eq!(column(&blocks, "samples"), [2.0, 2.0, 2.0], "{blocks}");
    let whole = column(
        &std::fs::read_to_string(analysis.join("summary.csv")).unwrap(),
        "mean_pressure_drop_pa",
    )[0];
    let means = column(&blocks, "mean_pressure_drop_pa");
    let mean_of_blocks = means.iter().sum::<f64>() / 3.0;
    assert!(
        (mean_of_blocks - whole).abs() <= 1e-12 * whole.abs(),
        "{mean_of_blocks} against {whole}"
    );
    let (ok, _, stderr) = spheroflow(&["analyze", out.to_str().unwrap(), "--block", "1.0"]);
    assert!(!ok && stderr.contains("fewer than two blocks"), "{stderr}");
}

/// The CSV files of a folder, by name, with their bytes, sorted by name.
fn csv_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&p).unwrap()))
        .collect();
    files.sort();
    files
}

#[test]
fn a_run_without_sampling_removes_an_old_sample_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join(SAMPLES_FILE), b"samples of an earlier run").unwrap();
    let text = gas_scenario()
        .replace(&format!("end_time: {END}"), "end_time: 1e-4")
        .replace(
            &format!("output: OutputSpec(sampling: Some(SamplingSpec(interval: {INTERVAL}, start: {START}))),"),
            "",
        )
        .replace("gas: Some(GasSpec(cell_size: 0.015, inflow_velocity: 1.0)),", "");
    spheroflow::run::run_loop::run(plan_of(&text), &out, 1, false).expect("the run succeeds");
    assert!(!out.join(SAMPLES_FILE).exists(), "the old samples.bin does not belong to this run");
    analyze_refuses(
        &out,
        &[],
        &format!("no samples.bin in {}: set output.sampling in the scenario", out.display()),
    );
}

#[test]
fn sampling_from_zero_takes_the_initial_state_and_a_run_without_gas_has_no_pressure_drop() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let text = gas_scenario()
        .replace(&format!("end_time: {END}"), "end_time: 1e-4")
        .replace(&format!("interval: {INTERVAL}, start: {START}"), "interval: 5e-5, start: 0.0")
        .replace("gas: Some(GasSpec(cell_size: 0.015, inflow_velocity: 1.0)),", "");
    spheroflow::run::run_loop::run(plan_of(&text), &out, 1, false).expect("the run succeeds");
    let reader = SampleReader::open(&out.join(SAMPLES_FILE)).unwrap();
    assert_eq!(reader.times(), [0.0, 5.0 * DT, 10.0 * DT], "steps 0, 5 and 10");
    let read = read_all(&reader);
    assert!(read.iter().all(|s| s.pressure_drop.is_none()));
    let initial = Sample::take(&mut Simulation::new(plan_of(&text), 1).unwrap());
    assert_eq!(bits(&read[0]), bits(&initial), "the first sample is the initial state");
}

// ---------------------------------------------------------------------------------------------
// The file format, on made-up samples
// ---------------------------------------------------------------------------------------------

const N: usize = 7;
const RECORDS: usize = 5;
const HEADER: SampleHeader = SampleHeader {
    particle_count: N,
    time_step: 1e-3,
    interval: 0.1,
    start: 0.1,
};
/// Length of one record of N particles: time, pressure drop, 12 f32 per particle, CRC.
const RECORD: u64 = 16 + 48 * N as u64 + 4;

/// Made-up sample `k` at t = 0.1 (k + 1) s, every number distinct, with a pressure drop in the
/// even samples only so that both encodings are read back.
fn made_up(k: usize) -> Sample {
    let v = |p: usize, c: usize| {
        Vec3::new(
            (k * 100 + p * 10 + c) as f32 * 1e-3,
            -(p as f32) * 0.5 - c as f32,
            1.0 / (1 + k + p + c) as f32,
        )
    };
    Sample {
        time: 0.1 * (k + 1) as f64,
        pressure_drop: k.is_multiple_of(2).then_some(1000.0 + k as f64),
        particles: (0..N)
            .map(|p| ParticleSample {
                position: v(p, 0),
                axis: v(p, 1).normalize(),
                velocity: v(p, 2),
                angular_momentum: v(p, 3),
            })
            .collect(),
    }
}

/// The bytes of a file holding the made-up samples 0 to `RECORDS − 1`.
fn made_up_file(dir: &Path) -> Vec<u8> {
    let path = dir.join("made_up.bin");
    let mut writer = SampleWriter::create(&path, HEADER).unwrap();
    for k in 0..RECORDS {
        writer.append(&made_up(k)).unwrap();
    }
    assert_eq!(writer.records(), RECORDS);
    writer.finish().unwrap();
    std::fs::read(&path).unwrap()
}

/// `bytes` as `dir/name`, opened.
fn open_bytes(dir: &Path, name: &str, bytes: &[u8]) -> (std::path::PathBuf, Result<SampleReader, SampleFileError>) {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    let reader = SampleReader::open(&path);
    (path, reader)
}

fn read_all(reader: &SampleReader) -> Vec<Sample> {
    reader.samples(0..reader.times().len()).unwrap().collect::<Result<_, _>>().unwrap()
}

#[test]
fn made_up_samples_read_back_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = made_up_file(dir.path());
    assert_eq!(bytes.len() as u64, HEADER_BYTES + RECORDS as u64 * RECORD);
    let (_, reader) = open_bytes(dir.path(), "whole.bin", &bytes);
    let reader = reader.unwrap();
    assert_eq!(*reader.header(), HEADER);
    assert_eq!(reader.times(), (0..RECORDS).map(|k| made_up(k).time).collect::<Vec<_>>());
    for (k, s) in read_all(&reader).iter().enumerate() {
        assert_eq!(bits(s), bits(&made_up(k)), "sample {k}");
    }
    // A range streams from its first record on.
    let middle: Vec<Sample> = reader.samples(2..4).unwrap().collect::<Result<_, _>>().unwrap();
    assert_eq!(middle.iter().map(bits).collect::<Vec<_>>(), [bits(&made_up(2)), bits(&made_up(3))]);
}

#[test]
fn a_file_cut_inside_its_last_record_reads_the_records_before_it_and_warns() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = made_up_file(dir.path());
    let last = HEADER_BYTES + (RECORDS as u64 - 1) * RECORD;
    let (_, reader) = open_bytes(dir.path(), "cut.bin", &bytes[..last as usize]);
    let reader = reader.unwrap();
    assert_eq!(reader.times().len(), RECORDS - 1);
    assert_eq!(reader.incomplete_tail(), None, "a file cut between records is whole");
    for cut in last + 1..last + RECORD {
        let (path, reader) = open_bytes(dir.path(), "cut.bin", &bytes[..cut as usize]);
        let reader = reader.unwrap_or_else(|e| panic!("cut at byte {cut}: {e}"));
        assert_eq!(reader.times().len(), RECORDS - 1, "cut at byte {cut}");
        let tail = reader.incomplete_tail().unwrap_or_else(|| panic!("cut at byte {cut}: no warning"));
        assert_eq!(
            (tail.record, tail.offset, tail.bytes, tail.record_bytes),
            (RECORDS - 1, last, cut - last, RECORD)
        );
        assert_eq!(
            tail.to_string(),
            format!(
                "{}: the last record (4, from byte {last}) is incomplete ({} of {RECORD} bytes), as a run stopped while writing it leaves it: it is left out and the 4 records before it are read",
                path.display(),
                cut - last
            )
        );
        let read = read_all(&reader);
        assert_eq!(
            read.iter().map(bits).collect::<Vec<_>>(),
            (0..4).map(|k| bits(&made_up(k))).collect::<Vec<_>>()
        );
    }
}

#[test]
fn a_whole_last_record_failing_its_crc_is_left_out_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = made_up_file(dir.path());
    let last = HEADER_BYTES + (RECORDS as u64 - 1) * RECORD;
    bytes[last as usize + 100] ^= 0x10;
    let (_, reader) = open_bytes(dir.path(), "torn.bin", &bytes);
    let reader = reader.unwrap();
    assert_eq!(reader.times().len(), RECORDS - 1);
    let tail = reader.incomplete_tail().expect("a warning");
    assert_eq!((tail.record, tail.bytes), (RECORDS - 1, RECORD));
    assert!(tail.to_string().contains("is whole but fails its CRC"), "{tail}");
}

#[test]
fn a_flipped_byte_in_a_middle_record_is_a_crc_error_naming_the_record() {
    let dir = tempfile::tempdir().unwrap();
    let good = made_up_file(dir.path());
    // In the time, the pressure drop, a particle's numbers and the CRC itself, of every record
    // with a record after it.
    for record in 0..RECORDS - 1 {
        let offset = HEADER_BYTES + record as u64 * RECORD;
        for at in [0, 9, 16, 16 + 48 * N as u64 - 1, RECORD - 1] {
            let mut bytes = good.clone();
            bytes[(offset + at) as usize] ^= 0x01;
            let (path, reader) = open_bytes(dir.path(), "flipped.bin", &bytes);
            let e = reader.expect_err("a corrupt record is refused");
            assert!(
                matches!(e, SampleFileError::CrcMismatch { record: r, offset: o, .. } if r == record && o == offset),
                "byte {at} of record {record}: {e:?}"
            );
            let says = format!(
                "{}: record {record} (bytes {offset} to {}) fails its CRC",
                path.display(),
                offset + RECORD
            );
            assert!(e.to_string().starts_with(&says), "{e}");
        }
    }

    // Corrupted after opening: the stream gives the records before it, the error, then ends.
    let (path, reader) = open_bytes(dir.path(), "changed.bin", &good);
    let reader = reader.unwrap();
    let mut bytes = good.clone();
    bytes[(HEADER_BYTES + 2 * RECORD + 20) as usize] ^= 0x80;
    std::fs::write(&path, &bytes).unwrap();
    let read: Vec<_> = reader.samples(0..RECORDS).unwrap().collect();
    assert_eq!(read.len(), 3, "two samples, the error, and nothing after it");
    assert!(read[0].is_ok() && read[1].is_ok());
    assert!(
        matches!(read[2], Err(SampleFileError::CrcMismatch { record: 2, .. })),
        "{:?}",
        read[2]
    );
}

#[test]
fn a_bad_header_is_refused_with_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let good = made_up_file(dir.path());

    let (path, reader) = open_bytes(dir.path(), "text.bin", b"time,x,y,z\n0.1,1,2,3\n");
    assert_eq!(
        reader.unwrap_err().to_string(),
        format!(
            "{}: not a spheroflow sample file: it starts with \"time,x,y\", not \"SFSAMPLE\"",
            path.display()
        )
    );

    let mut bytes = good.clone();
    bytes[8..12].copy_from_slice(&2u32.to_le_bytes());
    let (path, reader) = open_bytes(dir.path(), "v2.bin", &bytes);
    assert_eq!(
        reader.unwrap_err().to_string(),
        format!("{}: sample file format version 2; this build reads version 1", path.display())
    );

    for cut in [0, 5, 8, 11, 12, 30, HEADER_BYTES as usize - 1] {
        let (path, reader) = open_bytes(dir.path(), "short.bin", &good[..cut]);
        assert_eq!(
            reader.unwrap_err().to_string(),
            format!("{}: truncated header: the file has {cut} bytes, the header 48", path.display()),
            "cut at byte {cut}"
        );
    }

    let mut bytes = good.clone();
    bytes[25] ^= 0x04;
    let (path, reader) = open_bytes(dir.path(), "header.bin", &bytes);
    let e = reader.unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("{}: corrupt header: it fails its CRC", path.display())),
        "{e}"
    );
}

#[test]
fn the_writer_refuses_samples_that_do_not_fit_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("w.bin");
    let mut writer = SampleWriter::create(&path, HEADER).unwrap();
    writer.append(&made_up(1)).unwrap();
    let mut fewer = made_up(2);
    fewer.particles.pop();
    let e = writer.append(&fewer).unwrap_err().to_string();
    assert_eq!(
        e,
        format!(
            "{}: sample 1 at t = 0.30000000000000004 s has 6 particles; the file holds 7",
            path.display()
        )
    );
    let e = writer.append(&made_up(0)).unwrap_err().to_string();
    assert_eq!(
        e,
        format!(
            "{}: record 1 at t = 0.1 s is not after the record before it (t = 0.2 s)",
            path.display()
        )
    );
    assert_eq!(writer.records(), 1, "a refused sample is not written");
    writer.finish().unwrap();
    assert_eq!(SampleReader::open(&path).unwrap().times(), [0.2]);
}

// ---------------------------------------------------------------------------------------------
// `spheroflow analyze` on made-up samples (t = 0.1, 0.2, …, 0.5 s)
// ---------------------------------------------------------------------------------------------

#[test]
fn analyze_summarises_the_window_and_refuses_bad_windows_and_files() {
    let dir = tempfile::tempdir().unwrap();
    let good = made_up_file(dir.path());
    let run = dir.path().join("run");
    std::fs::create_dir_all(&run).unwrap();
    std::fs::write(run.join(SAMPLES_FILE), &good).unwrap();
    std::fs::write(run.join("scenario.ron"), gas_scenario()).unwrap();

    let (ok, stdout, stderr) = spheroflow(&["analyze", run.to_str().unwrap(), "--from", "0.2", "--to", "0.4"]);
    assert!(ok, "{stderr}");
    assert!(
        stdout.starts_with("analysed 3 samples from t = 0.2 s to t = 0.4 s; wrote"),
        "{stdout}"
    );
    let series = std::fs::read_to_string(run.join(ANALYSIS_DIR).join("time_series.csv")).unwrap();
    let lines: Vec<&str> = series.lines().collect();
    assert_eq!(lines.len(), 4, "{series}");
    for (line, k) in lines[1..].iter().zip(1..) {
        let sample = made_up(k);
        // Nearest rank ⌈0.99 · 7⌉ = 7: the highest of the seven centres.
        let bed = sample.particles.iter().map(|p| p.position.z).fold(f32::MIN, f32::max);
        let pressure = sample.pressure_drop.map(|p| p.to_string()).unwrap_or_default();
        assert_eq!(*line, format!("{},{},{pressure}", sample.time, f64::from(bed)));
    }

    let first_last = format!("{} holds samples from t = 0.1 s to t = 0.5 s", run.join(SAMPLES_FILE).display());
    analyze_refuses(
        &run,
        &["--from", "0.05"],
        &format!("--from 0.05 s lies outside the sampled time: {first_last}"),
    );
    analyze_refuses(
        &run,
        &["--from", "0.6"],
        &format!("--from 0.6 s lies outside the sampled time: {first_last}"),
    );
    analyze_refuses(
        &run,
        &["--to", "0.05"],
        &format!("--to 0.05 s lies outside the sampled time: {first_last}"),
    );
    analyze_refuses(
        &run,
        &["--to", "0.6"],
        &format!("--to 0.6 s lies outside the sampled time: {first_last}"),
    );
    analyze_refuses(&run, &["--from", "-1"], "--from -1 s lies outside the sampled time");
    analyze_refuses(&run, &["--from", "0.4", "--to", "0.2"], "--from 0.4 s is after --to 0.2 s");
    analyze_refuses(
        &run,
        &["--from", "0.25", "--to", "0.28"],
        "no sample lies between --from 0.25 s and --to 0.28 s",
    );
    analyze_refuses(&run, &["--to", "NaN"], "--to NaN: must be a finite time in seconds");

    let empty = dir.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    analyze_refuses(
        &empty,
        &[],
        &format!("no samples.bin in {}: set output.sampling in the scenario", empty.display()),
    );
    analyze_refuses(&dir.path().join("absent"), &[], "is not a folder");

    // Samples without the run's scenario: no grid to analyse on.
    let orphan = dir.path().join("orphan");
    std::fs::create_dir_all(&orphan).unwrap();
    std::fs::write(orphan.join(SAMPLES_FILE), &good).unwrap();
    analyze_refuses(
        &orphan,
        &[],
        &format!(
            "cannot read the run's scenario: cannot read {}",
            orphan.join("scenario.ron").display()
        ),
    );

    std::fs::write(empty.join(SAMPLES_FILE), &good[..HEADER_BYTES as usize]).unwrap();
    analyze_refuses(
        &empty,
        &[],
        "holds no samples: the run stopped before its first sample at t = 0.1 s",
    );

    let mut corrupt = good.clone();
    corrupt[(HEADER_BYTES + RECORD + 30) as usize] ^= 0x02;
    std::fs::write(run.join(SAMPLES_FILE), &corrupt).unwrap();
    analyze_refuses(&run, &[], "record 1 (bytes");

    std::fs::write(run.join(SAMPLES_FILE), &good[..good.len() - 10]).unwrap();
    let (ok, stdout, stderr) = spheroflow(&["analyze", run.to_str().unwrap()]);
    assert!(ok, "{stderr}");
    assert!(stderr.starts_with("warning: ") && stderr.contains("is incomplete"), "{stderr}");
    assert!(stdout.starts_with("analysed 4 samples from t = 0.1 s to t = 0.4 s"), "{stdout}");
}

//! The VTK files a run writes, in each encoding of `output.vtk_format`, opened by VTK's own XML
//! readers (PyPI's `vtk` in `target/vtk-venv`, made by `tests/vtk/venv.sh`): every `.vtp`, `.vti`
//! and `.pvd` opens, holds the points, cells and arrays the run wrote, and the three encodings
//! hold the same numbers, bit for bit (binary is exact, and `{:e}` of an f64 round-trips).

use serde_json::Value;
use spheroflow::output::vtk_read::VtkFile;
use std::path::{Path, PathBuf};
use std::process::Command;

/// 12 rods falling into a rising k–ε gas, a frame every 0.5 ms for 1.5 ms (4 frames).
const SCENARIO: &str = r#"
Scenario(
    domain: DomainSpec(size: (0.06, 0.06, 0.12)),
    particles: ParticleSpec(
        shape: Spherocylinder(length: 0.012, diameter: 0.003),
        density: 1395.0,
        creation: RandomInsertion(count: 12, seed: 4),
    ),
    contact: ContactSpec(restitution: 0.43, friction: 0.46),
    wall_contact: ContactSpec(restitution: 0.43, friction: 0.46),
    time_step: 1.0e-5,
    end_time: 1.5e-3,
    output: OutputSpec(vtk_interval: Some(5.0e-4)),
    gas: Some(GasSpec(cell_size: 0.015, inflow_velocity: 1.0)),
)
"#;

const ENCODINGS: [&str; 3] = ["Ascii", "Raw", "Compressed"];

/// The run's output folder for `encoding`.
fn run(dir: &Path, encoding: &str) -> PathBuf {
    let scenario = dir.join("vtk.ron");
    std::fs::write(&scenario, SCENARIO).unwrap();
    let out = dir.join(encoding);
    let status = Command::new(env!("CARGO_BIN_EXE_spheroflow"))
        .arg("run")
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        .args(["--threads", "1", "--set", &format!("output.vtk_format={encoding}")])
        .output()
        .unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    out
}

/// The files of a run folder with extension `ext`, sorted.
fn files(out: &Path, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    v.sort();
    v
}

/// The Python with VTK (made on first use).
fn vtk_python() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let made = Command::new("bash").arg(root.join("tests/vtk/venv.sh")).output().unwrap();
    assert!(
        made.status.success(),
        "cannot make the VTK environment: {}",
        String::from_utf8_lossy(&made.stderr)
    );
    PathBuf::from(String::from_utf8(made.stdout).unwrap().trim())
}

/// What VTK's readers see in `files`, one JSON object per file.
fn read_with_vtk(files: &[PathBuf]) -> Vec<Value> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/vtk/read_with_vtk.py");
    let out = Command::new(vtk_python()).arg(script).args(files).output().unwrap();
    assert!(out.status.success(), "VTK refused a file: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// The tuples `tuple` of `numbers` in `components`-wide rows, as VTK's JSON prints them.
fn tuple(numbers: &[f64], components: usize, k: usize) -> Vec<f64> {
    numbers[k * components..(k + 1) * components].to_vec()
}

fn doubles(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_str().unwrap().parse().unwrap()).collect()
}

#[test]
fn vtk_readers_open_every_file_in_every_encoding() {
    let dir = tempfile::tempdir().unwrap();
    let outs: Vec<PathBuf> = ENCODINGS.iter().map(|e| run(dir.path(), e)).collect();
    for (encoding, out) in ENCODINGS.iter().zip(&outs) {
        let (vtp, vti) = (files(out, "vtp"), files(out, "vti"));
        assert_eq!((vtp.len(), vti.len()), (4, 4), "{encoding}: frames");
        let mut all = vtp.clone();
        all.extend(vti.iter().cloned());
        all.extend(files(out, "pvd"));
        let seen = read_with_vtk(&all);
        for (file, report) in all.iter().zip(&seen) {
            if file.extension().unwrap() == "pvd" {
                let frames = report["frames"].as_array().unwrap();
                assert_eq!(frames.len(), 4, "{}", file.display());
                let gas = file.file_name().unwrap() == "gas.pvd";
                assert!(frames.iter().all(|f| f["count"] == if gas { 4 * 4 * 8 } else { 12 }), "{report}");
                continue;
            }
            // Every array VTK read holds the numbers our reader reads, first and last tuple
            // exactly, and as many tuples as there are points or cells.
            let ours = VtkFile::read(file).unwrap();
            let count = report.get("points").or(report.get("cells")).unwrap().as_u64().unwrap() as usize;
            assert_eq!(count, if file.extension().unwrap() == "vtp" { 12 } else { 128 });
            let arrays = report["arrays"].as_object().unwrap();
            let expected = if file.extension().unwrap() == "vtp" {
                "position"
            } else {
                "void_fraction"
            };
            assert!(arrays.contains_key(expected) && arrays.len() >= 4, "{}: {report}", file.display());
            for (name, array) in arrays {
                let numbers = ours.array(name).unwrap();
                let components = array["components"].as_u64().unwrap() as usize;
                assert_eq!(array["tuples"].as_u64().unwrap() as usize, count, "{name}");
                assert_eq!(numbers.len(), count * components, "{name}");
                assert_eq!(doubles(&array["first"]), tuple(&numbers, components, 0), "{name}");
                assert_eq!(doubles(&array["last"]), tuple(&numbers, components, count - 1), "{name}");
            }
        }
    }
    // The same numbers in the three encodings.
    for ext in ["vtp", "vti"] {
        let per_encoding: Vec<Vec<PathBuf>> = outs.iter().map(|o| files(o, ext)).collect();
        for k in 0..per_encoding[0].len() {
            let ascii = VtkFile::read(&per_encoding[0][k]).unwrap();
            for other in &per_encoding[1..] {
                let binary = VtkFile::read(&other[k]).unwrap();
                for name in ["position", "axis", "velocity", "force_drag", "void_fraction", "pressure", "k"] {
                    if let Ok(numbers) = ascii.array(name) {
                        assert_eq!(binary.array(name).unwrap(), numbers, "{}: {name}", other[k].display());
                    }
                }
            }
        }
    }
}

//! `spheroflow render` on runs of one rod: the rod lands where its position says in each view
//! (moved along x it moves right in the xz view, moved up it moves up, and it is hidden from
//! the yz view's horizontal axis), from samples and from VTK frames; bad requests are refused
//! with what the run has.

use std::path::Path;
use std::process::{Command, Output};

fn spheroflow(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_spheroflow"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .expect("spheroflow runs")
}

/// A 10-step run of one lying rod at `(x, y, z)` in a 0.03 × 0.03 × 0.06 m box without gravity,
/// sampled and written as VTK frames.
fn rod_run(dir: &Path, name: &str, position: (f64, f64, f64)) -> std::path::PathBuf {
    let scenario = dir.join(format!("{name}.ron"));
    std::fs::write(
        &scenario,
        format!(
            r#"Scenario(
    domain: DomainSpec(size: (0.03, 0.03, 0.06)),
    particles: ParticleSpec(shape: Spherocylinder(length: 0.012, diameter: 0.003), density: 1395.0,
        creation: Explicit(particles: [ExplicitParticle(position: {position:?}, axis: (1.0, 0.0, 0.0))])),
    contact: ContactSpec(restitution: 0.5, friction: 0.3),
    wall_contact: ContactSpec(restitution: 0.5, friction: 0.3),
    gravity: (0.0, 0.0, 0.0),
    time_step: 1.0e-5,
    end_time: 1.0e-4,
    output: OutputSpec(log_interval: 1.0e-4, vtk_interval: Some(5.0e-5), sampling: Some(SamplingSpec(interval: 5.0e-5, start: 0.0))),
)"#
        ),
    )
    .unwrap();
    let out = dir.join(name);
    let run = spheroflow(&["run", scenario.to_str().unwrap(), "--out", out.to_str().unwrap(), "--threads", "1"]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    out
}

/// The pixels of the picture in the lying rod's colour (viridis's dark purple end, shaded):
/// the rod's, and the bottom of the colour bar's.
fn purple(png_file: &Path) -> Picture {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(png_file).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buffer = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buffer).unwrap();
    let (w, h) = (info.width as usize, info.height as usize);
    let mask = (0..w * h)
        .map(|k| {
            let (r, g, b) = (i32::from(buffer[3 * k]), i32::from(buffer[3 * k + 1]), i32::from(buffer[3 * k + 2]));
            r > g + 15 && b > g + 30 && r < 120
        })
        .collect();
    Picture { mask, width: w }
}

/// Which pixels of a picture are rod-coloured, row by row, and the picture's width.
struct Picture {
    mask: Vec<bool>,
    width: usize,
}

/// The centroid (column, row) and count of the pixels of `mask` not in `common` (the colour
/// bar, the same in every picture).
fn centroid(picture: &Picture, common: &[bool]) -> ((f64, f64), usize) {
    let w = picture.width;
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    for (k, _) in picture.mask.iter().zip(common).enumerate().filter(|(_, (m, c))| **m && !**c) {
        sx += (k % w) as f64;
        sy += (k / w) as f64;
        n += 1;
    }
    assert!(n > 0, "no rod pixels");
    ((sx / n as f64, sy / n as f64), n)
}

fn render(run: &Path, extra: &[&str], file: &Path) {
    let mut args = vec!["render", run.to_str().unwrap(), "--top", "0.06", "--out", file.to_str().unwrap()];
    args.extend_from_slice(extra);
    let out = spheroflow(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// Moved 0.01 m along x the rod moves right by a third of the 0.03 m picture width in the xz
/// view, and not at all in the yz view (x is its depth); moved 0.02 m up it moves up by a third of
/// the 0.06 m picture height. A frame read from the VTK files lands where the sample does.
#[test]
fn a_rod_lands_where_it_is() {
    let dir = tempfile::tempdir().unwrap();
    let left = rod_run(dir.path(), "left", (0.01, 0.015, 0.02));
    let right = rod_run(dir.path(), "right", (0.02, 0.015, 0.02));
    let high = rod_run(dir.path(), "high", (0.01, 0.015, 0.04));
    let picture = |run: &Path, extra: &[&str], name: &str| {
        let file = dir.path().join(format!("{name}.png"));
        render(run, extra, &file);
        purple(&file)
    };
    let pictures = [
        picture(&left, &[], "left"),
        picture(&right, &[], "right"),
        picture(&high, &[], "high"),
        picture(&left, &["--frame", "1"], "left_frame"),
    ];
    // Pixels purple in pictures of rods that do not all overlap: the colour bar's.
    let common: Vec<bool> = (0..pictures[0].mask.len()).map(|k| pictures.iter().all(|p| p.mask[k])).collect();
    let ((lx, ly), n) = centroid(&pictures[0], &common);
    let ((rx, ry), _) = centroid(&pictures[1], &common);
    let ((hx, hy), _) = centroid(&pictures[2], &common);
    // The scale from the move up, which must be upward and near the 900 pixels the picture's
    // height has for its 0.06 m; the move along x at the same scale (no stretch), rightward.
    let scale = (ly - hy) / 0.02;
    assert!((14_000.0..=16_500.0).contains(&scale), "{scale} pixels per metre");
    assert!(
        ((rx - lx) - 0.01 * scale).abs() < 1.5,
        "moved {} pixels right, {scale} per metre",
        rx - lx
    );
    assert!((ry - ly).abs() < 1.0 && (hx - lx).abs() < 1.0);
    // A 12 × 3 mm rod lying across the view covers about 12 × 3 mm² less the corners its round
    // ends cut, (4 − π) R², of the picture.
    let area = (0.012 * 0.003 - (4.0 - std::f64::consts::PI) * 0.0015 * 0.0015) * scale * scale;
    assert!((n as f64 / area - 1.0).abs() < 0.05, "{n} pixels against {area}");
    let ((fx, fy), _) = centroid(&pictures[3], &common);
    assert!((fx - lx).abs() < 1.0 && (fy - ly).abs() < 1.0, "the frame and the sample disagree");
    let yz = [
        picture(&left, &["--view", "yz"], "left_yz"),
        picture(&right, &["--view", "yz"], "right_yz"),
    ];
    let bar: Vec<bool> = (0..yz[0].mask.len()).map(|k| yz[0].mask[k] && common[k]).collect();
    let ((yl, _), _) = centroid(&yz[0], &bar);
    let ((yr, _), _) = centroid(&yz[1], &bar);
    assert!((yl - yr).abs() < 1.0, "x is the yz view's depth");
}

/// A time outside the samples, a frame the run did not write and a folder that is not a run are
/// refused, each naming what there is; nothing is written.
#[test]
fn bad_requests_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let run = rod_run(dir.path(), "rod", (0.015, 0.015, 0.02));
    let run = run.to_str().unwrap();
    let cases: [(&[&str], &str); 3] = [
        (
            &["render", run, "--time", "5"],
            "--time 5: outside the run's samples (0 to 0.0001 s",
        ),
        (&["render", run, "--frame", "9"], "--frame 9: the run wrote 3 frames (0 to 2)"),
        (&["render", "/nonexistent/run"], "is not a run folder"),
    ];
    for (args, expected) in cases {
        let out = spheroflow(args);
        assert!(!out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(expected), "{args:?}: {err}");
    }
    let pngs = std::fs::read_dir(run)
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().extension().is_some_and(|x| x == "png"))
        .count();
    assert_eq!(pngs, 0);
}

//! The hydrodynamic closures of SPEC §5 against numbers derived here independently, and the
//! `spheroflow closures` command.
//!
//! - The drag's sphericities rest on two projected areas with closed forms (`A⊥ = πR² + 2Rl|sin α|`,
//!   `A∥ = πR² + (4/π) R l E(sin²α)`). Here both are measured by brute force instead: the
//!   silhouette of the 3-D body is rasterised (a grid point is inside when the line through it
//!   along the projection direction meets the rod), `A⊥` on the plane normal to the flow and `A∥`
//!   as the Simpson average over the turn about the flow of the silhouettes on planes containing
//!   it. C_D is then the Hölzer–Sommerfeld formula written out here.
//! - The command's CSV has the header, the grid's rows and the SPEC check values in the right
//!   rows; bad arguments give a message and a non-zero exit, not a panic.
//! - Fits of the user's own (`--lift-fit`, `--torque-fit`) give the columns `cl_custom` and
//!   `ct_custom`, checked against coefficient sets whose formula reduces to `sin 2α` over a power
//!   of Re; bad fit files are refused with file, line and column.
//! - `--plot DIR` writes one PNG per coefficient, each a picture of the figure size with curves
//!   of the expected colours on it.

use glam::DVec3;
use spheroflow_systems::drag_closure::{
    DragOptions, GasProperties, LengthwiseSphericity, ReynoldsConvention, Sphericities, di_felice_exponent, drag, holzer_sommerfeld_cd,
};
use spheroflow_systems::lift_torque_closure::{SanjeeviLift, SanjeeviTorque, ZastawnyLift, ZastawnyTorque};
use spheroflow_systems::shape::Shape;
use std::f64::consts::{FRAC_PI_2, PI};
use std::process::{Command, Output};

mod png_check;
use png_check::decode_png;

// ---------------------------------------------------------------------------------------------
// Brute-force geometry
// ---------------------------------------------------------------------------------------------

/// The paper particle of SPEC §1: R = 1.5 mm, L = 12 mm.
fn paper_particle() -> Shape {
    Shape::from_length_and_diameter(0.012, 0.003)
}

/// Grid cells per radius in the rasterisation. 400 makes the silhouette's caps discs of 400
/// cells' radius, counted to ~1e-5 of their area (see `rasterisation_of_a_disc`); one shadow of
/// the paper particle broadside is then 2.6e6 points.
const CELLS_PER_RADIUS: usize = 400;

/// Area of the shadow that `shape` with unit axis `axis`, centred at the origin, casts on a plane
/// normal to the unit vector `normal`, by counting the midpoints of a square grid in the plane:
/// a point `q` is shadowed when the line `q + t·normal` passes within R of the axis segment
/// `λ·axis, |λ| ≤ l/2`. The grid's rows run along the shadow of the axis (any in-plane direction
/// when the axis is along `normal`); its box is the shadow's bounding box.
fn rasterised_shadow(shape: &Shape, axis: DVec3, normal: DVec3) -> f64 {
    let r = shape.radius;
    let across = axis - axis.dot(normal) * normal;
    let e1 = if across.length() > 1e-12 {
        across.normalize()
    } else {
        normal.any_orthonormal_vector()
    };
    let e2 = normal.cross(e1);
    let half_shadow = shape.half_shaft() * across.length();
    let h = r / CELLS_PER_RADIUS as f64;
    let (nx, ny) = (((half_shadow + r) / h).ceil() as usize * 2, 2 * CELLS_PER_RADIUS);
    let (x0, y0) = (-(nx as f64) * h / 2.0, -r);
    let mut inside = 0usize;
    for i in 0..nx {
        let x = x0 + (i as f64 + 0.5) * h;
        for j in 0..ny {
            let q = x * e1 + (y0 + (j as f64 + 0.5) * h) * e2;
            // Closest approach of the line to the segment: minimise |λ a⊥ − q| over λ.
            let lambda = if across.length_squared() > 0.0 {
                (q.dot(across) / across.length_squared()).clamp(-shape.half_shaft(), shape.half_shaft())
            } else {
                0.0
            };
            if (lambda * across - q).length_squared() <= r * r {
                inside += 1;
            }
        }
    }
    inside as f64 * h * h
}

/// The rod's axis at incidence `alpha` to a flow along +z, tilted towards +x.
fn axis_at(alpha: f64) -> DVec3 {
    DVec3::new(alpha.sin(), 0.0, alpha.cos())
}

/// Brute-force `A⊥`: the shadow on the plane normal to the flow (+z).
fn brute_crosswise_area(shape: &Shape, alpha: f64) -> f64 {
    rasterised_shadow(shape, axis_at(alpha), DVec3::Z)
}

/// Brute-force `A∥`: the mean of the shadows on the planes containing the flow, whose normals
/// `n(φ) = (cos φ, sin φ, 0)` turn about it. The configuration is mirror symmetric in the x–z
/// and y–z planes, so the mean over the turn is the mean over φ ∈ [0, π/2], taken by Simpson's
/// rule on 24 intervals (the shadow is smooth in φ there; its error is below 1e-6 relative).
fn brute_lengthwise_area(shape: &Shape, alpha: f64) -> f64 {
    let n = 24;
    let step = FRAC_PI_2 / n as f64;
    let mut sum = 0.0;
    for k in 0..=n {
        let phi = k as f64 * step;
        let weight = if k == 0 || k == n {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        sum += weight * rasterised_shadow(shape, axis_at(alpha), DVec3::new(phi.cos(), phi.sin(), 0.0));
    }
    sum * step / 3.0 / FRAC_PI_2
}

/// `(Φ, Φ⊥, Φ∥)` from the brute-force areas and the definitions of SPEC §5.
fn brute_sphericities(shape: &Shape, alpha: f64) -> (f64, f64, f64) {
    let dv = shape.volume_equivalent_diameter();
    let section = PI * dv * dv / 4.0;
    (
        PI * dv * dv / shape.surface(),
        section / brute_crosswise_area(shape, alpha),
        section / (shape.surface() / 2.0 - brute_lengthwise_area(shape, alpha)),
    )
}

/// Hölzer & Sommerfeld (2008) C_D, written out from SPEC §5.
fn cd_by_hand(re: f64, phi: f64, perp: f64, par: f64) -> f64 {
    8.0 / (re * par.sqrt())
        + 16.0 / (re * phi.sqrt())
        + 3.0 / (re.sqrt() * phi.powf(0.75))
        + 0.42 * 10f64.powf(0.4 * (-phi.log10()).powf(0.2)) / perp
}

/// Rasterisation accuracy, measured on a shape with a known shadow: a sphere's shadow is a disc
/// of πR² whatever the direction. Midpoint counting of a disc of r = 400 cells' radius misses by
/// O(r^(2/3)) ≈ 50 cells of its 5e5 at worst (Gauss's circle problem), in practice a few: the
/// measured error is 5.6e-6 relative; tolerance 3e-5. The rod shadows below are a rectangle
/// whose straight edges run along grid rows at cell boundaries (counted exactly) and this disc,
/// so they share its error.
#[test]
fn rasterisation_of_a_disc() {
    let sphere = Shape::from_length_and_diameter(0.003, 0.003);
    let disc = PI * 0.0015 * 0.0015;
    for normal in [DVec3::Z, DVec3::new(0.3, -0.4, 0.5).normalize()] {
        let area = rasterised_shadow(&sphere, DVec3::X, normal);
        assert!(
            (area - disc).abs() <= 3e-5 * disc,
            "area {area}, πR² {disc}, rel {:e}",
            area / disc - 1.0
        );
    }
}

/// The areas themselves: closed forms against rasterisation for the paper particle at α = 0°,
/// 30°, 45°, 60°, 90°. The rod shadows are a rectangle (exact) plus the disc's error (3e-5 of
/// πR², less of the whole), and A∥ adds Simpson's 1e-6: tolerance 3e-5 relative (measured:
/// at most 9.1e-6 for A⊥, 8.0e-6 for A∥).
#[test]
fn projected_areas_by_rasterisation() {
    let shape = paper_particle();
    for deg in [0.0, 30.0, 45.0, 60.0, 90.0] {
        let alpha = f64::to_radians(deg);
        let (perp, par) = (brute_crosswise_area(&shape, alpha), brute_lengthwise_area(&shape, alpha));
        let (perp_formula, par_formula) = (
            spheroflow_systems::drag_closure::crosswise_projected_area(&shape, alpha),
            spheroflow_systems::drag_closure::lengthwise_projected_area(&shape, alpha),
        );
        assert!(
            (perp - perp_formula).abs() <= 3e-5 * perp_formula,
            "α {deg}°: A⊥ raster {perp}, formula {perp_formula}"
        );
        assert!(
            (par - par_formula).abs() <= 3e-5 * par_formula,
            "α {deg}°: A∥ raster {par}, formula {par_formula}"
        );
    }
}

/// Sixteen C_D values, α ∈ {0°, 30°, 60°, 90°} × Re ∈ {0.5, 20, 300, 5000}, plus the two SPEC
/// points, against C_D from the brute-force sphericities. The areas carry ≤ 3e-5 relative error;
/// Φ∥ divides by `S/2 − A∥`, which amplifies A∥'s error by `A∥/(S/2 − A∥)` ≤ 1.6, and C_D depends
/// on Φ⊥ and Φ∥ at most linearly and as their −½ power: 5e-5 relative (measured: at most 8.6e-6,
/// at Re = 5000, α = 60°). The brute-force C_D at the SPEC points also rounds to the SPEC's
/// 1.5310 and 1.3150, within the listing's half unit plus that 5e-5.
#[test]
fn drag_coefficient_against_brute_force_sphericities() {
    let shape = paper_particle();
    let mut cases: Vec<(f64, f64)> = Vec::new();
    for deg in [0.0, 30.0, 60.0, 90.0] {
        for re in [0.5, 20.0, 300.0, 5000.0] {
            cases.push((re, deg));
        }
    }
    cases.extend([(100.0, 45.0), (1000.0, 90.0)]);
    for (re, deg) in cases {
        let alpha = f64::to_radians(deg);
        let (phi, perp, par) = brute_sphericities(&shape, alpha);
        let want = cd_by_hand(re, phi, perp, par);
        let got = holzer_sommerfeld_cd(re, &Sphericities::new(&shape, alpha, LengthwiseSphericity::Exact));
        assert!(
            (got - want).abs() <= 5e-5 * want,
            "Re {re}, α {deg}°: C_D {got}, brute force {want}"
        );
    }
    for (re, alpha, quoted) in [(100.0, FRAC_PI_2 / 2.0, 1.5310), (1000.0, FRAC_PI_2, 1.3150)] {
        let (phi, perp, par) = brute_sphericities(&shape, alpha);
        let brute = cd_by_hand(re, phi, perp, par);
        assert!(
            (brute - quoted).abs() <= 0.5e-4 + 5e-5 * quoted,
            "Re {re}: brute-force C_D {brute}, SPEC {quoted}"
        );
    }
}

/// The whole drag force of a rod at α = 30° and 60° in a dense bed (ε = 0.4) under the
/// superficial convention, against Eq. 9 assembled here: Re = ρ d_v ε |v'| / μ (|v'| chosen for
/// particle Re 50, so Re = 20), C_D from the brute-force sphericities, χ = 3.7 − 0.65 e^(−(1.5 −
/// log10 20)²/2) by hand, `F = ½ C_D ρ ε^(2−χ) (π/4) d_v² |v'| v'`. Same 5e-5 as C_D (measured
/// 8.9e-7 and 3.5e-6).
#[test]
fn superficial_drag_force_against_brute_force() {
    let (shape, gas) = (paper_particle(), GasProperties::default());
    let dv = shape.volume_equivalent_diameter();
    let options = DragOptions {
        reynolds: ReynoldsConvention::Superficial,
        lengthwise: LengthwiseSphericity::Exact,
    };
    let eps = 0.4;
    let speed = 50.0 * gas.viscosity / (gas.density * dv);
    for deg in [30.0, 60.0] {
        let alpha = f64::to_radians(deg);
        let slip = speed * DVec3::Z;
        let d = drag(&shape, &gas, &options, axis_at(alpha), slip, eps);
        assert!((d.reynolds - 20.0).abs() < 1e-12 && (d.incidence - alpha).abs() < 1e-15);
        let (phi, perp, par) = brute_sphericities(&shape, alpha);
        let chi = 3.7 - 0.65 * (-(1.5 - 20f64.log10()).powi(2) / 2.0).exp();
        let want = 0.5 * cd_by_hand(20.0, phi, perp, par) * gas.density * eps.powf(2.0 - chi) * PI / 4.0 * dv * dv * speed * slip;
        assert!((d.force - want).length() <= 5e-5 * want.length(), "α {deg}°: {} vs {want}", d.force);
        assert!((d.chi - chi).abs() < 1e-14);
    }
}

/// Turning the flow the other way (or the rod end for end) gives the same drag magnitude, and
/// the force follows the slip: `F(−v') = −F(v')` exactly (only signs change).
#[test]
fn drag_follows_the_slip() {
    let (shape, gas, options) = (paper_particle(), GasProperties::default(), DragOptions::default());
    let (u, slip) = (axis_at(0.4), DVec3::new(0.2, -0.1, 1.3));
    let forward = drag(&shape, &gas, &options, u, slip, 0.8);
    assert_eq!(drag(&shape, &gas, &options, u, -slip, 0.8).force, -forward.force);
    assert_eq!(drag(&shape, &gas, &options, -u, slip, 0.8), forward);
}

// ---------------------------------------------------------------------------------------------
// Coefficients as data
// ---------------------------------------------------------------------------------------------

/// The fits and options deserialise from scenario-style RON: the SPEC's numbers written out as
/// lists give the `Default`s exactly, a list of the wrong length is refused with both counts, a
/// fit written out reads back the same; a partial options block takes defaults for the rest, and
/// an unknown field is refused.
#[test]
fn closures_are_data() {
    let zl: ZastawnyLift =
        ron::from_str("(b: [1.884, 0.1324, 0.001668, -0.8159, 0.8562, 0.003624, 0.6598, -0.2621, 0.8021, 0.04384])").unwrap();
    assert_eq!(zl, ZastawnyLift::default());
    let zt: ZastawnyTorque =
        ron::from_str("(c: [-2.283, -0.01145, 4.09, -0.01395, 0.3406, 0.3609, 0.1355, 0.2356, 0.3612, 0.1358])").unwrap();
    assert_eq!(zt, ZastawnyTorque::default());
    let sl: SanjeeviLift = ron::from_str("(b: [6.718, 0.069, -0.378, 2.666, 0.314, 0.046, 0.345, 3.50e-5, 1.194])").unwrap();
    assert_eq!(sl, SanjeeviLift::default());
    let st: SanjeeviTorque = ron::from_str("(c: [5.079, 0.342, 0.197, -0.161, 0, 0, 0, 0])").unwrap();
    assert_eq!(st, SanjeeviTorque::default());
    let options: DragOptions = ron::from_str("(reynolds: Superficial)").unwrap();
    assert_eq!(
        (options.reynolds, options.lengthwise),
        (ReynoldsConvention::Superficial, LengthwiseSphericity::Exact)
    );
    let gas: GasProperties = ron::from_str("(viscosity: 2e-5)").unwrap();
    assert_eq!((gas.density, gas.viscosity), (1.2, 2e-5));
    assert!(ron::from_str::<GasProperties>("(density: 1.2, viscosty: 2e-5)").is_err());
    let short = ron::from_str::<SanjeeviTorque>("(c: [5.079, 0.342])").unwrap_err().to_string();
    assert!(
        short.contains("a list of 8 coefficients") && short.contains("found 2 elements"),
        "{short}"
    );
    let written = ron::to_string(&ZastawnyLift::default()).unwrap();
    assert_eq!(ron::from_str::<ZastawnyLift>(&written).unwrap(), ZastawnyLift::default());
    assert!(written.contains("b:[1.884,"), "{written}");
}

// ---------------------------------------------------------------------------------------------
// The command
// ---------------------------------------------------------------------------------------------

/// Run `spheroflow closures` with `args`.
fn closures(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_spheroflow"))
        .arg("closures")
        .args(args)
        .output()
        .expect("spheroflow runs")
}

/// The rows of a CSV table as numbers, after checking the header.
fn rows(csv: &str) -> Vec<Vec<f64>> {
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some(spheroflow::output::closure_table::HEADER));
    assert_eq!(spheroflow::output::closure_table::HEADER.split(',').count(), 13);
    lines
        .map(|l| l.split(',').map(|x| x.parse().expect("a number")).collect())
        .collect()
}

/// The row with the given `(re, alpha_deg, voidage)`.
fn row(table: &[Vec<f64>], re: f64, alpha: f64, voidage: f64) -> &[f64] {
    table
        .iter()
        .find(|r| r[0] == re && r[1] == alpha && r[2] == voidage)
        .expect("row present")
}

/// Default table: the paper particle at Re = 0.1, 1, 10, 100, 1000 × α = 0, 15, …, 90 × ε = 1 is
/// 35 rows of 11 numbers, Re outermost; the row (100, 45°) carries the SPEC's C_D = 1.5310,
/// χ = 3.1264 and C_L, C_T = 0.6181, 1.0032 (Zastawny), 0.5019, 0.7325 (Sanjeevi), and the row
/// (1000, 90°) C_D = 1.3150, each to half a unit of the last quoted digit; lift and torque are
/// exactly 0 at 0° and 90°.
#[test]
fn default_table_has_the_check_values() {
    let out = closures(&[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let table = rows(&String::from_utf8(out.stdout).unwrap());
    assert_eq!(table.len(), 35);
    assert!(table.iter().all(|r| r.len() == 13 && r.iter().all(|x| x.is_finite())));
    assert_eq!((table[0][0], table[0][1], table[1][1], table[7][0]), (0.1, 0.0, 15.0, 1.0));
    let rounds_to = |x: f64, quoted: f64| (x - quoted).abs() <= 0.5e-4;
    let check = row(&table, 100.0, 45.0, 1.0);
    for (column, quoted) in [(5, 1.5310), (6, 3.1264), (7, 0.6181), (8, 1.0032), (9, 0.5019), (10, 0.7325)] {
        assert!(rounds_to(check[column], quoted), "column {column}: {} vs {quoted}", check[column]);
    }
    assert!(rounds_to(row(&table, 1000.0, 90.0, 1.0)[5], 1.3150));
    for r in table.iter().filter(|r| r[1] == 0.0 || r[1] == 90.0) {
        assert_eq!(&r[7..11], &[0.0; 4], "row {r:?}");
    }
}

/// `--reynolds Superficial` evaluates the closures at Re·ε: with ε = 0.5 the row for re = 200 is
/// the particle-convention row for re = 100 in every computed column, and with ε = 1 nothing
/// changes. `--lengthwise Crosswise` makes phi_par equal phi_perp. `--out` writes the same table
/// to the file (no temporary left beside it) and says so.
#[test]
fn options_and_output_file() {
    let particle = rows(&String::from_utf8(closures(&["--re", "100", "--alpha-deg", "30,45"]).stdout).unwrap());
    let out = closures(&[
        "--re",
        "200,100",
        "--alpha-deg",
        "30,45",
        "--voidage",
        "0.5,1",
        "--reynolds",
        "Superficial",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let superficial = rows(&String::from_utf8(out.stdout).unwrap());
    assert_eq!(superficial.len(), 8);
    for alpha in [30.0, 45.0] {
        let reference = &row(&particle, 100.0, alpha, 1.0)[3..];
        assert_eq!(&row(&superficial, 200.0, alpha, 0.5)[3..], reference);
        assert_eq!(&row(&superficial, 100.0, alpha, 1.0)[3..], reference);
    }

    let crosswise = rows(&String::from_utf8(closures(&["--lengthwise", "Crosswise"]).stdout).unwrap());
    assert!(crosswise.iter().all(|r| r[3] == r[4]));

    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("closures.csv");
    let out = closures(&["--out", file.to_str().unwrap()]);
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8(out.stdout).unwrap(),
        format!("wrote 35 rows to {}\n", file.display())
    );
    let written = std::fs::read_to_string(&file).unwrap();
    assert_eq!(written, String::from_utf8(closures(&[]).stdout).unwrap());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

/// Bad arguments are refused with the argument, the value and the limit on stderr and exit
/// status 1 (ours) or 2 (clap's, for an unknown option name), never a panic; every refused value
/// of one call is listed.
#[test]
fn bad_arguments_are_refused() {
    let cases: [(&[&str], &[&str]); 9] = [
        (&["--re", "-1"], &["--re = -1", "positive"]),
        (&["--re", "10,0"], &["--re = 0", "positive"]),
        (&["--alpha-deg", "95"], &["--alpha-deg = 95", "[0, 90]"]),
        (&["--alpha-deg", "-5"], &["--alpha-deg = -5"]),
        (&["--voidage", "0"], &["--voidage = 0", "(0, 1]"]),
        (&["--voidage", "1.5"], &["--voidage = 1.5"]),
        (
            &["--length", "0.002", "--diameter", "0.003"],
            &["--length = 0.002", "at least --diameter = 0.003"],
        ),
        (&["--re", "-1", "--voidage", "2"], &["--re = -1", "--voidage = 2"]),
        (
            &["--reynolds", "Bulk"],
            &["unknown Reynolds convention `Bulk`", "Particle or Superficial"],
        ),
    ];
    for (args, expected) in cases {
        let out = closures(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(matches!(out.status.code(), Some(1) | Some(2)), "{args:?}: status {:?}", out.status);
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        for text in expected {
            assert!(stderr.contains(text), "{args:?}: stderr lacks {text:?}:\n{stderr}");
        }
        assert!(out.stdout.is_empty(), "{args:?}: printed a table");
    }
}

/// A sphere (L = 2R) is a valid particle: Φ⊥ = Φ∥ = 1 in every row and C_D is the sphere curve
/// `24/Re + 3/√Re + 0.42` (rounding only, 1e-13), and the Di Felice column is χ(Re).
#[test]
fn sphere_table() {
    let out = closures(&["--length", "0.003", "--diameter", "0.003"]);
    let table = rows(&String::from_utf8(out.stdout).unwrap());
    for r in &table {
        let re = r[0];
        assert!((r[3] - 1.0).abs() < 1e-14 && (r[4] - 1.0).abs() < 1e-14);
        let cd = 24.0 / re + 3.0 / re.sqrt() + 0.42;
        assert!((r[5] - cd).abs() <= 1e-13 * cd);
        assert_eq!(r[6], di_felice_exponent(re));
    }
}

// ---------------------------------------------------------------------------------------------
// Lift and torque columns, custom fits and figures
// ---------------------------------------------------------------------------------------------

/// A CSV table as its header's names and its rows of numbers.
fn named_table(csv: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = csv.lines();
    let header = lines.next().expect("a header").split(',').map(str::to_owned).collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().expect("a number")).collect())
        .collect();
    (header, rows)
}

/// The index of the column `name`.
fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

/// A coefficient fit `(Re, α) ↦ C`.
type Fit = fn(f64, f64) -> f64;

/// Every lift and torque correlation has its own column, found by name: at the SPEC check point
/// Re = 100, α = 45° they round to the SPEC's C_L, C_T = 0.6181, 1.0032 (Zastawny) and 0.5019,
/// 0.7325 (Sanjeevi), to half a unit of the last quoted digit (the listing's rounding). At every
/// row they equal the fits evaluated here exactly: the table prints Rust's shortest round-trip
/// form, which parses back to the same f64.
#[test]
fn lift_and_torque_columns_by_name() {
    let out = closures(&["--re", "1,100,1000", "--alpha-deg", "10,45,80"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (header, table) = named_table(&String::from_utf8(out.stdout).unwrap());
    let fits: [(&str, Fit, f64); 4] = [
        ("cl_zastawny", |re, a| ZastawnyLift::default().coefficient(re, a), 0.6181),
        ("ct_zastawny", |re, a| ZastawnyTorque::default().coefficient(re, a), 1.0032),
        ("cl_sanjeevi", |re, a| SanjeeviLift::default().coefficient(re, a), 0.5019),
        ("ct_sanjeevi", |re, a| SanjeeviTorque::default().coefficient(re, a), 0.7325),
    ];
    for (name, fit, quoted) in &fits {
        let k = column(&header, name);
        let check = row(&table, 100.0, 45.0, 1.0)[k];
        assert!((check - quoted).abs() <= 0.5e-4, "{name}: {check} vs SPEC {quoted}");
        for r in &table {
            assert_eq!(r[k], fit(r[0], r[1].to_radians()), "{name} at Re {}, α {}°", r[0], r[1]);
        }
    }
}

/// The last two columns mark the rows outside the fitted Reynolds numbers: Zastawny et al. (2012)
/// fitted `0.1 ≤ Re ≤ 300`, Sanjeevi et al. (2018) `0.1 ≤ Re ≤ 2000` (both ends inside). The
/// marks follow the closures' own Re: with the superficial convention `Re ε_f` is judged, so
/// Re 500 at voidage 0.5 is Zastawny's 250, inside.
#[test]
fn extrapolated_rows_are_marked() {
    let out = closures(&["--re", "0.05,0.1,300,301,2000,2500", "--alpha-deg", "45"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (header, table) = named_table(&String::from_utf8(out.stdout).unwrap());
    let (z, s) = (column(&header, "zastawny_extrapolated"), column(&header, "sanjeevi_extrapolated"));
    let marks: Vec<(f64, f64, f64)> = table.iter().map(|r| (r[0], r[z], r[s])).collect();
    assert_eq!(
        marks,
        [
            (0.05, 1.0, 1.0),
            (0.1, 0.0, 0.0),
            (300.0, 0.0, 0.0),
            (301.0, 1.0, 0.0),
            (2000.0, 1.0, 0.0),
            (2500.0, 1.0, 1.0)
        ]
    );
    let out = closures(&["--re", "500", "--alpha-deg", "45", "--voidage", "0.5", "--reynolds", "Superficial"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (header, table) = named_table(&String::from_utf8(out.stdout).unwrap());
    assert_eq!(table[0][column(&header, "zastawny_extrapolated")], 0.0);
}

/// Write `text` to `dir/name` and return the path as a string.
fn fit_file(dir: &std::path::Path, name: &str, text: &str) -> String {
    let file = dir.join(name);
    std::fs::write(&file, text).unwrap();
    file.to_str().unwrap().to_owned()
}

/// Custom fits whose formula is known by hand. The Zastawny form with b = (3, 1, 0, 0, 1, 0, 0,
/// 1, 0, 0) is `(3/Re + 0) sin(α)^1 cos(α)^1 = (3 / 2Re) sin 2α`; the Sanjeevi torque form with
/// c = (4, 1, 0, 0, 0, 0, 0, 0) is `(4/Re + 0) sin(α)^1 cos(α)^1 = (2/Re) sin 2α`. The code takes
/// `sin α · cos α` and powers of exponent 1 and 0 (exact), so the difference from `sin 2α / 2` is
/// rounding only: tolerance 1e-14 relative. They are 0 at α = 0° and 90°. The columns come last,
/// named `cl_custom` and `ct_custom`, and leave the other columns as they were.
#[test]
fn custom_fit_columns() {
    let dir = tempfile::tempdir().unwrap();
    let lift = fit_file(dir.path(), "lift.ron", "Zastawny((b: [3, 1, 0, 0, 1, 0, 0, 1, 0, 0]))\n");
    let torque = fit_file(
        dir.path(),
        "torque.ron",
        "// C_T = 2 sin(2α) / Re\nSanjeevi((c: [4, 1, 0, 0, 0, 0, 0, 0]))\n",
    );
    let grid = ["--re", "0.5,10,200", "--alpha-deg", "0,15,30,45,60,90"];
    let out = closures(&[&grid[..], &["--lift-fit", &lift, "--torque-fit", &torque]].concat());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (header, table) = named_table(&String::from_utf8(out.stdout).unwrap());
    assert_eq!(
        header.join(","),
        format!("{},cl_custom,ct_custom", spheroflow::output::closure_table::HEADER)
    );
    let (cl, ct) = (column(&header, "cl_custom"), column(&header, "ct_custom"));
    for r in &table {
        let (re, alpha) = (r[0], r[1].to_radians());
        let (want_cl, want_ct) = (1.5 / re * (2.0 * alpha).sin(), 2.0 / re * (2.0 * alpha).sin());
        if r[1] == 0.0 || r[1] == 90.0 {
            assert_eq!((r[cl], r[ct]), (0.0, 0.0));
        } else {
            assert!((r[cl] - want_cl).abs() <= 1e-14 * want_cl, "C_L at {r:?}: want {want_cl}");
            assert!((r[ct] - want_ct).abs() <= 1e-14 * want_ct, "C_T at {r:?}: want {want_ct}");
        }
    }
    let (_, plain) = named_table(&String::from_utf8(closures(&grid).stdout).unwrap());
    for (with_fits, without) in table.iter().zip(&plain) {
        assert_eq!(&with_fits[..13], &without[..]);
    }
}

/// Bad fit files are refused with exit status 1 and no table, never a panic: a syntax error and a
/// list of the wrong length by file, line and column (and field); an empty file says what a fit
/// looks like; a torque fit given as a lift fit names the unexpected field; a non-finite
/// coefficient is named with its position; a missing file is named.
#[test]
fn bad_fit_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let syntax = fit_file(dir.path(), "syntax.ron", "Zastawny((\n    b: [1, 2, 3, x],\n))\n");
    let short = fit_file(dir.path(), "short.ron", "Zastawny((b: [1, 2, 3]))\n");
    let empty = fit_file(dir.path(), "empty.ron", "\n");
    let torque = fit_file(dir.path(), "torque.ron", "Sanjeevi((c: [1, 1, 0, 0, 0, 0, 0, 0]))\n");
    let infinite = fit_file(dir.path(), "infinite.ron", "Sanjeevi((b: [1, inf, 0, 0, 0, 0, 0, 0, 0]))\n");
    let missing = dir.path().join("missing.ron").to_str().unwrap().to_owned();
    let cases: [(&str, &str, Vec<String>); 6] = [
        ("--lift-fit", &syntax, vec![format!("{syntax}:2:18: "), "(in field `b`)".into()]),
        (
            "--lift-fit",
            &short,
            vec![format!("{short}:1:22: "), "a list of 10 coefficients".into()],
        ),
        (
            "--lift-fit",
            &empty,
            vec![format!("{empty}:1:1: the file is empty; a lift fit is `Zastawny((b: [")],
        ),
        ("--lift-fit", &torque, vec![format!("{torque}:1:11: "), "`c`".into()]),
        (
            "--lift-fit",
            &infinite,
            vec![format!("--lift-fit = {infinite}: coefficient b2 = inf must be finite")],
        ),
        ("--torque-fit", &missing, vec![format!("cannot read {missing}")]),
    ];
    for (option, file, expected) in cases {
        let out = closures(&[option, file]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{option} {file}: {stderr}");
        assert!(!stderr.contains("panicked") && out.stdout.is_empty(), "{option} {file}: {stderr}");
        for text in expected {
            assert!(stderr.contains(&text), "{option} {file}: stderr lacks {text:?}:\n{stderr}");
        }
    }
}

/// Colours of the first curves of a figure (the plot's palette: black, also the text's, orange,
/// sky blue).
const CURVE_COLOURS: [[u8; 3]; 3] = [[0, 0, 0], [230, 159, 0], [86, 180, 233]];

/// `--plot DIR` (made if missing) writes cd.png, one PNG per lift and torque column named as the
/// column, custom fits included, and nothing else (no temporary left), and says so on stderr
/// while the table goes to stdout. Each decodes as an 8-bit RGB PNG of the figure size. Each is a
/// picture, not a blank: it has more than 100 distinct colours (white, the curves' three, the
/// grid's and the text's anti-aliased shades: measured 290 to 360) and 3 % to 40 % of its pixels
/// not white (measured 11 % to 16 %: text, grid and curves on white). Each of the three curves
/// (Re = 1, 10, 100) shows at least 1000 pixels of its exact colour (measured at least 2500: a
/// 3-pixel line across the 800-pixel-wide plot, and its legend entry), so a curve clipped away
/// or drawn off the axes fails.
#[test]
fn plot_writes_the_figures() {
    let dir = tempfile::tempdir().unwrap();
    let lift = fit_file(dir.path(), "lift.ron", "Zastawny((b: [3, 1, 0, 0, 1, 0, 0, 1, 0, 0]))");
    let torque = fit_file(dir.path(), "torque.ron", "Sanjeevi((c: [4, 1, 0, 0, 0, 0, 0, 0]))");
    let figures = dir.path().join("figures");
    let out = closures(&[
        "--re",
        "1,10,100",
        "--lift-fit",
        &lift,
        "--torque-fit",
        &torque,
        "--plot",
        figures.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert_eq!(stderr, format!("wrote 7 figures to {}\n", figures.display()));
    assert!(
        String::from_utf8(out.stdout)
            .unwrap()
            .starts_with(spheroflow::output::closure_table::HEADER)
    );
    let mut names: Vec<String> = std::fs::read_dir(&figures)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    let expected = [
        "cd",
        "cl_custom",
        "cl_sanjeevi",
        "cl_zastawny",
        "ct_custom",
        "ct_sanjeevi",
        "ct_zastawny",
    ];
    assert_eq!(names, expected.map(|n| format!("{n}.png")));
    for name in names {
        let (info, rgb) = decode_png(&figures.join(&name));
        assert_eq!(
            (info.width, info.height, info.color_type, info.bit_depth),
            (
                spheroflow::output::plot::WIDTH,
                spheroflow::output::plot::HEIGHT,
                png::ColorType::Rgb,
                png::BitDepth::Eight
            ),
            "{name}"
        );
        let pixels: Vec<[u8; 3]> = rgb.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
        let colours: std::collections::HashSet<[u8; 3]> = pixels.iter().copied().collect();
        let not_white = pixels.iter().filter(|&&p| p != [255; 3]).count() as f64 / pixels.len() as f64;
        assert!(colours.len() > 100, "{name}: {} colours", colours.len());
        assert!((0.03..=0.4).contains(&not_white), "{name}: {not_white} not white");
        for colour in CURVE_COLOURS {
            let count = pixels.iter().filter(|&&p| p == colour).count();
            assert!(count >= 1000, "{name}: {count} pixels of {colour:?}");
        }
    }
}

/// `--plot` at a path that is a file is refused with the path, status 1 and no panic; with
/// `--out` the table and the figures' messages both go to stdout.
#[test]
fn plot_errors_and_messages() {
    let dir = tempfile::tempdir().unwrap();
    let file = fit_file(dir.path(), "a-file", "");
    let out = closures(&["--re", "1", "--plot", &file]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(&format!("cannot write {file}")) && !stderr.contains("panicked"),
        "{stderr}"
    );

    let (csv, figures) = (dir.path().join("table.csv"), dir.path().join("figures"));
    let out = closures(&["--re", "1", "--out", csv.to_str().unwrap(), "--plot", figures.to_str().unwrap()]);
    assert!(
        out.status.success() && out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        String::from_utf8(out.stdout).unwrap(),
        format!("wrote 7 rows to {}\nwrote 5 figures to {}\n", csv.display(), figures.display())
    );
}

//! VTK XML output that ParaView and OVITO open: particles as PolyData (`.vtp`) with per-particle
//! vectors, the gas as ImageData (`.vti`), each with its arrays in the scenario's
//! `output.vtk_format` ([`VtkEncoding`]), and a ParaView collection (`.pvd`) that ties the frames
//! to simulated time.

use crate::output::atomic::write_atomic;
use crate::output::vtk_encoding::{VtkDocument, VtkEncoding};
use crate::run::simulation::ParticleSnapshot;
use glam::DVec3;
use spheroflow_systems::gas_fields::GasFields;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A per-particle vector of a frame, read off the particle's snapshot.
type ParticleVector = fn(&ParticleSnapshot) -> DVec3;

/// The components of `vectors`, tuple after tuple.
fn flat(vectors: impl Iterator<Item = DVec3>) -> Vec<f64> {
    vectors.flat_map(|v| [v.x, v.y, v.z]).collect()
}

/// The particle file: points at the centres, with the axis `u`, velocity, angular velocity, and
/// force and torque split by source (contact, drag, pressure, lift, hydrodynamic torque), plus
/// radius and length for glyphs; its arrays in `encoding`.
pub fn particles_vtp(particles: &[ParticleSnapshot], encoding: VtkEncoding) -> Vec<u8> {
    let n = particles.len();
    let mut doc = VtkDocument::new("PolyData", encoding);
    doc.push("  <PolyData>\n");
    doc.push(&format!(
        "    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n"
    ));
    doc.push("      <Points>\n");
    doc.float_array("position", 3, &flat(particles.iter().map(|p| p.pose.position)));
    doc.push("      </Points>\n      <Verts>\n");
    doc.int_array("connectivity", &(0..n as i64).collect::<Vec<_>>());
    doc.int_array("offsets", &(1..=n as i64).collect::<Vec<_>>());
    doc.push("      </Verts>\n");
    doc.push("      <PointData Vectors=\"axis\" Scalars=\"radius\">\n");
    let vectors: [(&str, ParticleVector); 9] = [
        ("axis", |p| p.pose.axis()),
        ("velocity", |p| p.velocity.linear),
        ("angular_velocity", |p| p.velocity.angular),
        ("force_contact", |p| p.contact.force),
        ("torque_contact", |p| p.contact.torque),
        ("force_drag", |p| p.hydro.drag),
        ("force_pressure", |p| p.hydro.pressure),
        ("force_lift", |p| p.hydro.lift),
        ("torque_hydro", |p| p.hydro.torque),
    ];
    for (name, value) in vectors {
        doc.float_array(name, 3, &flat(particles.iter().map(value)));
    }
    doc.float_array("radius", 1, &particles.iter().map(|p| p.shape.radius).collect::<Vec<_>>());
    doc.float_array("length", 1, &particles.iter().map(|p| p.shape.length()).collect::<Vec<_>>());
    doc.push("      </PointData>\n    </Piece>\n  </PolyData>\n");
    doc.finish()
}

/// The gas grid as VTK image data (`.vti`) with cell data: void fraction, interstitial velocity
/// (cell centre), pressure, the drag exchange coefficient β, and with the k–ε model the
/// turbulent kinetic energy `k`, its dissipation `epsilon` and the eddy viscosity
/// `eddy_viscosity` (μ_t); its arrays in `encoding`.
pub fn gas_vti(gas: &GasFields, encoding: VtkEncoding) -> Vec<u8> {
    let g = &gas.grid;
    let [nx, ny, nz] = g.dims;
    let mut doc = VtkDocument::new("ImageData", encoding);
    doc.push(&format!(
        "  <ImageData WholeExtent=\"0 {nx} 0 {ny} 0 {nz}\" Origin=\"{:e} {:e} {:e}\" Spacing=\"{:e} {:e} {:e}\">\n",
        g.origin.x, g.origin.y, g.origin.z, g.spacing.x, g.spacing.y, g.spacing.z
    ));
    doc.push(&format!("    <Piece Extent=\"0 {nx} 0 {ny} 0 {nz}\">\n"));
    doc.push("      <CellData Scalars=\"void_fraction\" Vectors=\"velocity\">\n");
    doc.float_array("void_fraction", 1, &gas.void_fraction);
    doc.float_array("velocity", 3, &flat((0..g.cell_count()).map(|c| gas.cell_velocity(c))));
    doc.float_array("pressure", 1, &gas.pressure);
    doc.float_array("drag_coefficient_beta", 1, &gas.exchange.beta);
    if let Some(t) = &gas.turbulence {
        doc.float_array("k", 1, &t.k);
        doc.float_array("epsilon", 1, &t.epsilon);
        doc.float_array("eddy_viscosity", 1, &t.eddy_viscosity);
    }
    doc.push("      </CellData>\n    </Piece>\n  </ImageData>\n");
    doc.finish()
}

/// A ParaView collection of time-stamped frames, rewritten atomically after each new frame.
#[derive(Debug)]
pub struct Collection {
    path: PathBuf,
    frames: Vec<(f64, String)>,
}

impl Collection {
    /// A collection file at `path` (frames are named relative to its folder).
    pub fn new(path: PathBuf) -> Self {
        Self { path, frames: Vec::new() }
    }

    /// The collection at `path` of a run that had written `frames` (time, file) when it stopped;
    /// the next [`Self::add`] rewrites the collection file with them and the new frame.
    pub fn resume(path: PathBuf, frames: Vec<(f64, String)>) -> Self {
        Self { path, frames }
    }

    /// The frames so far (time, file).
    pub fn frames(&self) -> &[(f64, String)] {
        &self.frames
    }

    /// Write frame `file` (a name in the collection's folder) for time `time`, then the collection.
    pub fn add(&mut self, time: f64, file: &str, contents: &[u8]) -> std::io::Result<()> {
        let dir = self.path.parent().unwrap_or(Path::new("."));
        write_atomic(&dir.join(file), contents)?;
        self.frames.push((time, file.to_string()));
        let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n");
        for (t, f) in &self.frames {
            let _ = writeln!(s, r#"    <DataSet timestep="{t:e}" part="0" file="{f}"/>"#);
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        write_atomic(&self.path, s.as_bytes())
    }
}

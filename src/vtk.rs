//! VTK XML output that ParaView and OVITO open: particles as PolyData (`.vtp`) with per-particle
//! vectors, and a ParaView collection (`.pvd`) that ties the frames to simulated time.

use crate::atomic::write_atomic;
use crate::simulation::ParticleSnapshot;
use glam::DVec3;
use spheroflow_systems::gas_fields::GasFields;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn vector_array(out: &mut String, name: &str, values: impl Iterator<Item = DVec3>) {
    let _ = writeln!(
        out,
        r#"        <DataArray type="Float64" Name="{name}" NumberOfComponents="3" format="ascii">"#
    );
    for v in values {
        let _ = writeln!(out, "          {:e} {:e} {:e}", v.x, v.y, v.z);
    }
    out.push_str("        </DataArray>\n");
}

fn scalar_array(out: &mut String, name: &str, values: impl Iterator<Item = f64>) {
    let _ = writeln!(out, r#"        <DataArray type="Float64" Name="{name}" format="ascii">"#);
    for v in values {
        let _ = writeln!(out, "          {v:e}");
    }
    out.push_str("        </DataArray>\n");
}

/// The particle file: points at the centres, with the axis `u`, velocity, angular velocity, and
/// force and torque split by source (contact, drag, pressure, lift, hydrodynamic torque), plus
/// radius and length for glyphs.
pub fn particles_vtp(particles: &[ParticleSnapshot]) -> String {
    let n = particles.len();
    let mut s = String::with_capacity(64 + n * 600);
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <PolyData>\n");
    let _ = writeln!(
        s,
        r#"    <Piece NumberOfPoints="{n}" NumberOfVerts="{n}" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="0">"#
    );
    s.push_str("      <Points>\n");
    vector_array(&mut s, "position", particles.iter().map(|p| p.pose.position));
    s.push_str("      </Points>\n      <Verts>\n");
    s.push_str("        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    for k in 0..n {
        let _ = writeln!(s, "          {k}");
    }
    s.push_str("        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    for k in 1..=n {
        let _ = writeln!(s, "          {k}");
    }
    s.push_str("        </DataArray>\n      </Verts>\n");
    s.push_str("      <PointData Vectors=\"axis\" Scalars=\"radius\">\n");
    vector_array(&mut s, "axis", particles.iter().map(|p| p.pose.axis()));
    vector_array(&mut s, "velocity", particles.iter().map(|p| p.velocity.linear));
    vector_array(&mut s, "angular_velocity", particles.iter().map(|p| p.velocity.angular));
    vector_array(&mut s, "force_contact", particles.iter().map(|p| p.contact.force));
    vector_array(&mut s, "torque_contact", particles.iter().map(|p| p.contact.torque));
    vector_array(&mut s, "force_drag", particles.iter().map(|p| p.hydro.drag));
    vector_array(&mut s, "force_pressure", particles.iter().map(|p| p.hydro.pressure));
    vector_array(&mut s, "force_lift", particles.iter().map(|p| p.hydro.lift));
    vector_array(&mut s, "torque_hydro", particles.iter().map(|p| p.hydro.torque));
    scalar_array(&mut s, "radius", particles.iter().map(|p| p.shape.radius));
    scalar_array(&mut s, "length", particles.iter().map(|p| p.shape.length()));
    s.push_str("      </PointData>\n    </Piece>\n  </PolyData>\n</VTKFile>\n");
    s
}

/// The gas grid as VTK image data (`.vti`) with cell data: void fraction, interstitial velocity
/// (cell centre), pressure, the drag exchange coefficient β, and with the k–ε model the
/// turbulent kinetic energy `k`, its dissipation `epsilon` and the eddy viscosity
/// `eddy_viscosity` (μ_t).
pub fn gas_vti(gas: &GasFields) -> String {
    let g = &gas.grid;
    let [nx, ny, nz] = g.dims;
    let mut s = String::with_capacity(200 + g.cell_count() * 120);
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    let _ = writeln!(
        s,
        r#"  <ImageData WholeExtent="0 {nx} 0 {ny} 0 {nz}" Origin="{:e} {:e} {:e}" Spacing="{:e} {:e} {:e}">"#,
        g.origin.x, g.origin.y, g.origin.z, g.spacing.x, g.spacing.y, g.spacing.z
    );
    let _ = writeln!(s, r#"    <Piece Extent="0 {nx} 0 {ny} 0 {nz}">"#);
    s.push_str("      <CellData Scalars=\"void_fraction\" Vectors=\"velocity\">\n");
    scalar_array(&mut s, "void_fraction", gas.void_fraction.iter().copied());
    vector_array(&mut s, "velocity", (0..g.cell_count()).map(|c| gas.cell_velocity(c)));
    scalar_array(&mut s, "pressure", gas.pressure.iter().copied());
    scalar_array(&mut s, "drag_coefficient_beta", gas.exchange.beta.iter().copied());
    if let Some(t) = &gas.turbulence {
        scalar_array(&mut s, "k", t.k.iter().copied());
        scalar_array(&mut s, "epsilon", t.epsilon.iter().copied());
        scalar_array(&mut s, "eddy_viscosity", t.eddy_viscosity.iter().copied());
    }
    s.push_str("      </CellData>\n    </Piece>\n  </ImageData>\n</VTKFile>\n");
    s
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
    pub fn add(&mut self, time: f64, file: &str, contents: &str) -> std::io::Result<()> {
        let dir = self.path.parent().unwrap_or(Path::new("."));
        write_atomic(&dir.join(file), contents.as_bytes())?;
        self.frames.push((time, file.to_string()));
        let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n");
        for (t, f) in &self.frames {
            let _ = writeln!(s, r#"    <DataSet timestep="{t:e}" part="0" file="{f}"/>"#);
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        write_atomic(&self.path, s.as_bytes())
    }
}

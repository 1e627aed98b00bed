//! The sphere for ParaView: one VTK XML unstructured grid (`.vtu`, ASCII) per snapshot and a
//! `.pvd` collection over them (see the module docs of [`crate::output`]).
//!
//! Fields, SI units:
//!
//! | name | on | components | what |
//! | --- | --- | --- | --- |
//! | `displacement` | points | 3 | current minus reference position (m) |
//! | `velocity` | points | 3 | nodal velocity (m/s) |
//! | `cauchy_stress` | cells | 9 | Cauchy stress sigma = tau / J of the element (Pa), row-major xx xy xz yx ... |
//! | `von_mises_stress` | cells | 1 | sqrt(3/2 dev(sigma) : dev(sigma)) (Pa) |
//! | `strain_energy_density` | cells | 1 | stored strain energy per reference volume (J/m^3) |
//!
//! The element values are those of the last evaluation: tau is the element's mean Kirchhoff
//! stress and J the determinant of its mean deformation gradient. A rigid sphere carries
//! zero stress and energy. The mesh is the half model (z >= 0); ParaView's Reflect filter
//! about z shows the whole sphere. Each file also carries its time as the `TimeValue`
//! field, which ParaView reads.
use std::fmt::Write as _;
use std::io::{BufWriter, Write};
use std::path::Path;

use nalgebra::Matrix3;

use crate::fem::{Body, LagrangianBody};

/// Per-element fields of a body: (Cauchy stress row-major, von Mises stress, strain energy
/// density), one entry per element.
pub fn element_fields(body: &Body) -> Vec<([f64; 9], f64, f64)> {
    let ne = body.mesh().element_count();
    match body {
        Body::Rigid(_) => vec![([0.0; 9], 0.0, 0.0); ne],
        Body::Deformable(solid) => (0..ne)
            .map(|e| {
                let t = solid.element_kirchhoff(e);
                // Voigt xx yy zz yz xz xy.
                let tau = Matrix3::new(t[0], t[5], t[4], t[5], t[1], t[3], t[4], t[3], t[2]);
                let f = Matrix3::from_row_slice(&solid.element_deformation_gradient(e));
                let j = f.determinant();
                let sigma = if j > 0.0 { tau / j } else { Matrix3::zeros() };
                let dev = sigma - Matrix3::identity() * (sigma.trace() / 3.0);
                let von_mises = (1.5 * dev.component_mul(&dev).sum()).sqrt();
                let v0 = solid.geometry().volume[e];
                let density = solid.element_stored_energy(e) / v0;
                let mut row = [0.0; 9];
                for r in 0..3 {
                    for c in 0..3 {
                        row[3 * r + c] = sigma[(r, c)];
                    }
                }
                (row, von_mises, density)
            })
            .collect(),
    }
}

fn data_array(out: &mut String, name: &str, components: usize, values: impl Iterator<Item = f64>) {
    let _ = writeln!(
        out,
        r#"        <DataArray type="Float64" Name="{name}" NumberOfComponents="{components}" format="ascii">"#
    );
    let mut line = String::new();
    for (k, v) in values.enumerate() {
        let _ = write!(line, "{v:e} ");
        if (k + 1) % components == 0 {
            out.push_str("          ");
            out.push_str(line.trim_end());
            out.push('\n');
            line.clear();
        }
    }
    out.push_str("        </DataArray>\n");
}

/// The sphere at `time` (s) as VTK XML unstructured-grid text (fields in the module docs).
pub fn sphere_vtu(body: &Body, time: f64) -> String {
    let mesh = body.mesh();
    let pos = body.positions();
    let vel = body.velocities();
    let (nn, ne) = (mesh.node_count(), mesh.element_count());
    let mut s = String::with_capacity(200 * nn + 400 * ne);
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str("<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    s.push_str("  <UnstructuredGrid>\n");
    let _ = writeln!(
        s,
        "    <FieldData>\n      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{time:e}</DataArray>\n    </FieldData>"
    );
    let _ = writeln!(s, "    <Piece NumberOfPoints=\"{nn}\" NumberOfCells=\"{ne}\">");
    s.push_str("      <Points>\n");
    data_array(
        &mut s,
        "Points",
        3,
        (0..nn).flat_map(|a| [pos.x[a], pos.y[a], pos.z[a]]),
    );
    s.push_str("      </Points>\n");
    s.push_str("      <Cells>\n");
    s.push_str("        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    for e in &mesh.elements {
        let _ = writeln!(
            s,
            "          {} {} {} {} {} {} {} {}",
            e[0], e[1], e[2], e[3], e[4], e[5], e[6], e[7]
        );
    }
    s.push_str("        </DataArray>\n");
    s.push_str("        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    for e in 0..ne {
        let _ = writeln!(s, "          {}", 8 * (e + 1));
    }
    s.push_str("        </DataArray>\n");
    // 12: VTK_HEXAHEDRON, whose node order is the mesh's.
    s.push_str("        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    for _ in 0..ne {
        s.push_str("          12\n");
    }
    s.push_str("        </DataArray>\n");
    s.push_str("      </Cells>\n");
    s.push_str("      <PointData Vectors=\"displacement\">\n");
    data_array(
        &mut s,
        "displacement",
        3,
        (0..nn).flat_map(|a| [pos.x[a] - mesh.x[a], pos.y[a] - mesh.y[a], pos.z[a] - mesh.z[a]]),
    );
    data_array(
        &mut s,
        "velocity",
        3,
        (0..nn).flat_map(|a| [vel.x[a], vel.y[a], vel.z[a]]),
    );
    s.push_str("      </PointData>\n");
    let fields = element_fields(body);
    s.push_str("      <CellData Tensors=\"cauchy_stress\" Scalars=\"von_mises_stress\">\n");
    data_array(&mut s, "cauchy_stress", 9, fields.iter().flat_map(|f| f.0));
    data_array(&mut s, "von_mises_stress", 1, fields.iter().map(|f| f.1));
    data_array(&mut s, "strain_energy_density", 1, fields.iter().map(|f| f.2));
    s.push_str("      </CellData>\n");
    s.push_str("    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    s
}

/// Writes [`sphere_vtu`] to `path`.
pub fn write_sphere_vtu(body: &Body, time: f64, path: &Path) -> std::io::Result<()> {
    let mut w = BufWriter::new(std::fs::File::create(path)?);
    w.write_all(sphere_vtu(body, time).as_bytes())?;
    w.flush()
}

/// A ParaView collection (`.pvd`): data files with their times, in time order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Collection {
    /// (time in s, file name relative to the collection's folder).
    pub entries: Vec<(f64, String)>,
}

impl Collection {
    /// Adds a file at `time` (s).
    pub fn push(&mut self, time: f64, file: impl Into<String>) {
        self.entries.push((time, file.into()));
    }

    /// The collection as `.pvd` XML.
    pub fn to_xml(&self) -> String {
        let mut entries = self.entries.clone();
        entries.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut s = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
        );
        for (t, file) in &entries {
            let file = file.replace('&', "&amp;").replace('"', "&quot;").replace('<', "&lt;");
            let _ = writeln!(
                s,
                "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{file}\"/>"
            );
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        s
    }

    /// Writes [`Collection::to_xml`] to `path`.
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        std::fs::write(path, self.to_xml())
    }
}

//! ParaView VTU frames of the current state, and the nodal wear fields they carry.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use super::super::element::von_mises;
use super::super::error::StructureError;
use super::super::solver::Structure;
use super::io;

impl Structure {
    /// Nodal wear depth (summed over contact sides) and sliding distance (largest over contact
    /// sides) [m]; `None` when no contact has a wear law.
    pub fn nodal_wear(&self) -> Option<(Vec<f64>, Vec<f64>)> {
        let mut any = false;
        let n = self.nodes.pos.len();
        let (mut depth, mut dist) = (vec![0.0; n], vec![0.0f64; n]);
        for c in &self.contacts {
            for side in &c.sides {
                let Some(w) = &side.wear else { continue };
                any = true;
                for (i, &sn) in side.slave_nodes.iter().enumerate() {
                    depth[sn as usize] += w.depth_m[i];
                    dist[sn as usize] = dist[sn as usize].max(w.sliding_distance_m[i]);
                }
            }
        }
        any.then_some((depth, dist))
    }

    /// The wear laws' history variables as nodal fields, one per contact and variable: named
    /// `wear_<variable>`, or `wear_<contact>_<variable>` when two contacts declare a variable of
    /// that name. A node on no slave side of the contact has the variable's initial value.
    pub fn nodal_wear_history(&self) -> Vec<(String, Vec<f64>)> {
        let n = self.nodes.pos.len();
        let mut fields = Vec::new();
        for c in &self.contacts {
            for (j, var) in c.wear_history.iter().enumerate() {
                let shared = self
                    .contacts
                    .iter()
                    .filter(|o| o.wear_history.iter().any(|v| v.name == var.name))
                    .count()
                    > 1;
                let name = if shared {
                    format!("wear_{}_{}", c.name, var.name)
                } else {
                    format!("wear_{}", var.name)
                };
                let mut values = vec![var.initial; n];
                for side in &c.sides {
                    let Some(w) = &side.wear else { continue };
                    for (i, &sn) in side.slave_nodes.iter().enumerate() {
                        values[sn as usize] = w.history_value(i, j);
                    }
                }
                fields.push((name, values));
            }
        }
        fields
    }

    /// Writes the current state as a VTU file (ASCII): point data displacement, velocity,
    /// contact_pressure (and wear_depth, sliding_distance and the wear laws' history variables
    /// `wear_<name>` with wear); cell data stress (9-component tensor), von_mises, part_id.
    pub fn write_vtu(&self, path: &Path) -> Result<(), StructureError> {
        let mut s = String::with_capacity(256 * self.topo.conn.len() + 1024);
        let (nn, ne) = (self.nodes.pos.len(), self.topo.conn.len());
        let _ = write!(
            s,
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"{nn}\" NumberOfCells=\"{ne}\">\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n"
        );
        for p in &self.nodes.pos {
            let _ = writeln!(s, "{:e} {:e} {:e}", p[0], p[1], p[2]);
        }
        s.push_str("</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
        for c in &self.topo.conn {
            let _ = writeln!(
                s,
                "{} {} {} {} {} {} {} {}",
                c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
            );
        }
        s.push_str("</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
        for e in 0..ne {
            let _ = writeln!(s, "{}", 8 * (e + 1));
        }
        s.push_str("</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
        for _ in 0..ne {
            s.push_str("12\n");
        }
        s.push_str("</DataArray>\n</Cells>\n<PointData Vectors=\"displacement\">\n");
        s.push_str("<DataArray type=\"Float64\" Name=\"displacement\" NumberOfComponents=\"3\" format=\"ascii\">\n");
        for (p, p0) in self.nodes.pos.iter().zip(&self.topo.pos0) {
            let _ = writeln!(
                s,
                "{:e} {:e} {:e}",
                p[0] - p0[0],
                p[1] - p0[1],
                p[2] - p0[2]
            );
        }
        s.push_str("</DataArray>\n<DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n");
        for v in &self.nodes.vel {
            let _ = writeln!(s, "{:e} {:e} {:e}", v[0], v[1], v[2]);
        }
        s.push_str("</DataArray>\n<DataArray type=\"Float64\" Name=\"contact_pressure\" format=\"ascii\">\n");
        for p in self.nodal_contact_pressure() {
            let _ = writeln!(s, "{p:e}");
        }
        if let Some((depth, dist)) = self.nodal_wear() {
            s.push_str(
                "</DataArray>\n<DataArray type=\"Float64\" Name=\"wear_depth\" format=\"ascii\">\n",
            );
            for d in depth {
                let _ = writeln!(s, "{d:e}");
            }
            s.push_str("</DataArray>\n<DataArray type=\"Float64\" Name=\"sliding_distance\" format=\"ascii\">\n");
            for d in dist {
                let _ = writeln!(s, "{d:e}");
            }
        }
        for (name, values) in self.nodal_wear_history() {
            let _ = write!(
                s,
                "</DataArray>\n<DataArray type=\"Float64\" Name=\"{name}\" format=\"ascii\">\n"
            );
            for v in values {
                let _ = writeln!(s, "{v:e}");
            }
        }
        s.push_str("</DataArray>\n</PointData>\n<CellData Tensors=\"stress\">\n");
        s.push_str("<DataArray type=\"Float64\" Name=\"stress\" NumberOfComponents=\"9\" format=\"ascii\">\n");
        for e in &self.elements.state {
            let t = e.stress;
            let _ = writeln!(
                s,
                "{:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e}",
                t[0], t[3], t[5], t[3], t[1], t[4], t[5], t[4], t[2]
            );
        }
        s.push_str(
            "</DataArray>\n<DataArray type=\"Float64\" Name=\"von_mises\" format=\"ascii\">\n",
        );
        for e in &self.elements.state {
            let _ = writeln!(s, "{:e}", von_mises(&e.stress));
        }
        s.push_str("</DataArray>\n<DataArray type=\"Int32\" Name=\"part_id\" format=\"ascii\">\n");
        for p in &self.topo.elem_part {
            let _ = writeln!(s, "{p}");
        }
        s.push_str("</DataArray>\n</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
        io(
            path,
            crate::results::write_atomically(path, |f| f.write_all(s.as_bytes())),
        )
    }
}

//! ParaView VTU frames of the current state, and the nodal wear fields they carry.
//!
//! A frame is an XML `UnstructuredGrid` whose arrays are written as text (`ascii`), as base64
//! of the little-endian bytes (`binary`, the default: about a third of the text's size and far
//! faster to write and read), or as base64 of zlib-compressed bytes (`compressed`). The layout of
//! the binary forms is VTK's: each array's bytes are preceded by a `UInt64` header, the byte
//! count (binary) or `[blocks, block size, last block size, compressed sizes…]` (compressed);
//! book: structure.md#viewing-results-in-paraview.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use base64::Engine as _;
use serde::{Deserialize, Serialize};

use super::super::element::von_mises;
use super::super::error::StructureError;
use super::super::solver::Structure;
use super::io;

/// How the arrays of a VTU frame are encoded.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum VtuEncoding {
    /// Decimal text: readable, about three times the size of `binary`.
    Ascii,
    /// Base64 of the raw little-endian values (VTK "binary", inline).
    #[default]
    Binary,
    /// Base64 of zlib-compressed values (VTK `vtkZLibDataCompressor`): smallest, slower to write.
    Compressed,
}

/// A field a VTU frame can carry (the points and cells are always written).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum VtuField {
    /// Point data `displacement` (the active vector).
    Displacement,
    /// Point data `velocity` (mid-step).
    Velocity,
    /// Point data `contact_pressure`.
    ContactPressure,
    /// Point data `wear_depth` and `sliding_distance` (with a wear law).
    Wear,
    /// Cell data `stress` (9-component tensor).
    Stress,
    /// Cell data `von_mises`.
    VonMises,
    /// Cell data `part_id`.
    PartId,
}

impl VtuField {
    /// Every field, in the order they are written.
    pub const ALL: [VtuField; 7] = [
        VtuField::Displacement,
        VtuField::Velocity,
        VtuField::ContactPressure,
        VtuField::Wear,
        VtuField::Stress,
        VtuField::VonMises,
        VtuField::PartId,
    ];
}

/// What VTU frames hold and how they are written.
#[derive(Clone, Debug, PartialEq)]
pub struct VtuOptions {
    /// Write frames at all (`false`: no VTU and no PVD).
    pub enabled: bool,
    /// Encoding of the arrays.
    pub encoding: VtuEncoding,
    /// Fields to write.
    pub fields: Vec<VtuField>,
}

impl Default for VtuOptions {
    fn default() -> Self {
        VtuOptions {
            enabled: true,
            encoding: VtuEncoding::default(),
            fields: VtuField::ALL.to_vec(),
        }
    }
}

/// One frame's XML text, built array by array in the chosen encoding.
struct Frame {
    xml: String,
    encoding: VtuEncoding,
    bytes: Vec<u8>,
}

impl Frame {
    fn new(encoding: VtuEncoding, capacity: usize) -> Self {
        Frame {
            xml: String::with_capacity(capacity),
            encoding,
            bytes: Vec::new(),
        }
    }

    fn format(&self) -> &'static str {
        match self.encoding {
            VtuEncoding::Ascii => "ascii",
            VtuEncoding::Binary | VtuEncoding::Compressed => "binary",
        }
    }

    /// Writes one `DataArray` of `T` (`type_name` its VTK type) with `comps` components (as
    /// text, `per_line` values a line).
    fn array<T: Value>(
        &mut self,
        type_name: &str,
        name: Option<&str>,
        (comps, per_line): (usize, usize),
        values: impl Iterator<Item = T>,
    ) {
        let _ = write!(self.xml, "<DataArray type=\"{type_name}\"");
        if let Some(n) = name {
            let _ = write!(self.xml, " Name=\"{n}\"");
        }
        if comps > 1 {
            let _ = write!(self.xml, " NumberOfComponents=\"{comps}\"");
        }
        let _ = writeln!(self.xml, " format=\"{}\">", self.format());
        match self.encoding {
            VtuEncoding::Ascii => {
                for (i, v) in values.enumerate() {
                    if i > 0 {
                        self.xml.push(if i % per_line == 0 { '\n' } else { ' ' });
                    }
                    v.write_text(&mut self.xml);
                }
                self.xml.push('\n');
            }
            VtuEncoding::Binary => {
                self.bytes.clear();
                self.bytes.extend_from_slice(&[0; 8]);
                for v in values {
                    v.write_le(&mut self.bytes);
                }
                let n = (self.bytes.len() - 8) as u64;
                self.bytes[..8].copy_from_slice(&n.to_le_bytes());
                base64::engine::general_purpose::STANDARD.encode_string(&self.bytes, &mut self.xml);
                self.xml.push('\n');
            }
            VtuEncoding::Compressed => {
                self.bytes.clear();
                for v in values {
                    v.write_le(&mut self.bytes);
                }
                // One block: header [1, n, n, compressed size], then the compressed bytes, each
                // base64-encoded on its own (VTK's layout for compressed inline data).
                let mut z = flate2::write::ZlibEncoder::new(
                    Vec::with_capacity(self.bytes.len() / 2),
                    flate2::Compression::fast(),
                );
                let _ = z.write_all(&self.bytes);
                let compressed = z.finish().unwrap_or_default();
                let n = self.bytes.len() as u64;
                let mut header = Vec::with_capacity(32);
                for h in [1, n, n, compressed.len() as u64] {
                    header.extend_from_slice(&h.to_le_bytes());
                }
                let b64 = &base64::engine::general_purpose::STANDARD;
                b64.encode_string(&header, &mut self.xml);
                b64.encode_string(&compressed, &mut self.xml);
                self.xml.push('\n');
            }
        }
        self.xml.push_str("</DataArray>\n");
    }
}

/// A value of a VTU array: as text and as little-endian bytes.
trait Value: Copy {
    fn write_text(self, s: &mut String);
    fn write_le(self, b: &mut Vec<u8>);
}

impl Value for f64 {
    fn write_text(self, s: &mut String) {
        let _ = write!(s, "{self:e}");
    }
    fn write_le(self, b: &mut Vec<u8>) {
        b.extend_from_slice(&self.to_le_bytes());
    }
}

impl Value for i32 {
    fn write_text(self, s: &mut String) {
        let _ = write!(s, "{self}");
    }
    fn write_le(self, b: &mut Vec<u8>) {
        b.extend_from_slice(&self.to_le_bytes());
    }
}

impl Value for u8 {
    fn write_text(self, s: &mut String) {
        let _ = write!(s, "{self}");
    }
    fn write_le(self, b: &mut Vec<u8>) {
        b.push(self);
    }
}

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

    /// Writes the current state as a VTU file with every field, binary-encoded
    /// ([`Structure::write_vtu_with`] with the default [`VtuOptions`]).
    pub fn write_vtu(&self, path: &Path) -> Result<(), StructureError> {
        self.write_vtu_with(path, &VtuOptions::default())
    }

    /// Writes the current state as a VTU file with the fields and encoding of `options`.
    ///
    /// The points are the **reference (initial) coordinates** and the point array
    /// `displacement` (the active vector) carries the motion, the convention of FE results in
    /// ParaView: "Warp By Vector" on `displacement` at scale 1 shows the deformed shape, a larger
    /// scale magnifies it (book: structure.md#viewing-results-in-paraview). Point data:
    /// displacement, velocity (mid-step, t − Δt/2), contact_pressure (and wear_depth,
    /// sliding_distance and the wear laws' history variables `wear_<name>` with wear); cell data, at the frame's time
    /// ([`Structure::current_element_states`]): stress (9-component tensor), von_mises,
    /// part_id.
    pub fn write_vtu_with(&self, path: &Path, options: &VtuOptions) -> Result<(), StructureError> {
        let (nn, ne) = (self.nodes.pos.len(), self.topo.conn.len());
        let per_cell = match options.encoding {
            VtuEncoding::Ascii => 256,
            _ => 120,
        };
        let mut f = Frame::new(options.encoding, per_cell * ne + 1024);
        let has = |x: VtuField| options.fields.contains(&x);
        let compressor = if options.encoding == VtuEncoding::Compressed {
            " compressor=\"vtkZLibDataCompressor\""
        } else {
            ""
        };
        let _ = write!(
            f.xml,
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\"{compressor}>\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"{nn}\" NumberOfCells=\"{ne}\">\n<Points>\n"
        );
        f.array(
            "Float64",
            None,
            (3, 3),
            self.topo.pos0.iter().flatten().copied(),
        );
        f.xml.push_str("</Points>\n<Cells>\n");
        let conn = &self.topo.conn;
        // Int32 indices: half the bytes of Int64 (node counts above 2³¹ are far beyond a frame).
        f.array(
            "Int32",
            Some("connectivity"),
            (1, 8),
            conn.iter().flatten().map(|&n| n as i32),
        );
        f.array(
            "Int32",
            Some("offsets"),
            (1, 1),
            (1..=ne).map(|e| 8 * e as i32),
        );
        f.array("UInt8", Some("types"), (1, 1), (0..ne).map(|_| 12u8));
        f.xml.push_str("</Cells>\n");
        if has(VtuField::Displacement) {
            f.xml.push_str("<PointData Vectors=\"displacement\">\n");
        } else {
            f.xml.push_str("<PointData>\n");
        }
        if has(VtuField::Displacement) {
            let u = self
                .nodes
                .pos
                .iter()
                .zip(&self.topo.pos0)
                .flat_map(|(p, p0)| [p[0] - p0[0], p[1] - p0[1], p[2] - p0[2]]);
            f.array("Float64", Some("displacement"), (3, 3), u);
        }
        if has(VtuField::Velocity) {
            let v = self.nodes.vel.iter().flatten().copied();
            f.array("Float64", Some("velocity"), (3, 3), v);
        }
        if has(VtuField::ContactPressure) {
            let p = self.nodal_contact_pressure();
            f.array("Float64", Some("contact_pressure"), (1, 1), p.into_iter());
        }
        if has(VtuField::Wear) {
            if let Some((depth, dist)) = self.nodal_wear() {
                f.array("Float64", Some("wear_depth"), (1, 1), depth.into_iter());
                f.array(
                    "Float64",
                    Some("sliding_distance"),
                    (1, 1),
                    dist.into_iter(),
                );
            }
            for (name, values) in self.nodal_wear_history() {
                f.array("Float64", Some(&name), (1, 1), values.into_iter());
            }
        }
        f.xml.push_str("</PointData>\n");
        if has(VtuField::Stress) {
            f.xml.push_str("<CellData Tensors=\"stress\">\n");
        } else {
            f.xml.push_str("<CellData>\n");
        }
        if has(VtuField::Stress) || has(VtuField::VonMises) {
            let states = self.current_element_states();
            if has(VtuField::Stress) {
                let t = states.iter().flat_map(|e| {
                    let t = e.stress;
                    [t[0], t[3], t[5], t[3], t[1], t[4], t[5], t[4], t[2]]
                });
                f.array("Float64", Some("stress"), (9, 9), t);
            }
            if has(VtuField::VonMises) {
                let vm = states.iter().map(|e| von_mises(&e.stress));
                f.array("Float64", Some("von_mises"), (1, 1), vm);
            }
        }
        if has(VtuField::PartId) {
            let ids = self.topo.elem_part.iter().map(|&p| p as i32);
            f.array("Int32", Some("part_id"), (1, 1), ids);
        }
        f.xml
            .push_str("</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
        io(
            path,
            crate::results::write_atomically(path, |w| w.write_all(f.xml.as_bytes())),
        )
    }
}

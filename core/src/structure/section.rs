//! Cross-sections: the elements cut by a plane and their mean normal stress (for the impact
//! energy of a stress wave, Andersson (2022) Eq. 19; book: theory/hammer-analysis.md#impact-energy).

use super::element::hex_volume;
use super::error::StructureError;
use super::mesh::{dot, norm, scale};
use super::solver::Structure;

impl Structure {
    /// Section's mean normal (axial) stress: volume-weighted mean of `σ_ij n_i n_j` over the
    /// selected elements [Pa] (tension positive). Andersson (2022) Eq. 19 integrates its square.
    pub fn section_mean_normal_stress_pa(&self, section: &SectionSelection) -> f64 {
        let n = section.normal;
        let mut num = 0.0;
        let mut den = 0.0;
        for (&e, &w) in section.elements.iter().zip(&section.weights) {
            let s = &self.current_element_state(e as usize).stress;
            let sn = s[0] * n[0] * n[0]
                + s[1] * n[1] * n[1]
                + s[2] * n[2] * n[2]
                + 2.0 * (s[3] * n[0] * n[1] + s[4] * n[1] * n[2] + s[5] * n[2] * n[0]);
            num += w * sn;
            den += w;
        }
        if den > 0.0 {
            num / den
        } else {
            0.0
        }
    }

    /// Selects the elements of `part` cut by the plane through `point` with `normal` (in the
    /// initial configuration), weighted by their initial volume.
    pub fn select_section(
        &self,
        part: &str,
        point: [f64; 3],
        normal: [f64; 3],
    ) -> Result<SectionSelection, StructureError> {
        let pi = self.part_index(part)?;
        let l = norm(normal);
        if !(l > 0.0) {
            return Err(StructureError::invalid(
                format!("section in part '{part}'"),
                "normal must be non-zero",
            ));
        }
        let n = scale(normal, 1.0 / l);
        let mut elements = Vec::new();
        let mut weights = Vec::new();
        for e in self.topo.parts[pi].elements.clone() {
            let d: Vec<f64> = self.topo.conn[e]
                .iter()
                .map(|&k| {
                    dot(
                        n,
                        [
                            self.topo.pos0[k as usize][0] - point[0],
                            self.topo.pos0[k as usize][1] - point[1],
                            self.topo.pos0[k as usize][2] - point[2],
                        ],
                    )
                })
                .collect();
            let (mn, mx) = d
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                });
            if mn < 0.0 && mx >= 0.0 {
                let p = self.topo.conn[e].map(|k| self.topo.pos0[k as usize]);
                elements.push(e as u32);
                weights.push(hex_volume(
                    &p.map(|q| q[0]),
                    &p.map(|q| q[1]),
                    &p.map(|q| q[2]),
                ));
            }
        }
        if elements.is_empty() {
            return Err(StructureError::invalid(
                format!("section in part '{part}'"),
                format!("the plane through {point:?} cuts no element"),
            ));
        }
        Ok(SectionSelection {
            elements,
            weights,
            normal: n,
        })
    }
}

/// Elements of a cross-section, for [`Structure::section_mean_normal_stress_pa`].
#[derive(Clone, Debug)]
pub struct SectionSelection {
    /// Element indices.
    pub elements: Vec<u32>,
    /// Initial volumes (weights) [m³].
    pub weights: Vec<f64>,
    /// Unit normal of the section plane.
    pub normal: [f64; 3],
}

#[cfg(test)]
mod tests {
    use crate::structure::{
        mesher, IntegrationParameters, Material, PartOptions, StructureBuilder,
    };

    /// A bar of four 1 mm layers along z; the axial centroids of the elements a plane selects.
    fn layers_taken(point_z: f64, normal_z: f64) -> Vec<f64> {
        let mut b = StructureBuilder::new(IntegrationParameters::default());
        b.add_material(Material::new("steel", 2.1e11, 0.3, 7850.0))
            .unwrap();
        let mesh = mesher::block([0.002, 0.002, 0.004], [2, 2, 4]).unwrap();
        b.add_part("bar", "steel", mesh, PartOptions::default())
            .unwrap();
        let s = b.build().unwrap();
        let sel = s
            .select_section("bar", [0.0, 0.0, point_z], [0.0, 0.0, normal_z])
            .unwrap();
        let mut z: Vec<f64> = sel
            .elements
            .iter()
            .map(|&e| (s.topo.initial_centroid(e as usize)[2] * 1e4).round() / 1e4)
            .collect();
        z.sort_by(f64::total_cmp);
        z.dedup();
        z
    }

    /// book: structure.md#sections-on-a-node-plane — on a node plane the layer behind the plane
    /// (the −normal side) is taken; flipping the normal takes the other; inside a layer, that layer.
    #[test]
    fn a_section_on_a_node_plane_takes_the_layer_behind_it() {
        assert_eq!(layers_taken(0.002, 1.0), vec![0.0015]);
        assert_eq!(layers_taken(0.002, -1.0), vec![0.0025]);
        assert_eq!(layers_taken(0.0025, 1.0), vec![0.0025]);
        assert_eq!(layers_taken(0.0025, -1.0), vec![0.0025]);
    }
}

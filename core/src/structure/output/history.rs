//! History channels: resolved once to nodes, parts and sections, then one CSV row per call.

use std::fmt::Write as _;

use super::super::element::von_mises;
use super::super::error::StructureError;
use super::super::section::SectionSelection;
use super::super::solver::Structure;
use super::HistorySpec;

/// A resolved history channel.
pub(crate) enum Channel {
    Node(usize),
    Part(usize),
    Section(SectionSelection),
    Element(usize),
    Reaction(Vec<u32>, [f64; 3]),
    Contact(usize),
    Clearance(usize),
    /// The segments of a radiating surface and the air's `ρc`.
    Radiation(Vec<[u32; 4]>, f64),
}

/// Appends the columns `<name>.<q>` for each `q` to the CSV header.
fn columns(header: &mut String, name: &str, qs: &[&str]) {
    for q in qs {
        let _ = write!(header, ",{name}.{q}");
    }
}

impl Structure {
    pub(crate) fn resolve_history(
        &self,
        specs: &[HistorySpec],
    ) -> Result<(Vec<Channel>, String), StructureError> {
        let mut ch = Vec::new();
        let mut header = String::from("time_s");
        for h in specs {
            match h {
                HistorySpec::Node {
                    name,
                    part,
                    point_m,
                } => {
                    let p = self.part_index(part)?;
                    let node = self.topo.parts[p]
                        .nodes
                        .clone()
                        .min_by(|&a, &b| {
                            let d = |i: usize| {
                                (0..3)
                                    .map(|k| (self.topo.pos0[i][k] - point_m[k]).powi(2))
                                    .sum::<f64>()
                            };
                            d(a).total_cmp(&d(b))
                        })
                        .unwrap_or(0);
                    columns(
                        &mut header,
                        name,
                        &["ux_m", "uy_m", "uz_m", "vx_m_s", "vy_m_s", "vz_m_s"],
                    );
                    ch.push(Channel::Node(node));
                }
                HistorySpec::Part { name, part } => {
                    let p = self.part_index(part)?;
                    columns(
                        &mut header,
                        name,
                        &[
                            "kinetic_j",
                            "x_m",
                            "y_m",
                            "z_m",
                            "vx_m_s",
                            "vy_m_s",
                            "vz_m_s",
                        ],
                    );
                    ch.push(Channel::Part(p));
                }
                HistorySpec::Element {
                    name,
                    part,
                    point_m,
                } => {
                    let p = self.part_index(part)?;
                    let d = |e: usize| {
                        let c = self.topo.initial_centroid(e);
                        (0..3).map(|k| (c[k] - point_m[k]).powi(2)).sum::<f64>()
                    };
                    let e = self.topo.parts[p]
                        .elements
                        .clone()
                        .min_by(|&a, &b| d(a).total_cmp(&d(b)))
                        .ok_or_else(|| {
                            StructureError::invalid(
                                format!("history '{name}'"),
                                "the part has no elements",
                            )
                        })?;
                    columns(
                        &mut header,
                        name,
                        &[
                            "sxx_pa",
                            "syy_pa",
                            "szz_pa",
                            "sxy_pa",
                            "syz_pa",
                            "szx_pa",
                            "von_mises_pa",
                        ],
                    );
                    ch.push(Channel::Element(e));
                }
                HistorySpec::Reaction {
                    name,
                    node_set,
                    point_m,
                } => {
                    let nodes = self.topo.node_set(node_set)?.clone();
                    columns(
                        &mut header,
                        name,
                        &["fx_n", "fy_n", "fz_n", "mx_n_m", "my_n_m", "mz_n_m"],
                    );
                    ch.push(Channel::Reaction(nodes, *point_m));
                }
                HistorySpec::Contact { name, contact } => {
                    let c = self.contact_index(contact)?;
                    columns(
                        &mut header,
                        name,
                        &["fx_n", "fy_n", "fz_n", "normal_n", "friction_n"],
                    );
                    ch.push(Channel::Contact(c));
                }
                HistorySpec::Clearance { name, contact } => {
                    let c = self.contact_index(contact)?;
                    columns(
                        &mut header,
                        name,
                        &["min_gap_m", "max_pressure_pa", "contact_area_m2"],
                    );
                    ch.push(Channel::Clearance(c));
                }
                HistorySpec::Section {
                    name,
                    part,
                    point_m,
                    normal,
                } => {
                    let sel = self.select_section(part, *point_m, *normal)?;
                    let _ = write!(header, ",{name}.sigma_n_pa");
                    ch.push(Channel::Section(sel));
                }
                HistorySpec::Radiation {
                    name,
                    surface,
                    air_density_kg_m3: rho,
                    sound_speed_m_s: c,
                    ..
                } => {
                    for (key, v) in [("air_density_kg_m3", rho), ("sound_speed_m_s", c)] {
                        if !(v.is_finite() && *v > 0.0) {
                            return Err(StructureError::invalid(
                                format!("history '{name}': {key}"),
                                format!("{v} must be a positive number"),
                            ));
                        }
                    }
                    let segments = self.segment_set(surface)?.to_vec();
                    if segments.is_empty() {
                        return Err(StructureError::invalid(
                            format!("history '{name}'"),
                            format!("the surface '{surface}' has no segments"),
                        ));
                    }
                    columns(&mut header, name, &["erp_w", "erp_level_db"]);
                    ch.push(Channel::Radiation(segments, rho * c));
                }
            }
        }
        header.push('\n');
        Ok((ch, header))
    }

    pub(crate) fn history_row(&self, ch: &[Channel], out: &mut String) {
        out.clear();
        let _ = write!(out, "{:e}", self.clock.time);
        for c in ch {
            match c {
                Channel::Node(n) => {
                    let (p, p0, v) = (self.nodes.pos[*n], self.topo.pos0[*n], self.nodes.vel[*n]);
                    let _ = write!(
                        out,
                        ",{:e},{:e},{:e},{:e},{:e},{:e}",
                        p[0] - p0[0],
                        p[1] - p0[1],
                        p[2] - p0[2],
                        v[0],
                        v[1],
                        v[2]
                    );
                }
                Channel::Part(p) => {
                    let r = self.topo.parts[*p].nodes.clone();
                    let (mut m, mut x, mut v) = (0.0, [0.0; 3], [0.0; 3]);
                    for i in r {
                        m += self.nodes.mass[i];
                        for k in 0..3 {
                            x[k] += self.nodes.mass[i] * self.nodes.pos[i][k];
                            v[k] += self.nodes.mass[i] * self.nodes.vel[i][k];
                        }
                    }
                    let ke = self.ke_part_value(*p);
                    let _ = write!(
                        out,
                        ",{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
                        ke,
                        x[0] / m,
                        x[1] / m,
                        x[2] / m,
                        v[0] / m,
                        v[1] / m,
                        v[2] / m
                    );
                }
                Channel::Section(s) => {
                    let _ = write!(out, ",{:e}", self.section_mean_normal_stress_pa(s));
                }
                Channel::Element(e) => {
                    let st = self.current_element_state(*e).stress;
                    for v in st {
                        let _ = write!(out, ",{v:e}");
                    }
                    let _ = write!(out, ",{:e}", von_mises(&st));
                }
                Channel::Reaction(nodes, point) => {
                    let (f, m) = self.reaction_on(nodes, *point);
                    for v in f.iter().chain(&m) {
                        let _ = write!(out, ",{v:e}");
                    }
                }
                Channel::Radiation(segments, rho_c) => {
                    let erp = self.equivalent_radiated_power_w(segments, *rho_c);
                    let level = super::super::radiation::power_level_db(erp);
                    let _ = write!(out, ",{erp:e},{level:e}");
                }
                Channel::Contact(c) => {
                    let (f, normal, friction) = self.contact_force(*c);
                    let _ = write!(
                        out,
                        ",{:e},{:e},{:e},{normal:e},{friction:e}",
                        f[0], f[1], f[2]
                    );
                }
                Channel::Clearance(c) => {
                    let (gap, pressure, area) = self.contact_clearance(*c);
                    let _ = write!(out, ",{gap:e},{pressure:e},{area:e}");
                }
            }
        }
        out.push('\n');
    }
}

impl Structure {
    fn contact_index(&self, contact: &str) -> Result<usize, StructureError> {
        self.contacts
            .iter()
            .position(|c| c.name == contact)
            .ok_or_else(|| {
                StructureError::unknown(
                    "contact",
                    contact,
                    self.contacts.iter().map(|c| c.name.as_str()),
                )
            })
    }

    /// Contact `c`'s smallest signed gap over its slave points [m] (`INFINITY` when no point
    /// faces a segment), largest contact pressure [Pa] and area in contact [m²], over all its
    /// sides, from the last step. A segment-integrated side counts its Gauss points.
    pub fn contact_clearance(&self, c: usize) -> (f64, f64, f64) {
        let (mut gap, mut pressure, mut area) = (f64::INFINITY, 0.0f64, 0.0);
        for side in &self.contacts[c].sides {
            let (gaps, pressures, areas): (&[f64], &[f64], &[f64]) = match &side.gauss {
                Some(g) => (&g.gap_m, &g.pressure_pa, &g.area_m2),
                None => (&side.gap_m, &side.pressure_pa, &side.slave_area_m2),
            };
            for ((g, p), a) in gaps.iter().zip(pressures).zip(areas) {
                gap = gap.min(*g);
                pressure = pressure.max(*p);
                if *p > 0.0 {
                    area += a;
                }
            }
        }
        (gap, pressure, area)
    }

    /// Reaction force on `nodes` over the last step (the constraints' `m (v_held − v_free)/Δt`
    /// on fixed and prescribed dofs) [N], and its moment about `point` at the current
    /// positions [N·m].
    pub fn reaction_on(&self, nodes: &[u32], point: [f64; 3]) -> ([f64; 3], [f64; 3]) {
        let (mut f, mut m) = ([0.0; 3], [0.0; 3]);
        for &n in nodes {
            let r = self.nodes.reaction[n as usize];
            let x = self.nodes.pos[n as usize];
            let d = [x[0] - point[0], x[1] - point[1], x[2] - point[2]];
            for k in 0..3 {
                f[k] += r[k];
            }
            m[0] += d[1] * r[2] - d[2] * r[1];
            m[1] += d[2] * r[0] - d[0] * r[2];
            m[2] += d[0] * r[1] - d[1] * r[0];
        }
        (f, m)
    }

    /// Contact `c`'s force on its `surface_a` over the last step [N], its normal part `Σ p·A`
    /// [N] and its friction part `√(|F|² − N²)` [N] (exact where the surface is flat).
    pub fn contact_force(&self, c: usize) -> ([f64; 3], f64, f64) {
        let contact = &self.contacts[c];
        let mut f = [0.0; 3];
        let mut normal = 0.0;
        for (i, side) in contact.sides.iter().enumerate() {
            // Side 0 has surface_a as slave; side 1 (two-way) has it as master: the opposite.
            let sign = if i == 0 { 1.0 } else { -1.0 };
            for k in 0..3 {
                f[k] += sign * side.resultant_force_n[k];
            }
            normal += side
                .pressure_pa
                .iter()
                .zip(&side.slave_area_m2)
                .map(|(p, a)| p * a)
                .sum::<f64>();
        }
        let f2 = f[0] * f[0] + f[1] * f[1] + f[2] * f[2];
        (f, normal, (f2 - normal * normal).max(0.0).sqrt())
    }
}

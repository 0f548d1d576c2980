//! History channels: resolved once to nodes, parts and sections, then one CSV row per call.

use std::fmt::Write as _;

use super::super::error::StructureError;
use super::super::section::SectionSelection;
use super::super::solver::Structure;
use super::HistorySpec;

/// A resolved history channel.
pub(crate) enum Channel {
    Node(usize),
    Part(usize),
    Section(SectionSelection),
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
                    for q in ["ux_m", "uy_m", "uz_m", "vx_m_s", "vy_m_s", "vz_m_s"] {
                        let _ = write!(header, ",{name}.{q}");
                    }
                    ch.push(Channel::Node(node));
                }
                HistorySpec::Part { name, part } => {
                    let p = self.part_index(part)?;
                    for q in [
                        "kinetic_j",
                        "x_m",
                        "y_m",
                        "z_m",
                        "vx_m_s",
                        "vy_m_s",
                        "vz_m_s",
                    ] {
                        let _ = write!(header, ",{name}.{q}");
                    }
                    ch.push(Channel::Part(p));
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
            }
        }
        out.push('\n');
    }
}

//! Plausibility limits of node values: the run-time divergence check (book:
//! model-files.md#stability-checks).
//!
//! An unstable TLM network does not always reach NaN: a positive-feedback loop grows
//! exponentially for a long time, a closed volume fed by a huge flow climbs to 1e28 Pa. A node
//! value beyond a limit no percussion unit reaches (10 GPa, 10 km/s, …) stops the run as
//! diverged, naming the node's components, the quantity and the time. The same pass finds
//! non-finite values, so the check costs what the NaN check cost before.

use serde::Deserialize;

use super::nodes::NodeStore;

/// The largest magnitude a node value may reach before the run counts as diverged, in SI
/// units. `[simulation.limits]` of a model file overrides any of them.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NodeLimits {
    /// Pressure |p| [Pa] (default 1e10 Pa = 10 GPa, a hundred times what hydraulic parts bear).
    pub pressure_pa: f64,
    /// Volume flow |q| [m³/s] (default 1e2 m³/s: 6 million l/min).
    pub flow_m3_s: f64,
    /// Force |F| [N] (default 1e12 N).
    pub force_n: f64,
    /// Velocity |v| [m/s] (default 1e4 m/s: 10 km/s).
    pub velocity_m_s: f64,
    /// Position |x| [m] (default 1e3 m: a kilometre of travel).
    pub position_m: f64,
    /// Signal value (any unit; default 1e15).
    pub signal: f64,
}

impl Default for NodeLimits {
    fn default() -> Self {
        NodeLimits {
            pressure_pa: 1e10,
            flow_m3_s: 1e2,
            force_n: 1e12,
            velocity_m_s: 1e4,
            position_m: 1e3,
            signal: 1e15,
        }
    }
}

impl NodeLimits {
    /// The limits by their model-file names, for validation and messages.
    pub fn named(&self) -> [(&'static str, f64); 6] {
        [
            ("pressure_pa", self.pressure_pa),
            ("flow_m3_s", self.flow_m3_s),
            ("force_n", self.force_n),
            ("velocity_m_s", self.velocity_m_s),
            ("position_m", self.position_m),
            ("signal", self.signal),
        ]
    }

    /// The first limit that is not a positive number, by name.
    pub fn invalid(&self) -> Option<&'static str> {
        self.named()
            .into_iter()
            .find(|(_, v)| v.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater))
            .map(|(name, _)| name)
    }
}

/// What a failed stability check does (`[simulation] step_check`, `divergence_check`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CheckLevel {
    /// Refuse the model (step check) or stop the run (divergence check): the default.
    #[default]
    Error,
    /// Warn and go on (for experts who know why their model looks this way).
    Warning,
}

/// A node value beyond its limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Beyond {
    /// `hydraulic`, `mechanical` or `signal`.
    pub domain: super::Domain,
    /// Node index in its domain.
    pub node: usize,
    /// The quantity: `p`, `q`, `f`, `v`, `x` or `value`.
    pub quantity: &'static str,
    /// Its SI unit (`Pa`, `m³/s`, `N`, `m/s`, `m`; none for a signal).
    pub unit: &'static str,
    /// Its value.
    pub value: f64,
    /// The limit it passed.
    pub limit: f64,
}

impl NodeStore {
    /// True when every node value is finite and within `limits`: one pass that sums the values
    /// (a sum is finite only if every term is) and keeps the largest magnitude of each
    /// quantity, as cheap per node as the finiteness check alone.
    #[inline]
    pub fn within(&self, limits: &NodeLimits) -> bool {
        // `if b > a { b } else { a }` is one `maxsd`; NaN is the sums' to find.
        #[inline(always)]
        fn max(a: f64, b: f64) -> f64 {
            if b > a {
                b
            } else {
                a
            }
        }
        // A hydraulic node is four f64 (p, q, c, Zc): one vector each, summed and its
        // magnitudes kept lane by lane (wide's `max` keeps the other lane where one is NaN, as
        // `max` above does).
        let (mut sum4, mut big4) = (wide::f64x4::ZERO, wide::f64x4::ZERO);
        for n in &self.hydraulic {
            let v = wide::f64x4::new([n.p, n.q, n.c, n.zc]);
            sum4 += v;
            big4 = big4.max(v.abs());
        }
        let mut sum = sum4.to_array();
        let [p, q, _, _] = big4.to_array();
        let (mut f, mut v, mut x) = (0.0_f64, 0.0_f64, 0.0_f64);
        for n in &self.mechanical {
            sum[0] += n.f + n.x;
            sum[1] += n.v;
            sum[2] += n.c;
            sum[3] += n.zc;
            f = max(f, n.f.abs());
            v = max(v, n.v.abs());
            x = max(x, n.x.abs());
        }
        let mut signal = 0.0_f64;
        for (k, s) in self.signal.iter().enumerate() {
            sum[k % 4] += s;
            signal = max(signal, s.abs());
        }
        // A finite sum that overflowed is rechecked value by value.
        let finite =
            (sum[0] + sum[1] + sum[2] + sum[3]).is_finite() || self.first_non_finite().is_none();
        finite
            && p <= limits.pressure_pa
            && q <= limits.flow_m3_s
            && f <= limits.force_n
            && v <= limits.velocity_m_s
            && x <= limits.position_m
            && signal <= limits.signal
    }

    /// The first finite node value beyond its limit (hydraulic, then mechanical, then signal
    /// nodes), if any.
    pub fn first_beyond(&self, limits: &NodeLimits) -> Option<Beyond> {
        use super::Domain;
        let beyond = |domain, node, (quantity, unit), value: f64, limit| {
            (value.is_finite() && value.abs() > limit).then_some(Beyond {
                domain,
                node,
                quantity,
                unit,
                value,
                limit,
            })
        };
        for (i, n) in self.hydraulic.iter().enumerate() {
            let found = beyond(Domain::Hydraulic, i, ("p", "Pa"), n.p, limits.pressure_pa)
                .or_else(|| beyond(Domain::Hydraulic, i, ("q", "m³/s"), n.q, limits.flow_m3_s));
            if found.is_some() {
                return found;
            }
        }
        for (i, n) in self.mechanical.iter().enumerate() {
            let found = beyond(Domain::Mechanical, i, ("f", "N"), n.f, limits.force_n)
                .or_else(|| {
                    beyond(
                        Domain::Mechanical,
                        i,
                        ("v", "m/s"),
                        n.v,
                        limits.velocity_m_s,
                    )
                })
                .or_else(|| beyond(Domain::Mechanical, i, ("x", "m"), n.x, limits.position_m));
            if found.is_some() {
                return found;
            }
        }
        self.signal
            .iter()
            .enumerate()
            .find_map(|(i, &s)| beyond(Domain::Signal, i, ("value", ""), s, limits.signal))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::nodes::{HydraulicNode, MechanicalNode};

    #[test]
    fn within_finds_values_beyond_their_limit_and_non_finite_ones() {
        let limits = NodeLimits::default();
        let mut store = NodeStore::default();
        store.hydraulic.push(HydraulicNode {
            p: 2e7,
            q: 1e-3,
            c: 2e7,
            zc: 1e9,
        });
        store.mechanical.push(MechanicalNode {
            f: 1e5,
            v: 10.0,
            x: 0.1,
            c: 1e5,
            zc: 1e4,
            me: 10.0,
        });
        store.signal.push(3.0);
        assert!(store.within(&limits));
        assert_eq!(store.first_beyond(&limits), None);

        store.mechanical[0].x = 5.7e29;
        assert!(!store.within(&limits));
        let b = store.first_beyond(&limits).unwrap();
        assert_eq!((b.quantity, b.value, b.limit), ("x", 5.7e29, 1e3));
        store.mechanical[0].x = 0.1;

        store.hydraulic[0].p = 1e28;
        assert!(!store.within(&limits));
        assert_eq!(store.first_beyond(&limits).unwrap().quantity, "p");
        store.hydraulic[0].p = 2e7;
        // A second hydraulic node, its flow beyond the limit, then NaN.
        store.hydraulic.push(store.hydraulic[0]);
        assert!(store.within(&limits));
        store.hydraulic[1].q = -2e3;
        assert!(!store.within(&limits));
        assert_eq!(store.first_beyond(&limits).unwrap().quantity, "q");
        store.hydraulic[1].q = f64::NAN;
        assert!(!store.within(&limits));
        store.hydraulic[1].q = 1e-3;
        assert!(store.within(&limits));

        // Non-finite values fail `within`, but are the NaN check's to report.
        store.hydraulic[0].zc = f64::INFINITY;
        assert!(!store.within(&limits));
        assert_eq!(store.first_beyond(&limits), None);
        store.hydraulic[0].zc = 1e9;
        store.signal[0] = f64::NAN;
        assert!(!store.within(&limits));
        store.signal[0] = -2e15;
        assert_eq!(store.first_beyond(&limits).unwrap().quantity, "value");
    }

    #[test]
    fn a_limit_must_be_positive() {
        let limits = NodeLimits {
            velocity_m_s: -1.0,
            ..Default::default()
        };
        assert_eq!(limits.invalid(), Some("velocity_m_s"));
        let limits = NodeLimits {
            signal: f64::NAN,
            ..Default::default()
        };
        assert_eq!(limits.invalid(), Some("signal"));
        assert_eq!(NodeLimits::default().invalid(), None);
    }
}

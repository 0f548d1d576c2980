//! Node storage of the TLM network.
//!
//! Every power node joins exactly one C-type and one Q-type port (book: theory/tlm.md#component-kinds). Node data is stored
//! contiguously per domain: one `Vec` of small `#[repr(C)]` records for hydraulic and mechanical
//! nodes, one `Vec<f64>` for signals. Components address nodes through typed port handles
//! ([`HydraulicPort`], [`MechanicalPort`], [`SignalPort`]) which index these vectors.
//!
//! Sign convention (Hopsan's): the flow `q` (velocity `v`) stored in a node is positive from the
//! node's Q-type component *into* its C-type component.

use std::ops::{Index, IndexMut};

/// A hydraulic node: `p = c + Zc·q`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HydraulicNode {
    /// Pressure [Pa].
    pub p: f64,
    /// Volume flow [m³/s], positive from the Q-type component into the C-type component.
    pub q: f64,
    /// Wave variable [Pa].
    pub c: f64,
    /// Characteristic impedance [Pa·s/m³].
    pub zc: f64,
}

/// A mechanical (translational) node: `F = c + Zc·v`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MechanicalNode {
    /// Force [N], positive compressive (pushing into both components).
    pub f: f64,
    /// Velocity [m/s], positive out of the Q-type component (into the C-type component).
    pub v: f64,
    /// Position [m] of the port along the same direction as `v`.
    pub x: f64,
    /// Wave variable [N].
    pub c: f64,
    /// Characteristic impedance [N·s/m].
    pub zc: f64,
    /// Equivalent mass seen at the port [kg] (informative, used by C-type components that need it).
    pub me: f64,
}

/// Handle of a hydraulic node.
#[repr(transparent)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct HydraulicPort(pub u32);

/// Handle of a mechanical node.
#[repr(transparent)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MechanicalPort(pub u32);

/// Handle of a signal node.
#[repr(transparent)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SignalPort(pub u32);

/// All node data of one network (the owner; components see it through [`Nodes`] and
/// [`NodesRef`], plain slices that can also cross a plugin boundary).
#[derive(Clone, Debug, Default)]
pub struct NodeStore {
    /// Hydraulic nodes.
    pub hydraulic: Vec<HydraulicNode>,
    /// Mechanical nodes.
    pub mechanical: Vec<MechanicalNode>,
    /// Signal values (SI units of whatever they carry).
    pub signal: Vec<f64>,
}

/// The node data as components see it during a step: mutable slices over the [`NodeStore`].
#[derive(Debug)]
pub struct Nodes<'a> {
    /// Hydraulic nodes.
    pub hydraulic: &'a mut [HydraulicNode],
    /// Mechanical nodes.
    pub mechanical: &'a mut [MechanicalNode],
    /// Signal values.
    pub signal: &'a mut [f64],
}

/// Read-only node data (what [`crate::network::Component::variable`] sees).
#[derive(Clone, Copy, Debug)]
pub struct NodesRef<'a> {
    /// Hydraulic nodes.
    pub hydraulic: &'a [HydraulicNode],
    /// Mechanical nodes.
    pub mechanical: &'a [MechanicalNode],
    /// Signal values.
    pub signal: &'a [f64],
}

impl Nodes<'_> {
    /// A read-only view.
    pub fn as_ref(&self) -> NodesRef<'_> {
        NodesRef {
            hydraulic: self.hydraulic,
            mechanical: self.mechanical,
            signal: self.signal,
        }
    }
}

impl NodeStore {
    /// A mutable view for a step.
    pub fn view(&mut self) -> Nodes<'_> {
        Nodes {
            hydraulic: &mut self.hydraulic,
            mechanical: &mut self.mechanical,
            signal: &mut self.signal,
        }
    }
    /// A read-only view.
    pub fn view_ref(&self) -> NodesRef<'_> {
        NodesRef {
            hydraulic: &self.hydraulic,
            mechanical: &self.mechanical,
            signal: &self.signal,
        }
    }
    /// Adds a hydraulic node and returns its handle.
    pub fn add_hydraulic(&mut self) -> HydraulicPort {
        self.hydraulic.push(HydraulicNode::default());
        HydraulicPort((self.hydraulic.len() - 1) as u32)
    }
    /// Adds a mechanical node and returns its handle.
    pub fn add_mechanical(&mut self) -> MechanicalPort {
        self.mechanical.push(MechanicalNode::default());
        MechanicalPort((self.mechanical.len() - 1) as u32)
    }
    /// Adds a signal node and returns its handle.
    pub fn add_signal(&mut self) -> SignalPort {
        self.signal.push(0.0);
        SignalPort((self.signal.len() - 1) as u32)
    }
    /// True when every node value is finite: one pass of sums, cheap enough for every step.
    pub fn all_finite(&self) -> bool {
        // A sum is finite only if every term is (NaN and ±∞ propagate; ∞ − ∞ is NaN). Four
        // lanes keep the adds independent. A finite sum that overflowed is rechecked value by
        // value.
        let mut lanes = [0.0_f64; 4];
        for n in &self.hydraulic {
            lanes[0] += n.p;
            lanes[1] += n.q;
            lanes[2] += n.c;
            lanes[3] += n.zc;
        }
        for n in &self.mechanical {
            lanes[0] += n.f + n.x;
            lanes[1] += n.v;
            lanes[2] += n.c;
            lanes[3] += n.zc;
        }
        for (k, s) in self.signal.iter().enumerate() {
            lanes[k % 4] += s;
        }
        (lanes[0] + lanes[1] + lanes[2] + lanes[3]).is_finite() || self.first_non_finite().is_none()
    }

    /// Index of the first node holding a non-finite value, with its domain name.
    pub fn first_non_finite(&self) -> Option<(&'static str, usize)> {
        if let Some(i) = self.hydraulic.iter().position(|n| {
            !(n.p.is_finite() && n.q.is_finite() && n.c.is_finite() && n.zc.is_finite())
        }) {
            return Some(("hydraulic", i));
        }
        if let Some(i) = self.mechanical.iter().position(|n| {
            !(n.f.is_finite()
                && n.v.is_finite()
                && n.x.is_finite()
                && n.c.is_finite()
                && n.zc.is_finite())
        }) {
            return Some(("mechanical", i));
        }
        self.signal
            .iter()
            .position(|s| !s.is_finite())
            .map(|i| ("signal", i))
    }
}

impl Index<HydraulicPort> for NodeStore {
    type Output = HydraulicNode;
    #[inline(always)]
    fn index(&self, port: HydraulicPort) -> &HydraulicNode {
        &self.hydraulic[port.0 as usize]
    }
}
impl IndexMut<HydraulicPort> for NodeStore {
    #[inline(always)]
    fn index_mut(&mut self, port: HydraulicPort) -> &mut HydraulicNode {
        &mut self.hydraulic[port.0 as usize]
    }
}
impl Index<MechanicalPort> for NodeStore {
    type Output = MechanicalNode;
    #[inline(always)]
    fn index(&self, port: MechanicalPort) -> &MechanicalNode {
        &self.mechanical[port.0 as usize]
    }
}
impl IndexMut<MechanicalPort> for NodeStore {
    #[inline(always)]
    fn index_mut(&mut self, port: MechanicalPort) -> &mut MechanicalNode {
        &mut self.mechanical[port.0 as usize]
    }
}
impl Index<SignalPort> for NodeStore {
    type Output = f64;
    #[inline(always)]
    fn index(&self, port: SignalPort) -> &f64 {
        &self.signal[port.0 as usize]
    }
}
impl IndexMut<SignalPort> for NodeStore {
    #[inline(always)]
    fn index_mut(&mut self, port: SignalPort) -> &mut f64 {
        &mut self.signal[port.0 as usize]
    }
}

impl Index<HydraulicPort> for Nodes<'_> {
    type Output = HydraulicNode;
    #[inline(always)]
    fn index(&self, port: HydraulicPort) -> &HydraulicNode {
        &self.hydraulic[port.0 as usize]
    }
}
impl IndexMut<HydraulicPort> for Nodes<'_> {
    #[inline(always)]
    fn index_mut(&mut self, port: HydraulicPort) -> &mut HydraulicNode {
        &mut self.hydraulic[port.0 as usize]
    }
}
impl Index<MechanicalPort> for Nodes<'_> {
    type Output = MechanicalNode;
    #[inline(always)]
    fn index(&self, port: MechanicalPort) -> &MechanicalNode {
        &self.mechanical[port.0 as usize]
    }
}
impl IndexMut<MechanicalPort> for Nodes<'_> {
    #[inline(always)]
    fn index_mut(&mut self, port: MechanicalPort) -> &mut MechanicalNode {
        &mut self.mechanical[port.0 as usize]
    }
}
impl Index<SignalPort> for Nodes<'_> {
    type Output = f64;
    #[inline(always)]
    fn index(&self, port: SignalPort) -> &f64 {
        &self.signal[port.0 as usize]
    }
}
impl IndexMut<SignalPort> for Nodes<'_> {
    #[inline(always)]
    fn index_mut(&mut self, port: SignalPort) -> &mut f64 {
        &mut self.signal[port.0 as usize]
    }
}

impl Index<HydraulicPort> for NodesRef<'_> {
    type Output = HydraulicNode;
    #[inline(always)]
    fn index(&self, port: HydraulicPort) -> &HydraulicNode {
        &self.hydraulic[port.0 as usize]
    }
}
impl Index<MechanicalPort> for NodesRef<'_> {
    type Output = MechanicalNode;
    #[inline(always)]
    fn index(&self, port: MechanicalPort) -> &MechanicalNode {
        &self.mechanical[port.0 as usize]
    }
}
impl Index<SignalPort> for NodesRef<'_> {
    type Output = f64;
    #[inline(always)]
    fn index(&self, port: SignalPort) -> &f64 {
        &self.signal[port.0 as usize]
    }
}

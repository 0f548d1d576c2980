//! Tied contacts: slave nodes bound to points of master segments, and the two step kernels that
//! enforce the tie (LS-DYNA's `*CONTACT_TIED_NODES_TO_SURFACE`; book: theory/fe.md#tied-contact).

/// Bit of [`super::NodeState::fixed_mask`] marking a tied slave node: the node update skips it
/// (its mass and force are its masters'), [`Tie::move_slaves`] moves it.
pub(crate) const TIED: u8 = 0b1000;

/// One tie: every slave node with the four nodes of its master segment and the bilinear weights
/// `N_a(ξ, η)` of its projection (non-negative, summing to 1).
pub(crate) struct Tie {
    /// Tie name.
    pub name: String,
    /// Slave nodes (global indices).
    pub slaves: Vec<u32>,
    /// The master segment's nodes of each slave.
    pub masters: Vec<[u32; 4]>,
    /// `N_a(ξ, η)` of each slave.
    pub weights: Vec<[f64; 4]>,
    /// `x_s − Σ N_a x_a` in the initial configuration [m]: the slave's distance from the master
    /// surface (within the tie's tolerance), kept so that tying moves no node.
    pub offsets: Vec<[f64; 3]>,
}

/// What a tie bound, for reports ([`Structure::tie_summaries`](super::super::Structure::tie_summaries)).
#[derive(Clone, Debug, PartialEq)]
pub struct TieSummary {
    /// Tie name.
    pub name: String,
    /// Slave nodes tied.
    pub slaves: usize,
    /// The largest distance of a slave node from its point on the master surface [m].
    pub max_offset_m: f64,
}

impl Tie {
    /// The tie's summary.
    pub fn summary(&self) -> TieSummary {
        let max_offset_m = self
            .offsets
            .iter()
            .map(|d| (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt())
            .fold(0.0, f64::max);
        TieSummary {
            name: self.name.clone(),
            slaves: self.slaves.len(),
            max_offset_m,
        }
    }

    /// Before the node update: each slave's force goes to its masters, `f_a += N_a f_s`, and the
    /// slave's is cleared. The masters carry the slaves' mass since the build
    /// (`m_a += N_a m_s`), so their update `a_a = f_a/m_a` is the tied system's.
    #[inline]
    pub fn distribute_forces(&self, force: &mut [[f64; 3]]) {
        for ((&s, m), w) in self.slaves.iter().zip(&self.masters).zip(&self.weights) {
            let f = force[s as usize];
            for a in 0..4 {
                let fa = &mut force[m[a] as usize];
                for k in 0..3 {
                    fa[k] += w[a] * f[k];
                }
            }
            force[s as usize] = [0.0; 3];
        }
    }

    /// After the node update (and the prescribed velocities of masters): each slave takes the
    /// interpolated motion of its masters, `v_s = Σ N_a v_a` at both half steps and
    /// `x_s = Σ N_a x_a + d_s`.
    #[inline]
    pub fn move_slaves(
        &self,
        pos: &mut [[f64; 3]],
        vel: &mut [[f64; 3]],
        vel_old: &mut [[f64; 3]],
    ) {
        for (((&s, m), w), d) in self
            .slaves
            .iter()
            .zip(&self.masters)
            .zip(&self.weights)
            .zip(&self.offsets)
        {
            let (mut x, mut v, mut vo) = (*d, [0.0; 3], [0.0; 3]);
            for a in 0..4 {
                let i = m[a] as usize;
                for k in 0..3 {
                    x[k] += w[a] * pos[i][k];
                    v[k] += w[a] * vel[i][k];
                    vo[k] += w[a] * vel_old[i][k];
                }
            }
            let s = s as usize;
            pos[s] = x;
            vel[s] = v;
            vel_old[s] = vo;
        }
    }
}

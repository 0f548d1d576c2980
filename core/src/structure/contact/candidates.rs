//! Candidate lists of a contact side: for each slave point (node or Gauss point) the master
//! segments it can reach, kept over many steps (a Verlet list with a skin).
//!
//! A point `q` can take segment `j` only if `|q − c_j| ≤ 2·r_j + s` (`c_j` the centroid, `r_j`
//! the largest centroid-to-node distance, `s` the search distance; the filter of
//! [`super::ContactSideState::closest`]). At a build every segment with
//! `|q − c_j| ≤ 2·r_j + s + 6·δ` is listed, `δ` the skin. While every node of the side has
//! moved less than `δ` since the build, no other segment can pass the filter: `q` and `c_j`
//! have each moved less than `δ` (both are convex combinations of moved nodes) and `r_j` has
//! changed by less than `2·δ`, so `|q − c_j| − 2·r_j` has changed by less than `6·δ`. The step's
//! search over the list therefore gives what a search over all segments gives, and a bucket
//! sort is only needed when a node has moved a skin (book: theory/contact.md#candidate-lists).
//!
//! The lists have a fixed capacity per point, allocated at build; a point whose reachable
//! segments do not fit is marked and searched through the bucket grid of the last build (still
//! valid while no node has moved a skin: the grid's cells are `2·r_max + s + 6·δ` wide).

use super::Grid;

/// Largest number of listed segments per point (more: the point uses the bucket grid).
pub(super) const CAPACITY: usize = 32;

/// The skin as a fraction of the largest master segment's radius at the build.
pub(super) const SKIN_FRACTION: f64 = 0.05;

/// Listed segments per slave point, with the positions they were listed at.
pub(crate) struct CandidateLists {
    /// The side's nodes (slave and master), whose motion since the build is watched.
    tracked: Vec<u32>,
    /// Their positions at the build.
    reference: Vec<[f64; 3]>,
    /// `CAPACITY` entries per point.
    entries: Vec<u32>,
    /// Listed segments per point; `OVERFLOW`: more than `CAPACITY`.
    len: Vec<u32>,
    /// The skin of the current lists [m]; `None` before the first build.
    skin: Option<f64>,
    /// The bucket grid of the last build (for overflowed points).
    grid: Option<Grid>,
    /// Builds so far.
    builds: u64,
}

const OVERFLOW: u32 = u32::MAX;

impl CandidateLists {
    /// Lists for `points` slave points of a side whose nodes are `tracked` (sorted, unique).
    pub(crate) fn new(points: usize, tracked: Vec<u32>) -> Self {
        let n = tracked.len();
        CandidateLists {
            tracked,
            reference: vec![[0.0; 3]; n],
            entries: vec![0; points * CAPACITY],
            len: vec![0; points],
            skin: None,
            grid: None,
            builds: 0,
        }
    }

    /// `true` when the lists must be built again: never built, or some node has moved a skin.
    pub(crate) fn stale(&self, pos: &[[f64; 3]]) -> bool {
        let Some(skin) = self.skin else { return true };
        let limit = skin * skin;
        for (&n, r) in self.tracked.iter().zip(&self.reference) {
            let p = pos[n as usize];
            let d = [p[0] - r[0], p[1] - r[1], p[2] - r[2]];
            // `!(≤)` also catches a non-finite position.
            if !(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= limit) {
                return true;
            }
        }
        false
    }

    /// Starts a build at positions `pos` with skin `skin` and bucket grid `grid`.
    pub(crate) fn start(&mut self, pos: &[[f64; 3]], skin: f64, grid: Grid) {
        for (&n, r) in self.tracked.iter().zip(&mut self.reference) {
            *r = pos[n as usize];
        }
        self.skin = Some(skin);
        self.grid = Some(grid);
        self.len.fill(0);
        self.builds += 1;
    }

    /// Adds segment `j` to point `p`'s list (during a build).
    #[inline]
    pub(crate) fn push(&mut self, p: usize, j: u32) {
        let l = self.len[p];
        if l == OVERFLOW {
            return;
        }
        if l as usize == CAPACITY {
            self.len[p] = OVERFLOW;
            return;
        }
        self.entries[p * CAPACITY + l as usize] = j;
        self.len[p] = l + 1;
    }

    /// Point `p`'s segments, or `None` when they overflowed (search the grid instead).
    #[inline]
    pub(crate) fn of(&self, p: usize) -> Option<&[u32]> {
        let l = self.len[p];
        (l != OVERFLOW).then(|| &self.entries[p * CAPACITY..p * CAPACITY + l as usize])
    }

    /// The bucket grid of the last build.
    pub(crate) fn grid(&self) -> Option<&Grid> {
        self.grid.as_ref()
    }

    /// Builds so far.
    #[cfg(test)]
    pub(crate) fn builds(&self) -> u64 {
        self.builds
    }
}

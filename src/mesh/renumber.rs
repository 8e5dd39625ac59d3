//! Renumbering a mesh along a 3D Hilbert curve: nodes by position, tets by centroid, so
//! that what is near in space is near in memory (the walk, the BVH leaves and the node
//! shadows then touch fewer cache lines).

use glam::DVec3;

use crate::hilbert::hilbert_order;
use crate::huge_pages;

/// New orders of nodes and tets: `nodes[new] = old`, `tets[new] = old`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Renumbering {
    pub nodes: Vec<u32>,
    pub tets: Vec<u32>,
}

impl Renumbering {
    /// The Hilbert orders of `nodes` and of the centroids of `tets`.
    pub fn along_hilbert(nodes: &[DVec3], tets: &[[u32; 4]]) -> Renumbering {
        let centroids: Vec<DVec3> = tets
            .iter()
            .map(|t| 0.25 * t.iter().map(|&n| nodes[n as usize]).sum::<DVec3>())
            .collect();
        Renumbering {
            nodes: hilbert_order(nodes),
            tets: hilbert_order(&centroids),
        }
    }

    /// The new index of each old node: `node_ranks()[old] = new`.
    pub fn node_ranks(&self) -> Vec<u32> {
        let mut rank = vec![0u32; self.nodes.len()];
        for (new, &old) in self.nodes.iter().enumerate() {
            rank[old as usize] = new as u32;
        }
        rank
    }

    /// Nodes, tets (their node indices renumbered) and per-node values in the new orders
    /// (nodes and values on huge pages: see [`huge_pages`]).
    pub fn apply(
        &self,
        nodes: &[DVec3],
        tets: &[[u32; 4]],
        values: &[f64],
    ) -> (Vec<DVec3>, Vec<[u32; 4]>, Vec<f64>) {
        let rank = self.node_ranks();
        (
            huge_pages::collect(self.nodes.iter().map(|&i| nodes[i as usize])),
            self.tets
                .iter()
                .map(|&t| tets[t as usize].map(|n| rank[n as usize]))
                .collect(),
            huge_pages::collect(self.nodes.iter().map(|&i| values[i as usize])),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renumbering_keeps_every_tet_with_its_corners_and_values() {
        let nodes: Vec<DVec3> = (0..27)
            .map(|i| DVec3::new(f64::from(i % 3), f64::from(i / 3 % 3), f64::from(i / 9)))
            .collect();
        let tets: Vec<[u32; 4]> = (0..20u32).map(|i| [i, i + 1, i + 3, i + 7]).collect();
        let values: Vec<f64> = nodes
            .iter()
            .map(|p| p.x + 10.0 * p.y + 100.0 * p.z)
            .collect();
        let r = Renumbering::along_hilbert(&nodes, &tets);
        let (n2, t2, v2) = r.apply(&nodes, &tets, &values);
        for (new, &old) in r.tets.iter().enumerate() {
            let before = tets[old as usize].map(|n| nodes[n as usize]);
            let after = t2[new].map(|n| n2[n as usize]);
            assert_eq!(before, after);
        }
        for (p, v) in n2.iter().zip(&v2) {
            assert_eq!(*v, p.x + 10.0 * p.y + 100.0 * p.z);
        }
    }
}

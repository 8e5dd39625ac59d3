//! What a domain decomposition would cost pass 1 (docs/scale.md): pass 1 on dipole_L (the
//! window [2, 60], the default optics, 200,000 photons), walked through a medium that
//! counts, along every flight, the steps from a tet of one partition into a tet of another,
//! for P partitions that are ranges of the Hilbert-ordered tets (rank r holding tets
//! [r T / P, (r + 1) T / P)): each such step would hand the photon to another rank. Prints
//! hand-overs per photon and per interception for P = 8 and 64. The medium is the run's own
//! (the sub-mesh of non-empty tets, numbered as the mesh is), and pass 1 is the real one.
//!
//! Run: `cargo bench --bench partitions` after
//! `python3 tools/gen_dipole.py --tets 1000000 -o target/bench-data/dipole_L.vtk`.

use std::ops::ControlFlow;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use glam::DVec3;
use meshhaze::accel::{MeshIndex, Ray, Segment};
use meshhaze::field::Transfer;
use meshhaze::geometry::Bounds;
use meshhaze::io::FieldMesh;
use meshhaze::optics::medium::{Medium, NodeSite, NodeWeights, TetMedium, occupied_submesh};
use meshhaze::pass::energize::Energize;
use meshhaze::scene::{Scene, SceneSpec};

const PARTITIONS: [u64; 2] = [8, 64];

/// A medium that walks as `inner` does and counts the partition changes along each walk
/// (optical depths by the trait's default, through this `walk`).
struct Counting<'a> {
    inner: &'a TetMedium<'a>,
    tets: u64,
    handovers: [AtomicU64; 2],
}

impl Counting<'_> {
    fn count(&self, segments: impl Iterator<Item = u32>) {
        let mut previous: Option<u32> = None;
        let mut changes = [0u64; 2];
        for tet in segments {
            if let Some(p) = previous {
                for (k, &parts) in PARTITIONS.iter().enumerate() {
                    let part = |t: u32| u64::from(t) * parts / self.tets;
                    if part(p) != part(tet) {
                        changes[k] += 1;
                    }
                }
            }
            previous = Some(tet);
        }
        for (counter, n) in self.handovers.iter().zip(changes) {
            counter.fetch_add(n, Ordering::Relaxed);
        }
    }
}

impl Medium for Counting<'_> {
    fn bounds(&self) -> Bounds {
        self.inner.bounds()
    }

    fn transfer(&self) -> &Transfer {
        self.inner.transfer()
    }

    fn walk(
        &self,
        ray: Ray,
        t_min: f64,
        t_max: f64,
        hint: Option<u32>,
        visit: &mut dyn FnMut(&Segment) -> ControlFlow<()>,
    ) {
        let mut tets = Vec::new();
        self.inner.walk(ray, t_min, t_max, hint, &mut |s| {
            tets.push(s.tet);
            visit(s)
        });
        self.count(tets.into_iter());
    }

    fn record_flight(
        &self,
        sigma_t: f64,
        ray: Ray,
        t_max: f64,
        hint: Option<u32>,
        segments: &mut Vec<Segment>,
    ) -> f64 {
        let depth = self
            .inner
            .record_flight(sigma_t, ray, t_max, hint, segments);
        self.count(segments.iter().map(|s| s.tet));
        depth
    }

    fn fingerprint(&self) -> u64 {
        self.inner.fingerprint()
    }

    fn node_sites(&self) -> Vec<Option<NodeSite>> {
        self.inner.node_sites()
    }

    fn node_weights(&self, cell: u32, p: DVec3) -> NodeWeights {
        self.inner.node_weights(cell, p)
    }

    fn cell_centres(&self) -> Vec<DVec3> {
        self.inner.cell_centres()
    }
}

fn main() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench-data/dipole_L.vtk");
    if !path.exists() {
        eprintln!(
            "{} is missing: python3 tools/gen_dipole.py --tets 1000000 -o target/bench-data/dipole_L.vtk",
            path.display()
        );
        return;
    }
    let loaded = FieldMesh::load(&path, &"E_magnitude".parse().unwrap()).unwrap();
    let spec = SceneSpec {
        range: Some([2.0, 60.0]),
        rays: Some(200_000),
        ..Default::default()
    };
    let scene = Scene::resolve(spec, &loaded, None).unwrap();
    let occupancy = occupied_submesh(&loaded.mesh, &loaded.field, &scene.transfer);
    let (mesh, field) = match &occupancy.submesh {
        Some((mesh, field)) => (mesh, field),
        None => (&*loaded.mesh, &loaded.field),
    };
    let index = MeshIndex::build(mesh);
    let inner = TetMedium::new(mesh, field, &index, scene.transfer.clone());
    let counting = Counting {
        inner: &inner,
        tets: mesh.tet_count() as u64,
        handovers: Default::default(),
    };
    let pass1 = Energize {
        seed: 1,
        ..scene.pass1(&counting)
    };
    let (_, stats) = pass1.run(&|_| true);
    println!(
        "dipole_L, window [2, 60], default optics: {} photons, {} interceptions, {} tet crossings ({:.1} a photon, {:.1} an interception) over {} tets",
        stats.photons,
        stats.interceptions,
        stats.tet_crossings,
        stats.tet_crossings as f64 / stats.photons as f64,
        stats.tet_crossings as f64 / stats.interceptions as f64,
        mesh.tet_count()
    );
    for (parts, counter) in PARTITIONS.iter().zip(&counting.handovers) {
        let n = counter.load(Ordering::Relaxed);
        println!(
            "{parts} partitions: {n} hand-overs, {:.2} a photon, {:.2} an interception, {:.4} a tet crossing",
            n as f64 / stats.photons as f64,
            n as f64 / stats.interceptions as f64,
            n as f64 / stats.tet_crossings as f64
        );
    }
}

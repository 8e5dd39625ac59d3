//! A deterministic mutation test of every reader: each reader test file (tests/data, the
//! shipped floor, and a table and a glTF made here) is mutated by a seeded mutator (bit flips,
//! truncations, duplicated and dropped lines, huge numbers in place of numbers, swapped
//! tokens, inserted bytes, and two of them at once) and read through the whole load (reader,
//! mesh building, field selection, scattered samples to tets). No input may panic; each must
//! end within its time (a watchdog) and its memory (a counting allocator): at most
//! 64 MiB + 64 times its size above what its thread held when it began. Each input runs on a
//! rayon pool of one thread of its own, so all that its load allocates is counted on that
//! thread and no other input runs inside it.
//!
//! `cargo test --test mutation` runs a short pass (5,000 inputs); the full pass (100,000
//! inputs, under a minute on two cores) is `cargo test --test mutation -- --ignored`, as
//! .ci/run runs it (the test profile, with overflow checks; `--release` would turn them off). MESHHAZE_MUTATIONS sets another count. An input that fails
//! is written to target/mutation-failures/ with its file and seed, to become a named
//! regression test.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use meshhaze::io::{ArraySpec, FieldFile, LoadOptions, read_surfaces};
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};

/// Bytes allocated on each thread and their peak since the thread's input began (freeing on
/// another thread than allocated only lowers the count).
struct Counting;

thread_local! {
    static HELD: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

/// No single allocation above this is granted (a hard fence; the per-input limit is far
/// below it and is what the test checks).
const FENCE: usize = 4 << 30;

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if layout.size() > FENCE {
            return std::ptr::null_mut();
        }
        let _ = HELD.try_with(|h| {
            let held = h.get() + layout.size() as isize;
            h.set(held);
            let _ = PEAK.try_with(|p| p.set(p.get().max(held)));
        });
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        let _ = HELD.try_with(|h| h.set(h.get() - layout.size() as isize));
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > FENCE {
            return std::ptr::null_mut();
        }
        let _ = HELD.try_with(|h| {
            let held = h.get() + new_size as isize - layout.size() as isize;
            h.set(held);
            let _ = PEAK.try_with(|p| p.set(p.get().max(held)));
        });
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// A reader's seed file and how its mutants are read.
struct Seed {
    /// Where it came from, for failure reports.
    label: String,
    /// Where a mutant is written, "mutant" in its name replaced by the worker's (its
    /// extension chooses the reader; its folder holds what it refers to).
    path: PathBuf,
    bytes: Vec<u8>,
    /// For TetGen: the other file of the pair, copied beside each mutant.
    partner: Option<PathBuf>,
    kind: Kind,
}

/// A bilateral IES photometric file with a tilt table.
const IES: &str = "IESNA:LM-63-2002\n[TEST] mutation seed\nTILT=INCLUDE\n1\n3\n0 45 90\n1 0.9 0.8\n\
    1 -1 1 5 3 1 2 0 0 0\n1 1 10\n0 22.5 45 67.5 90\n0 90 180\n\
    900 700 300 80 0\n600 500 250 60 0\n300 200 100 30 0\n";

/// An EULUMDAT file symmetric about C0-C180: 4 C planes, 3 gamma angles, one lamp set.
fn ldt() -> String {
    let mut lines: Vec<String> = [
        "meshhaze", "1", "2", "4", "90", "3", "45", "r", "n", "1", "f", "d", "100", "100", "50",
        "80", "80", "0", "0", "0", "0", "100", "80", "1", "0", "1", "1", "LED", "2000", "c", "r",
        "20",
    ]
    .map(String::from)
    .to_vec();
    lines.extend((0..10).map(|_| "0.5".to_string()));
    lines.extend(["0", "90", "180", "270", "0", "45", "90"].map(String::from));
    lines.extend(["100", "50", "0", "80", "40", "0", "60", "30", "0"].map(String::from));
    lines.join("\r\n")
}

/// What reads a seed's mutants.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Kind {
    Field,
    Surface,
    /// A ParaView colour-map preset, read and sampled into the transport's table.
    Preset,
    /// A photometric file (IES, EULUMDAT), read into a goniometric lamp's table, sampled
    /// and evaluated.
    Photometry,
}

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

/// Every reader's seed files, copied with their neighbours into `work` (so that listings,
/// detached data and TetGen pairs find what they name).
fn seeds(work: &Path) -> Vec<Seed> {
    let readable = [
        "vtk", "vtu", "pvtu", "pvd", "vti", "nrrd", "nhdr", "msh", "node", "ele",
    ];
    let mut files = Vec::new();
    let mut dirs = vec![data_dir()];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                dirs.push(path);
            } else {
                files.push(path);
            }
        }
    }
    files.sort();
    let mut seeds = Vec::new();
    for file in files {
        let relative = file.strip_prefix(data_dir()).unwrap();
        let copy = work.join(relative);
        std::fs::create_dir_all(copy.parent().unwrap()).unwrap();
        std::fs::copy(&file, &copy).unwrap();
        let extension = file.extension().and_then(|e| e.to_str()).unwrap_or("");
        if !readable.contains(&extension) {
            continue;
        }
        let partner = match extension {
            "node" => Some(copy.with_extension("ele")),
            "ele" => Some(copy.with_extension("node")),
            _ => None,
        };
        seeds.push(Seed {
            label: relative.display().to_string(),
            path: copy.with_file_name(format!("mutant.{extension}")),
            bytes: std::fs::read(&file).unwrap(),
            partner,
            kind: Kind::Field,
        });
    }
    let floor = Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/floor.obj");
    seeds.push(Seed {
        label: "meshes/floor.obj".into(),
        path: work.join("mutant.obj"),
        bytes: std::fs::read(floor).unwrap(),
        partner: None,
        kind: Kind::Surface,
    });
    seeds.push(Seed {
        label: "a glTF triangle".into(),
        path: work.join("mutant.gltf"),
        bytes: GLTF.as_bytes().to_vec(),
        partner: None,
        kind: Kind::Surface,
    });
    for (label, bytes) in [
        (
            "src/colour/presets.json",
            std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/colour/presets.json"))
                .unwrap(),
        ),
        (
            "two-point presets",
            std::fs::read(data_dir().join("two_point_presets.json")).unwrap(),
        ),
    ] {
        seeds.push(Seed {
            label: label.into(),
            path: work.join("mutant.json"),
            bytes,
            partner: None,
            kind: Kind::Preset,
        });
    }
    for (label, name, text) in [
        ("an IES file", "mutant.ies", IES.to_string()),
        ("an EULUMDAT file", "mutant.ldt", ldt()),
    ] {
        seeds.push(Seed {
            label: label.into(),
            path: work.join(name),
            bytes: text.into_bytes(),
            partner: None,
            kind: Kind::Photometry,
        });
    }
    let mut table = String::from("x,y,z,T,flag\n");
    let mut rng = StdRng::seed_from_u64(3);
    for _ in 0..200 {
        let (x, y, z): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
        table.push_str(&format!("{x},{y},{z},{},{}\n", x + y, u8::from(z > 0.5)));
    }
    seeds.push(Seed {
        label: "a table of 200 samples".into(),
        path: work.join("mutant.csv"),
        bytes: table.into_bytes(),
        partner: None,
        kind: Kind::Field,
    });
    seeds
}

/// A triangle, two nodes deep, with an embedded buffer.
const GLTF: &str = r#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"children":[1],"translation":[0,0,1]},{"mesh":0,"scale":[2,2,2]}],"meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1,"material":0}]}],"materials":[{"pbrMetallicRoughness":{"baseColorFactor":[0.5,0.6,0.7,1]}}],"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},{"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}],"bufferViews":[{"buffer":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":6}],"buffers":[{"byteLength":42,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIA"}]}"#;

/// Numbers put in place of a number: the ends of the integer types, beyond them, negative
/// counts, floats where integers go and the other way round.
const HUGE: [&str; 10] = [
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "18446744073709551616",
    "9223372036854775807",
    "-9223372036854775808",
    "-1",
    "1e308",
    "nan",
    "0",
];

/// One seeded mutation of `bytes`.
fn mutate(bytes: &[u8], rng: &mut StdRng) -> Vec<u8> {
    let mut out = bytes.to_vec();
    let rounds = if rng.random_bool(0.2) { 2 } else { 1 };
    for _ in 0..rounds {
        if out.is_empty() {
            out.push(b'0');
        }
        match rng.random_range(0..7) {
            0 => {
                for _ in 0..rng.random_range(1..=8) {
                    let i = rng.random_range(0..out.len());
                    out[i] ^= 1 << rng.random_range(0..8);
                }
            }
            1 => {
                let at = rng.random_range(0..out.len());
                out.truncate(at);
            }
            2 | 3 => {
                let lines: Vec<&[u8]> = out.split_inclusive(|&b| b == b'\n').collect();
                let k = rng.random_range(0..lines.len());
                let mut next = Vec::with_capacity(out.len() + lines[k].len());
                for (i, line) in lines.iter().enumerate() {
                    let duplicate = rng.random_bool(0.5);
                    match (i == k, duplicate) {
                        (true, true) => {
                            next.extend_from_slice(line);
                            next.extend_from_slice(line);
                        }
                        (true, false) => {}
                        _ => next.extend_from_slice(line),
                    }
                }
                out = next;
            }
            4 => {
                // A number in the text replaced by a huge or odd one.
                let starts: Vec<usize> = (0..out.len())
                    .filter(|&i| {
                        out[i].is_ascii_digit() && (i == 0 || !out[i - 1].is_ascii_alphanumeric())
                    })
                    .collect();
                if let Some(&at) = starts.get(rng.random_range(0..starts.len().max(1))) {
                    let end = (at..out.len())
                        .find(|&i| !out[i].is_ascii_digit())
                        .unwrap_or(out.len());
                    let with = HUGE[rng.random_range(0..HUGE.len())].as_bytes();
                    out.splice(at..end, with.iter().copied());
                }
            }
            5 => {
                let mut tokens: Vec<&[u8]> =
                    out.split_inclusive(|b| b.is_ascii_whitespace()).collect();
                if tokens.len() > 1 {
                    let a = rng.random_range(0..tokens.len());
                    let b = rng.random_range(0..tokens.len());
                    tokens.swap(a, b);
                    if rng.random_bool(0.1) {
                        tokens.shuffle(rng);
                    }
                }
                out = tokens.concat();
            }
            _ => {
                let at = rng.random_range(0..=out.len());
                let n = rng.random_range(1..=16);
                let junk: Vec<u8> = (0..n).map(|_| rng.random()).collect();
                out.splice(at..at, junk);
            }
        }
    }
    out
}

/// Reads a mutant through the whole load: a field file (reader, mesh, field, samples to
/// tets), surfaces, or a colour-map preset (every map sampled as the transport reads it).
fn read(path: &Path, kind: Kind) {
    if kind == Kind::Surface {
        let _ = read_surfaces(&[path.to_path_buf()]);
    } else if kind == Kind::Preset {
        if let Ok(maps) = meshhaze::io::preset::read(path) {
            for map in &maps {
                let _ = meshhaze::colour::map::ColourTable::of(map);
            }
        }
    } else if kind == Kind::Photometry {
        if let Ok(table) = meshhaze::io::read_photometry(path) {
            let _ = table.sample(0.3, 0.6, 0.9);
            let _ = table.candela(30.0, 200.0);
        }
    } else {
        let _ = FieldFile::load(path, &ArraySpec::default(), &LoadOptions::default());
    }
}

/// How long one input may take (a debug build on a loaded machine included).
const TIME_LIMIT: Duration = Duration::from_secs(5);

fn run(inputs: usize) {
    let work = tempfile::tempdir().unwrap();
    let seeds = seeds(work.path());
    assert!(seeds.len() >= 40, "{} seed files", seeds.len());
    let per_seed = inputs.div_ceil(seeds.len());
    let failures: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let done = AtomicUsize::new(0);
    // The watchdog: the start (ms since `origin`, 0 = idle) of every worker's input.
    let origin = Instant::now();
    let starts: Vec<AtomicU64> = (0..64).map(|_| AtomicU64::new(0)).collect();
    let finished = std::sync::atomic::AtomicBool::new(false);
    std::thread::scope(|scope| {
        scope.spawn(|| {
            while !finished.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(200));
                let now = origin.elapsed().as_millis() as u64;
                for (worker, start) in starts.iter().enumerate() {
                    let s = start.load(Ordering::Relaxed);
                    if s != 0 && now.saturating_sub(s) > TIME_LIMIT.as_millis() as u64 {
                        eprintln!(
                            "mutation test: worker {worker}'s input takes over {TIME_LIMIT:?}; its file and seed are in target/mutation-failures/current-{worker}"
                        );
                        std::process::abort();
                    }
                }
            }
        });
        let total = seeds.len() * per_seed;
        let workers = std::thread::available_parallelism()
            .map_or(2, |n| n.get())
            .min(starts.len());
        let next = AtomicUsize::new(0);
        let run_worker = |worker: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .unwrap();
            loop {
                let n = next.fetch_add(1, Ordering::Relaxed);
                if n >= total {
                    break;
                }
                let (s, k) = (n / per_seed, n % per_seed);
                let seed = &seeds[s];
                let mut rng = StdRng::seed_from_u64((s as u64) << 32 | k as u64);
                let mutant = mutate(&seed.bytes, &mut rng);
                // One mutant file per worker, beside what it refers to.
                let name = seed
                    .path
                    .file_name()
                    .unwrap()
                    .to_string_lossy()
                    .replace("mutant", &format!("mutant{worker}"));
                let path = seed.path.with_file_name(name);
                if let Some(partner) = &seed.partner {
                    let extension = partner.extension().unwrap();
                    std::fs::copy(partner, path.with_extension(extension)).unwrap();
                }
                std::fs::write(&path, &mutant).unwrap();
                let label = format!("{} mutation {k} (seed ({s} << 32) | {k})", seed.label);
                let _ = std::fs::create_dir_all(failure_dir());
                let _ = std::fs::write(failure_dir().join(format!("current-{worker}")), &label);
                starts[worker].store(
                    origin.elapsed().as_millis().max(1) as u64,
                    Ordering::Relaxed,
                );
                // On the input's own one-thread pool: all its load allocates is counted there.
                let (outcome, peak) = pool.install(|| {
                    peak_during(|| std::panic::catch_unwind(|| read(&path, seed.kind)))
                });
                starts[worker].store(0, Ordering::Relaxed);
                let limit = (64 << 20) + 64 * mutant.len();
                let problem = match outcome {
                    Err(_) => Some("panicked".to_string()),
                    Ok(()) if peak > limit => Some(format!("took {peak} bytes (limit {limit})")),
                    Ok(()) => None,
                };
                if let Some(problem) = problem {
                    let keep = failure_dir().join(format!(
                        "{}-{k}.{}",
                        seed.label.replace(['/', ' '], "_"),
                        path.extension().unwrap().to_string_lossy()
                    ));
                    let _ = std::fs::write(&keep, &mutant);
                    failures
                        .lock()
                        .unwrap()
                        .push(format!("{label}: {problem} ({})", keep.display()));
                }
                done.fetch_add(1, Ordering::Relaxed);
            }
        };
        std::thread::scope(|workers_scope| {
            for worker in 0..workers {
                let run_worker = &run_worker;
                workers_scope.spawn(move || run_worker(worker));
            }
        });
        finished.store(true, Ordering::Relaxed);
    });
    let failures = failures.into_inner().unwrap();
    let count = done.load(Ordering::Relaxed);
    eprintln!(
        "mutation test: {count} inputs from {} seed files in {:.1} s, {} failures",
        seeds.len(),
        origin.elapsed().as_secs_f64(),
        failures.len()
    );
    assert!(count >= inputs, "{count} inputs run");
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

fn failure_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("target/mutation-failures")
}

fn count(default: usize) -> usize {
    std::env::var("MESHHAZE_MUTATIONS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

#[test]
fn every_reader_survives_mutated_inputs() {
    run(count(5_000));
}

#[test]
#[ignore = "the full pass, about two minutes: .ci/run runs it"]
fn every_reader_survives_100000_mutated_inputs() {
    run(count(100_000));
}

/// Peak bytes held on this thread while `f` runs, above what it held before.
fn peak_during<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let held = HELD.with(Cell::get);
    PEAK.with(|p| p.set(held));
    let result = f();
    (result, (PEAK.with(Cell::get) - held).max(0) as usize)
}

/// The counting allocator sees what a reader holds (the memory limit above would notice a
/// reader that allocated too much): reading a grid of 2 MB of values takes at least that.
#[test]
fn the_counting_allocator_sees_what_a_reader_holds() {
    let dir = tempfile::tempdir().unwrap();
    let mut nrrd =
        b"NRRD0004\ntype: double\ndimension: 3\nsizes: 64 64 64\nencoding: raw\n\n".to_vec();
    nrrd.extend(std::iter::repeat_n(0u8, 8 * 64 * 64 * 64));
    let path = dir.path().join("grid.nrrd");
    std::fs::write(&path, nrrd).unwrap();
    let (result, peak) =
        peak_during(|| FieldFile::load(&path, &ArraySpec::default(), &LoadOptions::default()));
    assert!(result.is_ok());
    assert!(peak >= 2 << 20, "{peak} bytes");
}

/// A Gmsh 2.2 file of a 40^3 lattice of nodes (64,000), one tet, and 4,000 views, view v
/// being `view(v)`.
fn gmsh_lattice_with_views(view: impl Fn(usize) -> String) -> String {
    use std::fmt::Write as _;
    let n = 40; // 40^3 = 64,000 nodes
    let mut text = String::from("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n");
    let _ = writeln!(text, "{}", n * n * n);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let _ = writeln!(text, "{} {i} {j} {k}", 1 + i + n * (j + n * k));
            }
        }
    }
    text.push_str("$EndNodes\n$Elements\n1\n1 4 2 0 1 1 2 41 1601\n$EndElements\n");
    for v in 0..4000 {
        text.push_str(&view(v));
    }
    text
}

/// A Gmsh file of 64,000 nodes and 4,000 views without entries (before: a dense array per
/// view, about 2 GiB) reads within a few times what its nodes and elements need; one view
/// with entries among them is kept, under its name.
#[test]
fn a_gmsh_file_of_many_empty_views_takes_little_memory() {
    let mut text = gmsh_lattice_with_views(|v| {
        format!("$NodeData\n1\n\"empty{v}\"\n1\n0.0\n3\n0\n1\n0\n$EndNodeData\n")
    });
    text.push_str("$NodeData\n1\n\"T\"\n1\n0.0\n3\n0\n1\n2\n1 5.0\n2 6.0\n$EndNodeData\n");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("views.msh");
    std::fs::write(&path, &text).unwrap();
    let (data, peak) = peak_during(|| meshhaze::io::read_mesh_data(&path));
    let data = data.unwrap();
    assert_eq!(data.arrays.len(), 1);
    assert_eq!(data.arrays[0].name, "T");
    assert_eq!(&data.arrays[0].values[..2], &[5.0, 6.0]);
    assert!(
        peak < 8 * text.len() + (16 << 20),
        "{peak} bytes for a file of {} bytes",
        text.len()
    );
}

/// A Gmsh file whose views each hold one entry over 64,000 nodes (4,000 of them: about 2 GiB
/// as dense arrays) is refused before they are allocated, saying why; within a few times what
/// its mesh needs.
#[test]
fn a_gmsh_file_of_many_sparse_views_is_refused_before_allocating_them() {
    let text = gmsh_lattice_with_views(|v| {
        format!("$NodeData\n1\n\"one{v}\"\n1\n0.0\n3\n0\n1\n1\n1 1.0\n$EndNodeData\n")
    });
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sparse.msh");
    std::fs::write(&path, &text).unwrap();
    let (data, peak) = peak_during(|| meshhaze::io::read_mesh_data(&path));
    let error = data.err().unwrap().to_string();
    assert!(
        error.contains("sparse.msh") && error.contains("4000 views would take"),
        "{error}"
    );
    assert!(peak < 8 * text.len() + (16 << 20), "{peak} bytes");
}

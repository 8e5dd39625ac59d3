//! The binary under MPI (`--features mpi`; `.ci/run` runs these with Debian's OpenMPI): on
//! 1, 2 and 3 ranks a render writes the bytes of the run without mpirun (image,
//! illumination, the report's figures but timings and memory), for the two-pass method
//! (one view, an orbit's frames, adaptive sampling) and the path tracer, and `converge`
//! measures the same errors; an error ends every rank with its message and the exit code of
//! its class.
#![cfg(feature = "mpi")]

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_meshhaze");

/// `meshhaze ARGS` on `ranks` MPI ranks (None: without mpirun), killed after two minutes
/// (its output read all along, so that a full pipe cannot stall it).
fn run(ranks: Option<usize>, args: &[&str]) -> Output {
    let mut command = match ranks {
        Some(n) => {
            let mut c = Command::new("mpirun");
            c.args([
                "--allow-run-as-root",
                "--oversubscribe",
                "-np",
                &n.to_string(),
                BIN,
            ]);
            c
        }
        None => Command::new(BIN),
    };
    let child = command
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("mpirun runs (Debian: openmpi-bin)");
    let pid = child.id().to_string();
    let (done, finished) = std::sync::mpsc::channel();
    let waiting = std::thread::spawn(move || {
        let output = child.wait_with_output().unwrap();
        done.send(()).ok();
        output
    });
    let start = Instant::now();
    if finished.recv_timeout(Duration::from_secs(120)).is_err() {
        Command::new("kill").args(["-9", &pid]).status().ok();
        panic!(
            "{ranks:?} ranks, {args:?}: still running after {:.0} s",
            start.elapsed().as_secs_f64()
        );
    }
    waiting.join().unwrap()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A report without what differs by run and rank: timings, seconds, memory, the ranks, and
/// the frames' file names.
fn figures(path: &Path) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(map) => {
                map.retain(|k, _| {
                    !(k == "timings"
                        || k == "memory"
                        || k == "ranks"
                        || k == "file"
                        || k.contains("seconds")
                        || k.ends_with("_read"))
                });
                map.values_mut().for_each(strip);
            }
            serde_json::Value::Array(items) => items.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    strip(&mut report);
    report
}

/// The files a render writes into `dir` under `name`: image (or frames), illumination, report.
fn render(dir: &Path, name: &str, ranks: Option<usize>, extra: &[&str]) -> Vec<Vec<u8>> {
    let at = |ext: &str| {
        dir.join(format!("{name}.{ext}"))
            .to_string_lossy()
            .into_owned()
    };
    let mut args = vec![
        "meshes/dipole.vtk",
        "meshes/floor.obj",
        "--rays",
        "30000",
        "--size",
        "48x36",
        "-q",
        "-o",
    ];
    let (image, illumination, report) = (at("exr"), at("mhi"), at("json"));
    args.extend([image.as_str(), "--report", report.as_str()]);
    let two_pass = !extra.contains(&"pathtrace");
    if two_pass {
        args.extend(["--save-illumination", illumination.as_str()]);
    }
    args.extend(extra);
    let out = run(ranks, &args);
    assert!(out.status.success(), "{ranks:?} ranks: {}", stderr(&out));
    let report_json = figures(Path::new(&report));
    let ranks_listed = serde_json::from_slice::<serde_json::Value>(
        &std::fs::read(&report).unwrap(),
    )
    .unwrap()["ranks"]
        .as_array()
        .map_or(0, Vec::len);
    assert_eq!(
        ranks_listed,
        ranks.filter(|&n| n > 1).unwrap_or(0),
        "the report's ranks"
    );
    let mut files: Vec<Vec<u8>> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let file = p.file_name().unwrap().to_string_lossy();
            file.starts_with(&format!("{name}.")) || file.starts_with(&format!("{name}_"))
        })
        .filter(|p| p.extension().is_some_and(|e| e == "exr" || e == "mhi"))
        .map(|p| (p.clone(), std::fs::read(p).unwrap()))
        .collect::<std::collections::BTreeMap<_, _>>()
        .into_values()
        .collect();
    files.push(serde_json::to_vec(&report_json).unwrap());
    files
}

#[test]
fn every_rank_count_writes_the_bytes_of_one_process() {
    let dir = tempfile::tempdir().unwrap();
    for (what, extra) in [
        ("one view", &[][..]),
        ("an orbit", &["--orbit", "3"][..]),
        ("adaptive", &["--spp", "4", "--adaptive", "0.05"][..]),
        ("adaptive at one sample", &["--adaptive", "0.05"][..]),
        (
            "the path tracer",
            &["--method", "pathtrace", "--spp", "2"][..],
        ),
    ] {
        let name = what.replace(' ', "-");
        let alone = render(dir.path(), &format!("{name}-alone"), None, extra);
        for ranks in [1, 2, 3] {
            let shared = render(dir.path(), &format!("{name}-{ranks}"), Some(ranks), extra);
            assert_eq!(alone.len(), shared.len(), "{what}: the files written");
            for (k, (a, b)) in alone.iter().zip(&shared).enumerate() {
                assert!(a == b, "{what}, {ranks} ranks: file {k} differs");
            }
        }
    }
}

/// converge.csv without its seconds column.
fn errors_of(dir: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(dir.join("converge.csv")).unwrap();
    let mut lines = text
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect::<Vec<_>>());
    let header = lines.next().unwrap();
    let seconds = header.iter().position(|h| h == "seconds").unwrap();
    std::iter::once(header)
        .chain(lines)
        .map(|mut row| {
            row.remove(seconds);
            row
        })
        .collect()
}

#[test]
fn converge_on_ranks_measures_the_errors_of_one_process() {
    let dir = tempfile::tempdir().unwrap();
    let study = |ranks: Option<usize>, name: &str| {
        let out = dir.path().join(name);
        let out_text = out.to_string_lossy().into_owned();
        let args = [
            "converge",
            "meshes/dipole.vtk",
            "--size",
            "24x18",
            "--reference-spp",
            "4",
            "--sweep-rays",
            "4000,8000",
            "--sweep-spp",
            "1,2",
            "-q",
            "--out-dir",
            &out_text,
        ];
        let result = run(ranks, &args);
        assert!(result.status.success(), "{ranks:?}: {}", stderr(&result));
        out
    };
    let alone = study(None, "alone");
    for ranks in [2, 3] {
        let shared = study(Some(ranks), &format!("np{ranks}"));
        assert_eq!(errors_of(&shared), errors_of(&alone), "{ranks} ranks");
        for reference in ["reference.exr", "reference_a.exr"] {
            assert!(
                std::fs::read(shared.join(reference)).unwrap()
                    == std::fs::read(alone.join(reference)).unwrap(),
                "{ranks} ranks: {reference}"
            );
        }
    }
}

#[test]
fn an_error_ends_every_rank_with_its_message() {
    let out = run(Some(2), &["meshes/no-such-field.vtk", "-o", "x.exr", "-q"]);
    assert_eq!(out.status.code(), Some(4), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("meshhaze: error (rank 0 of 2): meshes/no-such-field.vtk"),
        "{}",
        stderr(&out)
    );
    let out = run(
        Some(2),
        &[
            "meshes/dipole.vtk",
            "--part",
            "1/2",
            "--save-illumination",
            "x.mhi",
            "-q",
        ],
    );
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("the 2 ranks already share pass 1"),
        "{}",
        stderr(&out)
    );
    let out = run(Some(3), &["info", "meshes/dipole.vtk"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("only a render and `converge`"),
        "{}",
        stderr(&out)
    );
}

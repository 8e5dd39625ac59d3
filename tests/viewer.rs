//! The viewer over HTTP: every route, every kind of bad request, a flood of moves, the EXR
//! that equals the command line's, and Ctrl-C. The page itself is tested in a real browser
//! by tools/viewer_browser_test.py (run by .ci/run).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use meshhaze::io::{ArraySpec, LoadOptions};
use meshhaze::renderer::{Field, Renderer};
use meshhaze::scene::{Scene, SceneSpec};
use meshhaze::viewer::{Address, Viewer};

const FIELD: &str = "tests/data/tiny_field_scalars_lut.vtk";

/// One HTTP exchange (the test's client: a request written by hand, the response split at
/// its blank line): status, headers (lower-case names), body.
struct Reply {
    status: u16,
    headers: Vec<(String, String)>,
    body: Vec<u8>,
}

impl Reply {
    fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }
    fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }
}

/// A request with the headers `extra` (each line ending in CRLF) besides Host, Connection
/// and Content-Length.
fn exchange_with(
    address: SocketAddr,
    method: &str,
    target: &str,
    extra: &str,
    body: &[u8],
) -> Reply {
    let mut stream = TcpStream::connect(address).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(120)))
        .unwrap();
    write!(
        stream,
        "{method} {target} HTTP/1.1\r\nHost: {address}\r\n{extra}Connection: close\r\nContent-Length: {}\r\n\r\n",
        body.len()
    )
    .unwrap();
    stream.write_all(body).unwrap();
    let mut raw = Vec::new();
    stream.read_to_end(&mut raw).unwrap();
    let split = raw
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("a blank line after the headers");
    let head = String::from_utf8(raw[..split].to_vec()).unwrap();
    let mut lines = head.lines();
    let status = lines
        .next()
        .unwrap()
        .split(' ')
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    let headers = lines
        .filter_map(|l| l.split_once(':'))
        .map(|(n, v)| (n.trim().to_ascii_lowercase(), v.trim().to_string()))
        .collect();
    Reply {
        status,
        headers,
        body: raw[split + 4..].to_vec(),
    }
}

fn exchange(address: SocketAddr, method: &str, target: &str, body: &[u8]) -> Reply {
    exchange_with(address, method, target, "", body)
}

fn get(address: SocketAddr, target: &str) -> Reply {
    exchange(address, "GET", target, b"")
}

/// A relight request, as the page sends it.
fn relight(address: SocketAddr, body: &[u8]) -> Reply {
    exchange_with(
        address,
        "POST",
        "/relight",
        "Content-Type: application/toml\r\n",
        body,
    )
}

/// The scene every in-process test serves: the tiny field, 2,000 photons, 32x24.
fn renderer() -> Renderer {
    let (field, _) = Field::load(
        Path::new(FIELD),
        &ArraySpec::default(),
        &LoadOptions::default(),
    )
    .unwrap();
    let spec = SceneSpec {
        rays: Some(2_000),
        size: Some([32, 24]),
        field: Some(FIELD.into()),
        ..SceneSpec::default()
    };
    let scene = Scene::resolve(spec, &field, None).unwrap();
    Renderer::new(field, None, scene).unwrap()
}

/// A viewer on a free loopback port, answering in a thread of its own, once ready.
fn serve() -> (SocketAddr, meshhaze::viewer::Stopper) {
    let viewer = Viewer::start(
        renderer(),
        Address {
            host: "127.0.0.1".parse().unwrap(),
            port: 0,
        },
    )
    .unwrap();
    let (address, stopper) = (viewer.address(), viewer.stopper());
    std::thread::spawn(move || viewer.run());
    wait_ready(address, 1);
    (address, stopper)
}

fn status(address: SocketAddr) -> serde_json::Value {
    serde_json::from_slice(&get(address, "/status").body).unwrap()
}

/// Waits until the viewer holds illumination `generation`.
fn wait_ready(address: SocketAddr, generation: u64) -> serde_json::Value {
    let start = Instant::now();
    loop {
        let s = status(address);
        if s["state"] == "ready" && s["generation"] == generation {
            return s;
        }
        assert_ne!(s["state"], "failed", "{s}");
        assert!(start.elapsed() < Duration::from_secs(120), "not ready: {s}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn png_size(bytes: &[u8]) -> (u32, u32) {
    let info = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap()
        .info()
        .clone();
    (info.width, info.height)
}

#[test]
fn every_route_answers() {
    let (address, stopper) = serve();
    let page = get(address, "/");
    assert_eq!(page.status, 200);
    assert!(page.text().contains("/viewer.js"));
    assert!(
        page.header("content-type")
            .unwrap()
            .starts_with("text/html")
    );
    for (path, kind, needle) in [
        ("/viewer.js", "text/javascript", "/render?"),
        ("/viewer.css", "text/css", "#frame"),
    ] {
        let r = get(address, path);
        assert_eq!(r.status, 200, "{path}");
        assert!(
            r.header("content-type").unwrap().starts_with(kind),
            "{path}"
        );
        assert!(r.text().contains(needle), "{path}");
    }
    let s = status(address);
    assert_eq!(s["view"]["size"], serde_json::json!([32, 24]));
    assert_eq!(s["relight"]["rays"], 2000);

    // The served view, then another camera at another size.
    let r = get(address, "/render");
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.header("content-type"), Some("image/png"));
    assert_eq!(png_size(&r.body), (32, 24));
    let ev: f64 = r.header("x-meshhaze-exposure").unwrap().parse().unwrap();
    assert!(ev.is_finite());
    let moved = get(
        address,
        "/render?camera_position=3,0.5,0.5&size=20x10&spp=2&exposure=0",
    );
    assert_eq!(moved.status, 200, "{}", moved.text());
    assert_eq!(png_size(&moved.body), (20, 10));
    assert_ne!(moved.body, r.body);
    assert_eq!(moved.header("x-meshhaze-exposure"), Some("0"));
    let download = get(address, "/download?format=exr&size=20x10");
    assert_eq!(download.status, 200);
    assert_eq!(
        download.header("content-disposition"),
        Some("attachment; filename=\"meshhaze.exr\"")
    );
    let exr = get(address, "/render?format=exr");
    assert_eq!(exr.header("content-type"), Some("image/x-exr"));
    assert_eq!(&exr.body[..4], &[0x76, 0x2f, 0x31, 0x01], "EXR magic");

    // The scene and the camera of a view, readable again.
    let scene = get(address, "/scene?camera_position=3,0.5,0.5&spp=3");
    assert_eq!(scene.status, 200);
    let spec = SceneSpec::parse(&scene.text(), Path::new("scene")).unwrap();
    assert_eq!(spec.camera_position, Some([3.0, 0.5, 0.5]));
    assert_eq!(spec.spp, Some(3));
    assert_eq!(spec.rays, Some(2_000));
    assert!(spec.field.unwrap().is_absolute());
    let pvcc = get(
        address,
        "/camera.pvcc?camera_position=3,0.5,0.5&view_angle=20",
    );
    let camera = meshhaze::io::pvcc::parse(&pvcc.body, Path::new("camera.pvcc")).unwrap();
    assert_eq!(camera.position, [3.0, 0.5, 0.5]);
    assert_eq!(camera.view_angle, 20.0);
    let legend = get(address, "/legend.png?height=256");
    assert_eq!(legend.status, 200);
    assert_eq!(png_size(&legend.body).1, 256);

    // A relight: a new pass 1, then views of it.
    let relit = relight(address, b"sigma = 3\nrays = 1000\n");
    assert_eq!(relit.status, 202, "{}", relit.text());
    let s = wait_ready(address, 2);
    assert_eq!(s["relight"]["sigma"], 3.0);
    assert_eq!(s["relight"]["rays"], 1000);
    let after = get(address, "/render");
    assert_eq!(after.status, 200);
    assert_eq!(after.header("x-meshhaze-generation"), Some("2"));
    assert_ne!(after.body, r.body, "a new medium, the same image");
    stopper.stop();
}

#[test]
fn bad_requests_are_refused_with_what_is_wrong() {
    let (address, stopper) = serve();
    for (target, needle) in [
        ("/render?spp=0", "spp = 0"),
        ("/render?spp=-1", "spp = -1"),
        ("/render?size=0x10", "size = 0x10"),
        ("/render?size=9000x9000", "size = 9000x9000"),
        ("/render?size=abc", "size = abc"),
        ("/render?view_angle=NaN", "view_angle = NaN"),
        (
            "/render?camera_position=inf,0,0",
            "camera_position = inf,0,0",
        ),
        (
            "/render?camera_position=1,2",
            "camera_position = 1,2: three finite numbers",
        ),
        ("/render?kappa_render=-2", "kappa_render = -2"),
        ("/render?exposure=1e999", "exposure = 1e999"),
        ("/render?parallel_scale=-1", "parallel_scale = -1"),
        ("/render?format=gif", "format = gif"),
        ("/render?tonemap=x", "tonemap = x"),
        ("/render?zoom=2", "zoom: not a parameter"),
        ("/render?exposure=100", "exposure = 100"),
        ("/render?size=8192x8192&spp=64", "at most 2147483648"),
        ("/legend.png?height=100&height=200", "height: given twice"),
        ("/render?spp=1&spp=2", "given twice"),
        ("/render?view_up=0,0,0", "view-up"),
        ("/scene?size=0x0", "size = 0x0"),
        ("/camera.pvcc?focal_point=nan,0,0", "focal_point = nan,0,0"),
        ("/legend.png?height=10", "height = 10"),
        ("/legend.png?width=10", "width: not a parameter"),
    ] {
        let r = get(address, target);
        assert_eq!(r.status, 400, "{target}: {}", r.text());
        assert!(r.text().contains(needle), "{target}: {}", r.text());
    }
    for target in [
        "/nothing",
        "/../Cargo.toml",
        "/%2e%2e/Cargo.toml",
        "/viewer.js/../../Cargo.toml",
        "//etc/passwd",
        "/src/viewer/page/index.html",
    ] {
        assert_eq!(get(address, target).status, 404, "{target}");
    }
    assert_eq!(exchange(address, "POST", "/render", b"").status, 405);
    assert_eq!(get(address, "/relight").status, 405);
    for (body, needle) in [
        (&b"sigma = \"many\"\n"[..], "relight: line 1"),
        (b"field = \"other.vtk\"\n", "field is not a relight's"),
        (
            b"colormap = \"/etc/passwd\"\n",
            "reads no file a request names",
        ),
        (b"size = [100000, 100000]\n", "size is not a relight's"),
        (b"spp = 4000\n", "spp is not a relight's"),
        (
            b"camera_position = [1, 2, 3]\n",
            "camera_position is not a relight's",
        ),
        (b"rays = 100000000000\n", "rays = 100000000000: at most"),
        (b"optical = [1000, 1000, 1000]\n", "optical voxels"),
        (b"bins = [1000000, 1000]\n", "direction bins"),
    ] {
        let r = relight(address, body);
        assert_eq!(r.status, 400, "{}", r.text());
        assert!(r.text().contains(needle), "{}", r.text());
    }
    let r = exchange(address, "POST", "/relight", b"sigma = 3\n");
    assert_eq!(
        r.status,
        415,
        "a relight without its content type: {}",
        r.text()
    );
    let r = relight(address, b"sigma = -1\n");
    assert_eq!(r.status, 400, "{}", r.text());
    let r = relight(address, &[0xff, 0xfe]);
    assert_eq!(r.status, 400);
    let huge = vec![b'#'; meshhaze::viewer::MAX_RELIGHT_BYTES + 1];
    assert_eq!(relight(address, &huge).status, 413);
    // Requests that do not come from this viewer's page or a client of its own.
    for (extra, needle) in [
        ("Sec-Fetch-Site: cross-site\r\n", "another site"),
        ("Sec-Fetch-Site: same-site\r\n", "another site"),
    ] {
        let r = exchange_with(address, "GET", "/status", extra, b"");
        assert_eq!(r.status, 403, "{extra}");
        assert!(r.text().contains(needle));
    }
    let mut stream = TcpStream::connect(address).unwrap();
    write!(
        stream,
        "GET /scene HTTP/1.1\r\nHost: attacker.example:80\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut raw = String::new();
    stream.read_to_string(&mut raw).unwrap();
    assert!(raw.starts_with("HTTP/1.1 403"), "{raw}");
    assert!(raw.contains("Host header"));
    let same = exchange_with(
        address,
        "GET",
        "/status",
        "Sec-Fetch-Site: same-origin\r\n",
        b"",
    );
    assert_eq!(same.status, 200);
    // Still serving, the first illumination untouched.
    assert_eq!(status(address)["generation"], 1);
    assert_eq!(get(address, "/render").status, 200);
    stopper.stop();
}

#[test]
fn a_flood_of_moves_renders_only_the_latest() {
    let (address, stopper) = serve();
    // A slow render holds the worker while the moves arrive: the first move stops it.
    let slow = std::thread::spawn(move || get(address, "/render?size=800x800&spp=256"));
    std::thread::sleep(Duration::from_millis(100));
    // A download waits in a slot of its own: the moves neither replace nor stop it.
    let download =
        std::thread::spawn(move || get(address, "/download?size=300x300&spp=16&format=png"));
    std::thread::sleep(Duration::from_millis(20));
    let moves: Vec<_> = (0..24)
        .map(|i| {
            // Each move takes longer than the 5 ms to the next: they pile up.
            let target = format!(
                "/render?camera_position=3,{},0.5&size=300x300&spp=16",
                0.05 * f64::from(i)
            );
            let handle = std::thread::spawn(move || get(address, &target));
            std::thread::sleep(Duration::from_millis(5));
            handle
        })
        .collect();
    // The latest move, well after the others so that none can overtake it.
    std::thread::sleep(Duration::from_millis(100));
    let latest = get(address, "/render?camera_position=3,2,0.5");
    assert_eq!(
        latest.status,
        200,
        "the latest is rendered: {}",
        latest.text()
    );
    let replies: Vec<Reply> = moves.into_iter().map(|h| h.join().unwrap()).collect();
    let download = download.join().unwrap();
    assert_eq!(download.status, 200, "{}", download.text());
    assert_eq!(png_size(&download.body), (300, 300));
    let slow = slow.join().unwrap();
    assert_eq!(slow.status, 503, "{}", slow.text());
    assert!(slow.text().contains("superseded"));
    let rendered = replies.iter().filter(|r| r.status == 200).count();
    let superseded = replies
        .iter()
        .filter(|r| r.status == 503 && r.text().contains("superseded"))
        .count();
    assert_eq!(rendered + superseded, replies.len(), "every move answered");
    assert!(superseded > 0, "no move was superseded");
    assert_eq!(get(address, "/render").status, 200, "still serving");
    stopper.stop();
}

#[test]
fn many_connections_and_a_stalled_one_do_not_stop_the_viewer() {
    let (address, stopper) = serve();
    // A client that sends half a request and waits.
    let mut stalled = TcpStream::connect(address).unwrap();
    stalled.write_all(b"GET /sta").unwrap();
    let clients: Vec<_> = (0..200)
        .map(|_| std::thread::spawn(move || get(address, "/status").status))
        .collect();
    let statuses: Vec<u16> = clients.into_iter().map(|c| c.join().unwrap()).collect();
    assert!(statuses.iter().all(|s| *s == 200), "{statuses:?}");
    assert_eq!(get(address, "/render").status, 200);
    drop(stalled);
    stopper.stop();
}

/// `meshhaze view` as a process: its URL (from stderr) once it serves.
fn spawn_viewer(args: &[&str]) -> (Child, SocketAddr) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_meshhaze"))
        .arg("view")
        .args(args)
        .args(["--no-browser", "--port", "0", "-q"])
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let address = loop {
        let line = lines.next().expect("the viewer printed its URL").unwrap();
        if let Some(at) = line.find("http://") {
            let rest = &line[at + 7..];
            break rest[..rest.find('/').unwrap()].parse().unwrap();
        }
    };
    std::thread::spawn(move || lines.for_each(drop));
    (child, address)
}

fn run_ok(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_meshhaze"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_served_exr_is_the_command_line_s_bytes_and_ctrl_c_ends_the_viewer() {
    let dir = tempfile::tempdir().unwrap();
    let lit = dir.path().join("lit.mhi");
    let lit = lit.to_str().unwrap();
    let flags = ["--rays", "3000", "--size", "40x30", "--spp", "2"];
    let cli_exr = dir.path().join("cli.exr");
    run_ok(
        &[
            &[FIELD][..],
            &flags,
            &["--save-illumination", lit, "-o", cli_exr.to_str().unwrap()],
        ]
        .concat(),
    );
    let (mut child, address) =
        spawn_viewer(&[&[FIELD][..], &flags, &["--illumination", lit]].concat());
    wait_ready(address, 1);
    let served = get(address, "/render?format=exr");
    assert_eq!(
        served.body,
        std::fs::read(&cli_exr).unwrap(),
        "the served view"
    );

    // Another view: the scene the page downloads renders the same bytes from the command line.
    let view = "camera_position=2.5,-1,1.5&view_angle=40&spp=3&kappa_render=0.5";
    let served = get(address, &format!("/render?{view}&format=exr"));
    assert_eq!(served.status, 200);
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, get(address, &format!("/scene?{view}")).body).unwrap();
    let from_scene = dir.path().join("scene.exr");
    run_ok(&[
        "--scene",
        scene.to_str().unwrap(),
        "--illumination",
        lit,
        "-q",
        "-o",
        from_scene.to_str().unwrap(),
    ]);
    assert_eq!(
        served.body,
        std::fs::read(&from_scene).unwrap(),
        "the moved view"
    );

    // Ctrl-C: a clean end.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    let start = Instant::now();
    let exit = loop {
        if let Some(exit) = child.try_wait().unwrap() {
            break exit;
        }
        assert!(start.elapsed() < Duration::from_secs(20), "still running");
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(exit.success(), "{exit:?}");
}

#[test]
fn the_viewer_refuses_what_it_cannot_show_before_it_starts() {
    for (flags, needle) in [
        (&["-o", "x.png"][..], "-o: the viewer"),
        (&["--orbit", "4"][..], "--orbit"),
        (&["--method", "pathtrace"][..], "--method pathtrace"),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_meshhaze"))
            .args(["view", FIELD, "--no-browser", "--port", "0"])
            .args(flags)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{flags:?}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains(needle),
            "{flags:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

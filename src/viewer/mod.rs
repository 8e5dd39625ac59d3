//! The viewer: an HTTP server (tiny_http) on one prepared [`Renderer`], so that every camera
//! move is a pass 2 alone. It owns the routes, the render queue and the relight:
//!
//! - `GET /`, `/viewer.js`, `/viewer.css`: the page, shipped inside the binary; nothing else
//!   is ever read from the file system.
//! - `GET /render?...`: one view as PNG or EXR (the parameters of [`query`]); a parameter
//!   left out takes the served scene's value. An EXR is the bytes `meshhaze ... -o x.exr`
//!   writes for the same view. `GET /download?...` is the same as an attachment, rendered in
//!   a slot of its own that views neither replace nor stop.
//! - `GET /scene?...` (the scene as TOML, readable by `--scene`), `GET /camera.pvcc?...`
//!   (the camera as a ParaView camera file), `GET /legend.png?height=H`, `GET /status`
//!   (JSON: the illumination's progress and the served view).
//! - `POST /relight` with scene-file entries (colour map, bands, lights, medium) in its body
//!   (`Content-Type: application/toml`): a new pass 1, with its progress in `/status`.
//!
//! Each request is answered on a thread of its own and the worker never writes to a socket,
//! so no client, however slow, holds up another. Bound to loopback, the viewer answers only
//! requests whose `Host` names it and refuses cross-site ones (`Sec-Fetch-Site`), so a web
//! page elsewhere cannot drive it. One worker renders: it holds at most one waiting render,
//! one waiting download and one waiting relight. A newer render replaces the waiting one
//! (answered 503, superseded) and stops the render in progress at its next row (also
//! answered 503), so a flood of moves renders only the latest with bounded memory and a
//! move never waits for a long render of an older view. Relights go first, then downloads.

pub mod query;

use std::io::Read;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, RwLock};
use std::time::Instant;

use tiny_http::{Header, Request, Response, Server, StatusCode};

use crate::error::{Error, Result};
use crate::image::Image;
use crate::io::image::{display_pixels, encode_png};
use crate::legend::Legend;
use crate::renderer::{Field, Progress, Renderer, View};
use crate::scene::{Scene, SceneSpec};
use crate::surface::Surfaces;
use query::{
    Format, ViewQuery, new_file, parse_relight, parse_view, spec_with_view, with_absolute_paths,
};

const PAGE: &str = include_str!("page/index.html");
const SCRIPT: &str = include_str!("page/viewer.js");
const STYLE: &str = include_str!("page/viewer.css");

/// The largest relight body read (scene-file entries).
pub const MAX_RELIGHT_BYTES: usize = 64 * 1024;
/// The heights of a legend image served.
pub const LEGEND_HEIGHTS: std::ops::RangeInclusive<usize> = 64..=4096;

/// Where the viewer listens.
#[derive(Debug, Clone, Copy)]
pub struct Address {
    pub host: std::net::IpAddr,
    /// 0: any free port.
    pub port: u16,
}

/// A running viewer: its server and what it shares with the worker that renders.
pub struct Viewer {
    server: Arc<Server>,
    shared: Arc<Shared>,
    address: SocketAddr,
}

/// Stops a viewer from another thread (a Ctrl-C handler).
#[derive(Clone)]
pub struct Stopper {
    server: Arc<Server>,
    shared: Arc<Shared>,
}

impl Stopper {
    /// Ends [`Viewer::run`]: no new request is taken, the render in progress stops, and
    /// waiting ones are answered 503.
    pub fn stop(&self) {
        self.shared.stopping.store(true, Ordering::SeqCst);
        self.shared.wake.notify_all();
        self.server.unblock();
    }
}

/// What the served scene is: the renderer views come from (None until the first
/// illumination ends, or if it failed), the scene it renders, and its generation.
struct Current {
    renderer: Option<Arc<Renderer>>,
    scene: Arc<Scene>,
    /// Which illumination the renderer holds (1 for the first, +1 for each relight).
    generation: u64,
}

/// The worker's waiting jobs: the latest render, the latest download, the latest relight.
#[derive(Default)]
struct Queue {
    render: Option<RenderJob>,
    download: Option<RenderJob>,
    relight: Option<Box<Scene>>,
}

struct RenderJob {
    query: ViewQuery,
    request: Request,
}

/// The illumination's state as `/status` reports it.
#[derive(Debug, Clone, Default)]
struct Status {
    /// `illuminating`, `ready` or `failed`.
    state: &'static str,
    stage: String,
    /// Why the last relight failed.
    message: String,
    seconds: f64,
}

struct Shared {
    current: RwLock<Current>,
    queue: Mutex<Queue>,
    wake: Condvar,
    status: Mutex<Status>,
    done: AtomicU64,
    total: AtomicU64,
    stopping: AtomicBool,
    field: Field,
    surfaces: Option<Arc<Surfaces>>,
    /// The `Host` values a request must carry (loopback only; None: any).
    hosts: Option<Vec<String>>,
}

impl Viewer {
    /// Binds the server and starts the worker. A renderer not yet illuminated is illuminated
    /// first by the worker (pass 1, its progress in `/status`); requests for views wait
    /// for it.
    pub fn start(renderer: Renderer, address: Address) -> Result<Viewer> {
        let bind = SocketAddr::new(address.host, address.port);
        let server = Server::http(bind).map_err(|e| {
            Error::Usage(format!(
                "cannot listen on {bind}: {e} (--port 0 takes any free port)"
            ))
        })?;
        let address = server
            .server_addr()
            .to_ip()
            .expect("an HTTP server on an IP address");
        let port = address.port();
        let hosts = address.ip().is_loopback().then(|| {
            vec![
                address.to_string(),
                format!("localhost:{port}"),
                format!("127.0.0.1:{port}"),
                format!("[::1]:{port}"),
            ]
        });
        let illuminated = renderer.is_illuminated();
        let scene = Arc::new(renderer.scene().clone());
        let shared = Arc::new(Shared {
            current: RwLock::new(Current {
                renderer: None,
                scene,
                generation: 0,
            }),
            queue: Mutex::new(Queue::default()),
            wake: Condvar::new(),
            status: Mutex::new(Status {
                state: "illuminating",
                ..Status::default()
            }),
            done: AtomicU64::new(0),
            total: AtomicU64::new(0),
            stopping: AtomicBool::new(false),
            field: renderer.field().clone(),
            surfaces: renderer.surfaces().cloned(),
            hosts,
        });
        {
            let shared = Arc::clone(&shared);
            std::thread::Builder::new()
                .name("meshhaze-render".into())
                .spawn(move || {
                    shared.guarded(|| shared.publish(renderer, illuminated));
                    shared.work();
                })
                .map_err(|e| Error::Usage(format!("cannot start the render thread: {e}")))?;
        }
        Ok(Viewer {
            server: Arc::new(server),
            shared,
            address,
        })
    }

    /// The address the server listens on (with the port chosen where 0 was asked).
    pub fn address(&self) -> SocketAddr {
        self.address
    }

    /// The page's URL.
    pub fn url(&self) -> String {
        format!("http://{}/", self.address)
    }

    pub fn stopper(&self) -> Stopper {
        Stopper {
            server: Arc::clone(&self.server),
            shared: Arc::clone(&self.shared),
        }
    }

    /// Answers requests until stopped ([`Stopper::stop`]), each on a thread of its own. A
    /// pass 1 in progress is left to the process's end.
    pub fn run(self) {
        for request in self.server.incoming_requests() {
            if self.shared.stopping.load(Ordering::SeqCst) {
                send_text(request, 503, "the viewer is stopping");
                break;
            }
            let shared = Arc::clone(&self.shared);
            let spawned = std::thread::Builder::new()
                .name("meshhaze-request".into())
                .spawn(move || shared.answer(request));
            if spawned.is_err() {
                // No thread to answer on: the request is dropped, which tiny_http answers 500.
                continue;
            }
        }
        self.shared.stopping.store(true, Ordering::SeqCst);
        self.shared.wake.notify_all();
        let waiting = std::mem::take(&mut *self.shared.queue.lock().expect("not poisoned"));
        for job in [waiting.render, waiting.download].into_iter().flatten() {
            send_text(job.request, 503, "the viewer is stopping");
        }
    }
}

impl Shared {
    fn status(&self) -> Status {
        self.status.lock().expect("not poisoned").clone()
    }

    fn set_status(&self, state: &'static str, stage: &str, message: &str, seconds: f64) {
        *self.status.lock().expect("not poisoned") = Status {
            state,
            stage: stage.into(),
            message: message.into(),
            seconds,
        };
    }

    /// Runs a job; a panic (a bug) fails that job, not the viewer. A render's request,
    /// dropped while unwinding, is answered 500 by tiny_http; a pass 1 says so in the status.
    fn guarded(&self, job: impl FnOnce()) {
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(job));
        if outcome.is_err() && self.status().state == "illuminating" {
            self.set_status("failed", "", "pass 1 failed (a bug: see stderr)", 0.0);
        }
    }

    /// Illuminates `renderer` (unless it is) and makes it the one views come from. The
    /// status says ready unless a relight is waiting.
    fn publish(&self, mut renderer: Renderer, illuminated: bool) {
        let start = Instant::now();
        if !illuminated {
            self.set_status("illuminating", "preparing", "", 0.0);
            if let Err(e) = renderer.illuminate(&StatusProgress(self)) {
                self.set_status("failed", "", &e.to_string(), 0.0);
                return;
            }
        }
        let scene = Arc::new(renderer.scene().clone());
        {
            let mut current = self.current.write().expect("not poisoned");
            current.renderer = Some(Arc::new(renderer));
            current.scene = scene;
            current.generation += 1;
        }
        let queue = self.queue.lock().expect("not poisoned");
        if queue.relight.is_none() {
            self.set_status("ready", "", "", start.elapsed().as_secs_f64());
        }
    }

    /// The worker's loop: the waiting relight first, then the waiting download, then the
    /// waiting render.
    fn work(&self) {
        loop {
            let (relight, download, render) = {
                let mut queue = self.queue.lock().expect("not poisoned");
                while queue.render.is_none()
                    && queue.download.is_none()
                    && queue.relight.is_none()
                    && !self.stopping.load(Ordering::SeqCst)
                {
                    queue = self.wake.wait(queue).expect("not poisoned");
                }
                if self.stopping.load(Ordering::SeqCst) {
                    return;
                }
                if let Some(scene) = queue.relight.take() {
                    (Some(scene), None, None)
                } else if let Some(job) = queue.download.take() {
                    (None, Some(job), None)
                } else {
                    (None, None, queue.render.take())
                }
            };
            self.guarded(|| {
                if let Some(scene) = relight {
                    self.relight(*scene);
                }
                if let Some(job) = download {
                    self.render(job, true);
                }
                if let Some(job) = render {
                    self.render(job, false);
                }
            });
        }
    }

    fn relight(&self, scene: Scene) {
        self.set_status("illuminating", "preparing", "", 0.0);
        match Renderer::new(self.field.clone(), self.surfaces.clone(), scene) {
            Ok(renderer) => self.publish(renderer, false),
            Err(e) => self.set_status("failed", "", &e.to_string(), 0.0),
        }
    }

    /// Renders a job's view and hands the image to a thread that sends it: a download as an
    /// attachment, never cancelled by newer views.
    fn render(&self, job: RenderJob, download: bool) {
        let progress = Cancel {
            shared: self,
            download,
        };
        let (renderer, generation) = {
            let current = self.current.read().expect("not poisoned");
            (current.renderer.clone(), current.generation)
        };
        let Some(renderer) = renderer else {
            return send_text(
                job.request,
                503,
                "no illumination (pass 1 has not ended, or failed)",
            );
        };
        let result = renderer
            .render(&job.query.view, &progress)
            .and_then(|rendered| {
                let seconds = rendered.report.pass2.seconds;
                match job.query.format {
                    Format::Png => rendered.png().map(|(bytes, ev)| (bytes, Some(ev), seconds)),
                    Format::Exr => rendered.exr().map(|bytes| (bytes, None, seconds)),
                }
            });
        match result {
            Ok((bytes, ev, seconds)) => {
                let (kind, name) = match job.query.format {
                    Format::Png => ("image/png", "meshhaze.png"),
                    Format::Exr => ("image/x-exr", "meshhaze.exr"),
                };
                let mut response = Response::from_data(bytes)
                    .with_header(header("Content-Type", kind))
                    .with_header(header("Cache-Control", "no-store"))
                    .with_header(header("X-Meshhaze-Pass2-Seconds", &format!("{seconds}")))
                    .with_header(header("X-Meshhaze-Generation", &format!("{generation}")));
                if let Some(ev) = ev {
                    response =
                        response.with_header(header("X-Meshhaze-Exposure", &format!("{ev}")));
                }
                if download {
                    response = response.with_header(header(
                        "Content-Disposition",
                        &format!("attachment; filename=\"{name}\""),
                    ));
                }
                send(job.request, response);
            }
            Err(Error::Stopped(_)) => send_text(job.request, 503, "superseded by a newer view"),
            Err(e) => send_text(job.request, 500, &e.to_string()),
        }
    }

    /// Why a request is refused before its route: a `Host` that does not name this
    /// loopback viewer (a DNS-rebinding page), or a cross-site fetch.
    fn foreign(&self, request: &Request) -> Option<&'static str> {
        if let Some(hosts) = &self.hosts
            && !header_value(request, "Host").is_some_and(|host| hosts.contains(&host))
        {
            return Some("the Host header does not name this viewer");
        }
        match header_value(request, "Sec-Fetch-Site").as_deref() {
            None | Some("same-origin") | Some("none") => None,
            Some(_) => Some("a request from another site"),
        }
    }

    /// Answers one request: the page, the routes, or 404 / 405 / 400 with a message.
    fn answer(&self, request: Request) {
        if let Some(why) = self.foreign(&request) {
            return send_text(request, 403, why);
        }
        let url = request.url().to_string();
        let (path, query) = url.split_once('?').unwrap_or((&url, ""));
        let method = request.method().clone();
        let route = match path {
            "/" | "/index.html" => Some(("GET", Route::Page(PAGE, "text/html; charset=utf-8"))),
            "/viewer.js" => Some(("GET", Route::Page(SCRIPT, "text/javascript; charset=utf-8"))),
            "/viewer.css" => Some(("GET", Route::Page(STYLE, "text/css; charset=utf-8"))),
            "/render" => Some(("GET", Route::Render)),
            "/download" => Some(("GET", Route::Download)),
            "/scene" => Some(("GET", Route::Scene)),
            "/camera.pvcc" => Some(("GET", Route::Camera)),
            "/legend.png" => Some(("GET", Route::Legend)),
            "/status" => Some(("GET", Route::Status)),
            "/relight" => Some(("POST", Route::Relight)),
            _ => None,
        };
        let Some((allowed, route)) = route else {
            return send_text(request, 404, &format!("{path}: no such page"));
        };
        if method.as_str() != allowed {
            let response = Response::from_string(format!("{path}: {allowed} only\n"))
                .with_status_code(405)
                .with_header(header("Allow", allowed));
            return send(request, response);
        }
        let viewing =
            |request: Request, reply: &dyn Fn(ViewQuery, Request)| match self.view_query(query) {
                Ok(q) => reply(q, request),
                Err(message) => send_text(request, 400, &message),
            };
        match route {
            Route::Page(text, kind) => send_typed(request, text.to_string(), kind),
            Route::Render => viewing(request, &|query, request| {
                self.queue(RenderJob { query, request }, false)
            }),
            Route::Download => viewing(request, &|query, request| {
                self.queue(RenderJob { query, request }, true)
            }),
            Route::Scene => viewing(request, &|q, request| {
                let spec = spec_with_view(self.current_scene().spec.clone(), &q.view);
                let toml = with_absolute_paths(spec).to_toml();
                send_typed(request, toml, "application/toml; charset=utf-8");
            }),
            Route::Camera => viewing(request, &|q, request| {
                let xml = crate::io::pvcc::to_xml(&q.view.camera);
                send_typed(request, xml, "application/xml; charset=utf-8");
            }),
            Route::Legend => match self.legend_png(query) {
                Ok(bytes) => {
                    let response =
                        Response::from_data(bytes).with_header(header("Content-Type", "image/png"));
                    send(request, response);
                }
                Err(message) => send_text(request, 400, &message),
            },
            Route::Status => send_typed(request, self.status_json(), "application/json"),
            Route::Relight => self.queue_relight(request),
        }
    }

    fn current_scene(&self) -> Arc<Scene> {
        Arc::clone(&self.current.read().expect("not poisoned").scene)
    }

    /// A view query over the served scene's view.
    fn view_query(&self, query: &str) -> std::result::Result<ViewQuery, String> {
        parse_view(query, &View::of(&self.current_scene()))
    }

    /// Puts a render (or a download) in its slot; the one it replaces is answered 503.
    fn queue(&self, job: RenderJob, download: bool) {
        let replaced = {
            let mut queue = self.queue.lock().expect("not poisoned");
            let slot = if download {
                &mut queue.download
            } else {
                &mut queue.render
            };
            slot.replace(job)
        };
        self.wake.notify_one();
        if let Some(old) = replaced {
            send_text(old.request, 503, "superseded by a newer view");
        }
    }

    /// Reads a relight's entries, resolves the new scene (refusing what does not fit with
    /// 400) and queues it; answers 202 at once.
    fn queue_relight(&self, mut request: Request) {
        let toml = header_value(&request, "Content-Type")
            .is_some_and(|kind| kind.starts_with("application/toml"));
        if !toml {
            return send_text(
                request,
                415,
                "a relight's entries are scene-file TOML: Content-Type: application/toml",
            );
        }
        let too_long = format!("a relight's entries are at most {MAX_RELIGHT_BYTES} bytes");
        if request.body_length().is_some_and(|n| n > MAX_RELIGHT_BYTES) {
            return send_text(request, 413, &too_long);
        }
        let mut body = Vec::new();
        let read = request
            .as_reader()
            .take(MAX_RELIGHT_BYTES as u64 + 1)
            .read_to_end(&mut body);
        if let Err(e) = read {
            return send_text(request, 400, &format!("relight: {e}"));
        }
        if body.len() > MAX_RELIGHT_BYTES {
            return send_text(request, 413, &too_long);
        }
        let over = match parse_relight(&body) {
            Ok(over) => over,
            Err(message) => return send_text(request, 400, &message),
        };
        // Over the relight already waiting, if one is, so that its entries are kept.
        let waiting = self
            .queue
            .lock()
            .expect("not poisoned")
            .relight
            .as_ref()
            .map(|s| s.spec.clone());
        let base = waiting.unwrap_or_else(|| self.current_scene().spec.clone());
        match self.relight_scene(over, base) {
            Ok(scene) => {
                {
                    let mut queue = self.queue.lock().expect("not poisoned");
                    queue.relight = Some(Box::new(scene));
                    self.set_status("illuminating", "queued", "", 0.0);
                }
                self.wake.notify_one();
                let response = Response::from_string("{\"state\":\"illuminating\"}")
                    .with_status_code(202)
                    .with_header(header("Content-Type", "application/json"));
                send(request, response);
            }
            Err(message) => send_text(request, 400, &message),
        }
    }

    /// `base` with a relight's entries over it, resolved.
    fn relight_scene(
        &self,
        over: SceneSpec,
        base: SceneSpec,
    ) -> std::result::Result<Scene, String> {
        if let Some(file) = new_file(&over, &base) {
            return Err(format!(
                "relight: {file}: the viewer reads no file a request names (a preset or photometric file is given when it starts)"
            ));
        }
        let spec = base.overlaid_by(over);
        let bounds = self.surfaces.as_ref().map(|s| s.bounds());
        Scene::resolve(spec, &self.field, bounds).map_err(|e| e.to_string())
    }

    /// The legend alone (`height=H` pixels tall) over the scene's backdrop.
    fn legend_png(&self, query: &str) -> std::result::Result<Vec<u8>, String> {
        let mut height = None;
        for (key, value) in form_urlencoded::parse(query.as_bytes()) {
            match &*key {
                "height" if height.is_some() => return Err("height: given twice".into()),
                "height" => {
                    let h = value
                        .parse::<usize>()
                        .ok()
                        .filter(|h| LEGEND_HEIGHTS.contains(h))
                        .ok_or_else(|| {
                            format!(
                                "height = {value}: from {} to {} pixels",
                                LEGEND_HEIGHTS.start(),
                                LEGEND_HEIGHTS.end()
                            )
                        })?;
                    height = Some(h);
                }
                _ => return Err(format!("{key}: not a parameter (known: height)")),
            }
        }
        let height = height.unwrap_or(512);
        let scene = self.current_scene();
        let legend = Legend {
            title: self.field.summary().array,
            transfer: scene.transfer.clone(),
        };
        let width = (height * 220).div_ceil(512).max(120);
        let blank = Image::of_radiance(width, height, vec![0.0; Image::CHANNELS * width * height]);
        let display = crate::image::display::Display {
            exposure: Some(0.0),
            ..scene.display
        };
        let (rgb, _) =
            display_pixels(&blank, &display, Some(&legend)).map_err(|e| e.to_string())?;
        encode_png(&rgb, width, height).map_err(|e| format!("PNG encoding: {e}"))
    }

    /// `/status`: the illumination's state and progress, and the served view.
    fn status_json(&self) -> String {
        let status = self.status();
        let (generation, scene) = {
            let current = self.current.read().expect("not poisoned");
            (current.generation, Arc::clone(&current.scene))
        };
        let view = View::of(&scene);
        let c = view.camera;
        let spec = &scene.spec;
        let json = serde_json::json!({
            "state": status.state,
            "stage": status.stage,
            "done": self.done.load(Ordering::Relaxed),
            "total": self.total.load(Ordering::Relaxed),
            "message": status.message,
            "seconds": status.seconds,
            "generation": generation,
            "array": self.field.summary().array,
            "view": {
                "camera_position": c.position,
                "focal_point": c.focal_point,
                "view_up": c.view_up,
                "view_angle": c.view_angle,
                "parallel_scale": c.parallel_scale,
                "size": [c.width, c.height],
                "spp": view.spp,
                "kappa_render": view.kappa_render.0,
                "exposure": view.display.exposure,
                "tonemap": view.display.curve.name(),
                "legend": view.legend,
            },
            "relight": {
                "colormap": spec.colormap,
                "sigma": spec.sigma,
                "kappa": spec.kappa.as_ref().map(|k| k.rgb().0),
                "phase": spec.phase.as_ref().map(|p| p.text().to_string()),
                "rays": spec.rays,
            },
            "limits": {
                "max_side": query::MAX_SIDE,
                "max_spp": query::MAX_SPP,
                "max_samples": query::MAX_SAMPLES,
                "legend_heights": [LEGEND_HEIGHTS.start(), LEGEND_HEIGHTS.end()],
            },
        });
        json.to_string()
    }
}

enum Route {
    Page(&'static str, &'static str),
    Render,
    Download,
    Scene,
    Camera,
    Legend,
    Status,
    Relight,
}

/// A render's progress: cancelled when the viewer stops, and for a view (not a download)
/// once a newer render waits.
struct Cancel<'a> {
    shared: &'a Shared,
    download: bool,
}

impl Progress for Cancel<'_> {
    fn start(&self, _: &str, _: u64) {}
    fn advance(&self, _: u64) {}
    fn finish(&self) {}
    fn cancelled(&self) -> bool {
        let shared = self.shared;
        shared.stopping.load(Ordering::Relaxed)
            || (!self.download && shared.queue.lock().expect("not poisoned").render.is_some())
    }
}

/// Pass 1's progress into `/status`.
struct StatusProgress<'a>(&'a Shared);

impl Progress for StatusProgress<'_> {
    fn start(&self, stage: &str, total: u64) {
        self.0.done.store(0, Ordering::Relaxed);
        self.0.total.store(total, Ordering::Relaxed);
        self.0.status.lock().expect("not poisoned").stage = stage.into();
    }
    fn advance(&self, n: u64) {
        self.0.done.fetch_add(n, Ordering::Relaxed);
    }
    fn finish(&self) {}
}

/// A request header's value (the first of that name, any case), in lower case.
fn header_value(request: &Request, name: &str) -> Option<String> {
    request
        .headers()
        .iter()
        .find(|h| h.field.as_str().as_str().eq_ignore_ascii_case(name))
        .map(|h| h.value.as_str().to_ascii_lowercase())
}

fn header(name: &str, value: &str) -> Header {
    Header::from_bytes(name.as_bytes(), value.as_bytes()).expect("ASCII header")
}

/// Sends a response on a thread of its own, so that a client that does not read holds up
/// nothing else (tiny_http writes a connection's responses in order, and with no timeout).
fn send<R: Read + Send + 'static>(request: Request, response: Response<R>) {
    let _ = std::thread::Builder::new()
        .name("meshhaze-send".into())
        .spawn(move || {
            let _ = request.respond(response);
        });
}

fn send_text(request: Request, code: u16, message: &str) {
    let response = Response::from_string(format!("{message}\n"))
        .with_status_code(StatusCode(code))
        .with_header(header("Content-Type", "text/plain; charset=utf-8"));
    send(request, response);
}

fn send_typed(request: Request, body: String, kind: &str) {
    let response = Response::from_string(body)
        .with_header(header("Content-Type", kind))
        .with_header(header("Cache-Control", "no-store"));
    send(request, response);
}

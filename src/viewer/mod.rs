//! The viewer: an HTTP server (tiny_http) on one prepared [`Renderer`], so that every camera
//! move is a pass 2 alone. It owns the routes, the render queue and the relight:
//!
//! - `GET /`, `/viewer.js`, `/viewer.css`: the page, shipped inside the binary; nothing else
//!   is ever read from the file system.
//! - `GET /render?...`: one view as PNG or EXR (the parameters of [`query`]); a parameter
//!   left out takes the served scene's value. An EXR is the bytes `meshhaze ... -o x.exr`
//!   writes for the same view.
//! - `GET /scene?...` (the scene as TOML, readable by `--scene`), `GET /camera.pvcc?...`
//!   (the camera as a ParaView camera file), `GET /legend.png?height=H`, `GET /status`
//!   (JSON: the illumination's progress and the served view).
//! - `POST /relight` with scene-file entries (colour map, bands, lights, medium) in its body:
//!   a new pass 1, with its progress in `/status`.
//!
//! One worker renders: it holds at most one waiting render and one waiting relight, and a
//! newer request replaces the waiting one (answered 503, superseded) and stops the render in
//! progress at its next row (also answered 503), so a flood of moves renders only the latest
//! with bounded memory and a move never waits for a long render of an older view. Relights
//! go first.

pub mod query;

use std::io::Read;
use std::net::SocketAddr;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, RwLock};
use std::thread::JoinHandle;
use std::time::Instant;

use tiny_http::{Header, Request, Response, Server, StatusCode};

use crate::error::{Error, Result};
use crate::image::Image;
use crate::io::image::display_png;
use crate::legend::Legend;
use crate::renderer::{Field, Progress, Renderer, View};
use crate::scene::{Scene, SceneSpec};
use crate::surface::Surfaces;
use query::{
    Format, ViewQuery, new_file, parse_view, refused_by_relight, spec_with_view,
    with_absolute_paths,
};

const PAGE: &str = include_str!("page/index.html");
const SCRIPT: &str = include_str!("page/viewer.js");
const STYLE: &str = include_str!("page/viewer.css");

/// The largest relight body read (scene-file entries).
pub const MAX_RELIGHT_BYTES: usize = 64 * 1024;
/// The tallest legend image served.
const MAX_LEGEND_HEIGHT: usize = 4096;

/// Where the viewer listens.
#[derive(Debug, Clone, Copy)]
pub struct Address {
    pub host: std::net::IpAddr,
    /// 0: any free port.
    pub port: u16,
}

/// A running viewer: its server, the worker that renders, and what both share.
pub struct Viewer {
    server: Arc<Server>,
    shared: Arc<Shared>,
    worker: Option<JoinHandle<()>>,
    address: SocketAddr,
}

/// Stops a viewer from another thread (a Ctrl-C handler).
#[derive(Clone)]
pub struct Stopper {
    server: Arc<Server>,
    shared: Arc<Shared>,
}

impl Stopper {
    /// Ends [`Viewer::run`]: no new request is taken and waiting ones are answered 503.
    pub fn stop(&self) {
        self.shared.stopping.store(true, Ordering::SeqCst);
        self.shared.wake.notify_all();
        self.server.unblock();
    }
}

/// What the served scene is: the renderer views come from (None until the first
/// illumination ends), the scene it renders, and what a relight resolves against.
struct Current {
    renderer: Option<Arc<Renderer>>,
    scene: Arc<Scene>,
    /// Which illumination the renderer holds (1 for the first, +1 for each relight).
    generation: u64,
}

/// The worker's waiting jobs: the latest render and the latest relight.
#[derive(Default)]
struct Queue {
    render: Option<RenderJob>,
    relight: Option<Box<Scene>>,
}

struct RenderJob {
    query: ViewQuery,
    request: Request,
}

/// The illumination's state as `/status` reports it.
#[derive(Debug, Clone, Default, serde::Serialize)]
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
        });
        let worker = {
            let shared = Arc::clone(&shared);
            std::thread::Builder::new()
                .name("meshhaze-render".into())
                .spawn(move || {
                    shared.publish(renderer, illuminated);
                    shared.work();
                })
                .map_err(|e| Error::Usage(format!("cannot start the render thread: {e}")))?
        };
        Ok(Viewer {
            server: Arc::new(server),
            shared,
            worker: Some(worker),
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

    /// Answers requests until stopped ([`Stopper::stop`]).
    pub fn run(mut self) {
        for request in self.server.incoming_requests() {
            if self.shared.stopping.load(Ordering::SeqCst) {
                respond_text(request, 503, "the viewer is stopping");
                break;
            }
            self.shared.answer(request);
        }
        self.shared.stopping.store(true, Ordering::SeqCst);
        self.shared.wake.notify_all();
        let waiting = std::mem::take(&mut *self.shared.queue.lock().expect("not poisoned"));
        if let Some(job) = waiting.render {
            respond_text(job.request, 503, "the viewer is stopping");
        }
        // A render ends within its frame; a pass 1 in progress is left to the process's end.
        if let Some(worker) = self.worker.take()
            && self.shared.status().state != "illuminating"
        {
            let _ = worker.join();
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

    /// Illuminates `renderer` (unless it is) and makes it the one views come from.
    fn publish(&self, mut renderer: Renderer, illuminated: bool) {
        let start = Instant::now();
        if !illuminated {
            self.set_status("illuminating", "preparing", "", 0.0);
            renderer.illuminate(&StatusProgress(self));
        }
        let scene = Arc::new(renderer.scene().clone());
        {
            let mut current = self.current.write().expect("not poisoned");
            current.renderer = Some(Arc::new(renderer));
            current.scene = scene;
            current.generation += 1;
        }
        self.set_status("ready", "", "", start.elapsed().as_secs_f64());
    }

    /// The worker's loop: the waiting relight first, then the waiting render.
    fn work(&self) {
        loop {
            let (relight, render) = {
                let mut queue = self.queue.lock().expect("not poisoned");
                while queue.render.is_none()
                    && queue.relight.is_none()
                    && !self.stopping.load(Ordering::SeqCst)
                {
                    queue = self.wake.wait(queue).expect("not poisoned");
                }
                if self.stopping.load(Ordering::SeqCst) {
                    return;
                }
                match queue.relight.take() {
                    Some(scene) => (Some(scene), None),
                    None => (None, queue.render.take()),
                }
            };
            // A panic (a bug) fails its job, not the viewer: a render's request, dropped while
            // unwinding, is answered 500 by tiny_http; a relight says so in the status.
            let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                if let Some(scene) = relight {
                    self.relight(*scene);
                }
                if let Some(job) = render {
                    self.render(job);
                }
            }));
            if outcome.is_err() && self.status().state == "illuminating" {
                self.set_status("failed", "", "pass 1 failed (a bug: see stderr)", 0.0);
            }
        }
    }

    fn relight(&self, scene: Scene) {
        self.set_status("illuminating", "preparing", "", 0.0);
        match Renderer::new(self.field.clone(), self.surfaces.clone(), scene) {
            Ok(renderer) => self.publish(renderer, false),
            Err(e) => self.set_status("failed", "", &e.to_string(), 0.0),
        }
    }

    fn render(&self, job: RenderJob) {
        let (renderer, generation) = {
            let current = self.current.read().expect("not poisoned");
            (current.renderer.clone(), current.generation)
        };
        let Some(renderer) = renderer else {
            return respond_text(job.request, 503, "no illumination yet");
        };
        let result = renderer
            .render(&job.query.view, &Superseded(self))
            .and_then(|rendered| {
                let seconds = rendered.report.pass2.seconds;
                match job.query.format {
                    Format::Png => rendered
                        .png()
                        .map(|(bytes, ev)| (bytes, "image/png", Some(ev), seconds)),
                    Format::Exr => rendered
                        .exr()
                        .map(|bytes| (bytes, "image/x-exr", None, seconds)),
                }
            });
        match result {
            Ok((bytes, kind, ev, seconds)) => {
                let mut response = Response::from_data(bytes)
                    .with_header(header("Content-Type", kind))
                    .with_header(header("Cache-Control", "no-store"))
                    .with_header(header("X-Meshhaze-Pass2-Seconds", &format!("{seconds}")))
                    .with_header(header("X-Meshhaze-Generation", &format!("{generation}")));
                if let Some(ev) = ev {
                    response =
                        response.with_header(header("X-Meshhaze-Exposure", &format!("{ev}")));
                }
                let _ = job.request.respond(response);
            }
            Err(Error::Stopped(_)) => {
                respond_text(job.request, 503, "superseded by a newer view");
            }
            Err(e) => respond_text(job.request, 500, &e.to_string()),
        }
    }

    /// Answers one request: the page, the routes, or 404 / 405 / 400 with a message.
    fn answer(&self, request: Request) {
        let url = request.url().to_string();
        let (path, query) = url.split_once('?').unwrap_or((&url, ""));
        let method = request.method().clone();
        let route = match path {
            "/" | "/index.html" => Some(("GET", Route::Page(PAGE, "text/html; charset=utf-8"))),
            "/viewer.js" => Some(("GET", Route::Page(SCRIPT, "text/javascript; charset=utf-8"))),
            "/viewer.css" => Some(("GET", Route::Page(STYLE, "text/css; charset=utf-8"))),
            "/render" => Some(("GET", Route::Render)),
            "/scene" => Some(("GET", Route::Scene)),
            "/camera.pvcc" => Some(("GET", Route::Camera)),
            "/legend.png" => Some(("GET", Route::Legend)),
            "/status" => Some(("GET", Route::Status)),
            "/relight" => Some(("POST", Route::Relight)),
            _ => None,
        };
        let Some((allowed, route)) = route else {
            return respond_text(request, 404, &format!("{path}: no such page"));
        };
        if method.as_str() != allowed {
            let response = Response::from_string(format!("{path}: {allowed} only"))
                .with_status_code(405)
                .with_header(header("Allow", allowed));
            let _ = request.respond(response);
            return;
        }
        match route {
            Route::Page(text, kind) => {
                let response =
                    Response::from_string(text).with_header(header("Content-Type", kind));
                let _ = request.respond(response);
            }
            Route::Render => match self.view_query(query) {
                Ok(query) => self.queue_render(RenderJob { query, request }),
                Err(message) => respond_text(request, 400, &message),
            },
            Route::Scene => match self.view_query(query) {
                Ok(q) => {
                    let spec = spec_with_view(self.current_scene().spec.clone(), &q.view);
                    let spec = with_absolute_paths(spec);
                    respond_typed(request, spec.to_toml(), "application/toml; charset=utf-8");
                }
                Err(message) => respond_text(request, 400, &message),
            },
            Route::Camera => match self.view_query(query) {
                Ok(q) => respond_typed(
                    request,
                    crate::io::pvcc::to_xml(&q.view.camera),
                    "application/xml; charset=utf-8",
                ),
                Err(message) => respond_text(request, 400, &message),
            },
            Route::Legend => match self.legend_png(query) {
                Ok(bytes) => {
                    let response =
                        Response::from_data(bytes).with_header(header("Content-Type", "image/png"));
                    let _ = request.respond(response);
                }
                Err(message) => respond_text(request, 400, &message),
            },
            Route::Status => {
                let json = self.status_json();
                respond_typed(request, json, "application/json");
            }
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

    /// Puts a render in the queue; the one it replaces is answered 503.
    fn queue_render(&self, job: RenderJob) {
        let replaced = self.queue.lock().expect("not poisoned").render.replace(job);
        self.wake.notify_one();
        if let Some(old) = replaced {
            respond_text(old.request, 503, "superseded by a newer view");
        }
    }

    /// Reads a relight's entries, resolves the new scene (refusing what does not fit with
    /// 400) and queues it; answers 202 at once.
    fn queue_relight(&self, mut request: Request) {
        if request.body_length().is_some_and(|n| n > MAX_RELIGHT_BYTES) {
            return respond_text(
                request,
                413,
                &format!("a relight's entries are at most {MAX_RELIGHT_BYTES} bytes"),
            );
        }
        let mut body = Vec::new();
        let read = request
            .as_reader()
            .take(MAX_RELIGHT_BYTES as u64 + 1)
            .read_to_end(&mut body);
        if let Err(e) = read {
            return respond_text(request, 400, &format!("relight: {e}"));
        }
        if body.len() > MAX_RELIGHT_BYTES {
            return respond_text(
                request,
                413,
                &format!("a relight's entries are at most {MAX_RELIGHT_BYTES} bytes"),
            );
        }
        match self.relight_scene(&body) {
            Ok(scene) => {
                self.set_status("illuminating", "queued", "", 0.0);
                self.queue
                    .lock()
                    .expect("not poisoned")
                    .relight
                    .replace(Box::new(scene));
                self.wake.notify_one();
                let response = Response::from_string("{\"state\":\"illuminating\"}")
                    .with_status_code(202)
                    .with_header(header("Content-Type", "application/json"));
                let _ = request.respond(response);
            }
            Err(message) => respond_text(request, 400, &message),
        }
    }

    /// The served scene with a relight's entries over it, resolved.
    fn relight_scene(&self, body: &[u8]) -> std::result::Result<Scene, String> {
        let text = std::str::from_utf8(body).map_err(|e| format!("relight: not UTF-8: {e}"))?;
        let over = SceneSpec::parse(text, Path::new("relight")).map_err(|e| e.to_string())?;
        if let Some(entry) = refused_by_relight(&over) {
            return Err(format!(
                "relight: {entry} is chosen when the viewer starts; a relight changes the colour map, bands, lights and medium"
            ));
        }
        let current = self.current_scene();
        if let Some(file) = new_file(&over, &current.spec) {
            return Err(format!(
                "relight: {file}: the viewer reads no file a request names (a preset or photometric file is given when it starts)"
            ));
        }
        let spec = current.spec.clone().overlaid_by(over);
        let bounds = self.surfaces.as_ref().map(|s| s.bounds());
        Scene::resolve(spec, &self.field, bounds).map_err(|e| e.to_string())
    }

    /// The legend alone (`height=H` pixels tall) over the scene's backdrop.
    fn legend_png(&self, query: &str) -> std::result::Result<Vec<u8>, String> {
        let mut height = 512;
        for (key, value) in form_urlencoded::parse(query.as_bytes()) {
            match &*key {
                "height" => {
                    height = value
                        .parse::<usize>()
                        .ok()
                        .filter(|h| (64..=MAX_LEGEND_HEIGHT).contains(h))
                        .ok_or_else(|| {
                            format!("height = {value}: from 64 to {MAX_LEGEND_HEIGHT} pixels")
                        })?;
                }
                _ => return Err(format!("{key}: not a parameter (known: height)")),
            }
        }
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
        display_png(&blank, &display, Some(&legend))
            .map(|(bytes, _)| bytes)
            .map_err(|e| e.to_string())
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
            },
        });
        json.to_string()
    }
}

enum Route {
    Page(&'static str, &'static str),
    Render,
    Scene,
    Camera,
    Legend,
    Status,
    Relight,
}

/// A render's progress: cancelled once a newer render waits, or the viewer stops.
struct Superseded<'a>(&'a Shared);

impl Progress for Superseded<'_> {
    fn start(&self, _: &str, _: u64) {}
    fn advance(&self, _: u64) {}
    fn finish(&self) {}
    fn cancelled(&self) -> bool {
        self.0.stopping.load(Ordering::Relaxed)
            || self.0.queue.lock().expect("not poisoned").render.is_some()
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

fn header(name: &str, value: &str) -> Header {
    Header::from_bytes(name.as_bytes(), value.as_bytes()).expect("ASCII header")
}

fn respond_text(request: Request, code: u16, message: &str) {
    let response = Response::from_string(format!("{message}\n"))
        .with_status_code(StatusCode(code))
        .with_header(header("Content-Type", "text/plain; charset=utf-8"));
    let _ = request.respond(response);
}

fn respond_typed(request: Request, body: String, kind: &str) {
    let response = Response::from_string(body)
        .with_header(header("Content-Type", kind))
        .with_header(header("Cache-Control", "no-store"));
    let _ = request.respond(response);
}

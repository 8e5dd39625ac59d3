//! `meshhaze._native`, the extension the Python package `meshhaze` is built on: a mesh
//! handed over from numpy arrays ([`Mesh`]), a prepared scene ([`Renderer`]: load once,
//! illuminate once, render many views), images encoded as the command line writes them.
//!
//! Options cross over as JSON of the scene file's entries (`meshhaze::scene::SceneSpec`), so
//! that a render from Python is the command line's render of the same options, bit for bit.
//! Every long call runs on a worker thread with the GIL released, while the calling thread
//! reports progress to a Python callback and checks for Ctrl-C (Python sees signals on its
//! main thread only); a Ctrl-C cancels the work at its next row (pass 2) or batch of photons
//! (pass 1) and is raised as KeyboardInterrupt.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

use meshhaze::colour::Rgb;
use meshhaze::error::ErrorClass;
use meshhaze::image::Image;
use meshhaze::image::display::Display;
use meshhaze::io::memory::{self, ArrayIn};
use meshhaze::io::{Association, FieldFile, Lattice, LoadReport, MeshData};
use meshhaze::legend::Legend;
use meshhaze::renderer::{self, Field, Progress, View};
use meshhaze::report::info::FieldInfo;
use meshhaze::scene::{FieldSource, Method, Scene, SceneSpec};
use numpy::{
    IntoPyArray, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;

/// The options of `Renderer.render`: the view's entries, and the seed of its pixels' streams.
fn view_options() -> Vec<&'static str> {
    renderer::VIEW_ENTRIES
        .iter()
        .copied()
        .chain(["seed"])
        .collect()
}

/// A meshhaze error as the Python exception of its class, with meshhaze's message (which
/// names the file and the place): OSError (FileNotFoundError for a missing file) for files
/// that cannot be read or written, ValueError for bad input and bad options.
fn python_error(error: meshhaze::Error) -> PyErr {
    let message = error.to_string();
    match &error {
        meshhaze::Error::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(message)
        }
        _ => match error.class() {
            ErrorClass::Io => PyOSError::new_err(message),
            ErrorClass::BadInput | ErrorClass::Usage => PyValueError::new_err(message),
        },
    }
}

fn usage(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// Scene entries from their JSON (the scene file's names); an unknown entry or a value of
/// the wrong form is refused, naming the entry.
fn spec_of(json: &str, what: &str) -> PyResult<SceneSpec> {
    serde_json::from_str(json).map_err(|e| {
        // serde names the type it expected, not the entry: find the entry that fails alone.
        let entries: serde_json::Map<String, serde_json::Value> =
            serde_json::from_str(json).unwrap_or_default();
        let failing = entries.into_iter().find_map(|(key, value)| {
            let alone =
                serde_json::Value::Object([(key.clone(), value.clone())].into_iter().collect());
            serde_json::from_value::<SceneSpec>(alone)
                .err()
                .map(|e| format!("{key} = {value}: {e}"))
        });
        usage(format!(
            "{what}: {}",
            failing.unwrap_or_else(|| e.to_string())
        ))
    })
}

/// Progress as the worker reports it, read by the calling thread.
#[derive(Default)]
struct Watch {
    stage: Mutex<(String, u64)>,
    done: AtomicU64,
    cancel: AtomicBool,
    finished: Mutex<bool>,
    wake: Condvar,
}

impl Progress for Watch {
    fn start(&self, stage: &str, total: u64) {
        // Under the stage's lock, so that a reader sees a stage with its own count.
        let mut current = self.stage.lock().expect("not poisoned");
        *current = (stage.to_string(), total);
        self.done.store(0, Ordering::Relaxed);
    }

    fn advance(&self, n: u64) {
        self.done.fetch_add(n, Ordering::Relaxed);
    }

    fn finish(&self) {}

    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

impl Watch {
    fn set_finished(&self) {
        *self.finished.lock().expect("not poisoned") = true;
        self.wake.notify_all();
    }

    /// Waits up to `timeout` for the work to finish; whether it has.
    fn wait(&self, timeout: Duration) -> bool {
        let finished = self.finished.lock().expect("not poisoned");
        let (finished, _) = self
            .wake
            .wait_timeout_while(finished, timeout, |done| !*done)
            .expect("not poisoned");
        *finished
    }
}

/// Runs `work` on a worker thread with the GIL released (in a pool of `threads` threads if
/// given; the images do not depend on it). Meanwhile, ten times a second, the calling thread
/// checks for signals and calls `callback(stage, done, total)`; a signal (Ctrl-C) or an
/// exception raised by the callback cancels the work and is raised once it has stopped.
fn run<T: Send>(
    py: Python<'_>,
    callback: Option<&Bound<'_, PyAny>>,
    threads: Option<usize>,
    work: impl FnOnce(&Watch) -> meshhaze::Result<T> + Send,
) -> PyResult<T> {
    let pool = match threads {
        Some(0) => return Err(usage("threads = 0: at least one thread")),
        Some(n) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| PyRuntimeError::new_err(format!("threads = {n}: {e}")))?,
        ),
        None => None,
    };
    let watch = Watch::default();
    std::thread::scope(|scope| {
        let worker = scope.spawn(|| {
            let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| match &pool {
                Some(pool) => pool.install(|| work(&watch)),
                None => work(&watch),
            }));
            watch.set_finished();
            outcome
        });
        let mut raised: Option<PyErr> = None;
        let mut reported = (String::new(), u64::MAX);
        loop {
            let finished = py.detach(|| watch.wait(Duration::from_millis(100)));
            if raised.is_none() {
                let mut check = || -> PyResult<()> {
                    py.check_signals()?;
                    if let Some(callback) = callback {
                        let (stage, total, done) = {
                            let current = watch.stage.lock().expect("not poisoned");
                            let done = watch.done.load(Ordering::Relaxed).min(current.1);
                            (current.0.clone(), current.1, done)
                        };
                        if !stage.is_empty()
                            && (stage.as_str(), done) != (reported.0.as_str(), reported.1)
                        {
                            callback.call1((stage.as_str(), done, total))?;
                            reported = (stage, done);
                        }
                    }
                    Ok(())
                };
                if let Err(e) = check() {
                    watch.cancel.store(true, Ordering::Relaxed);
                    raised = Some(e);
                }
            }
            if finished {
                break;
            }
        }
        let outcome = worker.join().expect("the worker catches its panics");
        if let Some(e) = raised {
            return Err(e);
        }
        match outcome {
            Ok(Ok(value)) => Ok(value),
            Ok(Err(e)) => Err(python_error(e)),
            Err(panic) => {
                let what = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                Err(PyRuntimeError::new_err(format!(
                    "meshhaze stopped on an internal error (a bug; please report it): {what}"
                )))
            }
        }
    })
}

/// The values of a one-dimensional array, in place.
fn contiguous<'a>(
    array: &'a PyReadonlyArray1<'_, u64>,
    name: &str,
    what: &str,
) -> PyResult<&'a [u64]> {
    array
        .as_slice()
        .map_err(|_| usage(format!("{name}: {what} must be a contiguous array")))
}

/// A mesh handed over from arrays: its data as a reader would have read it from a file.
#[pyclass(frozen, module = "meshhaze._native")]
struct Mesh {
    name: PathBuf,
    data: Arc<MeshData>,
}

/// The arrays of a mesh: (name, "point" or "cell", values as tuples x components).
type Arrays<'py> = Vec<(String, String, PyReadonlyArray2<'py, f64>)>;

fn arrays_in(arrays: Arrays<'_>) -> PyResult<Vec<ArrayIn>> {
    arrays
        .into_iter()
        .map(|(name, association, values)| {
            let association = match association.as_str() {
                "point" => Association::Point,
                "cell" => Association::Cell,
                other => {
                    return Err(usage(format!(
                        "array '{name}': association '{other}', not 'point' or 'cell'"
                    )));
                }
            };
            let components = values.shape()[1];
            Ok(ArrayIn {
                name,
                association,
                components,
                values: values.as_array().iter().copied().collect(),
            })
        })
        .collect()
}

#[pymethods]
impl Mesh {
    /// A mesh of cells: points (n, 3), offsets (cells + 1), connectivity, VTK cell types.
    #[staticmethod]
    fn cells(
        name: &str,
        points: PyReadonlyArray2<'_, f64>,
        offsets: PyReadonlyArray1<'_, u64>,
        connectivity: PyReadonlyArray1<'_, u64>,
        types: PyReadonlyArray1<'_, u64>,
        arrays: Arrays<'_>,
    ) -> PyResult<Mesh> {
        if points.shape()[1] != 3 {
            return Err(usage(format!(
                "{name}: points of shape {:?}, not (n, 3)",
                points.shape()
            )));
        }
        let points: Vec<[f64; 3]> = points
            .as_array()
            .rows()
            .into_iter()
            .map(|p| [p[0], p[1], p[2]])
            .collect();
        // The cell list is read in place (the package hands it over contiguous).
        let data = memory::from_cells(
            Path::new(name),
            &points,
            (
                contiguous(&offsets, name, "offsets")?,
                contiguous(&connectivity, name, "connectivity")?,
                contiguous(&types, name, "types")?,
            ),
            arrays_in(arrays)?,
        )
        .map_err(python_error)?;
        Ok(Mesh {
            name: name.into(),
            data: Arc::new(data),
        })
    }

    /// A regular grid: points per axis, origin, spacing.
    #[staticmethod]
    fn lattice(
        name: &str,
        dims: [usize; 3],
        origin: [f64; 3],
        spacing: [f64; 3],
        arrays: Arrays<'_>,
    ) -> PyResult<Mesh> {
        let lattice = Lattice {
            dims,
            origin: origin.into(),
            spacing: spacing.into(),
        };
        let data = memory::from_lattice(Path::new(name), lattice, arrays_in(arrays)?)
            .map_err(python_error)?;
        Ok(Mesh {
            name: name.into(),
            data: Arc::new(data),
        })
    }

    /// The number of nodes (the points, and the centres that splitting hexahedra and
    /// polyhedra added) and of tets the cells became.
    #[getter]
    fn counts(&self) -> (usize, usize) {
        (self.data.nodes.len(), self.data.tets.len())
    }
}

/// Where a field comes from: a file, or a mesh handed over.
enum Source {
    File(PathBuf),
    Memory(PathBuf, Arc<MeshData>),
}

impl Source {
    fn of(source: &Bound<'_, PyAny>) -> PyResult<Source> {
        if let Ok(mesh) = source.cast::<Mesh>() {
            let mesh = mesh.get();
            return Ok(Source::Memory(mesh.name.clone(), Arc::clone(&mesh.data)));
        }
        let path: PathBuf = source
            .extract()
            .map_err(|_| usage("the field: a path, or a mesh (meshhaze.Field, pyvista, meshio)"))?;
        Ok(Source::File(path))
    }

    /// The field as `spec` chooses its array and load options, with what loading decided.
    fn load(&self, spec: &SceneSpec) -> meshhaze::Result<(Field, String)> {
        let file = self.load_file(spec)?;
        let report = LoadReport::of(
            self.name(),
            &file,
            &spec.array_spec()?,
            &spec.load_options(),
        );
        Ok((Field::from(file), report.to_string()))
    }

    /// The field file (a mesh or a grid) as `spec` chooses its array and load options.
    fn load_file(&self, spec: &SceneSpec) -> meshhaze::Result<FieldFile> {
        let array = spec.array_spec()?;
        let options = spec.load_options();
        match self {
            Source::File(path) => FieldFile::load(path, &array, &options),
            Source::Memory(name, data) => FieldFile::from_data(
                name,
                MeshData::clone(data),
                &array,
                &options,
                Duration::ZERO,
            ),
        }
    }

    /// The path, or the name a mesh in memory goes by in messages.
    fn name(&self) -> &Path {
        match self {
            Source::File(path) | Source::Memory(path, _) => path,
        }
    }
}

/// What `meshhaze info` prints of a field, with the window `options` set.
#[pyfunction]
#[pyo3(signature = (source, options = "{}"))]
fn info(py: Python<'_>, source: &Bound<'_, PyAny>, options: &str) -> PyResult<String> {
    let source = Source::of(source)?;
    let mut spec = spec_of(options, "options")?;
    run(py, None, None, |_| {
        let file = source.load_file(&spec)?;
        let field: &dyn FieldSource = match &file {
            FieldFile::Mesh(m) => m,
            FieldFile::Grid(g) => g,
        };
        let transfer = spec.fill_transfer(field)?;
        Ok(FieldInfo::new(&file, transfer).to_string())
    })
}

/// One prepared scene: the field loaded, the scene resolved, the medium built.
#[pyclass(module = "meshhaze._native")]
struct Renderer {
    inner: renderer::Renderer,
    load_report: String,
    /// The JSON report of the last render ("" before one).
    report: String,
}

/// What a rendered image carries besides its radiance: the planes an automatic exposure
/// and the backdrop read, the display and the legend its view chose.
#[pyclass(frozen, module = "meshhaze._native")]
struct Extras {
    width: usize,
    height: usize,
    haze: Vec<f32>,
    see_through: Vec<f32>,
    display: Display,
    legend: Option<Legend>,
}

impl Renderer {
    /// The view `json` asks for over the renderer's scene: only view entries, each over the
    /// scene's (a camera file under the others).
    fn view(&self, json: &str) -> PyResult<View> {
        let over = spec_of(json, "view options")?;
        let options = view_options();
        if let Some(key) = over
            .entries_set()
            .into_iter()
            .find(|k| !options.contains(&k.as_str()))
        {
            return Err(usage(format!(
                "{key} is not a view option: it changes pass 1, so give it to meshhaze.Renderer (view options: {})",
                options.join(", ")
            )));
        }
        if over == SceneSpec::default() {
            return Ok(self.inner.default_view());
        }
        let spec =
            SceneSpec::layered(self.inner.scene().spec.clone(), over).map_err(python_error)?;
        let bounds = self.inner.surfaces().map(|s| s.bounds());
        let scene = Scene::resolve(spec, self.inner.field(), bounds).map_err(python_error)?;
        let view = View::of(&scene);
        view.validate().map_err(python_error)?;
        Ok(view)
    }
}

#[pymethods]
impl Renderer {
    /// Loads the field as the options say (JSON of scene entries over the scene file, if
    /// any), resolves the scene as the command line does (the first look where no scene file
    /// sets the window) and prepares the medium. With `illumination`, its pass-1 entries
    /// are taken and the file is read instead of running pass 1.
    #[new]
    #[pyo3(signature = (source, options = "{}", scene = None, illumination = None, threads = None))]
    fn new(
        py: Python<'_>,
        source: &Bound<'_, PyAny>,
        options: &str,
        scene: Option<PathBuf>,
        illumination: Option<PathBuf>,
        threads: Option<usize>,
    ) -> PyResult<Renderer> {
        let source = Source::of(source)?;
        let mut over = spec_of(options, "options")?;
        if over.field.is_some() || over.series.is_some() {
            return Err(usage(
                "field and series are not options: give the field as the first argument",
            ));
        }
        if let Source::File(path) = &source {
            over.field = Some(path.clone());
        }
        let (mut spec, first_look) =
            SceneSpec::of_run(scene.as_deref(), over, illumination.as_deref())
                .map_err(python_error)?;
        if let Some(option) = spec.many_frames_option() {
            return Err(usage(format!(
                "{}: one view per call here; loop over the views with Renderer.render",
                option.trim_start_matches("--")
            )));
        }
        if let (Some(field), Source::Memory(..)) = (&spec.field, &source) {
            return Err(usage(format!(
                "the scene file names the field {}, and a mesh was given too",
                field.display()
            )));
        }
        run(py, None, threads, |_| {
            let surfaces = renderer::load_surfaces(&spec)?;
            let (field, load_report) = source.load(&spec)?;
            if first_look {
                spec.fill_first_look(&field);
            }
            let scene = Scene::resolve(spec, &field, surfaces.as_ref().map(|s| s.bounds()))?;
            let mut inner = renderer::Renderer::new(field, surfaces, scene)?;
            inner.default_view().validate()?;
            if let Some(path) = &illumination {
                inner.use_illumination(path)?;
            }
            Ok(Renderer {
                inner,
                load_report,
                report: String::new(),
            })
        })
    }

    /// Runs pass 1 (and the node shadows); replaces any illumination.
    #[pyo3(signature = (progress = None, threads = None))]
    fn illuminate(
        &mut self,
        py: Python<'_>,
        progress: Option<&Bound<'_, PyAny>>,
        threads: Option<usize>,
    ) -> PyResult<()> {
        let inner = &mut self.inner;
        run(py, progress, threads, |watch| inner.illuminate(watch))
    }

    /// Whether an illumination is there (run or read) for views to gather.
    #[getter]
    fn is_illuminated(&self) -> bool {
        self.inner.is_illuminated()
    }

    /// Whether the scene's method is the reference path tracer (no pass 1).
    #[getter]
    fn is_path_traced(&self) -> bool {
        self.inner.scene().method == Method::PathTrace
    }

    /// Reads a saved illumination instead of running pass 1 (refused if it was made for
    /// another field, medium, lights or pass-1 settings).
    fn use_illumination(&mut self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let inner = &mut self.inner;
        run(py, None, None, |_| inner.use_illumination(&path))
    }

    /// Saves the illumination for later runs, atomically.
    fn save_illumination(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        meshhaze::io::check_output(&path, &[], "the illumination").map_err(python_error)?;
        let inner = &self.inner;
        run(py, None, None, |_| inner.save_illumination(&path))
    }

    /// Renders a view (JSON of view entries over the scene's): the radiance (H, W, 3)
    /// float32, the extras a display needs, and the run's JSON report. Runs pass 1 first
    /// if none is there (the two-pass method).
    #[pyo3(signature = (view = "{}", progress = None, threads = None))]
    fn render<'py>(
        &mut self,
        py: Python<'py>,
        view: &str,
        progress: Option<&Bound<'py, PyAny>>,
        threads: Option<usize>,
    ) -> PyResult<(Bound<'py, PyArray3<f32>>, Extras, String)> {
        let view = self.view(view)?;
        let traced = self.is_path_traced();
        if !traced && !self.inner.is_illuminated() {
            self.illuminate(py, progress, threads)?;
        }
        let inner = &self.inner;
        let (image, report, legend) = run(py, progress, threads, |watch| {
            if traced {
                let out = inner.path_trace(&view, watch)?;
                Ok((out.image, out.report, inner.legend(&view)))
            } else {
                let out = inner.render(&view, watch)?;
                Ok((out.image, out.report, inner.legend(&view)))
            }
        })?;
        let report = serde_json::to_string(&report).expect("reports serialise");
        self.report.clone_from(&report);
        let Image {
            width,
            height,
            pixels,
            haze,
            see_through,
        } = image;
        let radiance = pixels.into_pyarray(py).reshape([height, width, 3])?;
        let extras = Extras {
            width,
            height,
            haze,
            see_through,
            display: view.display,
            legend,
        };
        Ok((radiance, extras, report))
    }

    /// The JSON report of the last render ("" before one).
    #[getter]
    fn report(&self) -> String {
        self.report.clone()
    }

    /// What loading the field decided (array, time step, cells, values), as printed.
    #[getter]
    fn load_report(&self) -> String {
        self.load_report.clone()
    }

    /// The resolved scene as a scene file (TOML) that `--scene` reads.
    #[getter]
    fn scene(&self) -> String {
        self.inner.scene().spec.to_toml()
    }
}

/// The radiance (H, W, 3) and, where it is a render's own, its extras, as the image the
/// command line writes: the pixels of the array, the planes, display and legend of the
/// render where the array has the render's size. `exposure` (EV) overrides the view's.
fn image_of(
    pixels: &PyReadonlyArray3<'_, f32>,
    extras: Option<&Extras>,
    exposure: Option<f64>,
) -> PyResult<(Image, Display, Option<Legend>)> {
    let shape = pixels.shape();
    if shape[2] != 3 {
        return Err(usage(format!(
            "an image of shape {shape:?}: (height, width, 3) linear radiance"
        )));
    }
    let (height, width) = (shape[0], shape[1]);
    if width == 0 || height == 0 {
        return Err(usage(format!("an image of shape {shape:?} has no pixels")));
    }
    let values: Vec<f32> = pixels.as_array().iter().copied().collect();
    let own = extras.filter(|e| (e.width, e.height) == (width, height));
    let mut image = Image::of_radiance(width, height, values);
    let (mut display, legend) = match own {
        Some(e) => {
            image.haze.clone_from(&e.haze);
            image.see_through.clone_from(&e.see_through);
            (e.display, e.legend.clone())
        }
        None => (Display::default(), None),
    };
    if let Some(ev) = exposure {
        if !ev.is_finite() {
            return Err(usage(format!("exposure = {ev}: a finite EV")));
        }
        display.exposure = Some(ev);
    }
    Ok((image, display, legend))
}

/// The image's bytes as a file of `format` ("png" or "exr") holds them, with the EV a PNG
/// used (None for an EXR).
#[pyfunction]
#[pyo3(signature = (pixels, format, extras = None, exposure = None))]
fn encode<'py>(
    py: Python<'py>,
    pixels: PyReadonlyArray3<'py, f32>,
    format: &str,
    extras: Option<&Extras>,
    exposure: Option<f64>,
) -> PyResult<(Bound<'py, PyBytes>, Option<f64>)> {
    let (image, display, legend) = image_of(&pixels, extras, exposure)?;
    let (bytes, ev) = match format {
        "png" => {
            let (rgb, ev) = meshhaze::io::image::display_pixels(&image, &display, legend.as_ref())
                .map_err(python_error)?;
            let bytes = meshhaze::io::image::encode_png(&rgb, image.width, image.height)
                .map_err(|e| PyRuntimeError::new_err(format!("PNG encoding: {e}")))?;
            (bytes, Some(ev))
        }
        "exr" => {
            let bytes = meshhaze::io::image::encode_exr(&image)
                .map_err(|e| PyRuntimeError::new_err(format!("EXR encoding: {e}")))?;
            (bytes, None)
        }
        other => return Err(usage(format!("format '{other}': png or exr"))),
    };
    Ok((PyBytes::new(py, &bytes), ev))
}

/// Writes the image to `path` (.png displayed, .exr linear radiance), atomically; the EV a
/// PNG used.
#[pyfunction]
#[pyo3(signature = (pixels, path, extras = None, exposure = None))]
fn write(
    pixels: PyReadonlyArray3<'_, f32>,
    path: PathBuf,
    extras: Option<&Extras>,
    exposure: Option<f64>,
) -> PyResult<Option<f64>> {
    meshhaze::io::check_output(&path, &["png", "exr"], "the image").map_err(python_error)?;
    let (image, display, legend) = image_of(&pixels, extras, exposure)?;
    meshhaze::io::image::write_image(&path, &image, &display, legend.as_ref()).map_err(python_error)
}

/// A colour as the command line writes it ("#RRGGBB", "R:G:B" linear, or a number), as
/// linear (r, g, b).
#[pyfunction]
fn parse_colour(text: &str) -> PyResult<(f64, f64, f64)> {
    let Rgb([r, g, b]) = Rgb::parse(text).map_err(python_error)?;
    Ok((r, g, b))
}

/// Whether meshhaze itself reads `text` as a colour map: a built-in map's name (or alias),
/// a preset file, or one colour.
#[pyfunction]
fn is_colour_map(text: &str) -> bool {
    meshhaze::scene::colour_map(text).is_ok()
}

/// The names of the built-in colour maps, as ParaView names them.
#[pyfunction]
fn colormap_names() -> Vec<String> {
    meshhaze::io::preset::built_in_names()
}

#[pymodule]
fn _native(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add_class::<Mesh>()?;
    module.add_class::<Renderer>()?;
    module.add_class::<Extras>()?;
    module.add_function(wrap_pyfunction!(info, module)?)?;
    module.add_function(wrap_pyfunction!(encode, module)?)?;
    module.add_function(wrap_pyfunction!(write, module)?)?;
    module.add_function(wrap_pyfunction!(parse_colour, module)?)?;
    module.add_function(wrap_pyfunction!(colormap_names, module)?)?;
    module.add_function(wrap_pyfunction!(is_colour_map, module)?)?;
    module.add("SCENE_ENTRIES", SceneSpec::entry_names())?;
    module.add("VERSION", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

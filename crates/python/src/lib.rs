//! # gargantua (Python) — the renderer as a Python module
//!
//! Depends on the command line's library half and the crates below it; nothing depends
//! on it.
//!
//! `pip install .` at the repository root builds this crate with maturin into the module
//! `gargantua` (see `pyproject.toml` and `docs/python.md`):
//!
//! - `gargantua.presets()`: the built-in preset names.
//! - `gargantua.Scene(preset_or_path=None)`: a scene file, an image Gargantua wrote, or a
//!   preset (default: the default preset, as `gargantua render`). `scene[key] = value` is
//!   `--set key=value` (the same validation, the same messages, raised as `ValueError`),
//!   `scene[key]` reads any key of the resolved scene, `scene.to_toml()` is what
//!   `gargantua scene` prints.
//! - `scene.render(width, height, spp, backend)`: a dict of numpy arrays (colour, 8-bit
//!   sRGB, physical channels); `scene.save(path, ...)`: the PNG or EXR `gargantua render`
//!   writes, byte for byte.
//! - `gargantua.trace(scene, alpha, beta, path=False)`: the report of `gargantua trace`.
//!
//! Everything goes through the command line's own code (the `gargantua` library: scene
//! loading, back-end choice, trace reports, render statistics; `media::output`: post-
//! processing and files), so Python and the command line give the same pixels and the
//! same messages. Renders run on a thread of their own without the GIL; the calling
//! thread waits, checks for signals every few milliseconds and on Ctrl-C raises the
//! renderer's stop flag (the CPU stops within a row, the GPU within a band) and raises
//! `KeyboardInterrupt`.

use gargantua::{Backend, Failure};
use media::output::{Format, ImageMetadata};
use numpy::ndarray::{Array2, Array3};
use numpy::IntoPyArray;
use pyo3::exceptions::{
    PyFileNotFoundError, PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyTypeError,
    PyUserWarning, PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use pyo3::IntoPyObjectExt;
use render::{Frame, Renderer};
use scene::Scene;
use std::ffi::CString;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The physical channels of a render, as the EXR's channels of the same names. The
/// intensity in physical units (`intensity`) joins them once the physical-units emitter
/// exists: its plane goes into `Frame`, its name here, and the arrays and the EXR carry
/// it without other changes. It is not faked from the relative channels meanwhile.
const CHANNELS: [&str; 3] = ["bolometric", "redshift", "radius"];

fn failure(f: Failure) -> PyErr {
    match f.code {
        2 => PyValueError::new_err(f.message),
        130 => PyKeyboardInterrupt::new_err(f.message),
        _ => PyRuntimeError::new_err(f.message),
    }
}

/// Issues a Python `UserWarning` (shown once per message by default, on stderr).
fn warn(py: Python<'_>, message: &str) -> PyResult<()> {
    let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
    PyErr::warn(py, py.get_type::<PyUserWarning>().as_any(), &text, 1)
}

/// A Python value as the TOML value `--set` would read: bool, int, float, str, lists
/// and tuples (arrays), dicts with str keys (tables), and numpy scalars and arrays (by
/// `tolist()`).
fn toml_from_py(value: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if value.is_none() {
        return Err(PyTypeError::new_err(
            "None is not a scene value: a key takes a number, a string, a bool, a list or a dict",
        ));
    }
    if value.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(value.extract::<bool>()?));
    }
    if value.is_instance_of::<PyInt>() {
        return value
            .extract::<i64>()
            .map(toml::Value::Integer)
            .map_err(|_| PyValueError::new_err(format!("{value} does not fit a 64-bit integer")));
    }
    if value.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(value.extract::<f64>()?));
    }
    if value.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(value.extract::<String>()?));
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for item in value.try_iter()? {
            items.push(toml_from_py(&item?)?);
        }
        return Ok(toml::Value::Array(items));
    }
    if let Ok(d) = value.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!("table keys must be strings, got {k}"))
            })?;
            table.insert(key, toml_from_py(&v)?);
        }
        return Ok(toml::Value::Table(table));
    }
    // numpy scalars and arrays become the Python values they hold.
    if value.hasattr("tolist")? {
        let plain = value.call_method0("tolist")?;
        if !plain.is(value) {
            return toml_from_py(&plain);
        }
    }
    Err(PyTypeError::new_err(format!(
        "{} is not a scene value: a key takes a number, a string, a bool, a list or a dict",
        value.get_type().name()?
    )))
}

/// A TOML value of the scene as a Python value.
fn toml_to_py<'py>(py: Python<'py>, value: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match value {
        toml::Value::String(s) => s.into_bound_py_any(py)?,
        toml::Value::Integer(i) => i.into_bound_py_any(py)?,
        toml::Value::Float(f) => f.into_bound_py_any(py)?,
        toml::Value::Boolean(b) => b.into_bound_py_any(py)?,
        toml::Value::Datetime(d) => d.to_string().into_bound_py_any(py)?,
        toml::Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(toml_to_py(py, item)?)?;
            }
            list.into_any()
        }
        toml::Value::Table(table) => {
            let dict = PyDict::new(py);
            for (k, v) in table {
                dict.set_item(k, toml_to_py(py, v)?)?;
            }
            dict.into_any()
        }
    })
}

/// A JSON value (the trace report, render statistics) as a Python value.
fn json_to_py<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match value {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_bound_py_any(py)?,
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_bound_py_any(py)?
            } else if let Some(u) = n.as_u64() {
                u.into_bound_py_any(py)?
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_bound_py_any(py)?
            }
        }
        Value::String(s) => s.into_bound_py_any(py)?,
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(json_to_py(py, item)?)?;
            }
            list.into_any()
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, v) in map {
                dict.set_item(k, json_to_py(py, v)?)?;
            }
            dict.into_any()
        }
    })
}

fn parse_backend(name: &str) -> PyResult<Backend> {
    match name {
        "cpu" => Ok(Backend::Cpu),
        "gpu" => Ok(Backend::Gpu),
        "auto" => Ok(Backend::Auto),
        other => Err(PyValueError::new_err(format!(
            "backend `{other}`: use \"cpu\" (f64, all cores), \"gpu\" (wgpu compute shaders, f32) or \"auto\" (a hardware GPU if there is one, else the CPU)"
        ))),
    }
}

/// Runs `work` on a thread of its own while this thread waits without the GIL, checking
/// for signals (Ctrl-C) every few milliseconds; a signal's exception (KeyboardInterrupt)
/// raises `stop`, waits for `work` to end and is returned instead of its result.
fn interruptible<T: Send>(
    py: Python<'_>,
    stop: &AtomicBool,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    std::thread::scope(|s| {
        let handle = s.spawn(work);
        let mut wait = Duration::from_micros(500);
        let mut signal: Option<PyErr> = None;
        while !handle.is_finished() {
            py.detach(|| std::thread::sleep(wait));
            wait = (wait * 2).min(Duration::from_millis(20));
            if signal.is_none() {
                if let Err(e) = py.check_signals() {
                    stop.store(true, Ordering::Relaxed);
                    signal = Some(e);
                }
            }
        }
        let out = handle.join().map_err(|_| {
            PyRuntimeError::new_err("gargantua: internal error (the render thread panicked)")
        })?;
        match signal {
            Some(e) => Err(e),
            None => Ok(out),
        }
    })
}

/// A finished render: the film after exposure and bloom (what an EXR holds), with the
/// GPU's tone-mapped picture, and what it takes to write it as `gargantua render` does.
struct Picture {
    /// The scene rendered (the Scene's keys with the size and spp asked for).
    scene: Scene,
    /// The back end asked for.
    asked: Backend,
    /// The back end that rendered, as the files say it: `cpu` or `gpu: DEVICE`.
    label: String,
    frame: Frame,
    /// The GPU's tone-mapped picture in [0, 1] (the CPU tone-maps when encoding).
    display: Option<Vec<[f32; 3]>>,
    stats: serde_json::Value,
    /// The renderer's notes (what it could not do as the scene asks).
    notes: Vec<String>,
}

/// Renders `scene` on `backend` (the command line's `render`, in memory); `stop` ends it
/// early (then the failure has code 130).
fn render_picture(scene: &Scene, asked: Backend, stop: &AtomicBool) -> Result<Picture, Failure> {
    let start = Instant::now();
    let renderer = Renderer::new(scene).map_err(Failure::input)?;
    let notes = renderer.emitters.notes.clone();
    let said = Mutex::new(Vec::new());
    let say = |m: String| said.lock().map(|mut s| s.push(m)).unwrap_or(());
    let gpu_renderer = gargantua::choose_backend(&renderer, asked, false, &say)?;
    let interrupted = |done: usize, total: usize| Failure {
        code: 130,
        message: format!("interrupted after {done} of {total} rows"),
    };
    let (frame, display, backend, device) = match gpu_renderer {
        None => {
            let Some(mut frame) = renderer.render_until(stop, &|_| {}) else {
                return Err(interrupted(0, renderer.height()));
            };
            render::post::post_process(&mut frame, &scene.post);
            (frame, None, "cpu", None)
        }
        Some((r, device)) => {
            let gpu_failure =
                |e: gpu::GpuError| Failure::runtime(format!("GPU render failed: {e}"));
            let mut frame = match r.render(stop, &|_| {}).map_err(gpu_failure)? {
                gpu::Outcome::Complete(frame) => frame,
                gpu::Outcome::Interrupted { done, total } => return Err(interrupted(done, total)),
            };
            let post = r
                .post(&scene.post, Some(&frame.bolometric), true)
                .map_err(gpu_failure)?
                .ok_or_else(|| Failure::runtime("GPU render failed: nothing read back"))?;
            frame.rgb = post.rgb;
            (frame, Some(post.display), "gpu", Some(device))
        }
    };
    let seconds = start.elapsed().as_secs_f64();
    let mut stats = gargantua::stats_json(
        backend,
        device.as_deref(),
        frame.width,
        frame.height,
        &frame.stats,
        seconds,
        &notes,
    );
    let said = said.into_inner().unwrap_or_default();
    if !said.is_empty() {
        stats["backend_choice"] = said.join("; ").into();
    }
    Ok(Picture {
        scene: scene.clone(),
        asked,
        label: match &device {
            Some(d) => format!("gpu: {d}"),
            None => "cpu".into(),
        },
        frame,
        display,
        stats,
        notes,
    })
}

/// The 8-bit sRGB picture, as the PNG holds it.
fn srgb8(p: &Picture) -> Vec<u8> {
    match &p.display {
        // Already tone-mapped: ToneMap::None only clamps, as write_processed does.
        Some(d) => render::display::to_srgb8(d, scene::ToneMapKind::None),
        None => render::display::to_srgb8(&p.frame.rgb, p.scene.post.tone_map),
    }
}

/// A scene: a scene file, an image Gargantua wrote or a preset, with keys set on top
/// (each like `--set KEY=VALUE`).
#[pyclass(name = "Scene", module = "gargantua")]
struct PyScene {
    /// The scene text and where it came from (for messages).
    text: String,
    origin: String,
    /// The keys set, as `--set` assignments, in order.
    overrides: Vec<String>,
    /// The validated scene: `text` with `overrides`.
    scene: Scene,
    /// Notes already given as warnings (each is said once).
    said: Vec<String>,
    /// The last render, which `save` writes when nothing changed since.
    last: Option<Picture>,
}

impl PyScene {
    /// The scene of `self.text` with `overrides`, warning of notes not said before.
    fn load(&mut self, py: Python<'_>, overrides: &[String]) -> PyResult<Scene> {
        let (scene, notes) = Scene::from_toml_with_notes(&self.text, &self.origin, overrides)
            .map_err(|e| failure(e.into()))?;
        self.say(py, &notes)?;
        Ok(scene)
    }

    fn say(&mut self, py: Python<'_>, notes: &[String]) -> PyResult<()> {
        for n in notes {
            if !self.said.contains(n) {
                warn(py, n)?;
                self.said.push(n.clone());
            }
        }
        Ok(())
    }

    /// The scene with the size and samples asked for (as `render --width --height --spp`).
    fn sized(
        &mut self,
        py: Python<'_>,
        width: Option<u32>,
        height: Option<u32>,
        spp: Option<u32>,
    ) -> PyResult<Scene> {
        if width.is_none() && height.is_none() && spp.is_none() {
            return Ok(self.scene.clone());
        }
        let mut overrides = self.overrides.clone();
        for (key, v) in [
            ("image.width", width),
            ("image.height", height),
            ("image.spp", spp),
        ] {
            if let Some(v) = v {
                overrides.push(format!("{key}={v}"));
            }
        }
        self.load(py, &overrides)
    }

    /// Renders `scene` (interruptibly, without the GIL), warns of the renderer's notes
    /// and keeps the picture for `save`.
    fn render_scene(&mut self, py: Python<'_>, scene: Scene, asked: Backend) -> PyResult<()> {
        let stop = AtomicBool::new(false);
        let picture =
            interruptible(py, &stop, || render_picture(&scene, asked, &stop))?.map_err(failure)?;
        let notes = picture.notes.clone();
        self.last = Some(picture);
        self.say(py, &notes)
    }
}

#[pymethods]
impl PyScene {
    /// Scene(preset_or_path=None): a scene file (TOML), a PNG or EXR that Gargantua wrote
    /// (the scene it carries), or a preset name (`gargantua.presets()`); None is the
    /// default preset, as for `gargantua render`.
    #[new]
    #[pyo3(signature = (preset_or_path=None))]
    fn new(py: Python<'_>, preset_or_path: Option<PathBuf>) -> PyResult<Self> {
        let arg = preset_or_path.map(|p| p.to_string_lossy().into_owned());
        let (text, origin) = gargantua::scene_source(arg.as_deref()).map_err(failure)?;
        let mut s = PyScene {
            text,
            origin,
            overrides: Vec::new(),
            scene: Scene::default(),
            said: Vec::new(),
            last: None,
        };
        s.scene = s.load(py, &[])?;
        Ok(s)
    }

    /// scene[key] = value sets a scene key as `--set key=value` does (dotted keys such as
    /// "camera.distance"; value a number, string, bool, list or dict). A misspelt key or
    /// an invalid value raises ValueError naming it; the scene is then unchanged.
    fn __setitem__(&mut self, py: Python<'_>, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let key = key.trim();
        if key.contains('=') {
            return Err(PyValueError::new_err(format!(
                "`{key}`: a key has no `=`; use scene[\"camera.distance\"] = 50"
            )));
        }
        let assignment = format!("{key}={}", toml_from_py(value)?);
        // A key set again replaces its earlier setting (and those of its sub-keys).
        let mut overrides: Vec<String> = self
            .overrides
            .iter()
            .filter(|o| {
                let k = o.split_once('=').map_or("", |(k, _)| k.trim());
                k != key && !k.starts_with(&format!("{key}."))
            })
            .cloned()
            .collect();
        overrides.push(assignment);
        self.scene = self.load(py, &overrides)?;
        self.overrides = overrides;
        Ok(())
    }

    /// scene[key]: the value of a key of the resolved scene (every default filled in),
    /// a dict for a section, None for an optional key that is not set. A key the scene
    /// does not have raises ValueError, with a did-you-mean.
    fn __getitem__<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let key = key.trim();
        let table = toml::Table::try_from(self.scene.resolved())
            .map_err(|e| PyRuntimeError::new_err(format!("internal: {e}")))?;
        let mut value: Option<&toml::Value> = None;
        let mut cursor = Some(&table);
        for part in key.split('.').map(str::trim) {
            value = cursor.and_then(|t| t.get(part));
            cursor = value.and_then(|v| v.as_table());
        }
        if let Some(v) = value {
            return toml_to_py(py, v);
        }
        // Not written out: an optional key that is not set, or no key at all. Setting it
        // tells which, with the message `--set` gives for a key that does not exist.
        let mut probe = table.clone();
        let unknown = match scene::apply_override(&mut probe, &format!("{key}=0")) {
            Err(e) => Some(e),
            Ok(()) => Scene::from_table(probe)
                .err()
                .filter(|e| e.message.starts_with("unknown key")),
        };
        match unknown {
            Some(e) => Err(failure(e.into())),
            None => Ok(py.None().into_bound(py)),
        }
    }

    /// The resolved scene as TOML, as `gargantua scene` prints it: every default written
    /// out; rendering it draws the same picture.
    fn to_toml(&self) -> String {
        self.scene.resolved().to_toml()
    }

    /// The keys set so far, as `--set` assignments: `gargantua render ORIGIN --set ...`
    /// with these renders the same scene.
    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.overrides.clone()
    }

    /// Where the scene came from: "preset NAME" or the file's path.
    #[getter]
    fn origin(&self) -> String {
        self.origin.clone()
    }

    /// Statistics of the last render (as `gargantua render --stats` writes them: back
    /// end, size, spp, rays, steps, seconds, fates, notes), or None before one.
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.last {
            Some(p) => json_to_py(py, &p.stats),
            None => Ok(py.None().into_bound(py)),
        }
    }

    /// An independent copy (keys set on it do not change this one).
    fn copy(&self) -> Self {
        PyScene {
            text: self.text.clone(),
            origin: self.origin.clone(),
            overrides: self.overrides.clone(),
            scene: self.scene.clone(),
            said: self.said.clone(),
            last: None,
        }
    }

    fn __copy__(&self) -> Self {
        self.copy()
    }

    fn __repr__(&self) -> String {
        let sets: String = self
            .overrides
            .iter()
            .map(|o| format!(" --set {o}"))
            .collect();
        format!("<gargantua.Scene {}{sets}>", self.origin)
    }

    /// render(width=None, height=None, spp=None, backend="cpu") renders the scene (the
    /// size and samples default to the scene's image.width, image.height, image.spp) and
    /// returns a dict of numpy arrays, row 0 at the top:
    /// - "rgb": H × W × 3 float32, linear sRGB after exposure and bloom, before tone
    ///   mapping (the EXR's R, G, B);
    /// - "srgb8": H × W × 3 uint8, tone-mapped 8-bit sRGB (the PNG's pixels);
    /// - "bolometric", "redshift", "radius": H × W float32, the EXR's physical channels.
    /// backend: "cpu", "gpu" or "auto", as `gargantua render --backend`. The GIL is
    /// released while rendering; Ctrl-C stops it and raises KeyboardInterrupt.
    #[pyo3(signature = (width=None, height=None, spp=None, backend="cpu"))]
    fn render<'py>(
        &mut self,
        py: Python<'py>,
        width: Option<u32>,
        height: Option<u32>,
        spp: Option<u32>,
        backend: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let asked = parse_backend(backend)?;
        let scene = self.sized(py, width, height, spp)?;
        self.render_scene(py, scene, asked)?;
        let p = self.last.as_ref().expect("just rendered");
        let (w, h) = (p.frame.width, p.frame.height);
        let shape_err =
            |e: numpy::ndarray::ShapeError| PyRuntimeError::new_err(format!("internal: {e}"));
        let out = PyDict::new(py);
        let rgb: Vec<f32> = p.frame.rgb.iter().flatten().copied().collect();
        out.set_item(
            "rgb",
            Array3::from_shape_vec((h, w, 3), rgb)
                .map_err(shape_err)?
                .into_pyarray(py),
        )?;
        out.set_item(
            "srgb8",
            Array3::from_shape_vec((h, w, 3), srgb8(p))
                .map_err(shape_err)?
                .into_pyarray(py),
        )?;
        let planes = [&p.frame.bolometric, &p.frame.redshift, &p.frame.radius];
        for (name, plane) in CHANNELS.iter().zip(planes) {
            if plane.len() == w * h {
                out.set_item(
                    *name,
                    Array2::from_shape_vec((h, w), plane.clone())
                        .map_err(shape_err)?
                        .into_pyarray(py),
                )?;
            }
        }
        Ok(out)
    }

    /// save(path, width=None, height=None, spp=None, backend=None) writes the picture as
    /// `gargantua render -o PATH` does, through the same code: the format from the
    /// extension (.png: tone-mapped 8-bit sRGB; .exr: linear colour and the physical
    /// channels), the resolved scene and the back end in the file's metadata, written to a
    /// temporary name and renamed. An extension the command line cannot write raises
    /// ValueError.
    ///
    /// What is written: the picture of the last render() when no key changed since and
    /// the size, spp and back end given (None: the last render's) are its own; otherwise
    /// the scene is rendered first (None: the scene's size and spp, the CPU).
    #[pyo3(signature = (path, width=None, height=None, spp=None, backend=None))]
    fn save(
        &mut self,
        py: Python<'_>,
        path: PathBuf,
        width: Option<u32>,
        height: Option<u32>,
        spp: Option<u32>,
        backend: Option<&str>,
    ) -> PyResult<()> {
        Format::from_path(&path).map_err(PyValueError::new_err)?;
        media::output::check_output_directory(&path).map_err(PyFileNotFoundError::new_err)?;
        let last = self.last.as_ref().map(|p| {
            (
                p.asked,
                p.scene.image.width,
                p.scene.image.height,
                p.scene.image.spp,
            )
        });
        let asked = match (backend, last) {
            (Some(b), _) => parse_backend(b)?,
            (None, Some((b, ..))) => b,
            (None, None) => Backend::Cpu,
        };
        let scene = match last {
            Some((_, w, h, n)) => self.sized(
                py,
                Some(width.unwrap_or(w)),
                Some(height.unwrap_or(h)),
                Some(spp.unwrap_or(n)),
            )?,
            None => self.sized(py, width, height, spp)?,
        };
        let fresh = self
            .last
            .as_ref()
            .is_some_and(|p| p.scene == scene && p.asked == asked);
        if !fresh {
            // Not the last render: the size and spp asked for, else the scene's own.
            let scene = self.sized(py, width, height, spp)?;
            self.render_scene(py, scene, asked)?;
        }
        let p = self.last.as_ref().expect("rendered");
        let meta = ImageMetadata::new(&p.scene, p.label.clone());
        py.detach(|| {
            media::output::write_processed(
                &p.frame,
                p.display.as_deref(),
                p.scene.post.tone_map,
                &meta,
                &path,
            )
        })
        .map_err(PyOSError::new_err)
    }
}

/// presets() -> list of the built-in preset names (`gargantua presets`).
#[pyfunction]
fn presets() -> Vec<&'static str> {
    scene::presets::PRESETS.iter().map(|(n, _)| *n).collect()
}

/// trace(scene, alpha, beta, path=False) traces the ray at image-plane coordinates
/// (alpha, beta), in M, backwards from the scene's camera and returns the report
/// `gargantua trace` prints, as a dict: fate, steps, final position, closest approach,
/// |H|, the drift of E, L_z and Carter's Q, disk crossings, escape direction and
/// deflection; with path=True also "path", the points (t, x, y, z) after every step.
#[pyfunction]
#[pyo3(signature = (scene, alpha, beta, path=false))]
fn trace<'py>(
    py: Python<'py>,
    scene: PyRef<'py, PyScene>,
    alpha: f64,
    beta: f64,
    path: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let s = scene.scene.clone();
    drop(scene);
    let report = py
        .detach(|| gargantua::trace::report(&s, alpha, beta, path))
        .map_err(failure)?;
    json_to_py(py, &report)
}

/// Gargantua: black holes as general relativity says they look (docs/python.md).
#[pymodule]
#[pyo3(name = "gargantua")]
fn gargantua_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // As the command line does: without a desktop session Mesa's Vulkan device-select
    // layer prints "XDG_RUNTIME_DIR is invalid" twice whenever an adapter is probed
    // (backend "gpu" or "auto"); the layer only orders devices. Set through os.environ,
    // so Python's view of the environment stays the process's.
    let environ = m.py().import("os")?.getattr("environ")?;
    if !environ.contains("XDG_RUNTIME_DIR")? {
        environ.call_method1("setdefault", ("NODEVICE_SELECT", "1"))?;
    }
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("DEFAULT_PRESET", scene::presets::DEFAULT_PRESET)?;
    m.add_class::<PyScene>()?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add_function(wrap_pyfunction!(trace, m)?)?;
    Ok(())
}

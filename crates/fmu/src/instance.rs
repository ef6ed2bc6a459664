//! One FMU instance on the [`Simulation`] facade: the scene in the FMU's resources, its
//! variables by value reference (the inputs, then every output column, in the order of
//! [`Simulation::variables`] — the order `simulate --fmu` writes into modelDescription.xml),
//! the communication steps, and the messages sent through the importer's logger.

use std::ffi::{CStr, CString};
use std::path::{Path, PathBuf};

use flexbody_runtime::simulation::{Simulation, SimulationError, Snapshot};

use crate::types::{ComponentEnvironment, Logger, Status};

/// The scene's file name inside the FMU's `resources/` folder.
pub const SCENE_FILE: &str = "scene.toml";

/// What a value reference names.
#[derive(Debug, Clone)]
enum Var {
    /// An input, by name.
    Input(String),
    /// Column `column` of output `output` (index into the recorder's outputs).
    Output { output: usize, column: usize },
}

/// Where an instance is in the FMI 2.0 co-simulation state machine (FMI 2.0 standard,
/// section 4.2.4): which calls it accepts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// After fmi2Instantiate or fmi2Reset (`set_up`: fmi2SetupExperiment was called).
    Instantiated {
        /// fmi2SetupExperiment was called.
        set_up: bool,
    },
    /// Between fmi2EnterInitializationMode and fmi2ExitInitializationMode.
    Initialization,
    /// After fmi2ExitInitializationMode: fmi2DoStep is allowed.
    Stepping,
    /// After fmi2Terminate: only fmi2GetReal, fmi2Reset and fmi2FreeInstance.
    Terminated,
}

impl Phase {
    /// The state as the messages name it.
    fn describe(self) -> &'static str {
        match self {
            Phase::Instantiated { set_up: false } => {
                "instantiated (after fmi2Instantiate or fmi2Reset, before fmi2SetupExperiment)"
            }
            Phase::Instantiated { set_up: true } => {
                "set up (after fmi2SetupExperiment, before fmi2EnterInitializationMode)"
            }
            Phase::Initialization => "in initialization mode",
            Phase::Stepping => "in step mode (after fmi2ExitInitializationMode)",
            Phase::Terminated => "terminated (after fmi2Terminate)",
        }
    }
}

/// What `fmi2GetFMUstate` keeps: the facade's snapshot and the state-machine phase.
pub struct SavedState {
    snapshot: Snapshot,
    phase: Phase,
}

/// An instance: the simulation, its variables and the importer's logger.
pub struct Instance {
    name: CString,
    logger: Logger,
    env: ComponentEnvironment,
    scene: PathBuf,
    sim: Simulation,
    vars: Vec<Var>,
    /// An input was set before the first step: the start is taken again at the end of the
    /// initialization (docs/embedding-fmu.md).
    set_before_start: bool,
    /// The state machine's phase.
    phase: Phase,
}

/// The folder of a `file:` URI (`file:///a/b`, `file:/a/b`, `%20` escapes decoded), or the
/// text itself if it is a plain path.
pub fn resource_folder(location: &str) -> PathBuf {
    let path = location
        .strip_prefix("file://localhost")
        .or_else(|| location.strip_prefix("file://"))
        .or_else(|| location.strip_prefix("file:"))
        .unwrap_or(location);
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let (Some(h), Some(l)) = (hex(bytes[i + 1]), hex(bytes[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    PathBuf::from(String::from_utf8_lossy(&out).into_owned())
}

impl Instance {
    /// Opens the scene `resources/scene.toml` of the FMU; the error is the facade's message.
    pub fn open(
        name: &str,
        resources: &Path,
        logger: Logger,
        env: ComponentEnvironment,
    ) -> Result<Instance, String> {
        let scene = resources.join(SCENE_FILE);
        missing_body_file(resources, &scene)?;
        let sim = Simulation::from_scene_file(&scene).map_err(|e| e.to_string())?;
        let vars = variables(&sim);
        Ok(Instance {
            name: CString::new(name.replace('\0', "")).unwrap_or_default(),
            logger,
            env,
            scene,
            sim,
            vars,
            set_before_start: false,
            phase: Phase::Instantiated { set_up: false },
        })
    }

    /// Logs that `call` is not allowed in the present phase, with what to call instead, and
    /// returns fmi2Error (the instance is unchanged).
    fn out_of_order(&self, call: &str) -> Status {
        let next = match (call, self.phase) {
            (_, Phase::Terminated) => "call fmi2Reset to start over".to_string(),
            ("fmi2EnterInitializationMode", Phase::Instantiated { set_up: false }) => {
                "call fmi2SetupExperiment (startTime = 0) first".to_string()
            }
            (_, Phase::Instantiated { .. } | Phase::Initialization) => format!(
                "{call} is allowed after fmi2ExitInitializationMode: call {}",
                match self.phase {
                    Phase::Instantiated { set_up: false } => {
                        "fmi2SetupExperiment, fmi2EnterInitializationMode and \
                         fmi2ExitInitializationMode first"
                    }
                    Phase::Instantiated { set_up: true } => {
                        "fmi2EnterInitializationMode and fmi2ExitInitializationMode first"
                    }
                    _ => "fmi2ExitInitializationMode first",
                }
            ),
            (_, Phase::Stepping) => {
                "the initialization is over; call fmi2Reset to start over".to_string()
            }
        };
        self.log(
            Status::Error,
            &format!(
                "{call}: not allowed while the FMU is {}; {next}",
                self.phase.describe()
            ),
        )
    }

    /// The state machine's phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Sends `message` to the importer's logger with `status` (category `logStatusError` for
    /// errors, `logStatusWarning` for warnings, else `logAll`) and returns `status`.
    pub fn log(&self, status: Status, message: &str) -> Status {
        let Some(logger) = self.logger else {
            return status;
        };
        let category = match status {
            Status::Error | Status::Fatal => c"logStatusError",
            Status::Warning | Status::Discard => c"logStatusWarning",
            _ => c"logAll",
        };
        let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the importer's logger with its own environment pointer; the message is
        // passed through "%s" so that a '%' in it is not read as a format.
        unsafe {
            logger(
                self.env,
                self.name.as_ptr(),
                status,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            )
        };
        status
    }

    /// Logs the facade's error `e` and returns fmi2Error.
    fn fail(&self, what: &str, e: &SimulationError) -> Status {
        self.log(Status::Error, &format!("{what}: {e}"))
    }

    /// `fmi2SetupExperiment`: the FMU starts at t = 0 (the scene's start).
    pub fn setup(&mut self, start: f64) -> Status {
        if !matches!(self.phase, Phase::Instantiated { .. }) {
            return self.out_of_order("fmi2SetupExperiment");
        }
        if start != 0.0 {
            return self.log(
                Status::Error,
                &format!(
                    "fmi2SetupExperiment: start time {start} s; the scene starts at t = 0 s \
                     (give startTime = 0)"
                ),
            );
        }
        self.phase = Phase::Instantiated { set_up: true };
        Status::Ok
    }

    /// `fmi2EnterInitializationMode`: after fmi2SetupExperiment.
    pub fn enter_initialization(&mut self) -> Status {
        if self.phase != (Phase::Instantiated { set_up: true }) {
            return self.out_of_order("fmi2EnterInitializationMode");
        }
        self.phase = Phase::Initialization;
        Status::Ok
    }

    /// `fmi2ExitInitializationMode`: inputs set before the first step enter the start.
    pub fn exit_initialization(&mut self) -> Status {
        if self.phase != Phase::Initialization {
            return self.out_of_order("fmi2ExitInitializationMode");
        }
        if self.set_before_start {
            if self.sim.steps_taken() != 0 {
                return self.log(
                    Status::Error,
                    &format!(
                        "fmi2ExitInitializationMode: the FMU's time is {} s, not 0 (a restored \
                         state after steps): inputs enter the start at t = 0 only; call \
                         fmi2Reset to start over",
                        self.sim.time()
                    ),
                );
            }
            if let Err(e) = self.sim.start_again() {
                return self.fail("fmi2ExitInitializationMode", &e);
            }
            self.set_before_start = false;
        }
        self.phase = Phase::Stepping;
        Status::Ok
    }

    /// `fmi2Terminate`: after fmi2ExitInitializationMode; outputs stay readable.
    pub fn terminate(&mut self) -> Status {
        if self.phase != Phase::Stepping {
            return self.out_of_order("fmi2Terminate");
        }
        self.phase = Phase::Terminated;
        Status::Ok
    }

    /// `fmi2Reset`: the scene opened again; the FMU is instantiated (set it up again).
    pub fn reset(&mut self) -> Status {
        match Simulation::from_scene_file(&self.scene) {
            Ok(sim) => {
                self.sim = sim;
                self.set_before_start = false;
                self.phase = Phase::Instantiated { set_up: false };
                Status::Ok
            }
            Err(e) => self.fail("fmi2Reset", &e),
        }
    }

    /// The variable of value reference `vr`; `call` names the FMI function in the message.
    fn var(&self, call: &str, vr: u32) -> Result<&Var, Status> {
        self.vars.get(vr as usize).ok_or_else(|| {
            self.log(
                Status::Error,
                &format!(
                    "{call}: value reference {vr} is out of range: the FMU has {} variables \
                     (value references 0 … {}, see its modelDescription.xml)",
                    self.vars.len(),
                    self.vars.len().saturating_sub(1)
                ),
            )
        })
    }

    /// `fmi2GetReal` of one variable: an input's present value, or an output column at the
    /// present time (its last recorded row).
    pub fn get(&mut self, vr: u32) -> Result<f64, Status> {
        if matches!(self.phase, Phase::Instantiated { .. }) {
            return Err(self.log(
                Status::Error,
                &format!(
                    "fmi2GetReal: not allowed while the FMU is {}; values are readable from \
                     fmi2EnterInitializationMode on",
                    self.phase.describe()
                ),
            ));
        }
        match self.var("fmi2GetReal", vr)?.clone() {
            Var::Input(name) => self
                .sim
                .input(&name)
                .map_err(|e| self.fail("fmi2GetReal", &e)),
            Var::Output { output, column } => self.output_now(output, column),
        }
    }

    fn output_now(&self, output: usize, column: usize) -> Result<f64, Status> {
        let rec = self.sim.recorder();
        let (t, now) = (rec.times().last().copied(), self.sim.time());
        if t.is_none_or(|t| (t - now).abs() > 1e-9 * self.sim.step_size()) {
            return Err(self.log(
                Status::Error,
                &format!(
                    "fmi2GetReal: no output row at t = {now} s (the scene records its outputs \
                     every {} steps); make the communication points multiples of that, or set \
                     `[simulation] output_every = 1`",
                    self.sim.built().output_every
                ),
            ));
        }
        let (spec, values) = rec
            .outputs()
            .nth(output)
            .expect("an output of the recorder");
        let w = spec.columns.len();
        Ok(values[values.len() - w + column])
    }

    /// `fmi2SetReal` of one variable (inputs only).
    pub fn set(&mut self, vr: u32, value: f64) -> Status {
        if self.phase == Phase::Terminated {
            return self.out_of_order("fmi2SetReal");
        }
        let name = match self.var("fmi2SetReal", vr) {
            Ok(Var::Input(name)) => name.clone(),
            Ok(Var::Output { .. }) => {
                return self.log(
                    Status::Error,
                    &format!("fmi2SetReal: value reference {vr} is an output, not an input"),
                )
            }
            Err(s) => return s,
        };
        match self.sim.set_input(&name, value) {
            Ok(()) => {
                if self.phase != Phase::Stepping {
                    self.set_before_start = true;
                }
                Status::Ok
            }
            Err(e) => self.fail("fmi2SetReal", &e),
        }
    }

    /// `fmi2DoStep` from `t` over `h_comm` \[s\]: a whole number of the scene's steps h.
    pub fn do_step(&mut self, t: f64, h_comm: f64) -> Status {
        if self.phase != Phase::Stepping {
            return self.out_of_order("fmi2DoStep");
        }
        let (now, h) = (self.sim.time(), self.sim.step_size());
        if (t - now).abs() > 1e-9 * h {
            return self.log(
                Status::Error,
                &format!(
                    "fmi2DoStep: the communication point {t} s is not the FMU's time {now} s \
                     (restore a saved FMU state to go back)"
                ),
            );
        }
        let n = h_comm / h;
        if !(h_comm.is_finite() && h_comm > 0.0) || (n - n.round()).abs() > 1e-6 {
            return self.log(
                Status::Error,
                &format!(
                    "fmi2DoStep: the communication step {h_comm} s is not a positive whole \
                     number of the scene's step h = {h} s (`[simulation] step`)"
                ),
            );
        }
        for _ in 0..n.round() as usize {
            if let Err(e) = self.sim.step() {
                return self.fail("fmi2DoStep", &e);
            }
        }
        Status::Ok
    }

    /// The time of the present state \[s\].
    pub fn time(&self) -> f64 {
        self.sim.time()
    }

    /// A saved state (`fmi2GetFMUstate`): the facade's snapshot and the phase.
    pub fn save(&mut self) -> Result<SavedState, Status> {
        let phase = self.phase;
        self.sim
            .save()
            .map(|snapshot| SavedState { snapshot, phase })
            .map_err(|e| self.fail("fmi2GetFMUstate", &e))
    }

    /// Back to a saved state (`fmi2SetFMUstate`), its phase included.
    pub fn restore(&mut self, s: &SavedState) -> Status {
        match self.sim.restore(&s.snapshot) {
            Ok(()) => {
                self.phase = s.phase;
                Status::Ok
            }
            Err(e) => self.fail("fmi2SetFMUstate", &e),
        }
    }
}

/// The message when a body file the packaged scene names is not in the FMU's resources (an
/// FMU copied incompletely or edited): the FMU is incomplete, export it again.
fn missing_body_file(resources: &Path, scene: &Path) -> Result<(), String> {
    let Ok(text) = std::fs::read_to_string(scene) else {
        return Ok(()); // the facade's message names the missing scene file
    };
    let Ok(table) = text.parse::<toml::Table>() else {
        return Ok(()); // the facade's message names the bad line
    };
    let files = table
        .get("body")
        .and_then(|b| b.as_array())
        .into_iter()
        .flatten()
        .filter_map(|b| b.get("file").and_then(|f| f.as_str()));
    for file in files {
        if !resources.join(file).is_file() {
            return Err(format!(
                "the FMU is incomplete: resources/{file} (a body file of resources/{SCENE_FILE}) \
                 is missing from {}; export the FMU again with `simulate <scene> --fmu <out.fmu>`",
                resources.display()
            ));
        }
    }
    Ok(())
}

/// The value references of `sim`: [`Simulation::variables`] in order (inputs, then output
/// columns).
fn variables(sim: &Simulation) -> Vec<Var> {
    let mut vars: Vec<Var> = sim
        .inputs()
        .iter()
        .map(|i| Var::Input(i.name.clone()))
        .collect();
    for (output, (spec, _)) in sim.recorder().outputs().enumerate() {
        vars.extend((0..spec.columns.len()).map(|column| Var::Output { output, column }));
    }
    vars
}

/// A C string argument as text (empty for null).
///
/// # Safety
/// `p` is null or a NUL-terminated string.
pub unsafe fn text(p: *const std::ffi::c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: the caller's promise
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

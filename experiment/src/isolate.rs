//! `--isolate`: each FMU in a process of its own. A third-party FMU that crashes (SIGSEGV,
//! abort) then ends its own process only: the master reports "instance 'plant' crashed with
//! SIGSEGV in fmi2DoStep at t = 1.234 s" and keeps the results up to then.
//!
//! The worker is this program (`hil-runner isolate-worker FMU INSTANCE INTERFACE`): it loads
//! the FMU and answers the [`CoSimUnit`] calls on its standard input and output, one binary
//! request and one answer at a time (little-endian, no allocation per call on either side
//! beyond the value arrays).

use crate::fmi::{
    CoSimUnit, Fmu, FmuError, Interface, MeSolver, ModelInfo, Status, StepEnd, UnitOptions,
};
use crate::loader::CallLogTarget;
use anyhow::{Context, Result};
use cosim::unit::{EventSample, EventWatch, WatchedValues};
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

const SETUP: u8 = 1;
const ENTER_INIT: u8 = 2;
const EXIT_INIT: u8 = 3;
const TERMINATE: u8 = 4;
const SET_REAL: u8 = 5;
const GET_REAL: u8 = 6;
const SET_INT: u8 = 7;
const GET_INT: u8 = 8;
const SET_BOOL: u8 = 9;
const GET_BOOL: u8 = 10;
const DO_STEP: u8 = 11;
const SET_STRING: u8 = 17;
const GET_STRING: u8 = 18;
/// The variables to read at events; the answer to every later `DO_STEP` then carries the
/// step's events.
const WATCH_EVENTS: u8 = 19;

/// The FMI calls a worker may name in an error (an error carries a `&'static str`); new
/// names go at the end, so that a code keeps its meaning.
const CALLS: [&str; 58] = [
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2SetReal",
    "fmi2GetReal",
    "fmi2SetInteger",
    "fmi2GetInteger",
    "fmi2SetBoolean",
    "fmi2GetBoolean",
    "fmi2DoStep",
    "fmi2GetBooleanStatus",
    "fmi2GetRealStatus",
    "fmi2NewDiscreteStates",
    "fmi2GetDerivatives",
    "ModelExchange solver",
    "fmi2SetString",
    "fmi2GetString",
    // FMI 3.0: an FMI 3.0 unit's errors keep their call, so they print fmi3 status names.
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3Terminate",
    "fmi3DoStep",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterEventMode",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3SetFloat64",
    "fmi3GetFloat64",
    "fmi3SetFloat32",
    "fmi3GetFloat32",
    "fmi3SetInt32",
    "fmi3GetInt32",
    "fmi3SetInt64",
    "fmi3GetInt64",
    "fmi3SetBoolean",
    "fmi3GetBoolean",
    "fmi3SetString",
    "fmi3GetString",
    "fmi3SetInt8",
    "fmi3GetInt8",
    "fmi3SetUInt8",
    "fmi3GetUInt8",
    "fmi3SetInt16",
    "fmi3GetInt16",
    "fmi3SetUInt16",
    "fmi3GetUInt16",
    "fmi3SetUInt32",
    "fmi3GetUInt32",
    "fmi3SetUInt64",
    "fmi3GetUInt64",
    "fmi3SetBinary",
    "fmi3GetBinary",
];

fn call_name(op: u8) -> &'static str {
    CALLS
        .get(usize::from(op).wrapping_sub(1))
        .copied()
        .unwrap_or("isolated FMU")
}

fn status_code(s: Status) -> i32 {
    match s {
        Status::Warning => 1,
        Status::Discard => 2,
        Status::Error => 3,
        Status::Fatal => 4,
        Status::Pending => 5,
        Status::Invalid(c) => c,
    }
}

/// What the master passes to a worker besides the FMU: its `UnitOptions` as arguments.
#[derive(Debug, Clone, Default)]
pub struct WorkerOptions {
    /// The master's tolerance.
    pub tolerance: Option<f64>,
    /// The ME solver.
    pub solver: MeSolver,
    /// `--debug-logging`.
    pub debug_logging: bool,
    /// The FMI call log, a file to append to or `-` for standard error.
    pub fmi_log: Option<std::path::PathBuf>,
}

/// A unit whose FMU runs in a worker process.
pub struct IsolatedUnit {
    name: String,
    info: ModelInfo,
    variable_step: bool,
    child: Child,
    to: BufWriter<ChildStdin>,
    from: BufReader<ChildStdout>,
    /// The simulation time of the latest call, for a crash report.
    time: Option<f64>,
    buf: Vec<u8>,
    /// The events the last steps' answers carried, until taken.
    events: Vec<EventSample>,
}

impl IsolatedUnit {
    /// Starts the worker for `instance` of the FMU at `path`.
    pub fn spawn(
        path: &Path,
        instance: &str,
        interface: Interface,
        tolerance: Option<f64>,
        calls: &crate::loader::CallSettings,
    ) -> Result<IsolatedUnit> {
        // The model description is read here, without loading the binary.
        let info =
            Fmu::read_info(path).map_err(|e| anyhow::anyhow!("instance '{instance}': {e}"))?;
        let variable_step = interface == Interface::ModelExchange || info.cs_variable_step;
        let exe = std::env::current_exe().context("finding this program for the FMU's process")?;
        let mut cmd = Command::new(exe);
        cmd.arg("isolate-worker")
            .arg(path)
            .arg(instance)
            .arg(match interface {
                Interface::CoSimulation => "cs",
                Interface::ModelExchange => "me",
            })
            .stdin(Stdio::piped())
            .stdout(Stdio::piped());
        if let Some(t) = tolerance {
            cmd.arg("--tolerance").arg(t.to_string());
        }
        cmd.arg("--solver").arg(calls.solver.name());
        if calls.debug_logging {
            cmd.arg("--debug-logging");
        }
        if let Some(target) = &calls.call_log {
            cmd.arg("--fmi-log").arg(target.arg());
        }
        let mut child = cmd
            .spawn()
            .with_context(|| format!("instance '{instance}': starting its process"))?;
        let to = BufWriter::new(child.stdin.take().context("the worker's input")?);
        let from = BufReader::new(child.stdout.take().context("the worker's output")?);
        let mut unit = IsolatedUnit {
            name: instance.to_string(),
            info,
            variable_step,
            child,
            to,
            from,
            time: None,
            buf: Vec::new(),
            events: Vec::new(),
        };
        // The worker answers once with the outcome of loading and instantiating.
        let mut ok = [0u8; 1];
        if unit.from.read_exact(&mut ok).is_err() || ok[0] != 0 {
            let e = unit.crashed("fmi2Instantiate");
            anyhow::bail!("{e}");
        }
        Ok(unit)
    }

    /// The error for a worker that stopped answering: how its process ended.
    fn crashed(&mut self, call: &'static str) -> FmuError {
        use std::os::unix::process::ExitStatusExt;
        let status = self.child.wait().ok();
        let how = match status.and_then(|s| s.signal()) {
            Some(libc::SIGSEGV) => "crashed with SIGSEGV".to_string(),
            Some(libc::SIGABRT) => "crashed with SIGABRT (abort)".to_string(),
            Some(libc::SIGBUS) => "crashed with SIGBUS".to_string(),
            Some(libc::SIGFPE) => "crashed with SIGFPE".to_string(),
            Some(libc::SIGILL) => "crashed with SIGILL".to_string(),
            Some(s) => format!("was killed by signal {s}"),
            None => match status.and_then(|s| s.code()) {
                Some(c) => format!("exited with status {c}"),
                None => "ended".into(),
            },
        };
        FmuError {
            instance: self.name.clone(),
            call,
            time: self.time,
            status: Status::Fatal,
            message: format!("the FMU's process {how}"),
        }
    }

    /// Sends the request in `self.buf`, reads the answer's status and returns the reader for
    /// its payload.
    fn call(&mut self, op: u8) -> Result<(), FmuError> {
        let sent = self.to.write_all(&self.buf).and_then(|()| self.to.flush());
        let mut head = [0u8; 1];
        if sent.is_err() || self.from.read_exact(&mut head).is_err() {
            return Err(self.crashed(call_name(op)));
        }
        if head[0] == 0 {
            return Ok(());
        }
        // An FmuError: status, call, time, message.
        let read = (|| -> std::io::Result<FmuError> {
            let status = read_i32(&mut self.from)?;
            let call = read_u8(&mut self.from)?;
            let time = read_f64(&mut self.from)?;
            let message = read_string(&mut self.from)?;
            Ok(FmuError {
                instance: self.name.clone(),
                call: call_name(call),
                time: (!time.is_nan()).then_some(time),
                status: Status::from_raw(status).unwrap_or(Status::Error),
                message,
            })
        })();
        Err(read.unwrap_or_else(|_| self.crashed(call_name(op))))
    }

    fn request(&mut self, op: u8) {
        self.buf.clear();
        self.buf.push(op);
    }

    fn put_vrs(&mut self, vrs: &[u32]) {
        self.buf
            .extend_from_slice(&(vrs.len() as u32).to_le_bytes());
        for vr in vrs {
            self.buf.extend_from_slice(&vr.to_le_bytes());
        }
    }

    fn read_into<const N: usize>(
        &mut self,
        op: u8,
        n: usize,
        mut f: impl FnMut(usize, [u8; N]),
    ) -> Result<(), FmuError> {
        let mut b = [0u8; N];
        for i in 0..n {
            if self.from.read_exact(&mut b).is_err() {
                return Err(self.crashed(call_name(op)));
            }
            f(i, b);
        }
        Ok(())
    }
}

impl Drop for IsolatedUnit {
    fn drop(&mut self) {
        // Closing its input ends the worker; it is reaped here.
        let _ = self.to.flush();
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl CoSimUnit for IsolatedUnit {
    fn instance_name(&self) -> &str {
        &self.name
    }
    fn info(&self) -> &ModelInfo {
        &self.info
    }
    fn setup_experiment(
        &mut self,
        start: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<(), FmuError> {
        self.time = Some(start);
        self.request(SETUP);
        for v in [
            start,
            stop.unwrap_or(f64::NAN),
            tolerance.unwrap_or(f64::NAN),
        ] {
            self.buf.extend_from_slice(&v.to_le_bytes());
        }
        self.call(SETUP)
    }
    fn enter_initialization(&mut self) -> Result<(), FmuError> {
        self.request(ENTER_INIT);
        self.call(ENTER_INIT)
    }
    fn exit_initialization(&mut self) -> Result<(), FmuError> {
        self.request(EXIT_INIT);
        self.call(EXIT_INIT)
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        self.request(SET_REAL);
        self.put_vrs(vrs);
        for v in values {
            self.buf.extend_from_slice(&v.to_le_bytes());
        }
        self.call(SET_REAL)
    }
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        self.request(GET_REAL);
        self.put_vrs(vrs);
        self.call(GET_REAL)?;
        self.read_into::<8>(GET_REAL, values.len(), |i, b| {
            values[i] = f64::from_le_bytes(b)
        })
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmuError> {
        self.request(SET_INT);
        self.put_vrs(vrs);
        for v in values {
            self.buf.extend_from_slice(&v.to_le_bytes());
        }
        self.call(SET_INT)
    }
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmuError> {
        self.request(GET_INT);
        self.put_vrs(vrs);
        self.call(GET_INT)?;
        self.read_into::<4>(GET_INT, values.len(), |i, b| {
            values[i] = i32::from_le_bytes(b)
        })
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmuError> {
        self.request(SET_BOOL);
        self.put_vrs(vrs);
        self.buf.extend(values.iter().map(|&v| u8::from(v)));
        self.call(SET_BOOL)
    }
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmuError> {
        self.request(GET_BOOL);
        self.put_vrs(vrs);
        self.call(GET_BOOL)?;
        self.read_into::<1>(GET_BOOL, values.len(), |i, b| values[i] = b[0] != 0)
    }
    fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), FmuError> {
        self.request(SET_STRING);
        self.put_vrs(vrs);
        for v in values {
            put_string(&mut self.buf, v);
        }
        self.call(SET_STRING)
    }
    fn get_string(&mut self, vrs: &[u32], values: &mut [String]) -> Result<(), FmuError> {
        self.request(GET_STRING);
        self.put_vrs(vrs);
        self.call(GET_STRING)?;
        for v in values.iter_mut() {
            *v = read_string(&mut self.from).map_err(|_| self.crashed("fmi2GetString"))?;
        }
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepEnd, FmuError> {
        self.time = Some(t);
        self.request(DO_STEP);
        self.buf.extend_from_slice(&t.to_le_bytes());
        self.buf.extend_from_slice(&h.to_le_bytes());
        self.call(DO_STEP)?;
        let mut end = (0u8, 0.0f64);
        self.read_into::<9>(DO_STEP, 1, |_, b| {
            end = (
                b[0],
                f64::from_le_bytes(b[1..9].try_into().unwrap_or([0; 8])),
            );
        })?;
        let events = (|| -> std::io::Result<()> {
            let n = read_u32(&mut self.from)?;
            for _ in 0..n {
                let time = read_f64(&mut self.from)?;
                let before = read_values(&mut self.from)?;
                let after = read_values(&mut self.from)?;
                self.events.push(EventSample {
                    time,
                    before,
                    after,
                });
            }
            Ok(())
        })();
        if events.is_err() {
            return Err(self.crashed("fmi2DoStep"));
        }
        Ok(match end {
            (1, time) => StepEnd::Terminated { time },
            _ => StepEnd::Completed,
        })
    }
    fn watch_events(&mut self, watch: &EventWatch) -> Result<(), FmuError> {
        self.request(WATCH_EVENTS);
        for vrs in [
            &watch.reals,
            &watch.integers,
            &watch.booleans,
            &watch.strings,
        ] {
            self.put_vrs(vrs);
        }
        self.call(WATCH_EVENTS)
    }
    fn take_events(&mut self) -> Vec<EventSample> {
        std::mem::take(&mut self.events)
    }
    fn terminate(&mut self) -> Result<(), FmuError> {
        self.request(TERMINATE);
        self.call(TERMINATE)
    }
    fn can_vary_step(&self) -> bool {
        self.variable_step
    }
}

fn read_u8(r: &mut impl Read) -> std::io::Result<u8> {
    let mut b = [0u8; 1];
    r.read_exact(&mut b)?;
    Ok(b[0])
}
fn read_u32(r: &mut impl Read) -> std::io::Result<u32> {
    let mut b = [0u8; 4];
    r.read_exact(&mut b)?;
    Ok(u32::from_le_bytes(b))
}
fn read_i32(r: &mut impl Read) -> std::io::Result<i32> {
    Ok(read_u32(r)? as i32)
}
fn read_f64(r: &mut impl Read) -> std::io::Result<f64> {
    let mut b = [0u8; 8];
    r.read_exact(&mut b)?;
    Ok(f64::from_le_bytes(b))
}
/// A string on the wire: its length (u32, little-endian), then its UTF-8 bytes.
fn put_string(buf: &mut Vec<u8>, s: &str) {
    buf.extend_from_slice(&(s.len() as u32).to_le_bytes());
    buf.extend_from_slice(s.as_bytes());
}

fn read_string(r: &mut impl Read) -> std::io::Result<String> {
    let n = read_u32(r)? as usize;
    // Refused rather than cut short: the rest would be read as the next answer.
    if n > 1 << 20 {
        return Err(std::io::Error::other(format!(
            "a string of {n} bytes (limit 1 MiB)"
        )));
    }
    let mut b = vec![0u8; n];
    r.read_exact(&mut b)?;
    Ok(String::from_utf8_lossy(&b).into_owned())
}
/// Watched values on the wire: each type's count and values (Booleans as bytes, strings as
/// [`put_string`] writes them).
fn put_values(buf: &mut Vec<u8>, v: &WatchedValues) {
    buf.extend_from_slice(&(v.reals.len() as u32).to_le_bytes());
    v.reals
        .iter()
        .for_each(|x| buf.extend_from_slice(&x.to_le_bytes()));
    buf.extend_from_slice(&(v.integers.len() as u32).to_le_bytes());
    v.integers
        .iter()
        .for_each(|x| buf.extend_from_slice(&x.to_le_bytes()));
    buf.extend_from_slice(&(v.booleans.len() as u32).to_le_bytes());
    buf.extend(v.booleans.iter().map(|&b| u8::from(b)));
    buf.extend_from_slice(&(v.strings.len() as u32).to_le_bytes());
    v.strings.iter().for_each(|s| put_string(buf, s));
}

fn read_values(r: &mut impl Read) -> std::io::Result<WatchedValues> {
    // Bounded like a request's list: a garbled answer must not allocate without end.
    let count = |r: &mut _| -> std::io::Result<usize> {
        let n = read_u32(r)? as usize;
        if n > 1 << 24 {
            return Err(std::io::Error::other("too many values"));
        }
        Ok(n)
    };
    let n = count(r)?;
    let reals = (0..n).map(|_| read_f64(r)).collect::<Result<_, _>>()?;
    let n = count(r)?;
    let integers = (0..n).map(|_| read_i32(r)).collect::<Result<_, _>>()?;
    let n = count(r)?;
    let booleans = (0..n)
        .map(|_| read_u8(r).map(|b| b != 0))
        .collect::<Result<_, _>>()?;
    let n = count(r)?;
    let strings = (0..n).map(|_| read_string(r)).collect::<Result<_, _>>()?;
    Ok(WatchedValues {
        reals,
        integers,
        booleans,
        strings,
    })
}

/// A request's value-reference list, bounded (a garbled request must not allocate without end).
fn read_vrs(r: &mut impl Read) -> std::io::Result<Vec<u32>> {
    let n = read_u32(r)? as usize;
    if n > 1 << 24 {
        return Err(std::io::Error::other("too many value references"));
    }
    (0..n).map(|_| read_u32(r)).collect()
}

/// The worker: loads the FMU, answers requests until its input closes. Returns the exit code.
pub fn worker(path: &Path, instance: &str, interface: &str, opts: &WorkerOptions) -> i32 {
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    let (mut input, mut out) = (BufReader::new(stdin.lock()), BufWriter::new(stdout.lock()));
    let interface = if interface == "me" {
        Interface::ModelExchange
    } else {
        Interface::CoSimulation
    };
    let call_log = match opts.fmi_log.as_deref().map(CallLogTarget::from_arg) {
        None => None,
        Some(target) => match target.open(true) {
            Ok(log) => Some(log),
            Err(e) => {
                eprintln!("error: instance '{instance}': {e:#}");
                let _ = out.write_all(&[1]).and_then(|()| out.flush());
                return 1;
            }
        },
    };
    let opts = UnitOptions {
        logging_on: log::log_enabled!(target: "fmu", log::Level::Debug),
        debug_logging: opts.debug_logging,
        tolerance: opts.tolerance,
        max_solver_step: None,
        solver: opts.solver,
        call_log,
    };
    let unit = Fmu::load(path).and_then(|f| f.instantiate(instance, interface, &opts));
    let mut unit = match unit {
        Ok(u) => u,
        Err(e) => {
            eprintln!("error: instance '{instance}': {e}");
            let _ = out.write_all(&[1]).and_then(|()| out.flush());
            return 1;
        }
    };
    if out.write_all(&[0]).and_then(|()| out.flush()).is_err() {
        return 1;
    }
    let mut answer = Vec::new();
    loop {
        let Ok(op) = read_u8(&mut input) else {
            return 0; // the master closed the pipe: done
        };
        answer.clear();
        let result = serve(unit.as_mut(), op, &mut input, &mut answer);
        let sent = match result {
            Ok(Ok(())) => out.write_all(&[0]).and_then(|()| out.write_all(&answer)),
            Ok(Err(e)) => {
                let mut b = vec![1u8];
                b.extend_from_slice(&status_code(e.status).to_le_bytes());
                let call = CALLS
                    .iter()
                    .position(|&c| c == e.call)
                    .map_or(0, |i| i as u8 + 1);
                b.push(call);
                b.extend_from_slice(&e.time.unwrap_or(f64::NAN).to_le_bytes());
                put_string(&mut b, &e.message);
                out.write_all(&b)
            }
            Err(_) => return 2, // a garbled request: nothing sensible to answer
        };
        if sent.and_then(|()| out.flush()).is_err() {
            return 0;
        }
    }
}

/// One request; the outer error is a transport failure, the inner the FMU's own.
fn serve(
    unit: &mut dyn CoSimUnit,
    op: u8,
    input: &mut impl Read,
    answer: &mut Vec<u8>,
) -> std::io::Result<Result<(), FmuError>> {
    let opt = |v: f64| (!v.is_nan()).then_some(v);
    Ok(match op {
        SETUP => {
            let (start, stop, tol) = (read_f64(input)?, read_f64(input)?, read_f64(input)?);
            unit.setup_experiment(start, opt(stop), opt(tol))
        }
        ENTER_INIT => unit.enter_initialization(),
        EXIT_INIT => unit.exit_initialization(),
        TERMINATE => unit.terminate(),
        SET_REAL => {
            let vrs = read_vrs(input)?;
            let v: Vec<f64> = (0..vrs.len())
                .map(|_| read_f64(input))
                .collect::<Result<_, _>>()?;
            unit.set_real(&vrs, &v)
        }
        GET_REAL => {
            let vrs = read_vrs(input)?;
            let mut v = vec![0.0; vrs.len()];
            let r = unit.get_real(&vrs, &mut v);
            v.iter()
                .for_each(|x| answer.extend_from_slice(&x.to_le_bytes()));
            r
        }
        SET_INT => {
            let vrs = read_vrs(input)?;
            let v: Vec<i32> = (0..vrs.len())
                .map(|_| read_i32(input))
                .collect::<Result<_, _>>()?;
            unit.set_integer(&vrs, &v)
        }
        GET_INT => {
            let vrs = read_vrs(input)?;
            let mut v = vec![0; vrs.len()];
            let r = unit.get_integer(&vrs, &mut v);
            v.iter()
                .for_each(|x| answer.extend_from_slice(&x.to_le_bytes()));
            r
        }
        SET_BOOL => {
            let vrs = read_vrs(input)?;
            let v: Vec<bool> = (0..vrs.len())
                .map(|_| read_u8(input).map(|b| b != 0))
                .collect::<Result<_, _>>()?;
            unit.set_boolean(&vrs, &v)
        }
        GET_BOOL => {
            let vrs = read_vrs(input)?;
            let mut v = vec![false; vrs.len()];
            let r = unit.get_boolean(&vrs, &mut v);
            answer.extend(v.iter().map(|&b| u8::from(b)));
            r
        }
        SET_STRING => {
            let vrs = read_vrs(input)?;
            let v: Vec<String> = (0..vrs.len())
                .map(|_| read_string(input))
                .collect::<Result<_, _>>()?;
            let refs: Vec<&str> = v.iter().map(String::as_str).collect();
            unit.set_string(&vrs, &refs)
        }
        GET_STRING => {
            let vrs = read_vrs(input)?;
            let mut v = vec![String::new(); vrs.len()];
            let r = unit.get_string(&vrs, &mut v);
            v.iter().for_each(|x| put_string(answer, x));
            r
        }
        DO_STEP => {
            let (t, h) = (read_f64(input)?, read_f64(input)?);
            unit.do_step(t, h).map(|end| {
                let (kind, time) = match end {
                    StepEnd::Completed => (0u8, t + h),
                    StepEnd::Terminated { time } => (1, time),
                };
                answer.push(kind);
                answer.extend_from_slice(&time.to_le_bytes());
                let events = unit.take_events();
                answer.extend_from_slice(&(events.len() as u32).to_le_bytes());
                for e in &events {
                    answer.extend_from_slice(&e.time.to_le_bytes());
                    put_values(answer, &e.before);
                    put_values(answer, &e.after);
                }
            })
        }
        WATCH_EVENTS => {
            let watch = EventWatch {
                reals: read_vrs(input)?,
                integers: read_vrs(input)?,
                booleans: read_vrs(input)?,
                strings: read_vrs(input)?,
            };
            unit.watch_events(&watch)
        }
        _ => return Err(std::io::Error::other("unknown request")),
    })
}

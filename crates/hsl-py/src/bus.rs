//! `hsl.Bus`: a `Sim` behind the virtual Dynamixel bus (`hsl_sim::bus`), served over a pseudo-terminal or TCP,
//! so that a team's robot code (the ROBOTIS dynamixel-sdk, the Darwin-OP framework, its own stack) drives the
//! simulated robot from a Python script, as `hsl-sim serve` does from the shell.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use hsl_dxl::Protocol;
use hsl_sim::bus::serve::{Endpoint, ServeOptions, ServeReport, Server};
use hsl_sim::bus::{At, BusOptions, Cycle, FaultOptions, SimBus, TimeMode};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors;
use crate::sim::PySim;

/// The bus and its transport, until `close()`.
struct Served {
    bus: SimBus,
    server: Server,
}

/// The simulated robot on a virtual Dynamixel bus.
#[pyclass(name = "Bus", module = "hsl")]
pub struct PyBus {
    sim: Py<PySim>,
    served: Mutex<Option<Served>>,
    stop: AtomicBool,
    realtime: bool,
    describe: String,
    port: Option<u16>,
    path: Option<String>,
}

/// Python checks signals at most this often while the bus serves.
const SIGNAL_CHECK: Duration = Duration::from_millis(50);

#[pymethods]
impl PyBus {
    /// `sim` behind a bus of Protocol `protocol` (1: the Darwin-OP framework's, with the CM730 at ID 200 and
    /// the FSR boards; 2: the servos only), served over `transport` `"pty"` (its slave path in `path`, with an
    /// optional stable symlink `link`) or `"tcp"` (`host`:`port`, 0 picks a free port: see `port`).
    /// Lockstep by default: the simulation advances `steps_per_cycle` steps per bus cycle, a cycle being a
    /// SYNC_WRITE (`cycle="sync_write"`, the framework's 8 ms pattern) or `cycle=n` instruction packets;
    /// `realtime=True` steps it on the wall clock instead. The servos power on limp (torque off), as the
    /// firmware does. Nothing is served until `serve()`. Faults for the robot code to survive, seeded by
    /// `fault_seed`: `drop_status` / `corrupt_status` the probability that a status packet is lost / has a bad
    /// checksum; `mute` and `overload` map servo IDs to when the servo goes off the line / shuts down with an
    /// overload alarm: simulated seconds (a float) or `"c500"` (after 500 lockstep cycles); `overload_clear`
    /// maps an overloaded servo's ID to when its overload condition goes away, after which the robot code
    /// recovers it as on the robot (1.0: write torque limit and torque enable again; 2.0: REBOOT). A recording attached to `sim` gets every packet
    /// served on `/bus/packets`. While `serve()` runs the Sim belongs to the bus: read it afterwards.
    #[new]
    #[pyo3(signature = (sim, transport="pty", host="127.0.0.1", port=0, link=None, protocol=1, realtime=false, steps_per_cycle=8, cycle=None, drop_status=0.0, corrupt_status=0.0, mute=None, overload=None, overload_clear=None, fault_seed=0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        sim: Py<PySim>,
        transport: &str,
        host: &str,
        port: u16,
        link: Option<std::path::PathBuf>,
        protocol: u8,
        realtime: bool,
        steps_per_cycle: u32,
        cycle: Option<&Bound<'_, PyAny>>,
        drop_status: f64,
        corrupt_status: f64,
        mute: Option<&Bound<'_, pyo3::types::PyDict>>,
        overload: Option<&Bound<'_, pyo3::types::PyDict>>,
        overload_clear: Option<&Bound<'_, pyo3::types::PyDict>>,
        fault_seed: u64,
    ) -> PyResult<Self> {
        let faults = FaultOptions {
            seed: fault_seed,
            drop_status,
            corrupt_status,
            mute: fault_list(mute, "mute")?,
            overload: fault_list(overload, "overload")?,
            overload_clear: fault_list(overload_clear, "overload_clear")?,
        };
        let protocol = match protocol {
            1 => Protocol::V1,
            2 => Protocol::V2,
            p => {
                return Err(errors::arg_err(format!(
                    "protocol: expected 1 or 2, got {p}"
                )));
            }
        };
        let cycle = match cycle {
            None => Cycle::SyncWrite,
            Some(c) => {
                if let Ok(s) = c.extract::<String>() {
                    if s != "sync_write" {
                        return Err(errors::arg_err(format!(
                            "cycle: expected \"sync_write\" or a number of instruction packets >= 1, got {s:?}"
                        )));
                    }
                    Cycle::SyncWrite
                } else {
                    let n = errors::u64_arg(c, "cycle")?;
                    let n = u32::try_from(n).ok().filter(|&n| n >= 1).ok_or_else(|| {
                        errors::arg_err(format!(
                            "cycle = {n}: expected a number of instruction packets 1..={}",
                            u32::MAX
                        ))
                    })?;
                    Cycle::Transactions(n)
                }
            }
        };
        if steps_per_cycle == 0 {
            return Err(errors::arg_err(
                "steps_per_cycle = 0: expected at least 1 step per bus cycle",
            ));
        }
        let endpoint = match transport {
            "pty" => Endpoint::Pty { link },
            "tcp" => {
                if link.is_some() {
                    return Err(errors::arg_err("link: only for transport=\"pty\""));
                }
                let ip: std::net::IpAddr = host.parse().map_err(|_| {
                    errors::arg_err(format!("host: expected an IP address, got {host:?}"))
                })?;
                Endpoint::Tcp(std::net::SocketAddr::new(ip, port))
            }
            t => {
                return Err(errors::arg_err(format!(
                    "transport: expected \"pty\" or \"tcp\", got {t:?}"
                )));
            }
        };
        let time = if realtime {
            TimeMode::External
        } else {
            TimeMode::Lockstep {
                steps: steps_per_cycle,
                cycle,
            }
        };
        let options = BusOptions {
            protocol,
            time,
            faults,
            ..BusOptions::default()
        };
        let mut bus = {
            let mut s = sim.bind(py).try_borrow_mut()?;
            SimBus::new(&mut s.sim, options).map_err(|e| errors::bus_err(py, &e))?
        };
        // The traffic goes to the Sim's recording when one is attached (`/bus/packets`).
        bus.set_recording(true);
        let server = Server::bind(&endpoint).map_err(|e| errors::bus_err(py, &e))?;
        Ok(PyBus {
            sim,
            describe: server.describe(),
            port: server.local_addr().map(|a| a.port()),
            path: server.pty_path().map(|p| p.display().to_string()),
            served: Mutex::new(Some(Served { bus, server })),
            stop: AtomicBool::new(false),
            realtime,
        })
    }

    /// Serves the robot's bus until `stop()` (from another thread), `seconds` of wall time, or
    /// `sim_seconds` of simulated time (`None`: no bound), with the GIL released; Ctrl-C stops it too
    /// (KeyboardInterrupt, after the bus is left consistent). Returns what was served as a dict (`sim_time`,
    /// `steps`, `instructions`, `replies`, `bytes_in`, `bytes_out`, `clients`, `wall`, `missed_deadlines`,
    /// `max_lag`, `max_reply_latency`, `stopped`). Call it again to go on serving.
    #[pyo3(signature = (seconds=None, sim_seconds=None))]
    fn serve<'py>(
        &self,
        py: Python<'py>,
        seconds: Option<f64>,
        sim_seconds: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        for (name, v) in [("seconds", seconds), ("sim_seconds", sim_seconds)] {
            if v.is_some_and(|v| !(v.is_finite() && v >= 0.0)) {
                return Err(errors::arg_err(format!(
                    "{name} = {}: expected a finite time >= 0 s, or None",
                    v.unwrap_or_default()
                )));
            }
        }
        let mut guard = self
            .served
            .lock()
            .map_err(|_| errors::arg_err("the bus failed in another thread; close it"))?;
        let served = guard
            .as_mut()
            .ok_or_else(|| errors::arg_err("the bus is closed"))?;
        let mut sim_ref = self.sim.bind(py).try_borrow_mut()?;
        let sim = &mut sim_ref.sim;
        self.stop.store(false, Ordering::SeqCst);
        let options = ServeOptions {
            max_sim_time: sim_seconds.map(|t| sim.time() + t),
            ..if self.realtime {
                ServeOptions::realtime()
            } else {
                ServeOptions::lockstep()
            }
        };
        let start = Instant::now();
        let last_check = Mutex::new(Instant::now());
        let interrupt: Mutex<Option<PyErr>> = Mutex::new(None);
        let stop = || {
            if self.stop.load(Ordering::SeqCst)
                || seconds.is_some_and(|s| start.elapsed().as_secs_f64() >= s)
            {
                return true;
            }
            let mut last = last_check.lock().expect("not poisoned");
            if last.elapsed() >= SIGNAL_CHECK {
                *last = Instant::now();
                if let Err(e) = Python::attach(|py| py.check_signals()) {
                    *interrupt.lock().expect("not poisoned") = Some(e);
                    return true;
                }
            }
            false
        };
        let Served { bus, server } = served;
        let result = py.detach(|| server.run(sim, bus, &options, &stop, &mut |_| {}));
        if let Some(e) = interrupt.into_inner().expect("not poisoned") {
            return Err(e);
        }
        let report = result.map_err(|e| errors::bus_err(py, &e))?;
        report_dict(py, &report)
    }

    /// Asks a running `serve()` (in another thread) to return.
    fn stop(&self) {
        self.stop.store(true, Ordering::SeqCst);
    }

    /// Closes the transport (the pseudo-terminal's link is removed). The simulation keeps its state.
    fn close(&self) -> PyResult<()> {
        self.stop.store(true, Ordering::SeqCst);
        let mut guard = self
            .served
            .lock()
            .map_err(|_| errors::arg_err("the bus failed in another thread"))?;
        *guard = None;
        Ok(())
    }

    fn __enter__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    #[pyo3(signature = (*_args))]
    fn __exit__(&self, _args: &Bound<'_, pyo3::types::PyTuple>) -> PyResult<bool> {
        self.close()?;
        Ok(false)
    }

    /// Where the bus listens: `TCP 127.0.0.1:5000` or the pseudo-terminal's path (and link).
    #[getter]
    fn address(&self) -> String {
        self.describe.clone()
    }

    /// The TCP port (`None` for a pseudo-terminal).
    #[getter]
    fn port(&self) -> Option<u16> {
        self.port
    }

    /// The pseudo-terminal's slave path, to open as the serial port (`None` for TCP).
    #[getter]
    fn path(&self) -> Option<String> {
        self.path.clone()
    }

    /// The `Sim` behind the bus.
    #[getter]
    fn sim(&self, py: Python<'_>) -> Py<PySim> {
        self.sim.clone_ref(py)
    }

    fn __repr__(&self) -> String {
        format!(
            "Bus({}, {})",
            self.describe,
            if self.realtime {
                "real time"
            } else {
                "lockstep"
            }
        )
    }
}

/// `{id: when}` of a `mute` / `overload` argument: `when` simulated seconds (a number) or `"cN"` (after N
/// lockstep cycles). The bus checks the IDs and times (`BusBadOptionError`).
fn fault_list(d: Option<&Bound<'_, pyo3::types::PyDict>>, what: &str) -> PyResult<Vec<(u8, At)>> {
    let Some(d) = d else { return Ok(Vec::new()) };
    let mut out = Vec::with_capacity(d.len());
    for (k, v) in d.iter() {
        let id = errors::u64_arg(&k, what)?;
        let id = u8::try_from(id).map_err(|_| {
            errors::arg_err(format!("{what}: ID {id} is not a Dynamixel ID (0..=253)"))
        })?;
        let at = if let Ok(s) = v.extract::<String>() {
            let n = s.strip_prefix('c').and_then(|n| n.parse::<u64>().ok()).ok_or_else(|| {
                errors::arg_err(format!(
                    "{what}[{id}] = {s:?}: expected simulated seconds (a number) or \"cN\" (after N cycles)"
                ))
            })?;
            At::Cycle(n)
        } else {
            let t: f64 = v.extract().map_err(|_| {
                errors::arg_err(format!(
                    "{what}[{id}]: expected simulated seconds (a number) or \"cN\" (after N cycles), got {v}"
                ))
            })?;
            At::Time(t)
        };
        out.push((id, at));
    }
    Ok(out)
}

fn report_dict<'py>(py: Python<'py>, r: &ServeReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("sim_time", r.sim_time)?;
    d.set_item("steps", r.steps)?;
    d.set_item("instructions", r.instructions)?;
    d.set_item("replies", r.replies)?;
    d.set_item("bytes_in", r.bytes_in)?;
    d.set_item("bytes_out", r.bytes_out)?;
    d.set_item("clients", r.clients)?;
    d.set_item("wall", r.wall)?;
    d.set_item("missed_deadlines", r.missed_deadlines)?;
    d.set_item("max_lag", r.max_lag)?;
    d.set_item("max_reply_latency", r.max_reply_latency)?;
    d.set_item("stopped", r.stopped)?;
    let f = &r.faults;
    d.set_item("faults_dropped", f.dropped)?;
    d.set_item("faults_corrupted", f.corrupted)?;
    d.set_item("faults_muted", f.muted)?;
    d.set_item("faults_overloads", f.overloads)?;
    d.set_item("faults_overload_clears", f.overload_clears)?;
    Ok(d)
}

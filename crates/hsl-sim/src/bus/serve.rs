//! The transports of the virtual bus (TCP, one client at a time; a pseudo-terminal) and the serving loop, in
//! lockstep or in real time (feature `serve`, Unix).
//!
//! ```no_run
//! use hsl_sim::Sim;
//! use hsl_sim::bus::{BusOptions, SimBus};
//! use hsl_sim::bus::serve::{Endpoint, ServeOptions, Server};
//!
//! let mut sim = Sim::builtin(0)?;
//! let mut bus = SimBus::new(&mut sim, BusOptions::default())?;
//! let mut server = Server::bind(&Endpoint::Pty { link: Some("/tmp/hsl-ttyUSB0".into()) })?;
//! println!("serving on {}", server.describe());
//! let report = server.run(&mut sim, &mut bus, &ServeOptions::realtime(), &|| false, &mut |e| eprintln!("{e}"))?;
//! println!("{report}");
//! # Ok::<(), hsl_sim::bus::BusError>(())
//! ```

use std::fmt;
use std::fs::File;
use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::os::fd::{AsFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use nix::poll::{PollFd, PollFlags};
use nix::sys::termios;

use super::{BusError, FaultStats, SimBus, TimeMode};
use crate::Sim;

/// Where the bus listens.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Endpoint {
    /// A TCP port (one client at a time; a second one is refused while the first is connected).
    Tcp(SocketAddr),
    /// A pseudo-terminal: the client opens its slave path as a serial port. `link`: a stable symbolic link to
    /// the slave (e.g. `/tmp/hsl-ttyUSB0`), removed at the end.
    Pty {
        /// The link path.
        link: Option<PathBuf>,
    },
}

/// How the loop runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServeOptions {
    /// Real time: the simulation steps on the wall clock, `dt` per `dt`, whatever the bus does, from the first
    /// byte a client sends (until then the robot waits for its code, as in lockstep). Otherwise the bus's own
    /// time mode runs it (lockstep), and the simulation waits for the client.
    pub realtime: bool,
    /// Real time: a step that starts later than this after its due time is a missed deadline.
    pub deadline_tolerance: Duration,
    /// A partial packet with no byte for this long is dropped (the firmware's receive timeout).
    pub idle_timeout: Duration,
    /// Stop after this much simulated time [s] (`None`: until stopped).
    pub max_sim_time: Option<f64>,
}

impl ServeOptions {
    /// Lockstep (the bus's time mode), partial packets dropped after 100 ms of silence.
    pub fn lockstep() -> ServeOptions {
        ServeOptions {
            realtime: false,
            deadline_tolerance: Duration::from_millis(1),
            idle_timeout: Duration::from_millis(100),
            max_sim_time: None,
        }
    }

    /// Real time, a deadline missed when a step is 1 ms late.
    pub fn realtime() -> ServeOptions {
        ServeOptions {
            realtime: true,
            ..ServeOptions::lockstep()
        }
    }
}

/// Something the loop reports as it happens.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ServeEvent {
    /// A TCP client connected.
    Connected(SocketAddr),
    /// A TCP client was refused: another one is connected.
    Refused(SocketAddr),
    /// The TCP client left; `partial` bytes of an unfinished packet were dropped.
    Disconnected {
        /// The client.
        peer: SocketAddr,
        /// Bytes of a partial packet dropped.
        partial: usize,
    },
    /// The line stayed idle in the middle of a packet: `bytes` dropped, as the firmware's receive timeout does.
    PartialDropped {
        /// Bytes dropped.
        bytes: usize,
    },
    /// A client that does not read its replies: `bytes` of status packets could not be written.
    RepliesDropped {
        /// Bytes not written.
        bytes: usize,
    },
}

impl fmt::Display for ServeEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ServeEvent::Connected(p) => write!(f, "client {p} connected"),
            ServeEvent::Refused(p) => write!(
                f,
                "client {p} refused: another client is connected (one at a time)"
            ),
            ServeEvent::Disconnected { peer, partial: 0 } => write!(f, "client {peer} left"),
            ServeEvent::Disconnected { peer, partial } => write!(
                f,
                "client {peer} left in the middle of a packet: {partial} bytes dropped"
            ),
            ServeEvent::PartialDropped { bytes } => write!(
                f,
                "line idle in the middle of a packet: {bytes} bytes dropped (receive timeout)"
            ),
            ServeEvent::RepliesDropped { bytes } => write!(
                f,
                "the client does not read: {bytes} bytes of status packets dropped"
            ),
        }
    }
}

/// What a [`Server::run`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ServeReport {
    /// Bytes received from clients.
    pub bytes_in: u64,
    /// Bytes of status packets written.
    pub bytes_out: u64,
    /// Instruction packets executed.
    pub instructions: u64,
    /// Status packets sent.
    pub replies: u64,
    /// TCP clients served.
    pub clients: u64,
    /// Simulation steps taken during the run.
    pub steps: u64,
    /// Simulated time at the end [s].
    pub sim_time: f64,
    /// Wall-clock time of the run [s].
    pub wall: f64,
    /// Real time: steps that started later than the tolerance after their due time.
    pub missed_deadlines: u64,
    /// Real time: the latest a step started after its due time [s].
    pub max_lag: f64,
    /// The longest time from a packet's arrival to its status packet written [s].
    pub max_reply_latency: f64,
    /// The faults injected during the run ([`super::FaultOptions`]).
    pub faults: FaultStats,
    /// Whether the loop ended because `stop` returned true.
    pub stopped: bool,
}

impl fmt::Display for ServeReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "simulated time     {:.3} s ({} steps)",
            self.sim_time, self.steps
        )?;
        writeln!(f, "wall time          {:.3} s", self.wall)?;
        writeln!(
            f,
            "bus                {} instructions, {} status packets, {} bytes in, {} bytes out, {} clients",
            self.instructions, self.replies, self.bytes_in, self.bytes_out, self.clients
        )?;
        writeln!(
            f,
            "reply latency      {:.3} ms at most",
            self.max_reply_latency * 1e3
        )?;
        writeln!(
            f,
            "missed deadlines   {} (largest lag {:.3} ms)",
            self.missed_deadlines,
            self.max_lag * 1e3
        )?;
        let x = &self.faults;
        if *x != FaultStats::default() {
            writeln!(
                f,
                "faults injected    {} status packets lost, {} corrupted, {} servos muted, {} overloads",
                x.dropped, x.corrupted, x.muted, x.overloads
            )?;
        }
        Ok(())
    }
}

enum Transport {
    Tcp {
        listener: TcpListener,
        addr: SocketAddr,
        client: Option<(TcpStream, SocketAddr)>,
    },
    Pty {
        master: File,
        /// Kept open so that the master never reads EIO between two clients.
        _slave: OwnedFd,
        path: PathBuf,
        link: Option<PathBuf>,
    },
}

/// A bound transport, ready to serve.
pub struct Server {
    transport: Transport,
}

impl fmt::Debug for Server {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Server")
            .field("endpoint", &self.describe())
            .finish()
    }
}

impl Server {
    /// Binds the TCP port or opens the pseudo-terminal (and its link).
    ///
    /// # Errors
    /// [`BusError::Io`] naming the address or device, [`BusError::PathInUse`] for a link path that exists and is
    /// not a stale link to a pseudo-terminal.
    pub fn bind(endpoint: &Endpoint) -> Result<Server, BusError> {
        let transport = match endpoint {
            Endpoint::Tcp(addr) => {
                let listener = TcpListener::bind(addr)
                    .map_err(|e| BusError::io(format!("bind TCP {addr}"), e))?;
                let addr = listener
                    .local_addr()
                    .map_err(|e| BusError::io(format!("TCP {addr}"), e))?;
                Transport::Tcp {
                    listener,
                    addr,
                    client: None,
                }
            }
            Endpoint::Pty { link } => open_pty(link.as_deref())?,
        };
        Ok(Server { transport })
    }

    /// The TCP address bound (`None` for a pseudo-terminal).
    pub fn local_addr(&self) -> Option<SocketAddr> {
        match &self.transport {
            Transport::Tcp { addr, .. } => Some(*addr),
            Transport::Pty { .. } => None,
        }
    }

    /// The pseudo-terminal's slave path (`None` for TCP).
    pub fn pty_path(&self) -> Option<&Path> {
        match &self.transport {
            Transport::Pty { path, .. } => Some(path),
            Transport::Tcp { .. } => None,
        }
    }

    /// Where the server listens, for people: `TCP 127.0.0.1:5000`, `/dev/pts/4 (link /tmp/hsl-ttyUSB0)`.
    pub fn describe(&self) -> String {
        match &self.transport {
            Transport::Tcp { addr, .. } => format!("TCP {addr}"),
            Transport::Pty {
                path,
                link: Some(l),
                ..
            } => format!("{} (link {})", path.display(), l.display()),
            Transport::Pty { path, .. } => path.display().to_string(),
        }
    }

    /// Serves until `stop` returns true (or `options.max_sim_time` is reached): bytes from the client go to `bus`,
    /// its status packets back. Real time: the simulation steps on the wall clock between packets; otherwise
    /// the bus's lockstep steps it. Events (clients, dropped partial packets) go to `events` as they happen.
    ///
    /// # Errors
    /// [`BusError::BadOption`] for lockstep with a bus in [`TimeMode::External`] (nothing would ever step the
    /// simulation) or real time with a lockstep bus; [`BusError::Sim`] if the simulation fails;
    /// [`BusError::Io`] if the transport fails. The simulation and the bus keep everything done until then.
    pub fn run(
        &mut self,
        sim: &mut Sim,
        bus: &mut SimBus,
        options: &ServeOptions,
        stop: &dyn Fn() -> bool,
        events: &mut dyn FnMut(&ServeEvent),
    ) -> Result<ServeReport, BusError> {
        match (options.realtime, bus.time_mode()) {
            (false, TimeMode::External) => {
                return Err(BusError::BadOption {
                    option: "time",
                    reason: "lockstep serving needs a bus in TimeMode::Lockstep (or use real time)"
                        .into(),
                });
            }
            (true, TimeMode::Lockstep { .. }) => {
                return Err(BusError::BadOption {
                    option: "time",
                    reason: "real-time serving needs a bus in TimeMode::External (the wall clock steps the \
                             simulation)"
                        .into(),
                });
            }
            _ => {}
        }
        let dt = sim.model().options.dt;
        let start = Instant::now();
        let steps0 = sim.step_count();
        let before = bus.stats();
        let mut report = ServeReport::default();
        let mut buf = vec![0u8; 4096];
        let mut replies = Vec::new();
        let mut last_byte = Instant::now();
        // Real time: step k (counted from the first byte a client sent) is due at clock + k·dt.
        let mut due_steps: u64 = 0;
        let mut clock: Option<Instant> = None;
        let ended = |sim: &Sim| {
            options
                .max_sim_time
                .is_some_and(|t| sim.time() >= t - 1e-12)
        };
        let result = loop {
            if stop() {
                report.stopped = true;
                break Ok(());
            }
            if ended(sim) {
                break Ok(());
            }
            let mut timeout = Duration::from_millis(50);
            if let (true, Some(clock)) = (options.realtime, clock) {
                // At most a few steps per turn, so that a simulation slower than real time still serves the bus.
                let mut failed = None;
                for _ in 0..8 {
                    // a turn that catches up on late steps stops at the end time too (it overshot by a step
                    // when the host was loaded)
                    if ended(sim) {
                        break;
                    }
                    let due = clock + Duration::from_secs_f64((due_steps + 1) as f64 * dt);
                    let now = Instant::now();
                    if now < due {
                        break;
                    }
                    let lag = now - due;
                    report.max_lag = report.max_lag.max(lag.as_secs_f64());
                    if lag > options.deadline_tolerance {
                        report.missed_deadlines += 1;
                    }
                    if let Err(e) = sim.step(1) {
                        failed = Some(e);
                        break;
                    }
                    due_steps += 1;
                }
                if let Some(e) = failed {
                    break Err(e.into());
                }
                let due = clock + Duration::from_secs_f64((due_steps + 1) as f64 * dt);
                timeout = due.saturating_duration_since(Instant::now());
            }
            if bus.pending() > 0 {
                let quiet = last_byte.elapsed();
                if quiet >= options.idle_timeout {
                    let bytes = bus.idle();
                    events(&ServeEvent::PartialDropped { bytes });
                } else {
                    timeout = timeout.min(options.idle_timeout - quiet);
                }
            }
            let input = match self.wait(timeout, &mut buf, bus, &mut report, events) {
                Ok(n) => n,
                Err(e) => break Err(e),
            };
            if input == 0 {
                continue;
            }
            let arrived = Instant::now();
            last_byte = arrived;
            clock.get_or_insert(arrived);
            report.bytes_in += input as u64;
            replies.clear();
            let r = bus.receive(sim, &buf[..input], &mut replies);
            let mut out = Vec::new();
            for reply in &replies {
                out.extend_from_slice(&reply.bytes);
            }
            if !out.is_empty() {
                match self.send(&out) {
                    Ok(0) => events(&ServeEvent::RepliesDropped { bytes: out.len() }),
                    Ok(n) => report.bytes_out += n as u64,
                    Err(e) => break Err(e),
                }
                report.max_reply_latency = report
                    .max_reply_latency
                    .max(arrived.elapsed().as_secs_f64());
            }
            if let Err(e) = r {
                break Err(e);
            }
        };
        let after = bus.stats();
        report.instructions = after.bus.instructions - before.bus.instructions;
        report.replies = after.bus.replies - before.bus.replies;
        report.faults = FaultStats {
            dropped: after.faults.dropped - before.faults.dropped,
            corrupted: after.faults.corrupted - before.faults.corrupted,
            muted: after.faults.muted - before.faults.muted,
            overloads: after.faults.overloads - before.faults.overloads,
            overload_clears: after.faults.overload_clears - before.faults.overload_clears,
        };
        report.steps = sim.step_count() - steps0;
        report.sim_time = sim.time();
        report.wall = start.elapsed().as_secs_f64();
        result.map(|()| report)
    }

    /// Waits up to `timeout` for bytes (accepting and dropping TCP clients meanwhile); returns how many were read
    /// into `buf` (0: none).
    fn wait(
        &mut self,
        timeout: Duration,
        buf: &mut [u8],
        bus: &mut SimBus,
        report: &mut ServeReport,
        events: &mut dyn FnMut(&ServeEvent),
    ) -> Result<usize, BusError> {
        // At most 1 s; to the nanosecond (ppoll), so that the real-time loop wakes when a step is due, not up
        // to a millisecond after (poll's resolution, which made 14 % of the steps more than 1 ms late).
        let ms = timeout.min(Duration::from_secs(1));
        let desc = self.describe();
        match &mut self.transport {
            Transport::Tcp {
                listener, client, ..
            } => {
                let (listen_ready, client_ready) = {
                    let mut fds = vec![PollFd::new(listener.as_fd(), PollFlags::POLLIN)];
                    if let Some((s, _)) = client.as_ref() {
                        fds.push(PollFd::new(s.as_fd(), PollFlags::POLLIN));
                    }
                    poll_fds(&mut fds, ms, &desc)?;
                    let ready = |f: &PollFd| f.any().unwrap_or(false);
                    (ready(&fds[0]), fds.get(1).is_some_and(ready))
                };
                if listen_ready {
                    match listener.accept() {
                        Ok((s, peer)) if client.is_none() => {
                            let _ = s.set_nodelay(true);
                            s.set_write_timeout(Some(Duration::from_secs(2)))
                                .map_err(|e| BusError::io(format!("client {peer}"), e))?;
                            report.clients += 1;
                            events(&ServeEvent::Connected(peer));
                            *client = Some((s, peer));
                        }
                        Ok((s, peer)) => {
                            drop(s);
                            events(&ServeEvent::Refused(peer));
                        }
                        Err(e) if e.kind() == ErrorKind::Interrupted => {}
                        Err(e) => return Err(BusError::io(format!("accept on {desc}"), e)),
                    }
                }
                if !client_ready {
                    return Ok(0);
                }
                let (s, peer) = client.as_mut().expect("polled");
                let peer = *peer;
                match s.read(buf) {
                    Err(e) if e.kind() == ErrorKind::Interrupted => Ok(0),
                    Ok(0) | Err(_) => {
                        *client = None;
                        let partial = bus.idle();
                        events(&ServeEvent::Disconnected { peer, partial });
                        Ok(0)
                    }
                    Ok(n) => Ok(n),
                }
            }
            Transport::Pty { master, .. } => {
                let ready = {
                    let mut fds = [PollFd::new(master.as_fd(), PollFlags::POLLIN)];
                    poll_fds(&mut fds, ms, &desc)?;
                    fds[0].any().unwrap_or(false)
                };
                if !ready {
                    return Ok(0);
                }
                match master.read(buf) {
                    Ok(n) => Ok(n),
                    Err(e)
                        if matches!(e.kind(), ErrorKind::Interrupted | ErrorKind::WouldBlock) =>
                    {
                        Ok(0)
                    }
                    Err(e) => Err(BusError::io(format!("read {desc}"), e)),
                }
            }
        }
    }

    /// Writes status packets to the client; returns the bytes written (0: nobody reads them, dropped).
    fn send(&mut self, bytes: &[u8]) -> Result<usize, BusError> {
        let desc = self.describe();
        match &mut self.transport {
            Transport::Tcp { client, .. } => match client {
                Some((s, _)) => match s.write_all(bytes) {
                    Ok(()) => Ok(bytes.len()),
                    // The client went away or stopped reading: the next read reports it.
                    Err(_) => Ok(0),
                },
                None => Ok(0),
            },
            Transport::Pty { master, .. } => match master.write_all(bytes) {
                Ok(()) => Ok(bytes.len()),
                Err(e) if e.kind() == ErrorKind::WouldBlock => Ok(0),
                Err(e) => Err(BusError::io(format!("write {desc}"), e)),
            },
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Transport::Pty {
            path,
            link: Some(l),
            ..
        } = &self.transport
            && std::fs::read_link(l).is_ok_and(|t| t == *path)
        {
            let _ = std::fs::remove_file(l);
        }
    }
}

fn poll_fds(fds: &mut [PollFd], timeout: Duration, desc: &str) -> Result<(), BusError> {
    let t = nix::sys::time::TimeSpec::from_duration(timeout);
    match nix::poll::ppoll(fds, Some(t), None) {
        Ok(_) | Err(nix::errno::Errno::EINTR) => Ok(()),
        Err(e) => Err(BusError::io(format!("poll {desc}"), e.into())),
    }
}

/// Opens a pseudo-terminal in raw mode (both ends), the master non-blocking for writes, and makes the link.
fn open_pty(link: Option<&Path>) -> Result<Transport, BusError> {
    let pty = nix::pty::openpty(None::<&nix::pty::Winsize>, None::<&termios::Termios>)
        .map_err(|e| BusError::io("open a pseudo-terminal", e.into()))?;
    let path = nix::unistd::ttyname(&pty.slave)
        .map_err(|e| BusError::io("name the pseudo-terminal", e.into()))?;
    let name = path.display().to_string();
    for fd in [pty.slave.as_fd(), pty.master.as_fd()] {
        let mut t = termios::tcgetattr(fd)
            .map_err(|e| BusError::io(format!("read the settings of {name}"), e.into()))?;
        termios::cfmakeraw(&mut t);
        termios::tcsetattr(fd, termios::SetArg::TCSANOW, &t)
            .map_err(|e| BusError::io(format!("set {name} to raw mode"), e.into()))?;
    }
    let flags = nix::fcntl::fcntl(&pty.master, nix::fcntl::FcntlArg::F_GETFL)
        .map_err(|e| BusError::io(format!("flags of {name}"), e.into()))?;
    let flags = nix::fcntl::OFlag::from_bits_truncate(flags) | nix::fcntl::OFlag::O_NONBLOCK;
    nix::fcntl::fcntl(&pty.master, nix::fcntl::FcntlArg::F_SETFL(flags))
        .map_err(|e| BusError::io(format!("make {name} non-blocking"), e.into()))?;
    if let Some(l) = link {
        make_link(l, &path)?;
    }
    Ok(Transport::Pty {
        master: File::from(pty.master),
        _slave: pty.slave,
        path,
        link: link.map(Path::to_path_buf),
    })
}

/// `link` → `target`. An existing link to a pseudo-terminal that is gone (a server killed outright) is
/// replaced; anything else at `link` is refused.
fn make_link(link: &Path, target: &Path) -> Result<(), BusError> {
    if let Ok(meta) = std::fs::symlink_metadata(link) {
        let stale = meta.file_type().is_symlink()
            && std::fs::read_link(link).is_ok_and(|t| t.starts_with("/dev/pts") && !t.exists());
        if !stale {
            let reason = if meta.file_type().is_symlink() {
                match std::fs::read_link(link) {
                    Ok(t) => format!("a link to {}", t.display()),
                    Err(_) => "a link".into(),
                }
            } else {
                "not a link".into()
            };
            return Err(BusError::PathInUse {
                path: link.to_path_buf(),
                reason,
            });
        }
        std::fs::remove_file(link)
            .map_err(|e| BusError::io(format!("remove the stale link {}", link.display()), e))?;
    }
    std::os::unix::fs::symlink(target, link).map_err(|e| {
        BusError::io(
            format!("link {} to {}", link.display(), target.display()),
            e,
        )
    })
}

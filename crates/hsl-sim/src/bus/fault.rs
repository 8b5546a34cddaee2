//! Fault injection for testing robot code against a misbehaving bus: lost and corrupted status packets, a
//! servo that stops answering, an overload shutdown. Seeded: the same seed and the same byte stream give the
//! same faults.

use std::fmt;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::BusError;

/// When a fault starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum At {
    /// When the simulated time reaches this [s] (checked before every instruction packet; within 1 ns counts).
    Time(f64),
    /// When the bus has completed this many lockstep cycles (0: from the start).
    Cycle(u64),
}

impl At {
    /// From the start.
    pub const START: At = At::Cycle(0);

    fn reached(self, time: f64, cycles: u64) -> bool {
        match self {
            At::Time(t) => time >= t - 1e-9,
            At::Cycle(n) => cycles >= n,
        }
    }
}

impl fmt::Display for At {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            At::Time(t) => write!(f, "{t} s"),
            At::Cycle(n) => write!(f, "cycle {n}"),
        }
    }
}

/// The faults a [`super::SimBus`] injects. The default injects none.
///
/// - `drop_status`: each status packet is lost with this probability (the host's read times out); each packet
///   is drawn independently, so in a sync/bulk read the devices after a lost packet still answer.
/// - `corrupt_status`: each status packet that is not lost has its checksum (1.0) or the high byte of its CRC
///   (2.0) inverted with this probability: the host's checksum check fails.
/// - `mute`: these servos (by ID) stop answering from a given time: they are off the line (a cut data wire),
///   they neither execute nor answer anything, a sync/bulk read stops at them, and the joint keeps holding its
///   last command.
/// - `overload`: these servos (by ID) raise the firmware's overload alarm at a given time, and keep it for the
///   rest of the run: the overload bit (1.0: bit 5, `0x20`, in every later status packet; 2.0: bit 5 of
///   Hardware Error Status and the alert bit `0x80` of the status error) and, as the MX firmware's Alarm
///   Shutdown register says (overload is in its power-on value), torque off (1.0: torque limit 0 too), so
///   the joint goes limp and a later torque enable is turned off again. The alarm LED blinks if the Alarm LED
///   register has the overload bit ([`super::SimBus::alarm_led`]).
/// - `overload_clear`: when the overload condition of these servos (by ID, each one of `overload`) goes away
///   (the load that caused it removed). What follows is the firmware's recovery, which the robot code must do:
///   1.0 clears the overload bit from its status packets and the alarm LED, but the torque stays off with torque
///   limit 0 until the host writes the torque limit (and torque enable) again; 2.0 keeps Hardware Error Status
///   latched, and refuses torque enable, until a REBOOT. Without an entry the overload lasts the whole run.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultOptions {
    /// The seed of the packet faults' random draws.
    pub seed: u64,
    /// Probability that a status packet is lost, in [0, 1].
    pub drop_status: f64,
    /// Probability that a status packet (not lost) has a corrupted checksum/CRC, in [0, 1].
    pub corrupt_status: f64,
    /// Servos that stop answering: (ID, from when).
    pub mute: Vec<(u8, At)>,
    /// Servos that shut down with an overload alarm: (ID, when).
    pub overload: Vec<(u8, At)>,
    /// When the overload condition of a servo of `overload` goes away: (ID, when).
    pub overload_clear: Vec<(u8, At)>,
}

impl Default for FaultOptions {
    fn default() -> FaultOptions {
        FaultOptions {
            seed: 0,
            drop_status: 0.0,
            corrupt_status: 0.0,
            mute: Vec::new(),
            overload: Vec::new(),
            overload_clear: Vec::new(),
        }
    }
}

impl FaultOptions {
    /// Whether any fault is configured.
    pub fn any(&self) -> bool {
        self.drop_status > 0.0
            || self.corrupt_status > 0.0
            || !self.mute.is_empty()
            || !self.overload.is_empty()
            || !self.overload_clear.is_empty()
    }

    /// Checks the options against the servos' IDs on the bus.
    ///
    /// # Errors
    /// [`BusError::BadOption`] naming the option (`drop_status`, `corrupt_status`, `mute`, `overload`,
    /// `overload_clear`): a probability outside [0, 1] or not a number, an ID that is not a servo on the bus, an
    /// ID listed twice, a time that is negative or not finite, a clear for a servo without an overload or before
    /// its start.
    pub fn validate(&self, servo_ids: &[u8]) -> Result<(), BusError> {
        for (option, p) in [
            ("drop_status", self.drop_status),
            ("corrupt_status", self.corrupt_status),
        ] {
            if !(0.0..=1.0).contains(&p) {
                return Err(BusError::BadOption {
                    option,
                    reason: format!("probability {p} is outside [0, 1]"),
                });
            }
        }
        for (option, list) in [
            ("mute", &self.mute),
            ("overload", &self.overload),
            ("overload_clear", &self.overload_clear),
        ] {
            for (k, &(id, at)) in list.iter().enumerate() {
                if !servo_ids.contains(&id) {
                    let mut ids = servo_ids.to_vec();
                    ids.sort_unstable();
                    let ids: Vec<String> = ids.iter().map(u8::to_string).collect();
                    return Err(BusError::BadOption {
                        option,
                        reason: format!(
                            "ID {id} is not a servo on the bus (servos: {})",
                            ids.join(" ")
                        ),
                    });
                }
                if list[..k].iter().any(|&(other, _)| other == id) {
                    return Err(BusError::BadOption {
                        option,
                        reason: format!("ID {id} is listed twice"),
                    });
                }
                if let At::Time(t) = at
                    && !(t.is_finite() && t >= 0.0)
                {
                    return Err(BusError::BadOption {
                        option,
                        reason: format!("ID {id}: time {t} s is not a finite time ≥ 0"),
                    });
                }
            }
        }
        for &(id, end) in &self.overload_clear {
            let Some(&(_, start)) = self.overload.iter().find(|&&(i, _)| i == id) else {
                return Err(BusError::BadOption {
                    option: "overload_clear",
                    reason: format!("ID {id} has no overload to clear"),
                });
            };
            let before = match (start, end) {
                (At::Time(a), At::Time(b)) => b < a,
                (At::Cycle(a), At::Cycle(b)) => b < a,
                // Of different kinds: the clear takes effect once both have come (see `Faults::due`).
                _ => false,
            };
            if before {
                return Err(BusError::BadOption {
                    option: "overload_clear",
                    reason: format!(
                        "ID {id}: the clear at {end} comes before the overload at {start}"
                    ),
                });
            }
        }
        Ok(())
    }
}

/// Counters of the faults injected.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FaultStats {
    /// Status packets lost.
    pub dropped: u64,
    /// Status packets sent with a corrupted checksum/CRC.
    pub corrupted: u64,
    /// Servos muted so far.
    pub muted: u64,
    /// Overload shutdowns so far.
    pub overloads: u64,
    /// Overload conditions cleared so far.
    pub overload_clears: u64,
}

/// The faults that start now ([`Faults::due`]), as servo IDs.
#[derive(Debug, Default)]
pub(crate) struct Due {
    pub(crate) mutes: Vec<u8>,
    pub(crate) overloads: Vec<u8>,
    pub(crate) clears: Vec<u8>,
}

/// The faults' state during a run.
#[derive(Debug, Clone)]
pub(crate) struct Faults {
    pub(crate) options: FaultOptions,
    rng: ChaCha8Rng,
    /// Which of `options.mute` / `options.overload` have started.
    pub(crate) muted: Vec<bool>,
    pub(crate) overloaded: Vec<bool>,
    pub(crate) cleared: Vec<bool>,
    pub(crate) stats: FaultStats,
}

impl Faults {
    pub(crate) fn new(options: FaultOptions) -> Faults {
        Faults {
            rng: ChaCha8Rng::seed_from_u64(options.seed),
            muted: vec![false; options.mute.len()],
            overloaded: vec![false; options.overload.len()],
            cleared: vec![false; options.overload_clear.len()],
            options,
            stats: FaultStats::default(),
        }
    }

    /// The faults due now that have not started yet, as IDs. An overload clear comes only after its overload
    /// has started (a clear due in the same packet comes after it).
    pub(crate) fn due(&mut self, time: f64, cycles: u64) -> Due {
        let start = |list: &[(u8, At)], done: &mut [bool]| {
            let mut ids = Vec::new();
            for (&(id, at), d) in list.iter().zip(done.iter_mut()) {
                if !*d && at.reached(time, cycles) {
                    *d = true;
                    ids.push(id);
                }
            }
            ids
        };
        let mutes = start(&self.options.mute, &mut self.muted);
        let overloads = start(&self.options.overload, &mut self.overloaded);
        let mut clears = Vec::new();
        for (k, &(id, at)) in self.options.overload_clear.iter().enumerate() {
            if !self.cleared[k] && at.reached(time, cycles) && self.overload_started(id) {
                self.cleared[k] = true;
                clears.push(id);
            }
        }
        self.stats.muted += mutes.len() as u64;
        self.stats.overloads += overloads.len() as u64;
        self.stats.overload_clears += clears.len() as u64;
        Due {
            mutes,
            overloads,
            clears,
        }
    }

    fn overload_started(&self, id: u8) -> bool {
        self.options
            .overload
            .iter()
            .zip(&self.overloaded)
            .any(|(&(i, _), &on)| on && i == id)
    }

    /// Whether the overload condition of servo `id` holds now: started and not cleared.
    pub(crate) fn overloaded(&self, id: u8) -> bool {
        self.overload_started(id)
            && !self
                .options
                .overload_clear
                .iter()
                .zip(&self.cleared)
                .any(|(&(i, _), &done)| done && i == id)
    }

    /// Drops or corrupts status packets (`bytes` of each, in bus order), one draw per packet and fault.
    pub(crate) fn packets(&mut self, replies: &mut Vec<hsl_dxl::Reply>) {
        let (drop, corrupt) = (self.options.drop_status, self.options.corrupt_status);
        if drop <= 0.0 && corrupt <= 0.0 {
            return;
        }
        replies.retain_mut(|r| {
            if drop > 0.0 && self.rng.random::<f64>() < drop {
                self.stats.dropped += 1;
                return false;
            }
            if corrupt > 0.0 && self.rng.random::<f64>() < corrupt {
                // The last byte: the 1.0 checksum, or the high byte of the 2.0 CRC.
                if let Some(b) = r.bytes.last_mut() {
                    *b = !*b;
                    self.stats.corrupted += 1;
                }
            }
            true
        });
    }
}

//! The simulator behind a Dynamixel bus: one hsl-dxl device per configured servo, the CM730 and the FSR boards,
//! with a [`Backend`] that carries register writes into the servo models and reports the simulated present
//! values in every read.

use hsl_dxl::{
    Alarm, Backend, Bus, BusStats, Cause, ControlTable, Device, Direction, Field, Frame,
    Instruction, Kind, Model as DxlModel, Parser, ParserStats, Protocol, Reply, error1,
};

use super::BusError;
use super::fault::{FaultOptions, FaultStats, Faults};
use crate::Sim;
use crate::servo::{Servo, decode_signed_1024};

/// The CM730's ID on the Darwin-OP bus.
pub const CM730_ID: u8 = 200;

/// How simulated time advances with the bus traffic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimeMode {
    /// The bus never steps the simulation: its owner does (the real-time server, a test, a script).
    External,
    /// Lockstep: after every bus cycle the simulation advances `steps` steps of its `dt`. Deterministic: the
    /// same byte stream gives the same simulation, as fast as the host can send.
    Lockstep {
        /// Steps per bus cycle (8 steps of 1 ms for the Darwin-OP framework's 8 ms cycle).
        steps: u32,
        /// What ends a cycle.
        cycle: Cycle,
    },
}

/// What ends a bus cycle in [`TimeMode::Lockstep`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cycle {
    /// A broadcast SYNC_WRITE (or a 2.0 BULK_WRITE): the goals of one control cycle (the Darwin-OP pattern:
    /// SYNC_WRITE of the goals, then BULK_READ of the sensors, which sees the robot one cycle later).
    SyncWrite,
    /// Every `n` instruction packets, whatever they are (`n` ≥ 1).
    Transactions(u32),
}

/// What goes on the bus besides the servos, and how the simulator fills values it does not model.
#[derive(Debug, Clone, PartialEq)]
pub struct BusOptions {
    /// The servos' firmware: Protocol 1.0 (the Darwin-OP framework's) or 2.0.
    pub protocol: Protocol,
    /// Time stepping.
    pub time: TimeMode,
    /// A CM730 at ID 200 (gyro, accelerometer, buttons, LEDs, voltage, Dynamixel power). Its firmware speaks
    /// Protocol 1.0 only: on a 2.0 bus it powers the servos but is silent to every packet, as the real board.
    pub cm730: bool,
    /// The FSR foot boards at the configured IDs (111 right, 112 left on the MRL-HSL); 1.0 only, silent on a
    /// 2.0 bus like the CM730.
    pub fsr: bool,
    /// The CM730's Dynamixel power at start. `true` (default): the servos are powered and answer at once, as
    /// after the robot's power switch; `false`: off until the host writes `dxl_power` = 1, as the CM730 firmware
    /// powers on (assumed, see hsl-dxl).
    pub dxl_power: bool,
    /// The internal temperature every device reports [°C]: the simulator has no thermal model.
    pub temperature_c: u8,
    /// Faults to inject (default: none).
    pub faults: FaultOptions,
}

impl Default for BusOptions {
    fn default() -> BusOptions {
        BusOptions {
            protocol: Protocol::V1,
            time: TimeMode::External,
            cm730: true,
            fsr: true,
            dxl_power: true,
            temperature_c: 35,
            faults: FaultOptions::default(),
        }
    }
}

/// What a device on the bus stands for in the simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Slot {
    /// The servo of the joint with this model index.
    Servo(usize),
    /// The CM730.
    Cm730,
    /// The FSR board of the foot with this index in `model.feet` / [`Sim::fsr`].
    Fsr(usize),
}

/// Counters of a [`SimBus`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SimBusStats {
    /// The devices' counters (instructions executed, corrupt frames answered, status packets).
    pub bus: BusStats,
    /// The byte parser's counters.
    pub parser: ParserStats,
    /// Lockstep cycles completed.
    pub cycles: u64,
    /// Simulation steps the bus took (lockstep).
    pub steps: u64,
    /// The faults injected.
    pub faults: FaultStats,
}

/// A Dynamixel bus whose devices are a [`Sim`]'s servos, CM730 and foot boards.
///
/// ```
/// use hsl_dxl::{InstructionPacket, Protocol, code};
/// use hsl_sim::Sim;
/// use hsl_sim::bus::{BusOptions, SimBus};
///
/// let mut sim = Sim::builtin(0)?;
/// let mut bus = SimBus::new(&mut sim, BusOptions::default())?;
/// // READ present position (address 36, 2 bytes) of ID 14, the right knee.
/// let read = InstructionPacket::new(14, code::READ, vec![36, 2]).encode(Protocol::V1).unwrap();
/// let mut replies = Vec::new();
/// bus.receive(&mut sim, &read, &mut replies)?;
/// let ticks = u16::from_le_bytes([replies[0].bytes[5], replies[0].bytes[6]]);
/// assert_eq!(ticks, sim.encoder_ticks()[sim.model().joint_index("r_knee")?]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// The devices power on as the firmware does: torque off (the simulated servos are switched off when the bus
/// is made), the gains, moving speed and torque limit at their power-on values, the goal at the present
/// position. From then on the control tables are the truth: every register write (WRITE, SYNC_WRITE, BULK_WRITE,
/// REG_WRITE + ACTION, REBOOT, FACTORY_RESET, an alarm shutdown) is carried into the servo model, and every read
/// reports the simulation. Drive the simulation's servos through the bus only: a goal set with
/// [`Sim::set_goal_rad`] behind the bus's back is overwritten by the next write to that servo.
///
/// Registers and the servo model (Protocol 1.0 MX firmware): the CW/CCW angle limits (the goal clamped into
/// them, as joint mode does; 2.0: the min/max position limits), torque enable, P/I/D gains, goal position,
/// moving speed and torque limit drive the model; present position, speed and load, moving, the MX-64/106
/// current and the realtime tick are the model's; present voltage is the supply voltage. Not modelled (stored
/// and read back only): wheel and multi-turn modes (goals outside 0..=4095 are clamped), torque control mode,
/// punch, goal acceleration, the alarm LED. Protocol 2.0: torque enable, position P/I/D gains (converted to
/// the 1.0 units with the e-Manual's gain formulas: P₁ = P₂/16, D₁ = D₂·15.625, I₁ = I₂·2048/65 536 000, clamped to
/// 0..=254), goal position, profile velocity (as the moving speed, ×0.229/0.114) and the PWM limit (as the
/// torque limit, ×1023/885; Goal PWM drives only the PWM mode, not modelled); present position, velocity, PWM, current or load, trajectory, input voltage; the
/// operating mode is position control whatever it says.
#[derive(Debug, Clone)]
pub struct SimBus {
    bus: Bus,
    /// Aligned with `bus.devices()` (ascending ID order, as the bus keeps them).
    slots: Vec<Slot>,
    parser: Parser,
    time: TimeMode,
    since_cycle: u32,
    cycles: u64,
    steps: u64,
    temperature: i64,
    faults: Faults,
    /// Record the packets into the simulation's recorder.
    record: bool,
    /// Recording: the received bytes from the absolute offset `rx_base` on (the parser has not consumed them).
    rx: Vec<u8>,
    rx_base: u64,
    /// Recording: received bytes so far, and recorded up to (absolute offsets).
    rx_pushed: u64,
    rx_recorded: u64,
}

impl SimBus {
    /// The bus of `sim`'s robot: one MX device per configured servo (ID and model from the robot
    /// configuration, firmware of `options.protocol`), the CM730 (ID 200) and the FSR boards. Switches the
    /// simulated servos' torque off and writes the devices' power-on registers into them.
    ///
    /// # Errors
    /// [`BusError::UnknownServoModel`] for a servo model without a control table, [`BusError::Device`] for an ID
    /// the protocol does not allow or used twice, [`BusError::BadOption`] for a lockstep cycle of 0, the
    /// Dynamixel power off at start on a 2.0 bus, or bad fault options ([`FaultOptions::validate`]).
    pub fn new(sim: &mut Sim, options: BusOptions) -> Result<SimBus, BusError> {
        match options.time {
            TimeMode::Lockstep { steps: 0, .. } => {
                return Err(BusError::BadOption {
                    option: "lockstep steps per cycle",
                    reason: "must be at least 1".into(),
                });
            }
            TimeMode::Lockstep {
                cycle: Cycle::Transactions(0),
                ..
            } => {
                return Err(BusError::BadOption {
                    option: "lockstep transactions per cycle",
                    reason: "must be at least 1".into(),
                });
            }
            _ => {}
        }
        if options.protocol == Protocol::V2 && options.cm730 && !options.dxl_power {
            return Err(BusError::BadOption {
                option: "dxl_power",
                reason: "off at start on a Protocol 2.0 bus: the CM730 speaks 1.0 only, so no 2.0 host could \
                         ever switch the servos on"
                    .into(),
            });
        }
        let protocol = options.protocol;
        let mut bus = Bus::new(protocol);
        let mut devices: Vec<(Device, Slot)> = Vec::new();
        let model = sim.model().clone();
        for (i, joint) in model.description.joints.iter().enumerate() {
            if sim.servo(i).is_none() {
                continue;
            }
            let Some(jc) = model.config.joint(&joint.name) else {
                continue;
            };
            let dxl = DxlModel::servo(&jc.servo, protocol).ok_or_else(|| {
                BusError::UnknownServoModel {
                    joint: joint.name.clone(),
                    id: jc.id,
                    model: jc.servo.clone(),
                }
            })?;
            let what = || format!("joint {} (ID {})", joint.name, jc.id);
            let d = Device::with_id(dxl, jc.id).map_err(|source| BusError::Device {
                what: what(),
                source,
            })?;
            devices.push((d, Slot::Servo(i)));
        }
        if options.cm730 {
            let mut d =
                Device::with_id(DxlModel::Cm730, CM730_ID).map_err(|source| BusError::Device {
                    what: "CM730".into(),
                    source,
                })?;
            d.table_mut()
                .set_present("dxl_power", i64::from(options.dxl_power))
                .map_err(|source| BusError::Device {
                    what: "CM730 dxl_power".into(),
                    source,
                })?;
            devices.push((d, Slot::Cm730));
        }
        if options.fsr {
            for (k, foot) in model.feet.iter().enumerate() {
                let Some(fc) = model
                    .config
                    .sensor
                    .fsr
                    .foot
                    .iter()
                    .find(|f| f.name == foot.name)
                else {
                    continue;
                };
                let d = Device::with_id(DxlModel::Fsr, fc.board_id).map_err(|source| {
                    BusError::Device {
                        what: format!("FSR board of {} (ID {})", foot.name, fc.board_id),
                        source,
                    }
                })?;
                devices.push((d, Slot::Fsr(k)));
            }
        }
        devices.sort_by_key(|(d, _)| d.id());
        let mut slots = Vec::with_capacity(devices.len());
        for (d, slot) in devices {
            let id = d.id();
            bus.add(d).map_err(|source| BusError::Device {
                what: format!("ID {id}"),
                source,
            })?;
            slots.push(slot);
        }
        let servo_ids: Vec<u8> = bus
            .devices()
            .iter()
            .zip(&slots)
            .filter(|(_, s)| matches!(s, Slot::Servo(_)))
            .map(|(d, _)| d.id())
            .collect();
        options.faults.validate(&servo_ids)?;
        let mut sb = SimBus {
            bus,
            slots,
            parser: Parser::new(protocol, Direction::ToDevice),
            time: options.time,
            since_cycle: 0,
            cycles: 0,
            steps: 0,
            temperature: i64::from(options.temperature_c),
            faults: Faults::new(options.faults.clone()),
            record: false,
            rx: Vec::new(),
            rx_base: 0,
            rx_pushed: 0,
            rx_recorded: 0,
        };
        sb.power_on(sim);
        Ok(sb)
    }

    /// The servos' power-on state written into the simulation: the present position read from the simulation
    /// (the goal register powers on at it), then every command register of every servo.
    fn power_on(&mut self, sim: &mut Sim) {
        let ids: Vec<u8> = self.bus.devices().iter().map(Device::id).collect();
        for (&id, &slot) in ids.iter().zip(&self.slots) {
            if let Slot::Servo(j) = slot {
                let device = self.bus.device_mut(id).expect("the device is on the bus");
                let table = device.table_mut();
                refresh_servo(sim, j, table, self.temperature);
                eeprom_angle_limits(sim, j, table);
                table.power_on();
                if let Some(s) = sim.servo_mut(j) {
                    apply_commands(s, table);
                }
            }
        }
    }

    /// The bus's protocol.
    pub fn protocol(&self) -> Protocol {
        self.bus.protocol()
    }

    /// The hsl-dxl bus (devices, control tables).
    pub fn bus(&self) -> &Bus {
        &self.bus
    }

    /// The devices and what each stands for, in ascending ID order.
    pub fn devices(&self) -> impl Iterator<Item = (&Device, Slot)> {
        self.bus.devices().iter().zip(self.slots.iter().copied())
    }

    /// The time mode.
    pub fn time_mode(&self) -> TimeMode {
        self.time
    }

    /// The counters so far.
    pub fn stats(&self) -> SimBusStats {
        SimBusStats {
            bus: self.bus.stats(),
            parser: self.parser.stats(),
            cycles: self.cycles,
            steps: self.steps,
            faults: self.faults.stats,
        }
    }

    /// Records every packet the bus receives and sends (after the faults: what is on the wire) on
    /// `/bus/packets` of the recorder attached to the simulation ([`Sim::attach_recorder`]), one message per
    /// packet in wire order: each received frame's bytes (with the garbage skipped before it; a frame with a
    /// bad checksum whole, once), then its status packets. Not recorded: a partial packet the receive timeout
    /// drops ([`SimBus::idle`]). Nothing is written while no recorder is attached.
    pub fn set_recording(&mut self, on: bool) {
        self.record = on;
        let pending = self.parser.pending() as u64;
        self.rx.clear();
        // Bytes already in the parser when the recording starts are not recorded.
        self.rx_pushed = pending;
        self.rx_base = pending;
        self.rx_recorded = pending;
    }

    /// Recording: the bytes of the frame the parser just returned (and the garbage before it), once.
    fn rx_packet(&mut self, frame: &Frame) -> Option<Vec<u8>> {
        let consumed = self.rx_pushed - self.parser.pending() as u64;
        let end = match frame {
            // The parser rescans a corrupt frame from its second byte: it is recorded whole, here.
            Frame::Corrupt { len, .. } => (consumed - 1 + *len as u64).min(self.rx_pushed),
            _ => consumed,
        };
        let out = (end > self.rx_recorded).then(|| {
            let from = self.rx_recorded.max(self.rx_base);
            self.rx[(from - self.rx_base) as usize..(end - self.rx_base) as usize].to_vec()
        });
        self.rx_recorded = self.rx_recorded.max(end);
        self.rx.drain(..(consumed - self.rx_base) as usize);
        self.rx_base = consumed;
        out
    }

    /// The fault options.
    pub fn fault_options(&self) -> &FaultOptions {
        &self.faults.options
    }

    /// Whether servo `id`'s LED blinks the alarm: an injected overload has started and its Alarm LED register
    /// has the overload bit (1.0), or a shutdown error is latched in Hardware Error Status (2.0, whose LED
    /// blinks on any). `None` if no servo has this ID.
    pub fn alarm_led(&self, id: u8) -> Option<bool> {
        let (d, _) = self
            .devices()
            .find(|(d, s)| d.id() == id && matches!(s, Slot::Servo(_)))?;
        let t = d.table();
        Some(match t.spec().kind {
            Kind::Servo2 => t.get("hardware_error_status").unwrap_or(0) != 0,
            _ => {
                self.faults.overloaded(id)
                    && t.get("alarm_led").unwrap_or(0) & i64::from(error1::OVERLOAD) != 0
            }
        })
    }

    /// Starts the mutes, overloads and overload clears that are due (before each instruction packet).
    fn start_faults(&mut self, sim: &mut Sim) {
        let due = self.faults.due(sim.time(), self.cycles);
        for id in due.mutes {
            if let Some(d) = self.bus.device_mut(id) {
                d.set_online(false);
            }
        }
        let alarms = due
            .overloads
            .into_iter()
            .map(|id| (id, true))
            .chain(due.clears.into_iter().map(|id| (id, false)));
        for (id, on) in alarms {
            let Some(k) = self.bus.devices().iter().position(|d| d.id() == id) else {
                continue;
            };
            let device = self.bus.device_mut(id).expect("found above");
            let changed = device.set_alarm(Alarm::Overload, on);
            if let (Slot::Servo(j), false) = (self.slots[k], changed.is_empty())
                && let Some(s) = sim.servo_mut(j)
            {
                apply_commands(s, device.table());
            }
        }
    }

    /// Bytes of a partial packet waiting for the rest.
    pub fn pending(&self) -> usize {
        self.parser.pending()
    }

    /// The line went idle or the client went away: drop a partial packet, as the firmware's receive timeout
    /// does. Returns the number of bytes dropped.
    pub fn idle(&mut self) -> usize {
        let n = self.parser.clear();
        self.rx.clear();
        self.rx_base = self.rx_pushed;
        self.rx_recorded = self.rx_recorded.max(self.rx_pushed);
        n
    }

    /// The host sent `bytes`: parse them (a partial packet is kept for the next call), execute every complete
    /// instruction against the simulation and append the status packets, in bus order, to `replies`. In
    /// lockstep mode the simulation advances at the end of every cycle.
    ///
    /// # Errors
    /// [`BusError::Sim`] if a lockstep step fails (divergence); `replies` then holds the answers of every
    /// instruction executed before, and the bytes after the failing cycle stay in the parser.
    pub fn receive(
        &mut self,
        sim: &mut Sim,
        bytes: &[u8],
        replies: &mut Vec<Reply>,
    ) -> Result<(), BusError> {
        self.parser.push(bytes);
        if self.record {
            self.rx.extend_from_slice(bytes);
            self.rx_pushed += bytes.len() as u64;
        }
        let protocol = match self.protocol() {
            Protocol::V1 => 1,
            Protocol::V2 => 2,
        };
        while let Some(frame) = self.parser.next_frame() {
            if self.record
                && let Some(packet) = self.rx_packet(&frame)
            {
                sim.record_bus_packet(false, protocol, &packet)?;
            }
            let (code, broadcast) = match &frame {
                Frame::Instruction(p) => (p.instruction, p.id == hsl_dxl::BROADCAST_ID),
                Frame::Corrupt { id, code, .. } => (*code, *id == hsl_dxl::BROADCAST_ID),
                // A status packet on the host's line (2.0 echo) is ignored by every firmware.
                Frame::Status(_) => continue,
            };
            if self.faults.options.any() {
                self.start_faults(sim);
            }
            let mut out = self.dispatch(sim, &frame);
            self.faults.packets(&mut out);
            if self.record {
                for r in &out {
                    sim.record_bus_packet(true, protocol, &r.bytes)?;
                }
            }
            replies.extend(out);
            let corrupt = matches!(frame, Frame::Corrupt { .. });
            self.after_transaction(sim, code, broadcast && !corrupt)?;
        }
        Ok(())
    }

    /// Executes one frame with the simulation as the backend, keeping `slots` aligned with the devices.
    fn dispatch(&mut self, sim: &mut Sim, frame: &Frame) -> Vec<Reply> {
        let tables: Vec<*const ControlTable> = self
            .bus
            .devices()
            .iter()
            .map(|d| d.table() as *const ControlTable)
            .collect();
        let ids: Vec<u8> = self.bus.devices().iter().map(Device::id).collect();
        let mut backend = SimBackend {
            sim,
            slots: &self.slots,
            tables: &tables,
            ids: ids.clone(),
            temperature: self.temperature,
        };
        let out = match frame {
            Frame::Instruction(p) => self.bus.dispatch(p, &mut backend),
            Frame::Corrupt { id, code, .. } => self.bus.dispatch_corrupt(*id, *code, &mut backend),
            Frame::Status(_) => Vec::new(),
        };
        let final_ids = backend.ids;
        if final_ids != ids {
            // An ID changed (a write to the ID register, FACTORY_RESET): the bus re-sorted its devices by ID (a
            // stable sort), so re-sort the slots the same way.
            let mut order: Vec<usize> = (0..self.slots.len()).collect();
            order.sort_by_key(|&k| final_ids[k]);
            self.slots = order.iter().map(|&k| self.slots[k]).collect();
            debug_assert!(
                self.bus
                    .devices()
                    .iter()
                    .zip(order.iter())
                    .all(|(d, &k)| d.id() == final_ids[k])
            );
        }
        out
    }

    fn after_transaction(
        &mut self,
        sim: &mut Sim,
        code: u8,
        broadcast: bool,
    ) -> Result<(), BusError> {
        let TimeMode::Lockstep { steps, cycle } = self.time else {
            return Ok(());
        };
        let end = match cycle {
            Cycle::SyncWrite => {
                let inst = Instruction::from_code(self.protocol(), code);
                broadcast && matches!(inst, Some(Instruction::SyncWrite | Instruction::BulkWrite))
            }
            Cycle::Transactions(n) => {
                self.since_cycle += 1;
                self.since_cycle >= n
            }
        };
        if end {
            self.since_cycle = 0;
            sim.step(steps as usize)?;
            self.cycles += 1;
            self.steps += u64::from(steps);
        }
        Ok(())
    }
}

/// The backend of one dispatch: finds the device a call is about by its table's address (devices do not move
/// during a dispatch), and records ID changes.
struct SimBackend<'a> {
    sim: &'a mut Sim,
    slots: &'a [Slot],
    tables: &'a [*const ControlTable],
    /// The devices' IDs, updated as writes change them.
    ids: Vec<u8>,
    temperature: i64,
}

impl SimBackend<'_> {
    fn index(&self, id: u8, table: &ControlTable) -> Option<usize> {
        self.tables
            .iter()
            .position(|&p| std::ptr::eq(p, table))
            .or_else(|| self.ids.iter().position(|&i| i == id))
    }
}

impl Backend for SimBackend<'_> {
    fn refresh(&mut self, id: u8, table: &mut ControlTable) {
        let Some(k) = self.index(id, table) else {
            return;
        };
        match self.slots[k] {
            Slot::Servo(j) => refresh_servo(self.sim, j, table, self.temperature),
            Slot::Cm730 => refresh_cm730(self.sim, table),
            Slot::Fsr(f) => refresh_fsr(self.sim, f, table),
        }
    }

    fn changed(&mut self, id: u8, table: &ControlTable, fields: &[&'static Field], _cause: Cause) {
        let Some(k) = self.index(id, table) else {
            return;
        };
        self.ids[k] = id;
        match self.slots[k] {
            Slot::Servo(j) => {
                if let Some(s) = self.sim.servo_mut(j) {
                    apply_commands(s, table);
                }
            }
            // The Dynamixel power switched off: every servo goes limp (switching it on powers the devices on,
            // which the bus reports for each of them).
            Slot::Cm730
                if fields.iter().any(|f| f.name == "dxl_power")
                    && table.get("dxl_power").unwrap_or(1) == 0 =>
            {
                self.sim.set_torque_enable_all(false);
            }
            _ => {}
        }
    }
}

/// Sets a present value clamped to the register's range; a register the model lacks is skipped.
fn put(table: &mut ControlTable, name: &str, value: i64) {
    if let Some(f) = table.spec().field(name) {
        let (lo, hi) = f.static_bounds();
        // In range by construction: the only error left is an unknown name, excluded above.
        let _ = table.set_present(name, value.clamp(lo, hi));
    }
}

/// The supply voltage of the robot [0.1 V].
fn supply_decivolts(sim: &Sim) -> i64 {
    let m = sim.model();
    let volts = m
        .options
        .supply_voltage
        .unwrap_or(m.config.servo_common.supply_voltage);
    (volts * 10.0).round() as i64
}

/// The simulator's realtime tick [ms, wrapping at 32767].
fn realtime_tick(sim: &Sim) -> i64 {
    ((sim.time() * 1000.0).round() as i64).rem_euclid(32768)
}

fn refresh_servo(sim: &Sim, joint: usize, table: &mut ControlTable, temperature: i64) {
    let Some(s) = sim.servo(joint) else {
        return;
    };
    let p = s.params();
    let dir = p.tick_map.direction;
    let volts = (p.supply_voltage * 10.0).round() as i64;
    let speed = decode_signed_1024(s.present_speed());
    put(table, "present_position", i64::from(s.present_position()));
    put(table, "present_temperature", temperature);
    put(table, "moving", i64::from(s.moving()));
    put(table, "realtime_tick", realtime_tick(sim));
    match table.spec().kind {
        Kind::Servo1 => {
            // Signed values: the table encodes them sign-magnitude (1024 + |v| clockwise), as the servo's register.
            put(table, "present_speed", speed);
            put(table, "present_load", decode_signed_1024(s.present_load()));
            put(table, "present_voltage", volts);
            // MX-64/106: I = 4.5 mA · (value − 2048), in the ticks' direction.
            put(
                table,
                "current",
                2048 + (s.current() * dir / 4.5e-3).round() as i64,
            );
        }
        Kind::Servo2 => {
            put(
                table,
                "present_velocity",
                (speed as f64 * 0.114 / 0.229).round() as i64,
            );
            put(
                table,
                "present_pwm",
                (s.pwm() * dir / f64::from(p.pwm_max) * 885.0).round() as i64,
            );
            put(
                table,
                "present_current",
                (s.current() * dir / 3.36e-3).round() as i64,
            );
            put(
                table,
                "present_load",
                decode_signed_1024(s.present_load()).clamp(-1000, 1000),
            );
            put(table, "present_input_voltage", volts);
            put(
                table,
                "position_trajectory",
                s.setpoint_ticks().round() as i64,
            );
            put(
                table,
                "velocity_trajectory",
                (speed as f64 * 0.114 / 0.229).round() as i64,
            );
            let goal = table.get("goal_position").unwrap_or(0);
            let in_position =
                (goal - i64::from(s.present_position())).abs() as f64 <= p.moving_threshold_ticks;
            put(table, "moving_status", i64::from(in_position));
        }
        _ => {}
    }
}

fn refresh_cm730(sim: &Sim, table: &mut ControlTable) {
    if let Some(imu) = sim.imu() {
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            put(table, &format!("gyro_{axis}"), i64::from(imu.gyro_raw[k]));
            put(table, &format!("accel_{axis}"), i64::from(imu.accel_raw[k]));
        }
    }
    put(table, "voltage", supply_decivolts(sim));
}

fn refresh_fsr(sim: &Sim, foot: usize, table: &mut ControlTable) {
    if let Some(r) = sim.fsr().get(foot) {
        for (k, &c) in r.raw.iter().enumerate() {
            put(table, &format!("fsr{}", k + 1), i64::from(c));
        }
        put(table, "fsr_x", i64::from(r.fsr_x));
        put(table, "fsr_y", i64::from(r.fsr_y));
    }
    put(table, "present_voltage", supply_decivolts(sim));
}

/// The servo model's angle limits (the robot's joint ranges, see `ServoBank::new`) as the EEPROM values of its
/// control table, so that the bus reads what the servo clamps to and power-on does not undo them. 2.0 firmware
/// names them min/max position limit.
fn eeprom_angle_limits(sim: &Sim, j: usize, table: &mut ControlTable) {
    let Some(s) = sim.servo(j) else { return };
    let r = s.registers();
    let (cw, ccw) = match table.spec().kind {
        Kind::Servo1 => ("cw_angle_limit", "ccw_angle_limit"),
        _ => ("min_position_limit", "max_position_limit"),
    };
    for (name, v) in [(cw, r.cw_angle_limit()), (ccw, r.ccw_angle_limit())] {
        // Both tables take 0..=4095 for these; a table without them keeps its own.
        let stored = table.set_present(name, i64::from(v));
        debug_assert!(stored.is_ok(), "{name} = {v}: {stored:?}");
    }
}

/// Writes a servo's command registers from its control table into the servo model (converted and clamped to the
/// model's registers, see [`SimBus`]).
fn apply_commands(s: &mut Servo, table: &ControlTable) {
    let get = |name: &str| table.get(name).unwrap_or(0);
    let (torque, p, i, d, goal, speed, limit) = match table.spec().kind {
        Kind::Servo1 => (
            get("torque_enable"),
            get("p_gain"),
            get("i_gain"),
            get("d_gain"),
            get("goal_position"),
            get("moving_speed") & 0x3FF,
            get("torque_limit"),
        ),
        Kind::Servo2 => {
            let pv = get("profile_velocity");
            let speed = if pv == 0 {
                0
            } else {
                ((pv as f64 * 0.229 / 0.114).round() as i64).max(1)
            };
            (
                get("torque_enable"),
                (get("position_p_gain") as f64 / 16.0).round() as i64,
                (get("position_i_gain") as f64 * 2048.0 / 65_536_000.0).round() as i64,
                (get("position_d_gain") as f64 * 15.625).round() as i64,
                get("goal_position"),
                speed,
                // Position control: the PWM limit caps the drive (Goal PWM drives only the PWM mode).
                (get("pwm_limit") as f64 * 1023.0 / 885.0).round() as i64,
            )
        }
        _ => return,
    };
    // Joint mode's angle limits clamp the goal; wheel mode (both 0) and multi-turn are not simulated: the
    // whole turn then.
    let (cw, ccw) = match table.spec().kind {
        Kind::Servo1 => (get("cw_angle_limit"), get("ccw_angle_limit")),
        _ => (get("min_position_limit"), get("max_position_limit")),
    };
    let (cw, ccw) = (cw.clamp(0, 4095) as u16, ccw.clamp(0, 4095) as u16);
    let mut w = s.registers_mut();
    if w.set_angle_limits(cw, ccw).is_err() {
        let whole_turn = w.set_angle_limits(0, 4095);
        debug_assert!(whole_turn.is_ok());
    }
    w.set_torque_enable(torque != 0);
    // Clamped to the model's ranges, so that none of these can fail.
    let results = [
        w.set_p_gain(p.clamp(0, 254)),
        w.set_i_gain(i.clamp(0, 254)),
        w.set_d_gain(d.clamp(0, 254)),
        w.set_goal_position(goal.clamp(0, 4095)),
        w.set_moving_speed(speed.clamp(0, 1023)),
        w.set_torque_limit(limit.clamp(0, 1023)),
    ];
    debug_assert!(results.iter().all(Result::is_ok));
}

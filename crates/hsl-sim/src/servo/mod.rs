//! Dynamixel MX servo model (MX-28, MX-64, MX-106), Protocol 1.0 semantics.
//!
//! One [`Servo`] is the firmware and the drive train of one joint:
//!
//! 1. [`Registers`]: the control-table registers a controller writes (torque enable, goal position, moving speed,
//!    torque limit, P/I/D gains) with their ranges checked, and the read-only present position / speed / load /
//!    moving flag in the units the real servo reports.
//! 2. The firmware loop at its own rate (default 1 kHz): quantised encoder reading (4096 ticks/rev), moving-speed
//!    ramp of the setpoint, position PID (Kp = P·`p_gain_scale` PWM per tick: P/4 measured, P/8 in the e-Manual;
//!    Ki = I·1000/2048, Kd = D·4/1000, in PWM units per tick·s, per tick/s), PWM clamped by the torque limit. The
//!    PWM is held between firmware ticks (zero-order hold).
//! 3. The DC motor: `V = clamp(pwm / pwm_max, ±max_duty) · supply_voltage` (the H-bridge's duty cap, 0.9625
//!    measured), `L di/dt = V − Ke·ω_m − R·i` (inductance optional), `τ = N·Kt·i` at the output, viscous and dry
//!    friction (Coulomb with an optional Stribeck rise at low speed), optional backlash.
//!
//! # Parameter sets
//! [`ServoModelKind`] picks the numbers: [`ServoModelKind::Identified`] (the default) takes the values measured on
//! real servos (`[servo."MODEL".identified]` in `robot.toml`: Rhoban's BAM identification for the MX-64 and
//! MX-106, the MRL-HSL authors' measurements for the MX-28, sources per value in `robot.toml` and
//! `docs/model-discrepancies.md`); [`ServoModelKind::Datasheet`] reads the ROBOTIS datasheet back (kept for
//! comparison; `tests/servo_measured.rs` shows where it misses the measurements).
//!
//! # Dry friction
//! The dry-friction bound `coulomb + stribeck·exp(−|q̇/v_s|^α)` is evaluated at the velocity the servo is given at
//! the start of the step (the previous step's end velocity), so it is a constant bound over the step: the engine
//! applies it as a bounded reaction (stiction at rest, `−bound·sign(q̇)` while sliding), which stays stable and
//! deterministic at any dt.
//!
//! # Coupling to an integrator
//! [`Servo::update`] returns a [`ServoOutput`]: an affine law in the joint velocity,
//! `τ(q̇) = torque − damping·q̇ − coulomb·sign(q̇)`, so that the physics engine can apply `damping` implicitly
//! (as its per-DoF joint damping) and `coulomb` as a bounded velocity-opposing force. With inductance 0 the split
//! is exact: `i = (V − Ke·N·q̇)/R` gives `torque = N·Kt·V/R` and `damping = N²·Kt·Ke/R + viscous`. With inductance
//! the current is a state integrated exactly (exponential) between calls; the average current over the coming
//! step is `(1 − φ)·(V − Ke·N·q̇)/R + φ·i₀` with `φ = (τₑ/h)(1 − e^{−h/τₑ})`, `τₑ = L/R`, so `damping` holds the
//! instantaneous part `(1 − φ)·N²·Kt·Ke/R` plus the viscous friction and the rest of the back-EMF acts through
//! the current state (`h` is the previous call interval; the state is finalised at the next call with the
//! velocity that call reports, i.e. the end-of-step velocity, which keeps the coupling implicit).
//!
//! # Firmware rate against the physics step
//! Firmware ticks fall at `t₀ + k / rate`. A call at time `t` runs every tick due at or before `t`, each on the
//! joint angle interpolated linearly between the previous call and this one; the last tick's PWM is held until the
//! next call. With a physics step shorter than the servo period, some calls run no tick (the PWM is held); with a
//! longer one, several ticks run per call (the integrator and the ramp advance correctly, but the drive can change
//! only once per physics step).
// Units in brackets (`[rad]`, `[N m]`) are the house style, not intra-doc links.
#![allow(rustdoc::broken_intra_doc_links)]

mod dynamixel;
mod error;
mod params;
mod registers;

pub use dynamixel::{Servo, ServoOutput};
pub use error::ServoError;
pub use params::{ServoModelKind, ServoParams};
pub(crate) use registers::POSITION_MAX;
pub use registers::{RegisterWriter, Registers, decode_signed_1024, encode_signed_1024};

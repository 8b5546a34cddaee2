#!/usr/bin/env python3
"""Side-by-side speed of hsl-sim and MuJoCo on the same scene: stand, squat or walk.

MuJoCo runs the MRL-HSL model of tools/mujoco_model.py (the same URDF and robot.toml: free chest on a
floor, servo armature and position actuators equivalent to the Dynamixel servos at their P gain,
implicitfast integrator; pip install mujoco). Both run the scene at the same timestep; the hsl number comes
from the release binary's own summary (steps / wall time of its loop) and its process CPU time, MuJoCo's
from `mujoco.rollout` over the scene's control sequence (its C loop; a Python loop of `mj_step` was 2-10 %
slower here).

- stand: hold q = 0.
- squat: `hsl-sim squat` (the chest's height a sine through the leg IK, the leg servos at P = 128).
- walk: `hsl-sim walk` (the ZMP engine at 0.3 m/s by default, `--walk-args` to change it; 3 s of standing,
  then `--seconds` of walking; leg servos at P = 32; dt 1 ms, the walk's step). MuJoCo's replay has no gyro
  feedback and another contact model, so it need not stay up: it prints when its chest fell (the Darwin
  gait's goals at 0.3 m/s fall there after 16 s of walking; the ZMP gait's walk through 20 s).

For squat and walk, MuJoCo replays the joint goals hsl's servos received (`/joint_commands` of a recording
of the same run, made before and not timed; held between their stamps), on position actuators at the same P
gains: the same motion through the same contacts, without hsl's engine or its gyro feedback in the loop (the
engine's tick, 1-9 us per 8 ms, is part of hsl's figure). Needs the `mcap` and `mcap-ros2-support` packages
for those two scenes (requirements-test.txt).

    cargo build --release -p hsl-sim --bin hsl-sim
    python3 benches/mujoco_compare.py [--scene stand|squat|walk] [--seconds 20] [--dt 0.001] [--hsl-bin PATH]
                                      [--walk-args "--gait zmp --vx 0.3"]
                                      [--velocity-products semi-implicit|explicit|both] [--repeats N]

`--velocity-products` is hsl-sim's flag of the same name: `semi-implicit` (hsl's default, rapier's
integration of the Coriolis, centrifugal and gyroscopic forces) or `explicit` (those forces from the step's
start, as MuJoCo's implicitfast, the integrator MuJoCo runs here, treats them: the like-for-like setting);
`both` (the default) runs hsl both ways, alternated with the MuJoCo run, and prints a ratio for each.
"""
import argparse
import os
import re
import resource
import shlex
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import mujoco_model  # noqa: E402

# The P gain register hsl's scenes write to the 12 leg servos (hsl-sim's scenario.rs and walk/mod.rs).
LEG_P_GAIN = {"stand": None, "squat": 128, "walk": 32}
LEG_PREFIXES = ("r_hip", "l_hip", "r_knee", "l_knee", "r_ankle", "l_ankle")
# A chest below this fraction of its standing height has fallen (hsl's fall detector: dropped > 40 %).
FALLEN = 0.6


def hsl_command(binary, scene, seconds, dt, walk_args, velocity_products="semi-implicit"):
    cmd = [binary]
    if scene == "walk":
        # the walk runs at hsl's 1 ms step, after its settle (3 s unless --walk-args sets --settle)
        cmd += ["walk", "--seconds", str(seconds)] + shlex.split(walk_args)
    else:
        cmd += [scene, "--seconds", str(seconds), "--dt", str(dt)]
    return cmd + ["--velocity-products", velocity_products]


def recorded_goals(cmd, dt, names):
    """The goals of every joint in `names` at every physics step of the run `cmd`, from a recording of
    /joint_commands at the step rate (the last command of each stamp), held between commands."""
    import numpy as np
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "goals.mcap")
        subprocess.run(cmd + ["--record", path, "--record-rate", str(round(1.0 / dt))],
                       capture_output=True, text=True, check=True)
        stamps, rows = [], []
        col = None
        with open(path, "rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            for _, _, message, msg in reader.iter_decoded_messages(topics=["/joint_commands"]):
                if col is None:
                    index = {n: k for k, n in enumerate(msg.name)}
                    missing = [n for n in names if n not in index]
                    if missing:
                        raise SystemExit(f"the recording has no goals for {missing}")
                    col = [index[n] for n in names]
                stamps.append(message.log_time * 1e-9)
                rows.append([msg.position[k] for k in col])
    stamps = np.asarray(stamps)
    rows = np.asarray(rows)
    # the goal in force over step k (ending at (k + 1) dt): the last command stamped at or before k dt
    n = int(round(stamps[-1] / dt)) + 1
    at = np.searchsorted(stamps, np.arange(n) * dt + 0.5 * dt, side="right") - 1
    goals = rows[np.clip(at, 0, len(rows) - 1)]
    goals[at < 0] = 0.0
    return goals


def run_mujoco(m, steps, dt, scene, goals=None):
    """MuJoCo's model `m` over `steps` steps with the actuator goals `goals` (one row per step; None: hold
    q = 0), by `mujoco.rollout` (its C loop over a control sequence, MuJoCo's fastest way to run one)."""
    import mujoco
    import numpy as np
    from mujoco import rollout

    names = [m.actuator(i).name for i in range(m.nu)]
    p_leg = LEG_P_GAIN[scene]
    if p_leg is not None:
        # kp is proportional to the P register (tools/mujoco_model.py); the model is built at the default
        p0 = mujoco_model.robot_config()["servo_common"]["default_p_gain"]
        for i, name in enumerate(names):
            if name.startswith(LEG_PREFIXES):
                kp = m.actuator_gainprm[i, 0] * p_leg / p0
                m.actuator_gainprm[i, 0] = kp
                m.actuator_biasprm[i, 1] = -kp
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    z0 = d.qpos[2]
    if goals is None:
        ctrl = np.zeros((steps, m.nu))
    else:
        ctrl = np.ascontiguousarray(goals[:steps])
        if len(ctrl) < steps:
            ctrl = np.vstack([ctrl, np.repeat(ctrl[-1:], steps - len(ctrl), axis=0)])
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    s0 = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, s0, spec)
    t0, c0 = time.perf_counter(), time.process_time()
    state, _ = rollout.rollout(m, d, s0, ctrl)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    z = state[0, :, 3]  # the full physics state: time, then qpos (the chest's x, y, z first)
    fallen = np.nonzero(z < FALLEN * z0)[0]
    weight = sum(m.body_mass) * mujoco_model.GRAVITY
    return dict(steps=steps, wall=wall, cpu=cpu, z0=z0, z=z[-1], z_min=z.min(), nv=m.nv, weight=weight,
                version=mujoco.__version__, fell_at=(fallen[0] + 1) * dt if len(fallen) else None)


def run_hsl(cmd):
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime + r1.ru_stime) - (r0.ru_utime + r0.ru_stime)
    steps = int(re.search(r"\((\d+) steps\)", out).group(1))
    wall = float(re.search(r"wall time\s+([0-9.]+) s", out).group(1))
    fell = re.search(r"^fell\s+(.+)$", out, re.MULTILINE).group(1).strip()
    return dict(steps=steps, wall=wall, cpu=cpu, fell=fell)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scene", choices=["stand", "squat", "walk"], default="stand")
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--dt", type=float, default=0.001)
    ap.add_argument("--walk-args", default="--gait zmp --vx 0.3",
                    help="hsl-sim walk flags for the walk scene (default: %(default)s)")
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    ap.add_argument("--hsl-bin", default=os.path.join(target, "release", "hsl-sim"))
    ap.add_argument("--velocity-products", choices=["semi-implicit", "explicit", "both"], default="both",
                    help="hsl-sim's integration of the velocity-product forces (default: %(default)s)")
    ap.add_argument("--repeats", type=int, default=1,
                    help="alternated rounds of hsl and MuJoCo; with more than one the medians are printed")
    a = ap.parse_args()
    if a.repeats < 1:
        sys.exit("--repeats: at least 1")
    if a.scene == "walk" and a.dt != 0.001:
        sys.exit("--dt: the walk scene runs at hsl-sim walk's 1 ms step")
    if not os.path.exists(a.hsl_bin):
        sys.exit(f"{a.hsl_bin} not found: cargo build --release -p hsl-sim --bin hsl-sim")
    modes = ["semi-implicit", "explicit"] if a.velocity_products == "both" else [a.velocity_products]
    cmds = {v: hsl_command(a.hsl_bin, a.scene, a.seconds, a.dt, a.walk_args, v) for v in modes}
    m = mujoco_model.build_model(a.dt)
    goals = None
    if a.scene != "stand":
        # MuJoCo replays the goals of hsl's default (semi-implicit) run
        goals = recorded_goals(hsl_command(a.hsl_bin, a.scene, a.seconds, a.dt, a.walk_args), a.dt,
                               [m.actuator(i).name for i in range(m.nu)])
    # Each round: hsl (each mode), then MuJoCo, the same number of steps (the walk's include its settle);
    # with --repeats N the rounds alternate and the medians are printed too (a shared machine's share of the
    # CPU drifts between runs: compare within a round).
    extra = f", walk {a.walk_args}" if a.scene == "walk" else ""
    ratios = {v: [] for v in modes}
    for r in range(a.repeats):
        runs = {v: run_hsl(c) for v, c in cmds.items()}
        steps = next(iter(runs.values()))["steps"]
        mj = run_mujoco(m, steps, a.dt, a.scene, goals)
        mj_sps = mj["steps"] / mj["wall"]
        # CPU time is robust against other load on the machine; the hsl figure includes loading the
        # model (a few ms), MuJoCo's covers its rollout only (not building the model or the goals).
        mj_cpu = mj["steps"] / mj["cpu"]
        if r == 0:
            print(f"scene: MRL-HSL {a.scene}{extra}, {steps} steps at dt = {a.dt} s")
        if a.repeats > 1:
            print(f"round {r + 1} of {a.repeats}")
        for v, h in runs.items():
            hsl_sps, hsl_cpu = h["steps"] / h["wall"], h["steps"] / h["cpu"]
            print(f"hsl-sim, velocity products {v:13}: {hsl_sps:8.0f} steps/s wall, {hsl_cpu:8.0f} steps/s CPU  "
                  f"(fell: {h['fell']})")
        print(f"MuJoCo {mj['version']} (implicitfast)      : {mj_sps:8.0f} steps/s wall, {mj_cpu:8.0f} steps/s CPU  "
              f"(nv {mj['nv']}, chest z {mj['z0']:.4f} -> {mj['z']:.4f} m, lowest {mj['z_min']:.4f} m"
              + (f"; fell at {mj['fell_at']:.2f} s: not the same scene after that" if mj["fell_at"] else "") + ")")
        for v, h in runs.items():
            hsl_sps, hsl_cpu = h["steps"] / h["wall"], h["steps"] / h["cpu"]
            ratios[v].append(hsl_cpu / mj_cpu)
            print(f"ratio hsl ({v})/MuJoCo: {hsl_sps / mj_sps:.3f} (wall), {hsl_cpu / mj_cpu:.3f} (CPU)")
    if a.repeats > 1:
        for v, rs in ratios.items():
            print(f"median over {a.repeats} rounds, hsl ({v})/MuJoCo per CPU s: {statistics.median(rs):.3f} "
                  f"(range {min(rs):.3f}-{max(rs):.3f})")


if __name__ == "__main__":
    main()

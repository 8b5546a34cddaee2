"""What the live viewer costs a stepping simulation: steps/s of `sim.step(1)` in a Python loop without a
viewer, and with `hsl.view.Viewer(sim)` drawing to a connected headless Chromium, side by side, and the
frames per second the viewer drew.

    python benches/view_overhead.py [--steps 20000] [--repeats 5] [--rate 30] [--budget 0.04|none]
                                    [--motion arm|walk] [--no-browser] [--browser-cpu N]

`--motion arm` swings the right arm (a goal step every 500 steps: most links stand still); `--motion walk` walks
the robot on a circle (0.1 m/s, 0.3 rad/s: it stays within 0.4 m of the start however long the bench runs) with
`hsl.motion.Walker` (after its 3 s settle, every link moves every frame), one `walker.step(sim, 1)` per loop
turn. Each repeat runs the bare loop (the viewer paused, its page still open),
then the viewed loop. Prints the medians over the repeats: steps/s without and with the viewer and their ratio
(1.0 = no slowdown), the viewer's frames per second (frames drawn / wall time of the viewed loop) and its
measured frame cost (the CPU time of a drawn frame: its update() call's and viser's thread's, the thread's CPU
clock: unlike wall time, it does not count what the OS gave other processes), the CPU time of an update() call
that returns at once, the CPU time per step of the main thread (the sim and the update calls) and of the other
threads of this process (viser's server thread encoding and sending the messages), the difference of each
per drawn frame, and the CPU seconds per second of the browser (a separate process rendering WebGL in
software here, on the same cores: with no GPU its rendering competes with the simulation). The CPU
model (`lscpu`) and the load average before and after are printed with the numbers: the machine is shared.
`--browser-cpu N` pins every chromium process to CPU N and this process (all its threads) to the others, once the
page is loaded: the browser then renders on a core of its own, as on a machine with more cores or a GPU, and the
ratio is what the viewer itself costs the simulation (its drawing, viser's thread, and what sharing the memory
system with a busy neighbour costs).
Needs the [view] extra, the `playwright` package and Debian's chromium (as the browser tests do).
"""

from __future__ import annotations

import argparse
import os
import shutil
import socket
import statistics
import subprocess
import time

import hsl
import hsl.view


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def cpu_name() -> str:
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return "unknown CPU (no lscpu)"
    fields = dict(line.split(":", 1) for line in out.splitlines() if ":" in line)
    name = fields.get("Model name", "unknown CPU").strip()
    return f"{name}, {os.cpu_count()} logical CPUs"


def make_stepper(sim: hsl.Sim, motion: str):
    """A function of the loop counter that advances the sim one step."""
    if motion == "arm":
        def step(k: int) -> None:
            sim.set_goal("r_shoulder_pitch", -1.0 if (k // 500) % 2 else 0.0)
            sim.step(1)
        return step
    from hsl.motion import Walker

    walker = Walker()
    walker.command(0.1, 0.0, 0.3)
    walker.start()
    walker.step(sim, 3500)  # the settle and the first steps, not timed

    def step(k: int) -> None:
        walker.step(sim, 1)
    return step


def chromium_processes():
    """(pid, the fields of /proc/PID/stat after its name) of every chromium process on this machine (those
    that end while being read are left out)."""
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open(f"/proc/{pid}/stat") as f:
                stat = f.read()
        except OSError:
            continue
        name = stat[stat.index("(") + 1:stat.rindex(")")]
        if "chrom" in name or "headless" in name:
            yield int(pid), stat[stat.rindex(")") + 2:].split()


def browser_cpu() -> float:
    """CPU seconds used so far by every chromium process on this machine (/proc; 0 where unreadable)."""
    tick = os.sysconf("SC_CLK_TCK")
    return sum((int(rest[11]) + int(rest[12])) / tick for _, rest in chromium_processes())  # utime, stime


def chromium_tids() -> list[int]:
    """Every thread of every chromium process on this machine (/proc)."""
    tids = []
    for pid, _ in chromium_processes():
        try:
            tids += [int(t) for t in os.listdir(f"/proc/{pid}/task")]
        except OSError:
            continue
    return tids


def pin(browser_cpu: int) -> None:
    """Chromium on `browser_cpu`, every thread of this process on the other CPUs."""
    cpus = set(range(os.cpu_count() or 1))
    if browser_cpu not in cpus or len(cpus) < 2:
        raise SystemExit(f"--browser-cpu {browser_cpu}: needs two CPUs or more, one of {sorted(cpus)}")
    for tid in chromium_tids():
        try:
            os.sched_setaffinity(tid, {browser_cpu})
        except OSError:
            pass  # a thread that ended meanwhile
    for tid in os.listdir("/proc/self/task"):
        os.sched_setaffinity(int(tid), cpus - {browser_cpu})


def run(step, steps: int, viewer=None) -> dict[str, float]:
    """Steps per wall second, CPU seconds per step of the main thread (the sim and the viewer's update calls)
    and of this process's other threads (viser's server thread, the viewer's idle thread), the browser's CPU
    seconds per wall second, frames per second drawn."""
    f0 = viewer.frames if viewer is not None else 0
    t0, c0, m0, b0 = time.perf_counter(), time.process_time(), time.thread_time(), browser_cpu()
    # The loop a user writes: no timing per call (a CPU-clock read is a system call of about 1 us, 2-3 % of
    # a step: it would count against the viewer). What a drawn frame costs is the viewer's own frame_cost.
    if viewer is None:
        for k in range(steps):
            step(k)
    else:
        for k in range(steps):
            step(k)
            viewer.update()
    wall = time.perf_counter() - t0
    main, proc = time.thread_time() - m0, time.process_time() - c0
    frames = (viewer.frames - f0) if viewer is not None else 0
    return {"rate": steps / wall, "main": main / steps, "other": (proc - main) / steps,
            "browser": (browser_cpu() - b0) / wall, "fps": frames / wall}


def skipped_update_cpu(viewer) -> float:
    """CPU seconds of one update() call that is not due (right after a drawn frame: 20 000 calls, well inside
    one frame period)."""
    viewer.update(force=True)
    t = time.thread_time()
    for _ in range(20000):
        viewer.update()
    return (time.thread_time() - t) / 20000


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--rate", type=float, default=30.0, help="viewer frames per second")
    ap.add_argument("--budget", default="0.04", help="the viewer's CPU budget, or 'none' (always `rate`)")
    ap.add_argument("--motion", choices=("arm", "walk"), default="arm")
    ap.add_argument("--no-browser", action="store_true", help="no page open: the viewer's cost alone")
    ap.add_argument("--browser-cpu", type=int, default=None,
                    help="pin chromium to this CPU and this process to the others (see the docstring)")
    args = ap.parse_args()
    budget = None if args.budget == "none" else float(args.budget)
    from playwright.sync_api import sync_playwright

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    flags = ["--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
             "--disable-gpu", "--disable-background-networking", "--no-first-run"]
    bare: list[dict[str, float]] = []
    viewed: list[dict[str, float]] = []
    cost: list[float] = []
    load0 = os.getloadavg()
    with sync_playwright() as p:
        browser = None if args.no_browser else p.chromium.launch(executable_path=chromium, args=flags, headless=True)
        sim = hsl.Sim(noise=False)
        step = make_stepper(sim, args.motion)
        # No page open: draw anyway, to measure the drawing alone (a Viewer draws nothing without a page).
        viewer = hsl.view.Viewer(sim, port=free_port(), rate=args.rate, budget=budget,
                                 draw_without_page=args.no_browser)
        if browser is not None:
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            page.goto(viewer.url)
            page.wait_for_selector("text=Connected", timeout=180_000)
            time.sleep(5.0)  # the meshes arrive
            if args.browser_cpu is not None:
                pin(args.browser_cpu)
        for _ in range(args.repeats):
            viewer.pause()  # the bare loop: same process, same sim, page open but not drawn
            time.sleep(0.2)
            bare.append(run(step, args.steps))
            viewer.resume()
            viewed.append(run(step, args.steps, viewer))
            cost.append(viewer.frame_cost)
        viewer.pause()
        skipped = skipped_update_cpu(viewer)
        viewer.close()
        if browser is not None:
            browser.close()
    load1 = os.getloadavg()

    def med(runs: list[dict[str, float]], key: str) -> float:
        return statistics.median(r[key] for r in runs)

    def runs(rs: list[dict[str, float]], key: str, fmt: str) -> str:
        return ", ".join(format(r[key], fmt) for r in rs)

    b, v = med(bare, "rate"), med(viewed, "rate")
    fps = med(viewed, "fps")
    print(f"{cpu_name()}; load average {load0[0]:.1f} before, {load1[0]:.1f} after; motion {args.motion}, "
          f"rate {args.rate:g}, budget {budget}, {args.repeats} x {args.steps} steps, "
          f"{'no browser' if args.no_browser else 'headless Chromium connected'}"
          f"{'' if args.browser_cpu is None else f' (pinned to CPU {args.browser_cpu}, this process to the others)'}"
          " (medians; the runs in brackets)")
    print(f"steps/s without viewer {b:8.0f}  ({runs(bare, 'rate', '.0f')})")
    print(f"steps/s with viewer    {v:8.0f}  ({runs(viewed, 'rate', '.0f')})")
    print(f"ratio {v / b:.3f}: the viewer slows the simulation by {100 * (1 - v / b):.1f} % (wall clock; the browser's"
          " software WebGL shares this machine's cores)")
    print(f"frames/s drawn {fps:.1f}  ({runs(viewed, 'fps', '.1f')}); frame cost {1e3 * statistics.median(cost):.2f} ms"
          " (the viewer's running mean of a frame's CPU time, at the end of each run)")
    print(f"CPU of an update() call that is not due {1e6 * skipped:.2f} us (20 000 calls)")
    for key, what in (("main", "main thread (sim + update calls)"), ("other", "other threads (viser's server)")):
        bc, vc = med(bare, key), med(viewed, key)
        print(f"CPU per step, {what}: {1e6 * bc:.1f} us without, {1e6 * vc:.1f} us with the viewer"
              + (f": {1e3 * (vc - bc) * v / fps:+.2f} ms per frame" if fps > 0 else ""))
    bt = med(bare, "main") + med(bare, "other")
    vt = statistics.median(r["main"] + r["other"] for r in viewed)
    print(f"CPU per step, the whole process: {1e6 * bt:.1f} us without, {1e6 * vt:.1f} us with the viewer: "
          f"{100 * (vt / bt - 1):+.1f} % (what the viewer costs the simulation in CPU time, which other processes' "
          "load does not enter)")
    print(f"browser CPU (all chromium processes): {med(bare, 'browser'):.2f} s/s without, "
          f"{med(viewed, 'browser'):.2f} s/s with the viewer drawing")


if __name__ == "__main__":
    main()

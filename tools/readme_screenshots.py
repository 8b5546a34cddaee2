#!/usr/bin/env python3
"""Takes the README's viewer screenshots (docs/img/viewer.png, docs/img/fig5.png) in headless Chromium.

    python tools/readme_screenshots.py [--out docs/img]

viewer.png: the replay page of a recording of the motion of examples/fig5_tracking.py (squat, right-hand circle,
head sweep) on the turf field with a ball in front of the robot, 2.5 s in. fig5.png: the same page's
commanded-vs-encoder plot of the right knee (the goal register against the encoder, the paper's Fig. 5). Needs
the [view] extra, the `playwright` package and Debian's chromium.
"""

from __future__ import annotations

import argparse
import importlib.util
import pathlib
import socket
import tempfile
import time

import numpy as np

import hsl
import hsl.view

ROOT = pathlib.Path(__file__).resolve().parent.parent
FLAGS = ["--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
         "--disable-gpu", "--disable-background-networking", "--no-first-run"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def trajectory():
    spec = importlib.util.spec_from_file_location("fig5", ROOT / "examples" / "fig5_tracking.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.trajectory


def drive(sim, traj, seconds, control_dt=0.01):
    k = int(round(seconds / control_dt))
    cmd = traj((np.arange(k) + 1) * control_dt)
    n = int(round(control_dt / sim.dt))
    for i in range(k):
        sim.set_goals(cmd[i])
        sim.step(n)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=pathlib.Path, default=ROOT / "docs" / "img")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    from playwright.sync_api import sync_playwright

    traj = trajectory()
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=FLAGS, headless=True)
        page = browser.new_page(viewport={"width": 1280, "height": 800})

        rec = pathlib.Path(tmp) / "fig5_motion.mcap"
        sim = hsl.Sim(field=True, ball=(0.35, -0.15))
        with sim.record(rec, every=10):
            drive(sim, traj, 6.0)
        replay = hsl.view.Replay(rec, port=free_port())
        replay.joint.value = "r_knee"
        replay.time.value = 2.5
        page.goto(replay.url)
        page.wait_for_selector("canvas", timeout=120_000)
        time.sleep(20.0)
        page.screenshot(path=str(args.out / "viewer.png"), timeout=300_000)
        page.locator(".uplot").first.screenshot(path=str(args.out / "fig5.png"), timeout=300_000)
        replay.close()
        browser.close()
    print(f"wrote {args.out / 'viewer.png'} and {args.out / 'fig5.png'}")


if __name__ == "__main__":
    main()

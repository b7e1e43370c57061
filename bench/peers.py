#!/usr/bin/env python3
"""Side-by-side speed: texmap's screen-order warp beside cv2.warpPerspective, same machine, same run.

Renders the survey's figure-5 view (2048² float32 checkerboard, 16-texel checks, repeating, to
1024×768) with every texmap filter (`texmap compare`, median of --repeats renders) and with
OpenCV (INTER_NEAREST beside `point`, INTER_LINEAR beside everything else; BORDER_WRAP for the
repeat), and prints throughput and the ratio. OpenCV aliases on this view; only texmap's
prefiltered filters do not, so the ratio is the price of anti-aliasing.

On a machine whose speed drifts (a shared VM), --rounds N alternates the two sides N times
(texmap's renders, then OpenCV's, each the median of --repeats) and reports each round's ratio
and their median, so that both sides of a ratio are timed within seconds of each other.

Needs numpy and opencv-python-headless (pip install -r bench/requirements.txt).
Run from the repository root: python3 bench/peers.py [--repeats 15] [--rounds 5] [--filters ewa-mip,feline,trilinear]
"""

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time

import cv2
import numpy as np


def texmap_times(binary, repeats, out, filters, cache):
    """Render the figure-5 scene with `texmap compare`; its report.json has the median times."""
    extra = ["--filters", filters] if filters else []
    subprocess.run(
        [binary, "compare", "--scenes", "figure5", "--repeats", str(repeats), "--out", out, "--cache", cache, *extra],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    report = json.load(open(os.path.join(out, "report.json")))
    scene = report["scenes"][0]
    # In the registry's order.
    times = {f["filter"]: f["render_ms"] / 1e3 for f in scene["filters"]}
    return times, scene


def opencv_time(texture, m_cv, size, flags, repeats):
    times = []
    for _ in range(repeats + 1):
        t = time.perf_counter()
        cv2.warpPerspective(texture, m_cv, size, flags=flags | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_WRAP)
        times.append(time.perf_counter() - t)
    return float(np.median(times[1:]))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--rounds", type=int, default=1, help="alternate texmap and OpenCV this many times")
    ap.add_argument("--binary", default="target/release/texmap")
    ap.add_argument("--filters", default="", help="comma-separated texmap filters (default: all)")
    ap.add_argument("--cache", default="target/peers-cache", help="where texmap compare keeps its reference")
    args = ap.parse_args()
    if args.rounds < 1 or args.repeats < 1:
        ap.error("--rounds and --repeats must be at least 1")
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "texmap-cli"], check=True)
    rounds, nearest, linear = [], [], []
    with tempfile.TemporaryDirectory() as out:
        for r in range(args.rounds):
            times, scene = texmap_times(args.binary, args.repeats, out, args.filters, args.cache)
            if r == 0:
                n, size, m_cv, texture = opencv_inputs(scene)
            rounds.append(times)
            nearest.append(opencv_time(texture, m_cv, size, cv2.INTER_NEAREST, args.repeats))
            linear.append(opencv_time(texture, m_cv, size, cv2.INTER_LINEAR, args.repeats))
    mpix = size[0] * size[1] / 1e6
    print(f"figure-5 view, {size[0]}x{size[1]} from {n}² float32; cv2 {cv2.__version__}, "
          f"{cv2.getNumThreads()} OpenCV threads, {os.cpu_count()} cores")
    for r, times in enumerate(rounds):
        if len(rounds) > 1:
            print(f"round {r + 1} of {len(rounds)}")
        print(f"OpenCV INTER_NEAREST {mpix / nearest[r]:8.1f} Mpix/s, INTER_LINEAR {mpix / linear[r]:8.1f} Mpix/s")
        print(f"{'texmap filter':<14} {'Mpix/s':>8}   {'vs OpenCV':<15} ratio")
        for name, tm in times.items():
            peer, label = (nearest[r], "INTER_NEAREST") if name == "point" else (linear[r], "INTER_LINEAR")
            print(f"{name:<14} {mpix / tm:8.1f}   {label:<15} {peer / tm:.3f}x")
    if len(rounds) > 1:
        print(f"median ratio over {len(rounds)} rounds (range)")
        for name in rounds[0]:
            peers = nearest if name == "point" else linear
            ratios = [p / t[name] for p, t in zip(peers, rounds)]
            print(f"{name:<14} {float(np.median(ratios)):.3f}x ({min(ratios):.3f}-{max(ratios):.3f})")
    return 0


def opencv_inputs(scene):
    """The scene's texture (the same checkerboard texmap builds) and OpenCV's matrix and size."""
    n = scene["texture_width"]
    i = np.arange(n) // 16
    board = ((i[None, :] + i[:, None]) % 2).astype(np.float32)
    texture = np.ascontiguousarray(np.repeat(board[:, :, None], 3, axis=2))
    h = np.array(scene["texture_from_screen"], dtype=np.float64)
    # texmap puts pixel centres at +0.5, OpenCV at integers: M_cv = T(-1/2) H T(+1/2).
    shift = lambda d: np.array([[1, 0, d], [0, 1, d], [0, 0, 1]], dtype=np.float64)
    m_cv = shift(-0.5) @ h @ shift(0.5)
    size = (scene["width"], scene["height"])
    return n, size, m_cv, texture


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Throughput of texmap.warp_perspective beside cv2.warpPerspective, same machine, same run.

One 1024×768 perspective warp (a ground plane receding to a far edge a quarter as wide) of a
2048² image, float32 RGBA and uint8 RGB, with texmap's default filter (ewa-mip), texmap's
``filter="bilinear"`` and OpenCV's INTER_LINEAR, each the median of --repeats calls after one
warm-up (which also builds texmap's pyramid, rebuilt on every call as cv2-style calls do). Both
libraries use all cores. Prints megapixels per second and the ratio to OpenCV.

Needs numpy, opencv-python-headless and the texmap package:
    pip install -r bench/requirements.txt && pip install ./crates/texmap-py
    python3 bench/python_peers.py [--repeats 9]
"""

import argparse
import os
import time

import cv2
import numpy as np

import texmap

N = 2048
W, H = 1024, 768


def texture(dtype):
    i = np.arange(N) // 16
    board = ((i[None, :] + i[:, None]) % 2).astype(np.float32)
    rgba = np.dstack([board, 0.5 * board + 0.25, 1.0 - board, np.ones_like(board)])
    if dtype == np.uint8:
        return np.round(rgba[..., :3] * 255).astype(np.uint8)
    return rgba.astype(np.float32)


def matrix():
    src = np.float32([[0, 0], [N - 1, 0], [N - 1, N - 1], [0, N - 1]])
    dst = np.float32([[384, 40], [640, 40], [W - 1, H - 1], [0, H - 1]])
    return cv2.getPerspectiveTransform(src, dst)


def median_time(fn, repeats):
    fn()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=9)
    args = ap.parse_args()
    M = matrix()
    print(f"{N}x{N} -> {W}x{H} perspective warp, {os.cpu_count()} CPUs, OpenCV {cv2.__version__}, "
          f"cv2 threads {cv2.getNumThreads()}, median of {args.repeats}")
    print(f"{'input':8s} {'method':28s} {'ms':>8s} {'Mpix/s':>8s} {'vs cv2':>7s}")
    mpix = W * H / 1e6
    for dtype in [np.float32, np.uint8]:
        img = texture(dtype)
        runs = {
            "cv2 INTER_LINEAR": lambda: cv2.warpPerspective(img, M, (W, H), flags=cv2.INTER_LINEAR),
            "texmap default (ewa-mip)": lambda: texmap.warp_perspective(img, M, (W, H)),
            "texmap filter=bilinear": lambda: texmap.warp_perspective(img, M, (W, H), filter="bilinear"),
        }
        times = {name: median_time(fn, args.repeats) for name, fn in runs.items()}
        base = times["cv2 INTER_LINEAR"]
        name_of = "float32x4" if dtype == np.float32 else "uint8x3"
        for name, t in times.items():
            print(f"{name_of:8s} {name:28s} {t * 1e3:8.1f} {mpix / t:8.1f} {base / t:7.3f}")


if __name__ == "__main__":
    main()

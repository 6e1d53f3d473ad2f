#!/usr/bin/env python3
"""OpenCV on the committed twin fixtures: the anchor of `cargo bench -p slam --bench same_data`.

Reads slam/benches/data/matches_stereo_square_f0_f10.txt (format: tools/src/cmd/match_fixture.rs)
and the rectified pair slam/benches/data/stereo_square_f0_{left,right}_rect.png, the very inputs
of the Rust bench, and times single-threaded (cv2.setNumThreads(1)), printing the thread-CPU
median of REPS runs:

- findEssentialMat (RANSAC) on the undistorted normalized points with focal 1, principal point
  (0, 0), threshold 1 px / mean focal (the Rust threshold; OpenCV's 5-point error is the Sampson
  distance too), confidence 0.999, maxIters 2000;
- findFundamentalMat (FM_RANSAC) on the undistorted pixels fx*xn + cx, fy*yn + cy, threshold 1 px
  (OpenCV scores F by the larger of the two point-to-epipolar-line distances, not Sampson),
  confidence 0.999, maxIters 2000;
- StereoBM (also with disp12MaxDiff 1, its left-right check) and StereoSGBM, 64 disparities,
  block 9, default filters, on the rectified pair; the
  valid fraction counts pixels whose disparity is not OpenCV's invalid value.

Run by hand: /tmp/cvenv/bin/python tools/scripts/opencv_same_data.py [REPS]
(venv: python3 -m venv /tmp/cvenv && /tmp/cvenv/bin/pip install opencv-contrib-python-headless numpy)
"""

import os
import sys
import time

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA = os.path.join(ROOT, "slam", "benches", "data")


def load_matches():
    cal, n1, n2 = None, [], []
    with open(os.path.join(DATA, "matches_stereo_square_f0_f10.txt")) as f:
        for line in f:
            if line.startswith("#"):
                continue
            parts = line.split()
            if not parts:
                continue
            vals = [float(v) for v in parts[1:]]
            if parts[0] == "calibration":
                cal = vals[:4]
            elif parts[0] == "match":
                n1.append(vals[4:6])
                n2.append(vals[6:8])
    if cal is None:
        sys.exit("no calibration line in the match fixture")
    return cal, np.array(n1, dtype=np.float64), np.array(n2, dtype=np.float64)


def cpu_median(fn, reps):
    times, out = [], None
    for _ in range(reps):
        t0 = time.thread_time()
        out = fn()
        times.append(1e3 * (time.thread_time() - t0))
    times.sort()
    return times[len(times) // 2], out


def main():
    reps = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    cv2.setNumThreads(1)
    print(f"OpenCV {cv2.__version__}, {cv2.getNumThreads()} thread, {reps} reps, load {os.getloadavg()}")
    (fx, fy, cx, cy), n1, n2 = load_matches()
    u1 = np.column_stack([fx * n1[:, 0] + cx, fy * n1[:, 1] + cy])
    u2 = np.column_stack([fx * n2[:, 0] + cx, fy * n2[:, 1] + cy])
    th = 1.0 / (0.5 * (fx + fy))
    print(f"{len(n1)} matches")

    def essential():
        return cv2.findEssentialMat(n1, n2, focal=1.0, pp=(0.0, 0.0), method=cv2.RANSAC,
                                    prob=0.999, threshold=th, maxIters=2000)

    def fundamental():
        return cv2.findFundamentalMat(u1, u2, cv2.FM_RANSAC, 1.0, 0.999, 2000)

    for name, fn in [("findEssentialMat RANSAC", essential),
                     ("findFundamentalMat FM_RANSAC", fundamental)]:
        ms, (_, mask) = cpu_median(fn, reps)
        print(f"{name}: {ms:.3f} ms CPU, {int(mask.sum())} inliers of {len(n1)}")

    left = cv2.imread(os.path.join(DATA, "stereo_square_f0_left_rect.png"), cv2.IMREAD_GRAYSCALE)
    right = cv2.imread(os.path.join(DATA, "stereo_square_f0_right_rect.png"), cv2.IMREAD_GRAYSCALE)
    if left is None or right is None:
        sys.exit("cannot read the rectified pair")
    bm = cv2.StereoBM_create(numDisparities=64, blockSize=9)
    bm_lr = cv2.StereoBM_create(numDisparities=64, blockSize=9)
    bm_lr.setDisp12MaxDiff(1)
    sgbm = cv2.StereoSGBM_create(minDisparity=0, numDisparities=64, blockSize=9)
    for name, m, r in [("StereoBM", bm, max(reps // 10, 5)),
                       ("StereoBM disp12MaxDiff 1 (LR check)", bm_lr, max(reps // 10, 5)),
                       ("StereoSGBM", sgbm, max(reps // 40, 3))]:
        ms, disp = cpu_median(lambda: m.compute(left, right), r)
        invalid = (m.getMinDisparity() - 1) * 16
        valid = float((disp > invalid).mean())
        print(f"{name}: {ms:.1f} ms CPU, valid {100 * valid:.2f} %")


if __name__ == "__main__":
    main()

"""Checks 11-13 of real_clients.sh: the MCAP files' images, transforms, counts and timestamps,
read with the `mcap` / `mcap_ros2` Python readers and OpenCV, against the TUM export and the run.

    python real_clients_mcap.py WORK

WORK holds `export/` (tum + foxglove mcap), `export-ros2/` (ros2 mcap), `export-jpeg/` (tum +
foxglove mcap of the same scenario with sensor.jpeg_quality), `run/` (twin run --out) and
`run.json`, as real_clients.sh leaves them.
"""
import base64
import collections
import json
import sys
from pathlib import Path

import cv2
import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from scipy.spatial.transform import Rotation

work = Path(sys.argv[1])
fail = []


def check(name, ok, detail):
    print(f"{'PASS' if ok else 'FAIL'}  {name}: {detail}")
    if not ok:
        fail.append(name)


def rows(path):
    return [l.split() for l in Path(path).read_text().splitlines() if l.strip() and not l.startswith("#")]


def mcap_file(d):
    return d / "mcap" / "dataset.mcap" if (d / "mcap").is_dir() else d / "dataset.mcap"


def json_msgs(path):
    with open(path, "rb") as f:
        for _, ch, m in make_reader(f).iter_messages():
            yield ch.topic, m.log_time, json.loads(m.data)


def ros_msgs(path):
    with open(path, "rb") as f:
        for _, ch, m, dec in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            yield ch.topic, m.log_time, dec


def ns_of(stamp):  # "12.345678" -> ns, exactly (no float)
    s, _, frac = stamp.partition(".")
    return int(s) * 1_000_000_000 + int((frac + "000000000")[:9])


def mat(t, q):  # translation, quaternion (x y z w) -> 4x4
    m = np.eye(4)
    m[:3, :3] = Rotation.from_quat(q).as_matrix()
    m[:3, 3] = t
    return m


def pose_err(m, tum_row):  # max |component| difference to a TUM row, quaternion sign-free
    t = m[:3, 3]
    q = Rotation.from_matrix(m[:3, :3]).as_quat()
    want = np.array(tum_row[1:8], float)
    return min(float(np.abs(np.r_[t, s * q] - want).max()) for s in (1.0, -1.0))


run_json = json.loads((work / "run.json").read_text())
tum = work / "export" / "tum"
rgb = rows(tum / "rgb.txt")
cam = rows(tum / "groundtruth.txt")
stamps = [ns_of(r[0]) for r in rgb]
n = len(rgb)
fox, ros, jpg = mcap_file(work / "export"), mcap_file(work / "export-ros2"), mcap_file(work / "export-jpeg")

# 11. Images: RawImage / sensor_msgs Image equal the PNGs; the CompressedImage JPEG decodes
# (OpenCV's libjpeg) to the JPEG export's PNG within what re-encoding that PNG costs OpenCV.
def png(d, name):
    return cv2.imread(str(d / name), cv2.IMREAD_UNCHANGED)


raw_bad, k = [], 0
for topic, _, v in json_msgs(fox):
    if topic == "/camera/image":
        img = np.frombuffer(base64.b64decode(v["data"]), np.uint8).reshape(v["height"], v["step"])
        if v["encoding"] != "mono8" or not np.array_equal(img[:, :v["width"]], png(tum, rgb[k][1])):
            raw_bad.append(k)
        k += 1
fox_images = k
k = 0
for topic, _, dec in ros_msgs(ros):
    if topic == "/camera/image_raw":
        img = np.frombuffer(bytes(dec.data), np.uint8).reshape(dec.height, dec.step)[:, :dec.width]
        if dec.encoding != "mono8" or not np.array_equal(img, png(tum, rgb[k][1])):
            raw_bad.append(k)
        k += 1
ros_images = k
jtum = work / "export-jpeg" / "tum"
jrgb = rows(jtum / "rgb.txt")
q = int(sys.argv[2]) if len(sys.argv) > 2 else 80
k, worst, worst_own, jbad = 0, 0.0, 0.0, []
for topic, _, v in json_msgs(jpg):
    if topic == "/camera/image":
        img = cv2.imdecode(np.frombuffer(base64.b64decode(v["data"]), np.uint8), cv2.IMREAD_UNCHANGED)
        ref = png(jtum, jrgb[k][1])
        own = cv2.imdecode(cv2.imencode(".jpg", ref, [cv2.IMWRITE_JPEG_QUALITY, q])[1], cv2.IMREAD_UNCHANGED)
        rms = float(np.sqrt(np.mean((img.astype(float) - ref) ** 2)))
        rms_own = float(np.sqrt(np.mean((own.astype(float) - ref) ** 2)))
        worst, worst_own = max(worst, rms), max(worst_own, rms_own)
        if v["format"] != "jpeg" or img.shape != ref.shape or img.ndim != 2 or rms > rms_own + 0.25:
            jbad.append(k)
        k += 1
check("11 MCAP images = the PNG export",
      not raw_bad and not jbad and fox_images == ros_images == n and k == len(jrgb) > 0,
      f"foxglove RawImage {fox_images} and ros2 Image {ros_images} of {n} frames identical to rgb/*.png "
      f"({len(raw_bad)} differ); CompressedImage q{q}: {k} frames, OpenCV decode vs PNG RMS ≤ {worst:.3f} "
      f"gray levels, OpenCV's own q{q} re-encode of the PNG ≤ {worst_own:.3f} ({len(jbad)} over it + 0.25)")

# 12. world → base_link → camera composes to the TUM camera truth (foxglove /tf and ros2 /tf).
by_t = collections.defaultdict(dict)
for topic, t, v in json_msgs(fox):
    if topic == "/tf":
        tr, r = v["translation"], v["rotation"]
        by_t[t][(v["parent_frame_id"], v["child_frame_id"])] = mat(
            [tr["x"], tr["y"], tr["z"]], [r["x"], r["y"], r["z"], r["w"]])
ros_t = {}
for topic, t, dec in ros_msgs(ros):
    if topic == "/tf":
        ros_t[t] = {(x.header.frame_id, x.child_frame_id): mat(
            [x.transform.translation.x, x.transform.translation.y, x.transform.translation.z],
            [x.transform.rotation.x, x.transform.rotation.y, x.transform.rotation.z, x.transform.rotation.w])
            for x in dec.transforms}
errs, missing = [], abs(len(by_t) - n) + abs(len(ros_t) - n)
for tfs in (by_t, ros_t):
    # In time order (their stamps are check 13's).
    for t, row in zip(sorted(tfs), cam):
        f = tfs[t]
        if ("world", "base_link") not in f or ("base_link", "camera") not in f:
            missing += 1
            continue
        errs.append(pose_err(f[("world", "base_link")] @ f[("base_link", "camera")], row))
check("12 /tf world→base_link→camera = TUM groundtruth.txt (camera in world)",
      missing == 0 and len(errs) == 2 * n and max(errs) <= 1e-9,
      f"{len(errs)} composed poses (foxglove + ros2), max component error {max(errs):.1e} "
      f"(the TUM file has 9 decimals), {missing} frames without both transforms")

# 13. Counts and timestamps: every per-frame topic of both exports has one message per frame at
# the frame's TUM stamp (log time = header stamp); run.mcap's at the run's groundtruth.txt stamps.
bad = []


def stamp_ns(v):
    st = v.get("timestamp") if isinstance(v, dict) else None
    return None if st is None else st["sec"] * 1_000_000_000 + st["nsec"]


per = collections.defaultdict(list)
for topic, t, v in json_msgs(fox):
    if topic not in ("/world", "/wheels"):
        per[("foxglove", topic)].append(t)
        if stamp_ns(v) not in (t, None) or (topic != "/tf" and stamp_ns(v) is None):
            bad.append(("foxglove", topic, t))
for topic, t, dec in ros_msgs(ros):
    if topic != "/wheels/joint_states":
        per[("ros2", topic)].append(t)
        hs = [dec.header] if hasattr(dec, "header") else [x.header for x in dec.transforms]
        if any(h.stamp.sec * 1_000_000_000 + h.stamp.nanosec != t for h in hs):
            bad.append(("ros2", topic, t))
run_stamps = [ns_of(r[0]) for r in rows(work / "run" / "groundtruth.txt")]
for topic, t, v in json_msgs(work / "run" / "run.mcap"):
    if topic not in ("/keyframes", "/loops"):
        per[("run.mcap", topic)].append(t)
        if stamp_ns(v) != t:
            bad.append(("run.mcap", topic, t))
for (src, topic), ts in per.items():
    want = run_stamps if src == "run.mcap" else stamps
    got = sorted(set(ts)) if topic == "/tf" and src == "foxglove" else ts
    mult = len(ts) // max(len(got), 1)
    # TUM stamps have 6 decimals: equal to the microsecond.
    if len(got) != len(want) or any(abs(a - b) > 500 for a, b in zip(got, want)) or \
            (topic == "/tf" and src == "foxglove" and mult != 2):
        bad.append((src, topic, len(ts)))
check("13 MCAP counts and timestamps = the run's frames",
      not bad and n == run_json["frames"] == len(run_stamps),
      f"{len(per)} per-frame topics over 3 files, each {n} frames (/tf: 2 per frame in foxglove) = "
      f"run.json frames {run_json['frames']}, stamps = TUM / run groundtruth.txt to the µs, "
      f"header = log time; {len(bad)} off: {bad[:3]}")

if fail:
    print(f"{len(fail)} check(s) failed")
    sys.exit(1)

#!/usr/bin/env bash
# Real-client checks of twin's exported datasets and run outputs, with the tools people actually
# use: evo (trajectory metrics), OpenCV (calibration files, images) and the mcap / mcap_ros2
# readers (MCAP files).
#
#   tools/scripts/real_clients.sh            # from the repository root
#
# Environment: TWIN_VENV (default /tmp/twin-venv; created with evo, opencv-python-headless, mcap
# and mcap-ros2-support if missing), TWIN (default target/release/twin; built if missing),
# TWIN_CHECK_DIR (work directory, default a fresh mktemp directory). Needs network access the
# first time (pip); if the packages cannot be installed it fails, it never skips. `.ci/run` runs
# it after the README's test command, with a fresh venv.
#
# Checks (any failure exits non-zero):
#  1. evo_ape (no alignment) on `twin run --out`'s groundtruth.txt / estimate.txt — both the body
#     frame in the start frame — equals `twin run --json`'s ate_rmse_m to 1e-4 m. twin's ATE is
#     start-pose aligned: the estimate's map frame is the true start pose, no fit.
#  2. evo_ape --align_origin on the exported groundtruth_body.txt (body in the WORLD, from
#     `twin export`) against estimate.txt gives the same number: the export and the run are the
#     same trajectory, and aligning the origins is exactly twin's start-pose convention.
#  3. evo_ape -a (SE(3) Umeyama, no scale) equals twin's ate_rmse_se2_aligned_m to 1e-4 m (the
#     trajectory is planar, so the best SE(3) fit is the best SE(2) fit).
#  4. The exported groundtruth.txt (camera optical frame in the world) equals
#     groundtruth_body.txt composed with the EuRoC T_BS (body → camera) to 1e-6.
#  5. cv2.FileStorage reads calibration.yaml; size, K and (k1 k2 p1 p2 k3) equal the scenario's.
#  6. TUM rgb.txt / depth.txt / groundtruth.txt share identical timestamp strings, every file
#     exists; cv2 reads the images as 8-bit gray and 16-bit depth of the calibrated size.
#  7. KITTI poses.txt equals the TUM camera ground truth relative to its first pose (1e-6).
#  8. `twin eval` equals evo to 1e-6 m for every alignment: ATE (evo_ape) and RPE over 10 frames,
#     all pairs (evo_rpe), on estimate.txt (origin = --align_origin, se2 and se3 = -a, sim3 =
#     -as) and on a "monocular" copy of it moved rigidly in 3D and scaled by 0.37 (origin, se3,
#     sim3).
#  9. The `mcap` reader decodes every message of the Foxglove export and of run.mcap as JSON of
#     its channel's JSON schema's fields; `mcap_ros2` decodes every message of the ROS 2 export
#     (ros2msg schemas, channels with the offered_qos_profiles metadata of the ros2 profile);
#     every per-frame topic has one message per frame, and the truth poses in both equal the
#     TUM groundtruth_body.txt (1e-9).
# 10. `twin eval` reads the same estimate as TUM, KITTI (with times.txt) and EuRoC CSV to the
#     same ATE (1e-9 m).
# 11–13 (real_clients_mcap.py): the images of the Foxglove RawImage and the ROS 2 Image equal the
#     TUM PNGs pixel for pixel; the Foxglove CompressedImage of a JPEG scenario (the first metre,
#     jpeg_quality 80) decodes with OpenCV to that export's PNG within what OpenCV's own re-encode
#     of the PNG at that quality costs (+0.25 gray RMS); /tf world → base_link → camera composed,
#     in both profiles, equals the TUM camera truth to 1e-9; every per-frame topic of both exports
#     and of run.mcap has one message per frame at the TUM / run groundtruth.txt stamps (to the
#     µs of their 6 decimals), header stamps = log times, frames = run.json's.
# 14. (real_clients_chessboard.py) the renderer's fidelity: cv2.projectPoints of the calibration
#     scene's board corners with the true poses against cv2.findChessboardCorners + cornerSubPix
#     (11×11) in `twin calibrate --views-out` renders with the pixel noise off, ≤ 0.05 px RMS
#     (the issue's bound) after a σ 0.8 px Gaussian prefilter (0.034 px). Unfiltered it measures
#     0.062 px, printed beside the gate as over the bound: cornerSubPix's own error on pixel-sharp
#     edges (an exact render from OpenCV's own model measures 0.063 px); see that file.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
VENV=${TWIN_VENV:-/tmp/twin-venv}
TWIN=${TWIN:-$ROOT/target/release/twin}
WORK=${TWIN_CHECK_DIR:-$(mktemp -d /tmp/twin-real-clients.XXXXXX)}
mkdir -p "$WORK"

PKGS=(evo==1.38.1 opencv-python-headless==5.1.0.95 mcap==1.6.0 mcap-ros2-support==0.6.0)
if [[ ! -x "$VENV/bin/evo_ape" ]] || ! "$VENV/bin/python" -c 'import cv2, mcap, mcap_ros2' 2>/dev/null; then
    echo "== creating $VENV with ${PKGS[*]}"
    python3 -m venv "$VENV" || { echo "real_clients.sh: python3 -m venv $VENV failed" >&2; exit 1; }
    "$VENV/bin/pip" install --quiet "${PKGS[@]}" || {
        echo "real_clients.sh: FAILED to install ${PKGS[*]} from the package registry (no network?);" \
            "the real-client checks need them and are not skipped" >&2
        exit 1
    }
fi
PY="$VENV/bin/python"
if [[ ! -x "$TWIN" ]]; then
    echo "== building twin"
    (cd "$ROOT" && cargo build --release --bin twin)
fi
ver() { "$VENV/bin/pip" show "$1" | awk '/^Version/{print $2}'; }
echo "== evo $(ver evo), opencv $("$PY" -c 'import cv2; print(cv2.__version__)'), mcap $(ver mcap), mcap-ros2-support $(ver mcap-ros2-support)"
echo "== work directory $WORK"

# The thesis square with every camera parameter spelled out (so the check compares against
# values written here, not defaults) and a start pose away from the world origin (so the world
# frame and the start frame differ and check 2 means something).
CAMERA='camera: (width: 640, height: 480, fx: 816.2478, fy: 809.7487, cx: 301.3167, cy: 242.6526, k1: 0.016, k2: 0.4792, p1: 0.0007, p2: -0.0004, k3: 0.0125),'
START='start: (x_m: 0.3, y_m: -0.2, theta_deg: 20.0),'
SCEN="$WORK/scenario.ron"
sed -e "s/^\( *\)camera: (),/\1$CAMERA/" \
    -e "s/^\( *\)start: (x_m: 0.0, y_m: 0.0, theta_deg: 0.0),/\1$START/" \
    "$ROOT/scenarios/thesis_square.ron" >"$SCEN"
grep -q 'fx: 816.2478' "$SCEN" && grep -q 'theta_deg: 20.0' "$SCEN" || {
    echo "could not set the camera / start pose in $SCEN" >&2
    exit 1
}

echo "== twin export"
rm -rf "$WORK/export"
"$TWIN" export "$SCEN" --format tum,euroc,kitti,mcap --out "$WORK/export"
rm -rf "$WORK/export-ros2"
"$TWIN" export "$SCEN" --format mcap --profile ros2 --out "$WORK/export-ros2"
# The first metre of the same scenario with the sensor's MJPEG round trip on (check 11's
# CompressedImage).
JPEG_Q=80
"$VENV/bin/python" - "$SCEN" "$WORK/scenario_jpeg.ron" "$JPEG_Q" <<'PYEOF'
import re, sys
text = open(sys.argv[1]).read()
text, n1 = re.subn(r"(camera: \(width: 640,)", rf"\1 sensor: (jpeg_quality: Some({sys.argv[3]})),", text)
text, n2 = re.subn(r"motion: \[.*?\n    \],", "motion: [Straight(metres: 1.0, rpm: 20.0)],", text, flags=re.S)
assert n1 == 1 and n2 == 1, (n1, n2)
open(sys.argv[2], "w").write(text)
PYEOF
rm -rf "$WORK/export-jpeg"
"$TWIN" export "$WORK/scenario_jpeg.ron" --format tum,mcap --out "$WORK/export-jpeg"
echo "== twin calibrate (pixel noise off)"
sed -e 's/pixel_noise_sigma: [0-9.]*/pixel_noise_sigma: 0.0/' "$ROOT/scenarios/calibration.ron" >"$WORK/calibration.ron"
grep -q 'pixel_noise_sigma: 0.0' "$WORK/calibration.ron" || { echo "could not turn the calibration noise off" >&2; exit 1; }
rm -rf "$WORK/calib-views"
"$TWIN" calibrate "$WORK/calibration.ron" --views-out "$WORK/calib-views" --out "$WORK/calib-views/calib.yaml"
echo "== twin run"
rm -rf "$WORK/run"
"$TWIN" run "$SCEN" --out "$WORK/run" --json >"$WORK/run.json"
cat "$WORK/run.json"
echo

# evo_ape → RMSE (from the saved results' stats.json).
ape() {
    local name=$1
    shift
    rm -f "$WORK/$name.zip"
    "$VENV/bin/evo_ape" tum "$@" --no_warnings --save_results "$WORK/$name.zip" >"$WORK/$name.log"
    "$PY" - "$WORK/$name.zip" <<'PYEOF'
import json, sys, zipfile
print(json.loads(zipfile.ZipFile(sys.argv[1]).read("stats.json"))["rmse"])
PYEOF
}
R="$WORK/run"
E="$WORK/export/tum"
ape1=$(ape none "$R/groundtruth.txt" "$R/estimate.txt")
ape2=$(ape origin "$E/groundtruth_body.txt" "$R/estimate.txt" --align_origin)
ape3=$(ape umeyama "$R/groundtruth.txt" "$R/estimate.txt" -a)

"$PY" - "$WORK" "$ape1" "$ape2" "$ape3" <<'PYEOF'
import json, sys
from pathlib import Path

import cv2
import numpy as np
import yaml
from scipy.spatial.transform import Rotation

work = Path(sys.argv[1])
ape_none, ape_origin, ape_umeyama = map(float, sys.argv[2:5])
rep = json.loads((work / "run.json").read_text())
fail = []


def check(name, ok, detail):
    print(f"{'PASS' if ok else 'FAIL'}  {name}: {detail}")
    if not ok:
        fail.append(name)


tol = 1e-4
ate = rep["ate_rmse_m"]
se2 = rep["ate_rmse_se2_aligned_m"]
check("1 evo_ape (no alignment) = twin ate_rmse_m", abs(ape_none - ate) <= tol,
      f"evo {ape_none:.9f} m, twin {ate:.9f} m, diff {abs(ape_none - ate):.2e}")
check("2 evo_ape --align_origin on exported body truth = twin ate_rmse_m",
      abs(ape_origin - ate) <= tol,
      f"evo {ape_origin:.9f} m, twin {ate:.9f} m, diff {abs(ape_origin - ate):.2e}")
check("3 evo_ape -a (SE(3) Umeyama) = twin ate_rmse_se2_aligned_m", abs(ape_umeyama - se2) <= tol,
      f"evo {ape_umeyama:.9f} m, twin {se2:.9f} m, diff {abs(ape_umeyama - se2):.2e}")


def tum(path):
    rows = [l.split() for l in path.read_text().splitlines() if l.strip() and not l.startswith("#")]
    return [r[0] for r in rows], np.array([[float(x) for x in r[1:]] for r in rows])


def mat(p):  # tx ty tz qx qy qz qw -> 4x4
    m = np.eye(4)
    m[:3, :3] = Rotation.from_quat(p[3:7]).as_matrix()
    m[:3, 3] = p[:3]
    return m


tumdir = work / "export" / "tum"
t_cam, cam = tum(tumdir / "groundtruth.txt")
t_body, body = tum(tumdir / "groundtruth_body.txt")
sensor = yaml.safe_load((work / "export" / "euroc" / "mav0" / "cam0" / "sensor.yaml").read_text())
b_t_c = np.array(sensor["T_BS"]["data"], dtype=float).reshape(4, 4)
err = max(np.abs(mat(b) @ b_t_c - mat(c)).max() for b, c in zip(body, cam))
check("4 camera truth = body truth ∘ T_BS", t_cam == t_body and err < 1e-6,
      f"{len(cam)} poses, max element error {err:.2e}")

# 5. calibration.yaml through OpenCV, against the values this script put in the scenario.
fs = cv2.FileStorage(str(tumdir / "calibration.yaml"), cv2.FILE_STORAGE_READ)
K = fs.getNode("camera_matrix").mat()
D = fs.getNode("distortion_coefficients").mat().ravel()
w, h = int(fs.getNode("image_width").real()), int(fs.getNode("image_height").real())
fs.release()
K_want = np.array([[816.2478, 0, 301.3167], [0, 809.7487, 242.6526], [0, 0, 1]])
D_want = np.array([0.016, 0.4792, 0.0007, -0.0004, 0.0125])
check("5 cv2.FileStorage calibration.yaml = scenario camera",
      (w, h) == (640, 480) and np.array_equal(K, K_want) and np.array_equal(D, D_want),
      f"{w}x{h}, fx {K[0,0]} fy {K[1,1]} cx {K[0,2]} cy {K[1,2]}, dist {D.tolist()}")

# 6. TUM association and images.
def index(path):
    rows = [l.split() for l in path.read_text().splitlines() if l.strip() and not l.startswith("#")]
    return [r[0] for r in rows], [r[1] for r in rows]


t_rgb, f_rgb = index(tumdir / "rgb.txt")
t_depth, f_depth = index(tumdir / "depth.txt")
missing = [f for f in f_rgb + f_depth if not (tumdir / f).exists()]
# The TUM benchmark's associate.py pairs nearest stamps within 0.02 s; here every pair is exact.
dt = max(abs(float(a) - float(b)) for a, b in zip(t_rgb, t_depth))
rgb = cv2.imread(str(tumdir / f_rgb[len(f_rgb) // 2]), cv2.IMREAD_UNCHANGED)
dep = cv2.imread(str(tumdir / f_depth[len(f_depth) // 2]), cv2.IMREAD_UNCHANGED)
valid = dep[dep > 0] / 5000.0
check("6 TUM rgb/depth/groundtruth association exact",
      t_rgb == t_depth == t_cam and dt == 0.0 and not missing
      and rgb.dtype == np.uint8 and rgb.shape == (h, w)
      and dep.dtype == np.uint16 and dep.shape == (h, w),
      f"{len(t_rgb)} frames, max |Δt| {dt}, {len(missing)} missing files; rgb {rgb.dtype} {rgb.shape}, "
      f"depth {dep.dtype} {dep.shape} ({valid.min():.3f}–{valid.max():.3f} m)")

# 7. KITTI poses = camera truth relative to the first camera pose.
kitti = np.loadtxt(work / "export" / "kitti" / "poses.txt").reshape(-1, 3, 4)
c0inv = np.linalg.inv(mat(cam[0]))
kerr = max(np.abs((c0inv @ mat(c))[:3, :] - k).max() for c, k in zip(cam, kitti))
check("7 KITTI poses.txt = TUM camera truth in the first camera frame",
      len(kitti) == len(cam) and kerr < 1e-6, f"{len(kitti)} poses, max element error {kerr:.2e}")

if fail:
    print(f"{len(fail)} check(s) failed")
    sys.exit(1)
PYEOF

# 8–10: twin eval against evo, the MCAP files through the Python readers, eval's formats.
"$PY" - "$WORK" "$TWIN" "$VENV/bin" <<'PYEOF'
import collections, json, os, subprocess, sys, zipfile
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from scipy.spatial.transform import Rotation

work, twin, bindir = Path(sys.argv[1]), sys.argv[2], Path(sys.argv[3])
run = work / "run"
fail = []


def check(name, ok, detail):
    print(f"{'PASS' if ok else 'FAIL'}  {name}: {detail}")
    if not ok:
        fail.append(name)


def tum(path):
    return [l.split() for l in Path(path).read_text().splitlines() if l.strip() and not l.startswith("#")]


def twin_eval(est, align, fmt="tum"):
    out = subprocess.run([twin, "eval", "--truth", str(run), "--estimate", str(est), "--align", align,
                          "--format", fmt, "--json"], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def evo(cmd, est, flags):
    z = work / "evo_eval.zip"
    if z.exists():
        z.unlink()
    subprocess.run([str(bindir / cmd), "tum", str(run / "groundtruth.txt"), str(est), "--no_warnings",
                    "--save_results", str(z), *flags], check=True, capture_output=True)
    return json.loads(zipfile.ZipFile(z).read("stats.json"))["rmse"]


# A monocular stand-in: the estimate moved rigidly in 3D and scaled by 0.37.
R, s, t = Rotation.from_euler("xyz", [0.3, -0.2, 1.1]), 0.37, np.array([1.5, -0.7, 0.4])
rows = tum(run / "estimate.txt")
with open(work / "mono.txt", "w") as f:
    for r in rows:
        p = s * R.apply(np.array(r[1:4], float)) + t
        q = (R * Rotation.from_quat(np.array(r[4:8], float))).as_quat()
        f.write(r[0] + " " + " ".join(f"{v:.9f}" for v in [*p, *q]) + "\n")
flags = {"origin": ["--align_origin"], "se2": ["-a"], "se3": ["-a"], "sim3": ["-a", "-s"]}
rpe = ["--delta", "10", "--delta_unit", "f", "--all_pairs"]
lines, worst = [], 0.0
for name, est, aligns in [("estimate.txt", run / "estimate.txt", ["origin", "se2", "se3", "sim3"]),
                          ("mono.txt", work / "mono.txt", ["origin", "se3", "sim3"])]:
    for al in aligns:
        tw = twin_eval(est, al)
        ape = evo("evo_ape", est, flags[al])
        rt = evo("evo_rpe", est, flags[al] + rpe + ["-r", "trans_part"])
        rr = evo("evo_rpe", est, flags[al] + rpe + ["-r", "angle_deg"])
        d = max(abs(ape - tw["ate_rmse_m"]), abs(rt - tw["rpe_trans_rmse_m"]))
        worst = max(worst, d)
        lines.append(f"{name} {al}: ATE evo {ape:.9f} twin {tw['ate_rmse_m']:.9f}, RPE evo {rt:.9f} "
                     f"twin {tw['rpe_trans_rmse_m']:.9f} m, {rr:.6f}° / {tw['rpe_rot_rmse_deg']:.6f}°, "
                     f"scale {tw['scale']:.6f}")
print("\n".join("      " + l for l in lines))
check("8 twin eval = evo_ape / evo_rpe for origin, se2, se3, sim3", worst <= 1e-6,
      f"{len(lines)} cases, max |twin − evo| {worst:.2e} m")

# 9. MCAP through the Python readers.
body = tum(work / "export" / "tum" / "groundtruth_body.txt")
n = len(body)
counts, bad, truth_err = collections.Counter(), [], 0.0
for path in [work / "export" / "mcap" / "dataset.mcap", run / "run.mcap"]:
    with open(path, "rb") as f:
        for schema, channel, msg in make_reader(f).iter_messages():
            v = json.loads(msg.data)
            props = json.loads(schema.data)["properties"]
            if channel.message_encoding != "json" or schema.encoding != "jsonschema" \
                    or any(k not in props for k in v):
                bad.append(channel.topic)
            counts[(path.name, channel.topic)] += 1
            if path.parent.name == "mcap" and channel.topic == "/truth/pose":
                b = body[counts[(path.name, channel.topic)] - 1]
                p, q = v["pose"]["position"], v["pose"]["orientation"]
                got = [p["x"], p["y"], p["z"], q["x"], q["y"], q["z"], q["w"]]
                truth_err = max(truth_err, max(abs(a - float(c)) for a, c in zip(got, b[1:])))
ros_counts = collections.Counter()
with open(work / "export-ros2" / "mcap" / "dataset.mcap" if (work / "export-ros2" / "mcap").is_dir()
          else work / "export-ros2" / "dataset.mcap", "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    profile = reader.get_header().profile
    for schema, channel, msg, dec in reader.iter_decoded_messages():
        ros_counts[(schema.name, channel.topic)] += 1
        if "offered_qos_profiles" not in channel.metadata or schema.encoding != "ros2msg":
            bad.append(channel.topic)
        if channel.topic == "/ground_truth/odom":
            b = body[ros_counts[(schema.name, channel.topic)] - 1]
            p, q = dec.pose.pose.position, dec.pose.pose.orientation
            got = [p.x, p.y, p.z, q.x, q.y, q.z, q.w]
            truth_err = max(truth_err, max(abs(a - float(c)) for a, c in zip(got, b[1:])))
per_frame = [k for k in counts if k[1] not in ("/world", "/wheels", "/keyframes", "/loops")]
ros_frame = [k for k in ros_counts if k[1] != "/wheels/joint_states"]
ok = (not bad and all(counts[k] == (2 * n if k[1] == "/tf" else n) for k in per_frame)
      and all(ros_counts[k] == n for k in ros_frame) and profile == "ros2" and truth_err < 1e-9)
check("9 mcap / mcap_ros2 decode every channel", ok,
      f"foxglove + run.mcap {sum(counts.values())} JSON messages on {len(counts)} channels "
      f"({len(bad)} off-schema), ros2 {sum(ros_counts.values())} CDR messages on "
      f"{', '.join(sorted(t for t, _ in ros_counts))}; truth vs TUM body {truth_err:.1e}")

# 10. The same estimate as KITTI (+ times.txt) and EuRoC CSV.
kdir = work / "kitti_est"
kdir.mkdir(exist_ok=True)
with open(kdir / "poses.txt", "w") as fk, open(kdir / "times.txt", "w") as ft, \
        open(work / "estimate.csv", "w") as fe:
    fe.write("#timestamp [ns],p_x,p_y,p_z,q_w,q_x,q_y,q_z\n")
    for r in rows:
        p, q = np.array(r[1:4], float), np.array(r[4:8], float)
        m = np.hstack([Rotation.from_quat(q).as_matrix(), p[:, None]])
        fk.write(" ".join(f"{v:.12e}" for v in m.ravel()) + "\n")
        ft.write(r[0] + "\n")
        fe.write(f"{round(float(r[0]) * 1e9)},{r[1]},{r[2]},{r[3]},{r[7]},{r[4]},{r[5]},{r[6]}\n")
a = [twin_eval(run / "estimate.txt", "se3")["ate_rmse_m"], twin_eval(kdir / "poses.txt", "se3", "kitti")["ate_rmse_m"],
     twin_eval(work / "estimate.csv", "se3", "euroc")["ate_rmse_m"]]
check("10 twin eval reads TUM, KITTI and EuRoC alike", max(a) - min(a) <= 1e-9,
      f"ATE (se3) {a[0]:.9f} / {a[1]:.9f} / {a[2]:.9f} m")

if fail:
    print(f"{len(fail)} check(s) failed")
    sys.exit(1)
PYEOF

# 11–14: MCAP images, transforms, counts and stamps; the chessboard corners through OpenCV.
"$PY" "$ROOT/tools/scripts/real_clients_mcap.py" "$WORK" "$JPEG_Q"
"$PY" "$ROOT/tools/scripts/real_clients_chessboard.py" "$WORK/calib-views"
echo "all real-client checks passed"

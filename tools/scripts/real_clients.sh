#!/usr/bin/env bash
# Real-client checks of twin's exported datasets and run outputs, with the tools people actually
# use: evo (trajectory metrics) and OpenCV (calibration files, images).
#
#   tools/scripts/real_clients.sh            # from the repository root
#
# Environment: TWIN_VENV (default /tmp/twin-venv; created with evo + opencv-python-headless if
# missing), TWIN (default target/release/twin; built if missing), TWIN_CHECK_DIR (work directory,
# default a fresh mktemp directory). Needs network access the first time (pip). Not run in CI,
# because CI does not install evo.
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
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
VENV=${TWIN_VENV:-/tmp/twin-venv}
TWIN=${TWIN:-$ROOT/target/release/twin}
WORK=${TWIN_CHECK_DIR:-$(mktemp -d /tmp/twin-real-clients.XXXXXX)}
mkdir -p "$WORK"

if [[ ! -x "$VENV/bin/evo_ape" ]] || ! "$VENV/bin/python" -c 'import cv2' 2>/dev/null; then
    echo "== creating $VENV with evo and opencv-python-headless"
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install --quiet evo opencv-python-headless
fi
PY="$VENV/bin/python"
if [[ ! -x "$TWIN" ]]; then
    echo "== building twin"
    (cd "$ROOT" && cargo build --release --bin twin)
fi
echo "== evo $("$VENV/bin/pip" show evo | awk '/^Version/{print $2}'), opencv $("$PY" -c 'import cv2; print(cv2.__version__)')"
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
"$TWIN" export "$SCEN" --format tum,euroc,kitti --out "$WORK/export"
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
print("all real-client checks passed")
PYEOF

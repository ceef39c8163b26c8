#!/usr/bin/env bash
# Regenerates tests/data/compare_golden.json: the metrics of the independent tool
# shared/reference/tools/compare.py (numpy + OpenEXR + flip-evaluator) that
# `radcache compare` must reproduce (checked by tests/compare.rs).
#
# Python environment (outside the repository; Mitsuba is not needed):
#   python3 -m venv /tmp/cmpvenv
#   /tmp/cmpvenv/bin/pip install numpy==1.26.4 OpenEXR==3.5.3 flip-evaluator==1.7
#
# Usage (from anywhere):
#   tests/data/make_compare_golden.sh [PYTHON]      # default /tmp/cmpvenv/bin/python
#   COMPARE_TOOLS=DIR overrides the folder of compare.py (default ../shared/reference/tools
#   beside the repository).
#
# Cases (reference = the Mitsuba 8192-spp render in tests/data/reference/):
#   cycles_vs_mitsuba   test = the Cycles 1024-spp render (a real pair of renderers)
#   mitsuba_times_1.05  test = reference * float32(1.05)  (f32 arithmetic)
#   mitsuba_plus_0.01   test = reference + float32(0.01)  (f32 arithmetic)
# The synthetic tests are written as f32 EXR files and read back by compare.py;
# tests/compare.rs rebuilds them in memory with the same f32 operations.
#
# Values are compare.py's `compare()` results at full double precision: its
# `--json` output rounds to 7 decimals, too coarse for a 1e-6 relative check of
# relMSE ~ 1e-3. The script also runs the `--json` command line and checks that it
# prints the same numbers rounded.
#
# `ldr_flip_flip_evaluator` is not compare.py output: it is flip-evaluator's
# LDR-FLIP on both images tone-mapped as radcache's `Image::to_srgb8(0)` (clamp to
# [0, 1], sRGB encode in f32, round to 8 bits), the quantity radcache reports as
# `flip_ldr` through nv-flip; `hdr_flip` is compare.py's HDR-FLIP.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
python="${1:-/tmp/cmpvenv/bin/python}"
tools="${COMPARE_TOOLS:-$repo/../shared/reference/tools}"

cd "$repo"
trap 'rm -f "$here/compare_golden.json.tmp"' EXIT
"$python" - "$tools" > "$here/compare_golden.json.tmp" <<'PY'
import hashlib, json, os, subprocess, sys, tempfile
from importlib.metadata import version

tools = sys.argv[1]
sys.path.insert(0, tools)
import numpy as np
import OpenEXR
import flip_evaluator
import compare  # shared/reference/tools/compare.py

REF = "tests/data/reference/cbox_gltf_mitsuba_8192spp.exr"
CYCLES = "tests/data/reference/cbox_gltf_cycles_1024spp.exr"


def srgb8(img):
    """radcache's Image::to_srgb8(0.0), in f32, returned as floats in [0, 1] for FLIP."""
    v = np.clip(img, np.float32(0), np.float32(1)).astype(np.float32)
    s = np.where(v <= np.float32(0.0031308), v * np.float32(12.92),
                 np.float32(1.055) * np.power(v, np.float32(1 / 2.4)) - np.float32(0.055))
    q = np.floor(s.astype(np.float32) * np.float32(255) + np.float32(0.5))
    return (q / 255.0).astype(np.float32)


def write_exr(path, img):
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, {"RGB": np.ascontiguousarray(img, dtype=np.float32)}) as f:
        f.write(path)


def cli(ref_path, test_path):
    out = subprocess.run([sys.executable, os.path.join(tools, "compare.py"), ref_path, test_path, "--json"],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


ref = compare.read_exr(REF)
tmp = tempfile.mkdtemp(prefix="compare_golden.")
cases = [
    ("cycles_vs_mitsuba", CYCLES, None),
    ("mitsuba_times_1.05", None, {"op": "multiply", "value": 1.05, "test": ref * np.float32(1.05)}),
    ("mitsuba_plus_0.01", None, {"op": "add", "value": 0.01, "test": ref + np.float32(0.01)}),
]
out_cases = []
for name, test_path, synthetic in cases:
    if synthetic is not None:
        test_path_for_tool = os.path.join(tmp, name + ".exr")
        write_exr(test_path_for_tool, synthetic.pop("test"))
    else:
        test_path_for_tool = test_path
    test = compare.read_exr(test_path_for_tool)
    r = compare.compare(ref, test)
    # The command line must print the same numbers (rounded to 7 decimals).
    c = cli(REF, test_path_for_tool)
    for key, value in r.items():
        assert abs(c[key] - round(value, 7)) < 1e-12, (name, key, c[key], value)
    _, ldr_flip, _ = flip_evaluator.evaluate(srgb8(ref), srgb8(test), "LDR")
    out_cases.append(dict(name=name, reference=REF, test=test_path, synthetic=synthetic,
                          width=int(ref.shape[1]), height=int(ref.shape[0]),
                          **{k: float(v) for k, v in r.items()},
                          ldr_flip_flip_evaluator=float(ldr_flip)))

with open(os.path.join(tools, "compare.py"), "rb") as f:
    tool_sha256 = hashlib.sha256(f.read()).hexdigest()
golden = dict(
    generator="tests/data/make_compare_golden.sh",
    tool="shared/reference/tools/compare.py",
    tool_sha256=tool_sha256,
    versions={"python": sys.version.split()[0], "numpy": np.__version__,
              "OpenEXR": version("OpenEXR"), "flip-evaluator": version("flip-evaluator")},
    keys="rmse, rel_mse, mean_lum_ref, mean_lum_test, lum_ratio, hdr_flip: compare.compare() in full "
         "precision; ldr_flip_flip_evaluator: flip-evaluator LDR-FLIP of the 8-bit sRGB tone-mapped pair",
    cases=out_cases,
)
print(json.dumps(golden, indent=2))
PY
mv "$here/compare_golden.json.tmp" "$here/compare_golden.json"
echo "wrote $here/compare_golden.json" >&2

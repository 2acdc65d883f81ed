#!/usr/bin/env bash
# DPMFoam (OpenFOAM v1912, Debian package `openfoam`) side of the bubbling-bed benchmark.
#
#   bash bench/dpmfoam/run_dpmfoam.sh [--end-time T] [--json FILE] [--fluid-dt DT]
#        [--crs N] [--youngs E] [--inlet superficial|face] [--p-every N] [--keep]
#        [--workdir DIR]
#
# Copies case_template/ to a scratch folder under /tmp, writes the 9,240 lattice positions
# (make_lattice.py) to constant/kinematicCloudPositions, runs blockMesh and DPMFoam on one core
# (nice -n 5) and prints a JSON report (also written to --json FILE, with FILE's stem + _dp.csv
# holding the whole pressure-drop series). See README.md.
#
#   --end-time T    simulated seconds (default 0.01)
#   --fluid-dt DT   CFD step (default 2.5e-6 = the DEM step: one gas step per DEM step, DEM
#                   step fixed); e.g. 2.5e-5 gives ~10 adaptive DEM sub-steps per gas step
#   --crs N         collisionResolutionSteps (default: 12 when fluid-dt <= 2.5e-6, which
#                   keeps one DEM step per gas step; else 27, which makes v1912's adaptive
#                   sub-step ~2.5e-6 s at a max particle speed of 0.5 m/s)
#   --youngs E      Young's modulus [Pa] of particles and walls (default 5e6)
#   --inlet MODE    superficial (default): 0.66 m/s superficial inflow (interstitialInlet-
#                   Velocity); face: 0.66 m/s on the face, superficial = alpha x 0.66 (granair)
#   --p-every N     write the patch pressures every N gas steps (default 1)
#   --keep          keep the scratch case (default: keep only on failure)
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PY=/usr/bin/python3

end_time=0.01
fluid_dt=2.5e-6
crs=auto
youngs=5e6
inlet=superficial
p_every=1
json=""
keep=0
workdir=""

while [ $# -gt 0 ]; do
    case "$1" in
        --end-time) end_time="$2"; shift 2 ;;
        --fluid-dt) fluid_dt="$2"; shift 2 ;;
        --crs) crs="$2"; shift 2 ;;
        --youngs) youngs="$2"; shift 2 ;;
        --inlet) inlet="$2"; shift 2 ;;
        --p-every) p_every="$2"; shift 2 ;;
        --json) json="$2"; shift 2 ;;
        --keep) keep=1; shift ;;
        --workdir) workdir="$2"; shift 2 ;;
        -h|--help) sed -n '2,27p' "$0"; exit 0 ;;
        *) echo "unknown option: $1" >&2; exit 2 ;;
    esac
done

if [ "$crs" = auto ]; then
    crs=$($PY -c "print(12 if float('$fluid_dt') <= 2.5e-6 * (1 + 1e-9) else 27)")
fi

for tool in blockMesh DPMFoam; do
    command -v "$tool" >/dev/null || {
        echo "$tool not found: apt-get install -y openfoam (Debian 12: OpenFOAM v1912)" >&2
        exit 1
    }
done
# The Debian package puts the binaries in /usr/bin and its etc/ (global controlDict etc.) in
# /usr/share/openfoam; its etc/bashrc is not needed (and half-works), WM_PROJECT_DIR is enough.
if [ -z "${WM_PROJECT_DIR:-}" ] && [ -d /usr/share/openfoam/etc ]; then
    export WM_PROJECT_DIR=/usr/share/openfoam
fi
of_pkg="$(dpkg-query -W -f='${Version}' openfoam 2>/dev/null || echo unknown)"

if [ -z "$workdir" ]; then
    workdir="$(mktemp -d /tmp/granair_dpmfoam.XXXXXX)"
else
    rm -rf "$workdir"; mkdir -p "$workdir"
fi
case_dir="$workdir/case"
cp -r "$here/case_template" "$case_dir"

$PY "$here/make_lattice.py" --openfoam "$case_dir/constant/kinematicCloudPositions" >&2
$PY "$here/case_tools.py" fill "$case_dir" --end-time "$end_time" --fluid-dt "$fluid_dt" \
    --crs "$crs" --youngs "$youngs" --inlet "$inlet" --p-every "$p_every"

cd "$case_dir"
blockMesh > log.blockMesh 2>&1 || { echo "blockMesh failed, see $case_dir/log.blockMesh" >&2; exit 1; }
checkMesh > log.checkMesh 2>&1 || true

echo "DPMFoam: end time $end_time s, fluid dt $fluid_dt s, crs $crs, E $youngs Pa, inlet $inlet," \
     "case $case_dir" >&2
t0=$(date +%s.%N)
set +e
nice -n 5 DPMFoam > log.DPMFoam 2>&1
rc=$?
set -e
t1=$(date +%s.%N)
wall=$($PY -c "print($t1 - $t0)")
if [ $rc -ne 0 ]; then
    echo "DPMFoam failed (rc $rc) after $wall s; log: $case_dir/log.DPMFoam" >&2
    tail -30 log.DPMFoam >&2
    exit 1
fi

json_args=()
[ -n "$json" ] && json_args=(--json "$json")
$PY "$here/case_tools.py" report "$case_dir" --wall-s "$wall" --fluid-dt "$fluid_dt" \
    --crs "$crs" --youngs "$youngs" --inlet "$inlet" "${json_args[@]}" \
    --set "openfoam_package=openfoam $of_pkg" --set "end_time_requested_s=$end_time" \
    --set "case_dir=$case_dir" --set "host_cores=$(nproc)"

if [ $keep -eq 0 ]; then
    rm -rf "$workdir"
fi

#!/usr/bin/env bash
# Independent-solver check (OpenSees) of the vehicle frame FE model and of the complete
# vehicle of problems/vehicle.toml (stage 4), idempotent and callable from .ci/run on a
# fresh machine: installs Debian's libblas3/liblapack3 and PyPI's openseespy only if
# missing, exports the meshes from Rust, and compares the frequencies (exit 1 on > 0.5 %).
set -euo pipefail
cd "$(dirname "$0")/../.."

missing=()
for pkg in libblas3 liblapack3; do
    dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
if [ "${#missing[@]}" -gt 0 ]; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}"
fi
if ! python3 -c "import openseespy.opensees" >/dev/null 2>&1; then
    python3 -m pip install --quiet openseespy \
        || python3 -m pip install --quiet --break-system-packages openseespy
fi

out=target/validate
mkdir -p "$out"
cargo run --release --quiet --example export_frame -- "$out/frame_mesh.json"
python3 scripts/validate/opensees_frame.py "$out/frame_mesh.json"
cargo run --release --quiet --example export_vehicle -- "$out/vehicle_model.json"
python3 scripts/validate/opensees_vehicle.py "$out/vehicle_model.json"

#!/usr/bin/env bash
# FilterPy on the same paper-mode model, side by side with the Rust filters.
# Makes its own virtual environment (bench/filterpy/.venv: filterpy, numpy,
# scipy from PyPI), checks FilterPy against the Rust reference and fast
# filters (20 steps, to 1e-9), then times predict + update at n = 16 and 28.
#   bash bench/filterpy/run.sh [REPS] [STEPS]      (default 11 x 300)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$here/../.."
venv="$here/.venv"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet filterpy numpy scipy
fi
"$venv/bin/python" -c "import filterpy, numpy, sys; print('python', sys.version.split()[0], 'filterpy', filterpy.__version__, 'numpy', numpy.__version__)"
out="$(mktemp)"
(cd "$root" && cargo run --quiet --release -p sins-strapdown --example crosscheck) > "$out"
"$venv/bin/python" "$here/ukf_filterpy.py" "$out" "${1:-11}" "${2:-300}"
rm -f "$out"

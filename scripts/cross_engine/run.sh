#!/usr/bin/env bash
# Cross-engine accuracy check (docs/cross_engine.md): the straight-line traction threshold, the
# block on an incline and the combined-slip case in MuJoCo, PyBullet and twmr, against closed
# forms. Creates a virtual environment, pip-installs the pinned peers (requirements.txt), runs
# cross_engine.py and writes $OUT/results.md (the tables) and $OUT/results.json (every number).
#
#   scripts/cross_engine/run.sh [TWMR_BINARY]
#
# env: TWMR    the twmr binary (or the first argument); default target/release/twmr of this
#              repository, built with `cargo build --release` if it is missing
#      VENV    the virtual environment (default scripts/cross_engine/.venv; reused if present)
#      OUT     the output directory (default scripts/cross_engine/out)
#      PYTHON  the interpreter that creates the venv (default python3)
#      MAIN_ONLY=1  skip the sensitivity variants (cone, noslip, cylinder wheels)
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
REPO="$(cd "$HERE/../.." && pwd)"
PY=${PYTHON:-python3}
VENV=${VENV:-$HERE/.venv}
OUT=${OUT:-$HERE/out}
DEFAULT_TWMR="$REPO/target/release/twmr"
TWMR=${TWMR:-${1:-$DEFAULT_TWMR}}

if [ ! -x "$TWMR" ]; then
  if [ "$TWMR" = "$DEFAULT_TWMR" ]; then
    echo "# building twmr (cargo build --release)"
    (cd "$REPO" && cargo build --release)
  else
    echo "no twmr binary at $TWMR" >&2
    exit 2
  fi
fi
TWMR="$(cd "$(dirname "$TWMR")" && pwd)/$(basename "$TWMR")"

if [ ! -x "$VENV/bin/python" ]; then
  echo "# creating $VENV"
  "$PY" -m venv "$VENV"
fi
echo "# pip install -r requirements.txt"
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r "$HERE/requirements.txt"
"$VENV/bin/python" - <<'PYEOF'
import importlib.metadata as md
print("# versions: " + " ".join(f"{p}={md.version(p)}" for p in ("mujoco", "pybullet", "numpy")))
PYEOF

mkdir -p "$OUT"
ARGS=(--twmr "$TWMR" --out "$OUT")
[ "${MAIN_ONLY:-0}" = 1 ] && ARGS+=(--main-only)
"$VENV/bin/python" "$HERE/cross_engine.py" "${ARGS[@]}" 2> >(grep -v '^pybullet build time' >&2)

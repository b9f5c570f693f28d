#!/usr/bin/env bash
# Set up infogather-bench in ./.venv: system library for Open3D and bubblewrap (as root, via apt-get),
# then the package with its test extras. Safe to re-run: a no-op when nothing changed.
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON=${PYTHON:-python3}
VENV=${VENV:-.venv}

need_apt=()
if ! ldconfig -p 2>/dev/null | grep -q 'libusb-1.0.so.0'; then
  need_apt+=(libusb-1.0-0)
fi
if ! "$PYTHON" -c 'import venv, ensurepip' >/dev/null 2>&1; then
  need_apt+=(python3-venv)
fi
# bubblewrap: the sandbox of isolated policies (without it they run in plain processes, and say so)
if ! command -v bwrap >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    need_apt+=(bubblewrap)
  else
    echo "setup: recommended: 'sudo apt-get install bubblewrap' sandboxes isolated policies" >&2
  fi
fi
# optional: headless Chromium, for the test that opens report.html in a real browser
if ! command -v chromium >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    need_apt+=(chromium)
  else
    echo "setup: optional: 'sudo apt-get install chromium' enables the browser test of report.html" >&2
  fi
fi
if [ ${#need_apt[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "setup: installing system packages: ${need_apt[*]}"
    # another apt (an unattended upgrade, say) may hold the lock: wait for it, up to 10 min
    lock=(-o DPkg::Lock::Timeout=600)
    if command -v fuser >/dev/null && fuser /var/lib/dpkg/lock-frontend /var/lib/apt/lists/lock >/dev/null 2>&1; then
      echo "setup: another apt holds its lock; waiting for it (up to 10 min)"
    fi
    apt-get "${lock[@]}" update -qq
    DEBIAN_FRONTEND=noninteractive apt-get "${lock[@]}" install -y -qq "${need_apt[@]}" >/dev/null
  else
    echo "setup: missing system packages: ${need_apt[*]}" >&2
    echo "setup: install them first, e.g.  sudo apt-get install ${need_apt[*]}" >&2
    exit 2
  fi
fi

"$PYTHON" - <<'PY' || { echo "setup: Python 3.10 or newer is needed" >&2; exit 2; }
import sys
sys.exit(0 if sys.version_info >= (3, 10) else 1)
PY

[ -x "$VENV/bin/python" ] || "$PYTHON" -m venv "$VENV"
stamp="$VENV/.installed-$(sha256sum pyproject.toml | cut -c1-16)"
if [ ! -f "$stamp" ]; then
  echo "setup: installing infogather-bench and its dependencies into $VENV"
  # uv (installed into the venv) installs from its cache in seconds where pip takes about a
  # minute, and byte-compiles on every core; pip where uv cannot be had or fails
  if "$VENV/bin/python" -m pip install -q "uv>=0.5" >/dev/null 2>&1 &&
     "$VENV/bin/uv" pip install -q --compile-bytecode --python "$VENV/bin/python" -e ".[dev]"; then
    :
  else
    echo "setup: installing with pip (uv unavailable)"
    # editable installs from pyproject.toml need pip 21.3 (Python 3.10's own is newer)
    "$VENV/bin/python" - <<'PY' || "$VENV/bin/python" -m pip install -q --upgrade pip
import sys
from importlib.metadata import version
sys.exit(0 if tuple(int(p) for p in version("pip").split(".")[:2]) >= (21, 3) else 1)
PY
    # pip byte-compiles one file after another; compileall does it on every core
    "$VENV/bin/python" -m pip install -q --no-compile -e ".[dev]"
    "$VENV/bin/python" -m compileall -q -j 0 "$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_path("purelib"))')" >/dev/null
  fi
  rm -f "$VENV"/.installed-*
  touch "$stamp"
fi

# last: compile the kernels a run uses into numba's cache beside the sources (once per
# machine and source version; a no-op load when they are cached), so a first run loads them
echo "setup: $("$VENV/bin/python" -m harness.warmup)"

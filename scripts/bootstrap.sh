#!/usr/bin/env bash
# Installs what building and testing this project need, and nothing that is already there:
#   - Debian packages: libclang-dev (bindgen in fmi-sys) and a TTF font (the plots' text) for
#     the main job; for the tests also munge and Slurm (the sweep's cluster test), chromium (the
#     live view's browser test), valgrind (the test that commands run under a profiler),
#     libtbb12 (the Ecos engine that the SSP tests run exported packages in);
#   - the live view's uPlot from the npm registry into live/web/node_modules (npm ci, at
#     the version and integrity live/web/package-lock.json pins; the live crate's build
#     embeds it);
#   - the FMU binaries' build tools in .tools (cargo-zigbuild and zig: the glibc 2.17 baseline),
#     pinned by scripts/build-tools.txt;
#   - with no option (the test command): the test-only Debian packages above and the pytest
#     suite's Python environment in .venv, pinned by tests/requirements.txt. --rust-only (the
#     main job, `cargo xtask run`) installs neither.
# Each environment is re-created only when its list or the Python version changes.
# Usage: scripts/bootstrap.sh [--rust-only]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

python_part=1
case "${1:-}" in
  "") ;;
  --rust-only) python_part=0 ;;
  *) echo "bootstrap: unknown option '$1' (expected --rust-only)" >&2; exit 2 ;;
esac

# What the main job builds with: bindgen's libclang, the plots' font.
debian_packages=(libclang-dev fonts-dejavu-core)
# What only the tests use. munge, slurmctld, slurmd, slurm-client: the one-node Slurm cluster
# the sweep test starts. chromium: the headless browser the live-view test drives. valgrind:
# the test that every command runs under a profiler. libtbb12: the threading library PyPI's
# ecospy links against (the SSP tests' Ecos engine).
if [ "$python_part" -eq 1 ]; then
  debian_packages+=(munge slurmctld slurmd slurm-client chromium valgrind libtbb12)
fi

installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q 'install ok installed'; }

apt_install() {
  local sudo=()
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "bootstrap: need root (or sudo) to install: $*" >&2; exit 1; }
    sudo=(sudo)
  fi
  echo "bootstrap: installing Debian packages: $*"
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "$@"
}

if command -v dpkg-query >/dev/null; then
  missing=()
  for p in "${debian_packages[@]}"; do installed "$p" || missing+=("$p"); done
  if [ "${#missing[@]}" -gt 0 ]; then apt_install "${missing[@]}"; fi
else
  echo "bootstrap: not a Debian system; make sure these are installed: ${debian_packages[*]}" >&2
fi

python=${PYTHON:-python3}
command -v "$python" >/dev/null || { echo "bootstrap: $python not found (set PYTHON)" >&2; exit 1; }
if ! "$python" -c 'import venv, ensurepip' 2>/dev/null; then
  if command -v dpkg-query >/dev/null; then apt_install python3-venv; fi
fi

# venv DIR REQUIREMENTS: a virtual environment with exactly the pinned packages.
venv() {
  local dir=$1 requirements=$2
  local stamp=$dir/requirements.stamp
  local want
  want="$( { "$python" --version 2>&1; cat "$requirements"; } | sha256sum | cut -d' ' -f1)"
  if [ -x "$dir/bin/python" ] && [ "$(cat "$stamp" 2>/dev/null)" = "$want" ]; then
    echo "bootstrap: $dir is up to date"
    return
  fi
  echo "bootstrap: creating $dir from $requirements"
  rm -rf "$dir"
  "$python" -m venv "$dir"
  "$dir/bin/python" -m pip install --quiet --disable-pip-version-check --no-input -r "$requirements"
  echo "$want" > "$stamp"
}

# The live view's third-party code, from the npm registry as package-lock.json pins it (npm ci
# checks each package's integrity hash); re-installed only when the lock file changes.
web=live/web
if ! command -v npm >/dev/null && command -v dpkg-query >/dev/null; then apt_install nodejs npm; fi
command -v npm >/dev/null || { echo "bootstrap: npm not found (install Node.js and npm)" >&2; exit 1; }
web_want="$(sha256sum "$web/package-lock.json" | cut -d' ' -f1)"
if [ "$(cat "$web/node_modules/.lock.stamp" 2>/dev/null)" = "$web_want" ]; then
  echo "bootstrap: $web/node_modules is up to date"
else
  echo "bootstrap: installing $web/node_modules from $web/package-lock.json"
  npm ci --prefix "$web" --ignore-scripts --no-audit --no-fund --loglevel=error
  echo "$web_want" > "$web/node_modules/.lock.stamp"
fi

venv .tools scripts/build-tools.txt
[ "$python_part" -eq 1 ] || exit 0
venv .venv tests/requirements.txt

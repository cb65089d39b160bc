#!/usr/bin/env bash
# Everything `cargo build` needs beyond the Rust toolchain, installed only when missing (so a
# machine that has it all pays a few milliseconds): pkg-config, the fontconfig headers and a
# font for the plots' text (plotters; with apt, or a message naming them where there is no
# apt), pyarrow for the test of `scope export` (tests/export_e2e.rs reads its Parquet output
# with pyarrow), then the pinned MuJoCo library (scripts/fetch-mujoco.sh).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
# What the Rust build truly needs beyond the toolchain: pkg-config and the fontconfig headers
# (plotters finds fonts through fontconfig) and one font for the plots' text. The Python
# package needs none of these (`pip install ./python` takes only libmujoco, from the mujoco
# wheel). Installed with apt where there is apt; elsewhere this says what is missing.
missing=()
if command -v pkg-config >/dev/null 2>&1; then
  pkg-config --exists fontconfig 2>/dev/null || missing+=(fontconfig-headers)
else
  missing+=(pkg-config fontconfig-headers)  # without pkg-config the headers cannot be found
fi
if ! { command -v fc-list >/dev/null 2>&1 && [ -n "$(fc-list 2>/dev/null | head -1)" ]; }; then
  missing+=(a-font)
fi
if [ ${#missing[@]} -gt 0 ]; then
  if command -v apt-get >/dev/null 2>&1 && command -v dpkg >/dev/null 2>&1; then
    need=()
    dpkg -s libfontconfig1-dev >/dev/null 2>&1 || need+=(libfontconfig1-dev)
    dpkg -s fonts-dejavu-core >/dev/null 2>&1 || need+=(fonts-dejavu-core)
    dpkg -s pkg-config >/dev/null 2>&1 || need+=(pkg-config)
    if [ ${#need[@]} -gt 0 ]; then
      if [ "$(id -u)" -ne 0 ] && ! command -v sudo >/dev/null; then
        echo "setup: please install the Debian packages ${need[*]} (needed to build the plots)" >&2
        exit 1
      fi
      sudo=""; [ "$(id -u)" -ne 0 ] && sudo=sudo
      echo "setup: installing ${need[*]}" >&2
      $sudo apt-get update -qq >&2
      DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${need[@]}" >&2
    fi
  else
    echo "setup: the Rust build needs ${missing[*]} (pkg-config, the fontconfig development files and one font, for the plots), and there is no apt here to install them:" >&2
    echo "setup:   Fedora/RHEL: sudo dnf install pkgconf-pkg-config fontconfig-devel dejavu-sans-fonts" >&2
    echo "setup:   macOS (Homebrew): brew install pkg-config fontconfig" >&2
    echo "setup:   no root (e.g. HPC): conda install -c conda-forge pkg-config fontconfig, or a module that provides them" >&2
    echo "setup: (the Python package alone needs none of them: pip install ./python)" >&2
    exit 1
  fi
fi
# Only the test suite needs pyarrow, so a failed install warns instead of stopping `make demo`;
# the export test itself then fails and says what to install.
if ! python3 -c "import pyarrow" >/dev/null 2>&1; then
  echo "setup: installing pyarrow (pip), used by the test of scope export" >&2
  python3 -m pip install --quiet --disable-pip-version-check pyarrow >&2 ||
    echo "setup: warning: pip could not install pyarrow; tests/export_e2e.rs will fail until it is installed (pip install pyarrow)" >&2
fi
exec "$root/scripts/fetch-mujoco.sh"

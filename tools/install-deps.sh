#!/usr/bin/env bash
# Installs the Debian packages walkerd builds and tests with, only those missing.
# Usage: tools/install-deps.sh [--with-training]   (training adds python3-torch, ~600 MiB)
#        tools/install-deps.sh --with-qp-fixtures  (CVXOPT + SciPy for tools/gen_qp_fixtures.py;
#        `make test` reads the committed fixtures and never needs them)
#        tools/install-deps.sh --with-libtorch      (libtorch-dev, for the optional libtorch bench)
# At the end it installs tests/mcap's npm packages (`npm ci`, from the committed lock), only
# when tests/mcap/node_modules does not match package-lock.json.
set -euo pipefail

# Each one is used: by the build (CMake's find_package / pkg-config), a test, a tool, or a
# command the docs give. No OpenSSL: the datagram HMAC is libsodium's (hal/hmac_sha256.hpp).
packages=(
  build-essential cmake ninja-build pkg-config  # pkg-config finds libsodium (hal/CMakeLists.txt)
  libtsan2  # gcc's ThreadSanitizer runtime (`make tsan`)
  libeigen3-dev libspdlog-dev libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev
  libtomlplusplus-dev nlohmann-json3-dev libarchive-dev
  clang-format clang-tidy cppcheck  # tools/lint.sh (clang-tidy also brings run-clang-tidy)
  python3 python3-numpy python3-matplotlib  # tools/ and the CLI tests that run them
  zlib1g-dev  # CRC-32 (walker_core's protocol/crc32; libarchive-dev reads the SisFall archives)
  # Issue 6 (hal/): HMAC of the speed datagrams; peers for the interoperability tests
  # (python-can over SLCAN and SocketCAN — it brings python3-serial —, canmatrix reads
  # walker.dbc, socat pty pairs, can-utils' candump/cansend in docs/protocols.md); the
  # SocketCAN VM test (qemu under TCG, busybox, modprobe, iproute2's ip).
  libsodium-dev python3-can python3-canmatrix socat can-utils
  qemu-system-x86 busybox-static iproute2 kmod
  # Issue 11: the Debian package (cpack's DEB generator runs dpkg-shlibdeps from dpkg-dev) and
  # the unit's checks (systemd-analyze verify / security from systemd).
  dpkg-dev systemd
  # Issue 11: walkerd's log lines to journald with their priorities (spdlog's systemd sink).
  libsystemd-dev
  # Issue 20: the system test boots the package under systemd: a Debian root from debootstrap,
  # booted with systemd-nspawn (systemd-container), walkerd's system calls traced with strace.
  debootstrap systemd-container strace
  # Issue 13: the libFuzzer targets of tests/fuzz (clang 14, its fuzzer and sanitizer runtimes).
  clang libclang-rt-14-dev libfuzzer-14-dev
  # Issue 20: walkerctl monitor's screen is tested in a real terminal emulator (tests/cli/
  # monitor_tmux.py: a detached 80x24 tmux session, send-keys, capture-pane).
  tmux
  # Issue 20: promtool (from prometheus) checks walkerd's metrics and alert rules; the CLI test
  # runs node_exporter and prometheus on loopback ports of its own (docs/metrics.md). Where
  # systemd runs, apt also starts Debian's own two services (ports 9100 and 9090).
  prometheus prometheus-node-exporter
  # Issue 22: every core busy and memory pressure for the loop's load figures (make load).
  stress-ng
  # Issue 23: tests/mcap/render_page.mjs renders `walkerctl report`'s page in headless Chromium
  # (playwright-core drives Debian's /usr/bin/chromium; no browser is ever downloaded).
  chromium
  # Issue 23: MCAP recordings' chunks are zstd-compressed (libzstd, src/app/mcap_writer.cpp).
  libzstd-dev
)
# Issue 23: tests/mcap (the independent MCAP reader @mcap/core, render_page.mjs) runs on Node.js
# and npm. Debian's nodejs and npm only where no `node`/`npm` is on PATH: a Node.js installed
# otherwise (nodesource's, say) is kept, not replaced.
command -v node >/dev/null || packages+=(nodejs)
command -v npm >/dev/null || packages+=(npm)
if [[ " $* " == *" --with-training "* ]]; then
  packages+=(python3-torch)
  # Issue 23: tools/fall/mcap.py reads the walkers' zstd-chunked MCAP recordings
  # (train_fall.py --recordings, make sim-recordings / train-recordings).
  packages+=(python3-zstandard)
fi
# `make latency` (tools/latency_compare.py): cyclictest beside walkerd's own loop.
if [[ " $* " == *" --with-latency "* ]]; then
  packages+=(rt-tests)
fi
if [[ " $* " == *" --with-qp-fixtures "* ]]; then
  packages+=(python3-cvxopt python3-scipy)
fi
# The optional libtorch side of bench/bench_fall.cpp (cmake -DWALKER_WITH_LIBTORCH=ON).
if [[ " $* " == *" --with-libtorch "* ]]; then
  packages+=(libtorch-dev)
fi

missing=()
for p in "${packages[@]}"; do
  # dpkg-query prints "install ok installed" only for fully installed packages.
  if [[ "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null)" != "install ok installed" ]]; then
    missing+=("$p")
  fi
done
if [[ ${#missing[@]} -gt 0 ]]; then
  echo "install-deps: installing ${missing[*]}"
  sudo_cmd=()
  if [[ $(id -u) -ne 0 ]]; then
    command -v sudo >/dev/null || { echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
    sudo_cmd=(sudo)
  fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# Issue 23: tests/mcap's npm packages, exactly as package-lock.json locks them. The stamp holds
# the lock's hash of the last successful `npm ci`: nothing to do while it matches.
mcap_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/tests/mcap"
if [[ -f "$mcap_dir/package-lock.json" ]]; then
  stamp="$mcap_dir/node_modules/.install-deps-stamp"
  lock_hash="$(sha256sum "$mcap_dir/package-lock.json" | cut -d' ' -f1)"
  if [[ "$(cat "$stamp" 2>/dev/null)" != "$lock_hash" ]]; then
    echo "install-deps: npm ci --prefix tests/mcap"
    npm ci --prefix "$mcap_dir" --no-audit --no-fund
    echo "$lock_hash" >"$stamp"
  fi
fi

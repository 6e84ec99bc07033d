#!/usr/bin/env bash
# hullnav flight check: build the frame program (cpp/flight/) for the host, for aarch64 Linux and for
# a bare-metal Cortex-M7, run the two cross builds under QEMU, compare every frame with the host build
# and with Python (hullnav.select / dop / estimate_pose; tools/flight/compare.py), and print one
# budget table.
#
#   tools/flight/check.sh [OUT_DIR]        (default: build/flight)
#
# Installs nothing. Needs (Debian/Ubuntu packages):
#   g++ gcc-aarch64-linux-gnu g++-aarch64-linux-gnu gcc-arm-none-eabi libnewlib-arm-none-eabi
#   libstdc++-arm-none-eabi-newlib qemu-user qemu-system-arm
# plus a Python with hullnav installed (pip install ".[test]": it also brings the Eigen headers,
# cmeel-eigen). Environment: PYTHON (default python3), EIGEN_INCLUDE (default: found from PYTHON).
#   tools/flight/check.sh --missing   prints the missing packages (one line, empty if none) and exits 0.
# Exit status: 0 when every frame of every target matches; 1 on a mismatch or a failed run; 2 when a
# tool is missing or a build fails.
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
SRC="$ROOT/cpp/flight"  # the flight program's C++ sources (frame, platforms, start-up, linker script)
PYTHON="${PYTHON:-python3}"

M7_ARCH=(-mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb)

missing_packages() {
  local miss=()
  command -v g++ >/dev/null || miss+=(g++)
  command -v aarch64-linux-gnu-g++ >/dev/null || miss+=(gcc-aarch64-linux-gnu g++-aarch64-linux-gnu)
  if command -v arm-none-eabi-g++ >/dev/null; then
    [[ "$(arm-none-eabi-g++ "${M7_ARCH[@]}" -print-file-name=libc.a)" == /* ]] || miss+=(libnewlib-arm-none-eabi)
    [[ "$(arm-none-eabi-g++ "${M7_ARCH[@]}" -print-file-name=libstdc++.a)" == /* ]] || miss+=(libstdc++-arm-none-eabi-newlib)
  else
    miss+=(gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib)
  fi
  command -v qemu-aarch64 >/dev/null || miss+=(qemu-user)
  command -v qemu-system-arm >/dev/null || miss+=(qemu-system-arm)
  echo "${miss[*]:-}"
}

if [[ "${1:-}" == "--missing" ]]; then
  missing_packages
  exit 0
fi

MISS="$(missing_packages)"
if [[ -n "$MISS" ]]; then
  echo "flight check: missing Debian packages: $MISS" >&2
  echo "  install with: apt-get install -y $MISS" >&2
  exit 2
fi

OUT="${1:-$ROOT/build/flight}"
mkdir -p "$OUT"/host "$OUT"/aarch64 "$OUT"/m7
EIGEN="${EIGEN_INCLUDE:-$("$PYTHON" -c 'import sys; sys.path.insert(0, sys.argv[1]); from cpp_build import eigen_include; print(eigen_include())' "$ROOT/tests")}"

COMMON=(-std=c++17 -O2 -Wall -Wextra -Werror -fno-exceptions -fno-rtti -fstack-usage
        -I "$ROOT/cpp/include" -I "$SRC" -isystem "$EIGEN")
WRAP=-Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=free

build_linux() {  # $1 = dir, $2 = compiler, rest = extra flags
  local dir="$1" cxx="$2"
  shift 2
  "$cxx" "${COMMON[@]}" "$@" -c "$SRC/frame.cpp" -o "$OUT/$dir/frame.o"
  "$cxx" "${COMMON[@]}" "$@" -c "$SRC/platform_linux.cpp" -o "$OUT/$dir/platform_linux.o"
  "$cxx" "$@" "$OUT/$dir/frame.o" "$OUT/$dir/platform_linux.o" $WRAP -Wl,-Map="$OUT/$dir/frame.map" \
    -o "$OUT/$dir/frame"
}

build_m7() {
  local f=("${M7_ARCH[@]}" "${COMMON[@]}" -fno-threadsafe-statics -ffunction-sections -fdata-sections)
  arm-none-eabi-g++ "${f[@]}" -c "$SRC/frame.cpp" -o "$OUT/m7/frame.o"
  arm-none-eabi-g++ "${f[@]}" -c "$SRC/startup_m7.cpp" -o "$OUT/m7/startup_m7.o"
  arm-none-eabi-g++ "${M7_ARCH[@]}" -nostartfiles -Wl,--gc-sections -T "$SRC/mps2_an500.ld" \
    -Wl,-Map="$OUT/m7/frame.map" "$OUT/m7/frame.o" "$OUT/m7/startup_m7.o" -o "$OUT/m7/frame.elf"
}

# The three builds in parallel (each is one Eigen-heavy translation unit).
build_linux host g++ >"$OUT/host/build.log" 2>&1 &
P1=$!
build_linux aarch64 aarch64-linux-gnu-g++ -mcpu=cortex-a53 -static >"$OUT/aarch64/build.log" 2>&1 &
P2=$!
build_m7 >"$OUT/m7/build.log" 2>&1 &
P3=$!
FAIL=0
for p in "$P1:host" "$P2:aarch64" "$P3:m7"; do
  if ! wait "${p%%:*}"; then
    echo "flight check: the ${p#*:} build failed:" >&2
    cat "$OUT/${p#*:}/build.log" >&2
    FAIL=1
  fi
done
[[ $FAIL == 0 ]] || exit 2

# Run. Each run's exit status is kept for the comparison.
set +e
"$OUT/host/frame" >"$OUT/host/frame.out"
echo $? >"$OUT/host/rc"
qemu-aarch64 -cpu cortex-a53 "$OUT/aarch64/frame" >"$OUT/aarch64/frame.out"
echo $? >"$OUT/aarch64/rc"
# Bare metal: semihosting console to a file; -icount shift=0 makes the emulated clock count guest
# instructions (1 ns each), so the M7 tick counts are instruction counts / 40 and reproducible.
rm -f "$OUT/m7/frame.out"
timeout 300 qemu-system-arm -M mps2-an500 -display none -serial null -monitor none \
  -chardev file,id=sh,path="$OUT/m7/frame.out" -semihosting-config enable=on,target=native,chardev=sh \
  -icount shift=0 -kernel "$OUT/m7/frame.elf"
echo $? >"$OUT/m7/rc"
set -e

exec "$PYTHON" "$HERE/compare.py" "$OUT"

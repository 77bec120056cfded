#!/usr/bin/env bash
# freestanding.sh EMBEDDED_DIR CC CXX [arm]: cats_embedded compiles with no hosted library
# (docs/embedded.md), checked by building it as
#   - C99 with -ffreestanding (linked with -nostdlib), and as C++20 with -ffreestanding -fno-exceptions -fno-rtti
#     (a C++ PLC project compiles it so), -Werror, for x86-64: its objects may need no symbol but
#     the five libm functions (sqrt, exp, expm1, sin, cos and their float forms), and link with
#     -nostdlib into a shared object against stubs of just those;
#   - arm: with arm-none-eabi-gcc for a Cortex-M4F (single-precision FPU) and a Cortex-R5 (double
#     FPU), the same symbol check (and the compiler's own runtime, libgcc's __aeabi_* soft-double
#     helpers that _d needs on the M4F); exits 77 (ctest: skipped) when that compiler is absent.
set -euo pipefail
dir=$1 cc=$2 cxx=$3 target=${4:-x86-64}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# The five libm functions, and memcpy/memset, which GCC requires of every freestanding environment
# (it may emit them for a struct copy).
allowed=" sqrt exp expm1 sin cos sqrtf expf expm1f sinf cosf memcpy memset "
laws="pid dobapc adrc"
warn=(-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Werror)

check_symbols() {  # check_symbols NM OBJECT...: only the allowed undefined symbols
  local nm=$1 s
  shift
  for s in $("$nm" -u "$@" | awk '$1 == "U" {print $2}' | sort -u); do
    case "$s" in __aeabi_*) continue ;; esac  # the compiler's runtime (libgcc), not a library
    case "$allowed" in
      *" $s "*) ;;
      *) echo "freestanding.sh: $target: unexpected undefined symbol '$s' in cats_embedded" >&2; exit 1 ;;
    esac
  done
}

if [ "$target" = "x86-64" ]; then
  for law in $laws; do
    "$cc" -std=c99 -O2 -ffreestanding -fno-math-errno "${warn[@]}" -fPIC -I"$dir/include" \
      -c "$dir/src/$law.c" -o "$out/$law.o"
    "$cxx" -x c++ -std=c++20 -O2 -ffreestanding -fno-exceptions -fno-rtti -fno-math-errno \
      "${warn[@]}" -Wno-old-style-cast -I"$dir/include" -c "$dir/src/$law.c" -o "$out/$law.cxx.o"
  done
  check_symbols nm "$out"/*.o
  # Link: nothing beyond the five functions (stubs here) may be needed.
  printf '%s\n' 'double sqrt(double x) { return x; }' 'double exp(double x) { return x; }' \
    'double expm1(double x) { return x; }' 'double sin(double x) { return x; }' 'double cos(double x) { return x; }' \
    'float sqrtf(float x) { return x; }' 'float expf(float x) { return x; }' 'float expm1f(float x) { return x; }' \
    'float sinf(float x) { return x; }' 'float cosf(float x) { return x; }' \
    'typedef __SIZE_TYPE__ size_t;' \
    'void* memcpy(void* d, const void* s, size_t n) { char* a = d; const char* b = s; while (n--) *a++ = *b++; return d; }' \
    'void* memset(void* d, int c, size_t n) { char* a = d; while (n--) *a++ = (char)c; return d; }' > "$out/stubs.c"
  "$cc" -std=c99 -O2 -ffreestanding -fno-builtin -fPIC -c "$out/stubs.c" -o "$out/stubs.o"
  "$cc" -shared -nostdlib -Wl,--no-undefined -o "$out/libcats_embedded.so" "$out"/pid.o "$out"/dobapc.o "$out"/adrc.o "$out/stubs.o"
  echo "freestanding.sh: x86-64: C99 and C++20 freestanding builds, no symbols beyond sqrt, exp, expm1, sin, cos, memcpy, memset"
  size "$out"/pid.o "$out"/dobapc.o "$out"/adrc.o
  exit 0
fi

arm=arm-none-eabi-gcc
if ! command -v "$arm" > /dev/null 2>&1; then
  echo "freestanding.sh: SKIPPED: $arm is not installed (Debian package gcc-arm-none-eabi)"
  exit 77
fi
for cpu in "cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16" "cortex-r5 -marm -mfloat-abi=hard -mfpu=vfpv3-d16"; do
  name=${cpu%% *}
  mkdir -p "$out/$name"
  for law in $laws; do
    # shellcheck disable=SC2086
    "$arm" -mcpu=$cpu -std=c99 -O2 -ffreestanding -fno-math-errno "${warn[@]}" -I"$dir/include" \
      -c "$dir/src/$law.c" -o "$out/$name/$law.o"
  done
  check_symbols arm-none-eabi-nm "$out/$name"/*.o
  echo "freestanding.sh: $name: C99 freestanding build, no symbols beyond sqrt, exp, expm1, sin, cos, memcpy, memset"
  arm-none-eabi-size "$out/$name"/*.o
done

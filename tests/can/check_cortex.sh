#!/bin/sh
# The CAN codec as a Cortex-M4F drive would build it: C99, hard-float FPU, the project's warning
# set (-Werror, -Wdouble-promotion: no double arithmetic), then every undefined symbol of the
# object must be on the allowed list: memcpy/memset (struct copies) and libgcc's 64-bit shift
# helpers. A heap, stdio, libm or soft-double call (malloc, printf, lroundf, __aeabi_d*) fails.
# usage: check_cortex.sh ARM_GCC ARM_NM SOURCE OUTDIR [warning flags...]
set -eu
gcc=$1; nm=$2; src=$3; out=$4; shift 4
obj="$out/hf_can_codec.cortex-m4f.o"
"$gcc" -std=c99 -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -Os -ffreestanding \
  -fno-builtin-malloc "$@" -c "$src" -o "$obj"
undef=$("$nm" -u "$obj" | awk '{print $2}')
echo "undefined symbols of the Cortex-M4F object: ${undef:-none}"
bad=$(printf '%s\n' "$undef" | grep -v -E '^(memcpy|memset|__aeabi_(llsl|llsr|lasr|memcpy[48]?|memset[48]?|memclr[48]?))?$' || true)
if [ -n "$bad" ]; then
  echo "FAIL: the codec needs library symbols a drive may not have: $bad"
  exit 1
fi
size=$(arm-none-eabi-size "$obj" 2>/dev/null | tail -1 || true)
echo "size (text data bss dec hex): $size"
echo "ok"

#!/bin/bash
# The golden logits and gradients (test_dat_modules) with one of OpenBLAS's
# x86-64 kernel sets forced by OPENBLAS_CORETYPE. OpenBLAS picks its kernels
# from the CPU unless that variable names them, and the kernel sets sum in other
# orders (docs/dat.md, "The BLAS kernels"): the model must keep the golden
# values to the test's stated tolerance under each one this CPU can run.
#
# Usage: golden_under_blas_core.sh TEST_DAT_MODULES CORE (Haswell, SkylakeX, Cooperlake)
# Exit 77 (skipped) where the CPU lacks the core's instructions or OpenBLAS
# does not report running that core (another BLAS, or a build for one CPU).
set -uo pipefail
test_binary=$1 core=$2
case $core in
  Haswell) needs="avx2 fma" ;;
  SkylakeX) needs="avx2 fma avx512f avx512cd avx512bw avx512dq avx512vl" ;;
  Cooperlake) needs="avx2 fma avx512f avx512cd avx512bw avx512dq avx512vl avx512_bf16" ;;
  *) echo "golden_under_blas_core: unknown core '$core'" >&2; exit 2 ;;
esac
flags=" $(grep -m1 '^flags' /proc/cpuinfo | cut -d: -f2) "
for flag in $needs; do
  case $flags in
    *" $flag "*) ;;
    *) echo "skipped: this CPU has no $flag, which OpenBLAS's $core kernels need"; exit 77 ;;
  esac
done
out=$(OPENBLAS_CORETYPE=$core OPENBLAS_VERBOSE=2 "$test_binary" \
  --gtest_filter='DatModules.LogitsAndGradientsEqualTheGoldenOnesForEveryVariant' 2>&1)
status=$?
echo "$out"
if ! grep -q "^Core: $core$" <<<"$out"; then
  echo "skipped: OpenBLAS did not report running its $core kernels (another BLAS, or not DYNAMIC_ARCH)"
  exit 77
fi
grep -q "^\[  PASSED  \] 1 test" <<<"$out" || { echo "the golden test did not pass under $core"; exit 1; }
exit $status

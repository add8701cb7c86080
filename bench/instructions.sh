#!/bin/sh
# instructions.sh - instructions per call (callgrind) of RNEA (id), ABA (fd), CRBA (M), RNEA's
# derivatives dtau/dq and dtau/dqd (dd) and the regressor (Y) on the H-drive, the 7-DOF arm
# and the 30-body chain, in three builds of this checkout: the default one
# (`make`: -O2, baseline x86-64, kernels picked at run time), the same with the portable
# kernels forced (MBD_KERNELS=portable), and one compiled for x86-64-v3 throughout (what a
# user tuning for this CPU builds). Counts do not depend on the machine's load.
# usage: sh bench/instructions.sh [OUT.csv]     (from the repository root; needs valgrind)
#        MODELS="hdrive" ALGS="id dd" sh bench/instructions.sh    counts a subset
set -eu
out=${1:-build/bench/instructions.csv}
command -v valgrind >/dev/null 2>&1 || { echo "instructions.sh: valgrind not found, skipped"; exit 0; }
mkdir -p "$(dirname "$out")"
make --no-print-directory -s lib build/libmbd_examples.a >/dev/null
make --no-print-directory -s BUILD=build/v3 OPT="-O2 -march=x86-64-v3" lib build/v3/libmbd_examples.a >/dev/null
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for b in build build/v3; do
    cc -O2 -std=c11 -D_POSIX_C_SOURCE=200809L -Ilibmbd/include -Iexamples bench/tools/icount.c \
        $b/libmbd_examples.a $b/libmbd.a -lexpat -lspqr -lcholmod -lm -o "$tmp/icount.$(echo $b | tr / _)"
done
count() { # BINARY ENV MODEL ALG
    env $2 valgrind --tool=callgrind --callgrind-out-file="$tmp/cg" --toggle-collect=counted_loop \
        "$1" "$3" "$4" 1000 >/dev/null 2>&1
    awk '/^(summary|totals):/ { print int($2 / 1000); exit }' "$tmp/cg"
}
echo "model,algorithm,default,default_portable,x86_64_v3" > "$out"
printf '%-8s %-5s %10s %12s %10s %8s\n' model alg default portable v3 default/v3
for model in ${MODELS:-hdrive arm7 chain30}; do
    for alg in ${ALGS:-id fd M dd Y}; do
        d=$(count "$tmp/icount.build" MBD_KERNELS=auto $model $alg)
        p=$(count "$tmp/icount.build" MBD_KERNELS=portable $model $alg)
        v=$(count "$tmp/icount.build_v3" MBD_KERNELS=auto $model $alg)
        echo "$model,$alg,$d,$p,$v" >> "$out"
        printf '%-8s %-5s %10s %12s %10s %8s\n' $model $alg $d $p $v \
            "$(awk -v a=$d -v b=$v 'BEGIN { printf "%.3f", a / b }')"
    done
done
echo "instructions: $out"

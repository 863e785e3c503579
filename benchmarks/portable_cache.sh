#!/bin/bash
# Can machine code compiled in one install serve another? Two fresh clones of this checkout, at different paths,
# each installed as the README's main command installs it (its own venv and HOME). A compiles fig5-jkr's engine
# with NUMBA_CPU_NAME=generic (code for any x86-64, not this CPU's); every numba cache file it wrote (beside the
# package's sources in site-packages, and the fibrillar cache in its HOME) is copied into B, which then runs the
# scene three times with NUMBA_CPU_NAME=generic. A first run of B with no "compiling" line, in about a second, means
# the copied cache served it. docs/performance.md, "A portable cache". Usage: bash benchmarks/portable_cache.sh
set -e
ROOT=$(cd "$(dirname "$0")/.." && pwd)
WORK=$(mktemp -d)
E="env -i PATH=/usr/local/bin:/usr/bin:/bin"
for b in a b; do
  mkdir -p "$WORK/$b/home" && git clone -q "$ROOT" "$WORK/$b/src-$b"
  (cd "$WORK/$b/src-$b" && $E HOME="$WORK/$b/home" bash -c \
    "python3 -m venv .venv && . .venv/bin/activate && pip install -q . ./plugins/fibrillar-jkr ./plugins/fibrillar-kendall" \
    > /dev/null 2>&1)
done
run() {  # run B|A LABEL
  (cd "$WORK/$1/src-$1" && /usr/bin/time -f "$2: %e s" $E HOME="$WORK/$1/home" NUMBA_CPU_NAME=generic bash -c \
    ". .venv/bin/activate && fibrillar run examples/fig5-jkr.toml -o out -q --no-plot" 2>&1 | grep -E "compiling|: [0-9.]+ s$")
}
run a "A, its first run (compiling)"
SA=$(echo "$WORK"/a/src-a/.venv/lib/python3*/site-packages) && SB=$(echo "$WORK"/b/src-b/.venv/lib/python3*/site-packages)
(cd "$SA" && find . -name "*.nbi" -o -name "*.nbc" | tar cf "$WORK/numba.tar" -T -) && (cd "$SB" && tar xf "$WORK/numba.tar")
mkdir -p "$WORK/b/home/.cache" && cp -a "$WORK/a/home/.cache/fibrillar" "$WORK/b/home/.cache/"
echo "copied $(tar tf "$WORK/numba.tar" | wc -l) cache files of site-packages and $(du -sh "$WORK/a/home/.cache/fibrillar" | cut -f1) of engines"
for k in 1 2 3; do run b "B, run $k on A's cache"; done
rm -rf "$WORK"

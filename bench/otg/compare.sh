#!/bin/sh
# Builds otg_compare: the motion library of commit $1 (default: the merge base with main)
# beside this tree's, both -O3 -DNDEBUG -fno-math-errno like the CMake target, in one binary
# (the other commit's namespace renamed by the preprocessor), then runs it. Usage, from the
# repository root:  bench/otg/compare.sh [commit] [build-dir]
set -eu
base=${1:-$(git merge-base HEAD main)}
out=${2:-build/otg_compare}
mkdir -p "$out/old"
git archive "$base" libs/motion libs/common | tar -x -C "$out/old"
flags="-std=c++20 -O3 -DNDEBUG -fno-math-errno"
objs=""
for f in profile roots position otg_core; do
  c++ $flags -Dtrackpick=trackpick_old -I"$out/old/libs/motion/include" \
    -I"$out/old/libs/common/include" -c "$out/old/libs/motion/src/$f.cpp" -o "$out/old_$f.o"
  c++ $flags -Ilibs/motion/include -Ilibs/common/include -c "libs/motion/src/$f.cpp" \
    -o "$out/new_$f.o"
  objs="$objs $out/old_$f.o $out/new_$f.o"
done
c++ $flags -Dtrackpick=trackpick_old -DSIDE=old_side -I"$out/old/libs/motion/include" \
  -I"$out/old/libs/common/include" -Itests -c bench/otg/otg_compare_side.cpp -o "$out/old_side.o"
c++ $flags -DSIDE=new_side -Ilibs/motion/include -Ilibs/common/include -Itests \
  -c bench/otg/otg_compare_side.cpp -o "$out/new_side.o"
c++ $flags -Ilibs/motion/include -Ilibs/common/include -Itests -c bench/otg/otg_compare.cpp \
  -o "$out/main.o"
# shellcheck disable=SC2086
c++ -o "$out/otg_compare" "$out/main.o" "$out/old_side.o" "$out/new_side.o" $objs
echo "old: $base, new: working tree" >&2
"$out/otg_compare"

#!/bin/bash
# check-public-headers.sh DIR - the installed header set of libmodicas
# (DIR = build/include/modicas, or /usr/include/modicas) is self-contained:
#   1. no header names a header of firmware/, hal/ or sim_hal/ (by path:
#      core/ comm/ control/ fts/ nav/ vf/ kin/ hal... or a file of those
#      directories by its bare name);
#   2. every #include "X" is a file of DIR itself;
#   3. every header compiles alone with only DIR on the include path, as C11
#      and as C++17 (so nothing outside the set and the system is reachable).
# Exit 0: clean; 1: a finding (each printed); 2: usage.
# Environment: CC (default cc), CXX (default c++).
set -u
if [ $# -ne 1 ] || [ "$1" = "--help" ] || [ ! -d "$1" ]; then
  echo "usage: $0 DIR   (the public headers of libmodicas, e.g. build/include/modicas)" >&2
  exit 2
fi
dir=$1
cc=${CC:-cc}
cxx=${CXX:-c++}
root=$(cd "$(dirname "$0")/.." && pwd)
# Names of every header of the target's tree (what a public header must not reach).
fw_names=$(cd "$root" && find firmware hal sim_hal -name '*.h' -printf '%f\n' 2>/dev/null | sort -u)
fail=0
say() { echo "check-public-headers: $*" >&2; fail=1; }
n=0
for h in "$dir"/*; do
  [ -f "$h" ] || continue
  n=$((n + 1))
  b=$(basename "$h")
  while IFS= read -r inc; do
    name=$(sed -E 's/^[[:space:]]*#[[:space:]]*include[[:space:]]*[<"]([^>"]+)[>"].*/\1/' <<<"$inc")
    case "$name" in
      core/*|comm/*|control/*|fts/*|nav/*|vf/*|kin/*|hal/*|hal.h|sim_hal/*|firmware/*)
        say "$b includes $name (a firmware/hal header)"; continue ;;
    esac
    if grep -qxF "$(basename "$name")" <<<"$fw_names" && [ ! -f "$dir/$(basename "$name")" ]; then
      say "$b includes $name, the name of a firmware/hal header"
    fi
    if [[ "$inc" == *'"'* ]] && [ ! -f "$dir/$name" ]; then
      say "$b includes \"$name\", which is not in $dir"
    fi
  done < <(grep -E '^[[:space:]]*#[[:space:]]*include' "$h")
  case "$b" in
    *.h|*.def)
      if ! out=$(echo "#include \"$b\"" | $cc -std=c11 -Wall -Wextra -Werror -fsyntax-only -I"$dir" -x c - 2>&1); then
        say "$b does not compile alone as C11 with only $dir:"; echo "$out" >&2
      fi
      if ! out=$(echo "#include \"$b\"" | $cxx -std=c++17 -Wall -Wextra -Werror -fsyntax-only -I"$dir" -x c++ - 2>&1); then
        say "$b does not compile alone as C++17 with only $dir:"; echo "$out" >&2
      fi ;;
  esac
done
[ "$n" -gt 0 ] || say "no headers in $dir"
[ $fail -eq 0 ] && echo "check-public-headers: $n headers in $dir: self-contained, no firmware/hal header reachable"
exit $fail

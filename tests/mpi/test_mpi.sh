#!/usr/bin/env bash
# Renders spread over an MPI job (render/distributed/distributed.h), run by CTest where libhcrt_mpi.so is
# built:  tests/mpi/test_mpi.sh HCRT SCENES_DIR
#   - 2 ranks give the same bytes as one process, streamed in tiles (EXR) and in bands (PNG),
#     for a whole frame and for a crop, and with the radiosity pre-pass and the irradiance
#     cache's records split over 2 and 3;
#   - input that is bad on one rank only, and ranks that loaded different settings, end the
#     job with one message and exit status 2;
#   - a rank killed in the middle of a render, and an interrupted mpirun, leave no file.
set -euo pipefail

hcrt=$1
scenes=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mpi=(mpirun --oversubscribe -np 2)
# Open MPI refuses to run as root unless told that it may.
if [ "$(id -u)" = 0 ]; then mpi+=(--allow-run-as-root); fi
room="$scenes/room.json"
failures=0

fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}

# 1. The same bytes as one process, at one thread per rank and at two.
"$hcrt" render "$room" -o "$work/one.exr" --resolution 160x120 --aov -q --threads 2
"$hcrt" render "$room" -o "$work/one.png" --resolution 160x120 -q --threads 2
"$hcrt" render "$room" -o "$work/one-crop.exr" --resolution 160x120 --crop 7,5,150,99 -q
for threads in 1 2; do
  "${mpi[@]}" "$hcrt" render "$room" -o "$work/two.exr" --resolution 160x120 --aov -q \
    --threads $threads
  "${mpi[@]}" "$hcrt" render "$room" -o "$work/two.png" --resolution 160x120 -q \
    --threads $threads
  "${mpi[@]}" "$hcrt" render "$room" -o "$work/two-crop.exr" --resolution 160x120 \
    --crop 7,5,150,99 -q --threads $threads
  cmp -s "$work/one.exr" "$work/two.exr" || fail "tiled EXR differs from one process's ($threads threads a rank)"
  cmp -s "$work/one.png" "$work/two.png" || fail "PNG differs from one process's ($threads threads a rank)"
  cmp -s "$work/one-crop.exr" "$work/two-crop.exr" || fail "cropped EXR differs ($threads threads a rank)"
done
# The statistics are the job's: every pixel and sample counted once, as one process counts
# them, and both ranks' threads.
stats=$("${mpi[@]}" "$hcrt" render "$room" -o "$work/stats.png" --resolution 160x120 --threads 1 2>&1)
single=$("$hcrt" render "$room" -o "$work/stats.png" --resolution 160x120 --threads 2 2>&1)
counts() { grep -oE '^  (samples|hemi-cubes|triangles) +[0-9]+' <<<"$1"; }
[ -n "$(counts "$single")" ] || fail "no statistics from one process: $single"
[ "$(counts "$stats")" = "$(counts "$single")" ] ||
  fail "the job's samples, hemi-cubes or triangles are not one process's: $stats"
grep -q "with 2 threads" <<<"$stats" || fail "the statistics do not count both ranks' threads: $stats"
[ "$(grep -c '^wrote' <<<"$stats")" = 1 ] || fail "more than one rank reported"

# The radiosity pre-pass is split over the ranks (each builds part of the rows and they
# share the iterations' values), and so are the irradiance cache's records (each makes part of
# a level's and they share them): still the same bytes, and the form factors and the records
# counted once.
box="$scenes/cornell-box.json"
rad=(--resolution 48x48 --set render.indirect=radiosity)
one=$("$hcrt" render "$box" -o "$work/rad-one.exr" "${rad[@]}" --threads 2 2>&1)
for np in 2 3; do
  two=$(mpirun --oversubscribe $([ "$(id -u)" = 0 ] && echo --allow-run-as-root) -np $np \
    "$hcrt" render "$box" -o "$work/rad-two.exr" "${rad[@]}" --threads 1 2>&1)
  cmp -s "$work/rad-one.exr" "$work/rad-two.exr" || fail "radiosity at $np ranks differs from one process's"
  grep -q '[0-9]* form factors' <<<"$one" || fail "no form factors in one process's statistics: $one"
  [ "$(grep -o '[0-9]* form factors' <<<"$one")" = "$(grep -o '[0-9]* form factors' <<<"$two")" ] ||
    fail "radiosity at $np ranks: the form factors are not counted once: $two"
  grep -q '[0-9]* records' <<<"$one" || fail "no irradiance-cache records: $one"
  [ "$(grep -o '[0-9]* records' <<<"$one")" = "$(grep -o '[0-9]* records' <<<"$two")" ] ||
    fail "radiosity at $np ranks: the records are not the one process's: $two"
done

# 2. Bad input on one rank only (MPMD: rank 1 gets its own arguments), and a mismatch.
set +e
out=$(mpirun --oversubscribe $([ "$(id -u)" = 0 ] && echo --allow-run-as-root) \
  -np 1 "$hcrt" render "$room" -o "$work/bad.png" -q : \
  -np 1 "$hcrt" render "$room" -o "$work/bad.png" -q --crop 0,0,9999,9999 2>&1)
rc=$?
set -e
[ $rc = 2 ] || fail "bad input on rank 1: exit status $rc, not 2"
[ "$(grep -c '^hcrt:' <<<"$out")" = 1 ] || fail "bad input on rank 1: not one message: $out"
grep -q '^hcrt: rank 1: --crop' <<<"$out" || fail "bad input on rank 1: the message does not name it: $out"
set +e
out=$(mpirun --oversubscribe $([ "$(id -u)" = 0 ] && echo --allow-run-as-root) \
  -np 1 "$hcrt" render "$room" -o "$work/bad.png" -q : \
  -np 1 "$hcrt" render "$room" -o "$work/bad.png" -q --seed 9 2>&1)
rc=$?
set -e
[ $rc = 2 ] || fail "ranks with different seeds: exit status $rc, not 2"
grep -q '^hcrt: the ranks of this job loaded different scenes' <<<"$out" ||
  fail "ranks with different seeds: no message: $out"
[ -e "$work/bad.png" ] && fail "a refused job wrote its image"

# 3. A render long enough to be stopped in the middle: once rank 0 has begun writing (it holds
# the image's unnamed file open, or, on a file system without O_TMPFILE, its temporary file
# exists), rank 1 is killed, or mpirun is interrupted as Ctrl-C does it (SIGINT
# to its process group; job control gives the background job a group of its own, and keeps
# SIGINT from being ignored there).
set -m
long_render() {
  "${mpi[@]}" "$hcrt" render "$room" -o "$work/long.exr" --resolution 4096x3072 -q \
    --threads 1 >"$work/long.log" 2>&1 &
  job=$!
  for _ in $(seq 600); do
    if writing; then return 0; fi
    sleep 0.1
  done
  fail "the long render never began writing"
}
writing() {
  compgen -G "$work/.long.tmp*" >/dev/null && return 0
  local p
  p=$(rank_pid 0)
  [ -n "$p" ] && ls -l "/proc/$p/fd" 2>/dev/null | grep -q -- "-> $(realpath "$work")/#"
}
rank_pid() {  # the pid of rank $1 of mpirun $job
  for p in $(pgrep -P "$job"); do
    if tr '\0' '\n' <"/proc/$p/environ" 2>/dev/null | grep -qx "OMPI_COMM_WORLD_RANK=$1"; then
      echo "$p"
      return
    fi
  done
}
for how in kill-rank-1 interrupt; do
  long_render
  if [ $how = kill-rank-1 ]; then
    kill -KILL "$(rank_pid 1)"
  else
    kill -INT -- "-$job"
  fi
  set +e
  wait "$job"
  rc=$?
  set -e
  [ $rc != 0 ] || fail "$how: mpirun exited 0"
  [ -e "$work/long.exr" ] && fail "$how: an image was written"
  compgen -G "$work/.long.tmp*" >/dev/null && fail "$how: the temporary file was left: $(cat "$work/long.log")"
  # Rank 0 says so (whether mpirun, ending too, passes it on is a race); no other rank does.
  said=$(grep -c '^hcrt: the job is ending (a rank failed or was stopped, or it was interrupted); no image written' "$work/long.log" || true)
  [ "$said" -le 1 ] || fail "$how: more than one rank said so: $(cat "$work/long.log")"
  grep -q 'interrupted; no image written' "$work/long.log" &&
    fail "$how: a rank spoke of an interrupt alone: $(cat "$work/long.log")"
done

if [ $failures != 0 ]; then
  echo "$failures failure(s)" >&2
  exit 1
fi
echo "MPI renders: all checks passed"

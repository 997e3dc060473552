#!/bin/sh
# End-to-end smoke test of the device loop: simulate a short sequence, run the whole chain on
# it with the simulated detector, and check that commands and speech came out.
#   smoke_test.sh RGBDVIO_SIM WROMA_DEVICE_LOOP WORK_DIR
set -eu
sim="$1"
loop="$2"
work="$3"
rm -rf "$work"
mkdir -p "$work"
"$sim" --builtin handheld_loop --duration 8 --seed 3 --out "$work/seq" --quiet
"$loop" --dataset "$work/seq" --out "$work/out" --detector simulated --overlay-every 0 --quiet
for f in timeline.csv timeline.json speech.txt frames.csv; do
  [ -s "$work/out/$f" ] || { echo "smoke_test: $f missing or empty" >&2; exit 1; }
done
commands=$(($(wc -l < "$work/out/timeline.csv") - 1))
[ "$commands" -ge 2 ] || { echo "smoke_test: only $commands commands in 8 s (one every 2 s expected)" >&2; exit 1; }
# The detector and the guidance on every third frame (as the closed-loop trial runs them).
"$loop" --dataset "$work/seq" --out "$work/out3" --detector simulated --overlay-every 0 --detect-every 3 --quiet
all=$(($(wc -l < "$work/out/frames.csv") - 1))
third=$(($(wc -l < "$work/out3/frames.csv") - 1))
[ "$third" -eq $(((all + 2) / 3)) ] || { echo "smoke_test: --detect-every 3 ran on $third of $all frames" >&2; exit 1; }
echo "smoke_test: $commands commands, $(wc -l < "$work/out/speech.txt") spoken lines; every third frame: $third of $all"
rm -rf "$work"

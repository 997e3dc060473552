#!/usr/bin/env bash
# rgbdvio_eval with several estimates of one ground truth: the ATE of two constructed estimates
# (known by hand) in the --markdown table, the same figures against the EuRoC csv of the same
# ground truth, a label-count mismatch refused with status 2, a bad estimate named while the
# others are still scored, the comparison figure written, and the single-estimate output
# unchanged (tests/data/eval_multi/single_expected.txt).
set -euo pipefail
tool=$(realpath "$1")
dir=$2
expected_single=$(realpath "$3")
mkdir -p "$dir"
cd "$dir"  # the files are named relative to it, as they appear in single_expected.txt

# Ground truth: 40 poses on a circle of radius 1 m, then 40 on one of radius 2 m, in the plane
# z = 0, at 10 Hz. est_offset lifts them by z = +a, −a, … (inner) and +b, −b, … (outer): with an
# even count per circle Σz = Σxz = Σyz = 0, so the best rigid alignment is the one that undoes
# the misalignment below and the errors are exactly a and b, i.e. ATE RMSE = √((a² + b²)/2) =
# 0.2236 m for a = 0.1, b = 0.3. est_rigid is the ground truth under the same misalignment
# (ATE 0). The misalignment: 120° about (1,1,1) (q = (0.5, 0.5, 0.5, 0.5), R (x,y,z) = (z,x,y),
# exact in floating point), then a shift (3, −1, 0.5).
awk -v n=40 -v a=0.1 -v b=0.3 'BEGIN {
  pi = atan2(0, -1)
  print "# timestamp tx ty tz qx qy qz qw" > "gt.tum"
  print "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]" > "gt_euroc.csv"
  for (k = 0; k < 2 * n; k++) {
    r = k < n ? 1 : 2
    th = 2 * pi * (k % n) / n
    x = r * cos(th); y = r * sin(th)
    z = (k < n ? a : b) * (k % 2 == 0 ? 1 : -1)
    s = 100 + int(k / 10); ns = (k % 10) * 100000000
    printf "%d.%09d %.9f %.9f %.9f 0 0 0 1\n", s, ns, x, y, 0 > "gt.tum"
    printf "%d%09d,%.9f,%.9f,%.9f,1,0,0,0,0,0,0,0,0,0,0,0,0\n", s, ns, x, y, 0 > "gt_euroc.csv"
    printf "%d%09d,%.9f,%.9f,%.9f,0.5,0.5,0.5,0.5,0,0,0,\n", s, ns + 3000000, 3, x - 1, y + 0.5 > "est_rigid.csv"
    printf "%d.%09d %.9f %.9f %.9f 0.5 0.5 0.5 0.5\n", s, ns + 3000000, z + 3, x - 1, y + 0.5 > "est_offset.tum"
    printf "%d.%09d %.9f %.9f %.9f 0.5 0.5 0.5 0.5\n", s + 1000, ns, z + 3, x - 1, y + 0.5 > "est_late.tum"
  }
}'

fail() {
  echo "rgbdvio_eval_multi_test: $*" >&2
  exit 1
}

# The single-estimate output is what it was before the comparison mode existed.
"$tool" gt.tum est_offset.tum > single.txt
diff "$expected_single" single.txt || fail "the single-estimate output changed"

# Two estimates, default labels (the file stems), one table.
"$tool" gt.tum est_rigid.csv est_offset.tum --markdown > table.md
grep -q '^| estimate | ATE RMSE \[m\] | ATE \[% of GT length\] | GT length \[m\] | RPE/1 m \[m\] | RPE/1 m \[deg\] | RPE/1 s \[m\] | RPE/1 s \[deg\] | matched poses | duration \[s\] |$' table.md ||
  fail "unexpected header: $(head -n 1 table.md)"
test "$(grep -c '^| est_' table.md)" -eq 2 || fail "expected two rows: $(cat table.md)"
grep -q '^| est_rigid | 0.000 | 0.00 | ' table.md || fail "est_rigid: ATE is not 0: $(cat table.md)"
grep -q '^| est_offset | 0.224 | ' table.md || fail "est_offset: ATE is not 0.224 m: $(cat table.md)"
grep -q '^| est_offset | .* | 80 | 7.9 |$' table.md || fail "est_offset: not 80 poses over 7.9 s: $(cat table.md)"

# The same ground truth as EuRoC csv gives the same table.
"$tool" gt_euroc.csv est_rigid.csv est_offset.tum --markdown > table_euroc.md
diff table.md table_euroc.md || fail "the EuRoC ground truth scores differently from the TUM one"

# Labels: given ones are used; a count mismatch is refused with status 2.
"$tool" gt.tum est_rigid.csv est_offset.tum --labels rigid,offset --markdown > labelled.md
grep -q '^| offset | 0.224 | ' labelled.md || fail "label not used: $(cat labelled.md)"
status=0
"$tool" gt.tum est_rigid.csv est_offset.tum --labels only-one --markdown > /dev/null 2> mismatch.err || status=$?
test "$status" -eq 2 || fail "a label-count mismatch exited with $status, not 2"
grep -q -- '--labels: 1 label for 2 estimates' mismatch.err || fail "unclear mismatch message: $(cat mismatch.err)"

# A missing file and one without time overlap are named and shown as failed; the rest is scored.
status=0
"$tool" gt.tum est_offset.tum missing.csv est_late.tum --markdown > partial.md 2> partial.err || status=$?
test "$status" -eq 2 || fail "a failed estimate exited with $status, not 2"
grep -q '^| est_offset | 0.224 | ' partial.md || fail "the good estimate was not scored: $(cat partial.md)"
grep -q '^| missing | failed |' partial.md || fail "the missing file is not in the table: $(cat partial.md)"
grep -q '^| est_late | failed |' partial.md || fail "the late estimate is not in the table: $(cat partial.md)"
grep -q 'missing.csv: cannot open the trajectory file' partial.err || fail "missing file not named: $(cat partial.err)"
grep -q 'est_late.tum.*no time overlap' partial.err || fail "late estimate not named: $(cat partial.err)"

# One figure with every estimate.
"$tool" gt.tum est_rigid.csv est_offset.tum --plot compare.png > plot.log
test -s compare.png || fail "no figure written"
grep -q '^plot  *compare.png$' plot.log || fail "figure not reported: $(cat plot.log)"

echo "multi-estimate evaluation works"

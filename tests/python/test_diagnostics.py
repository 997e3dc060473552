"""The estimator's diagnostic scripts (benchmarks/error_over_time.py --after, state_errors.py,
track_calibration_fit.py) on the simulated sequence, whose calibration is exact and whose ground
truth has the whole state: what they report must say so."""
import re
import subprocess
import sys

import pytest


@pytest.fixture(scope="module")
def run_outputs(sequence, tmp_root, tool):
    out = {"tum": tmp_root / "diagnostics.tum", "states": tmp_root / "diagnostics_states.csv",
           "tracks": tmp_root / "diagnostics_tracks.csv"}
    tool("rgbdvio_run", sequence, "--out", out["tum"], "--states", out["states"], "--tracks-csv", out["tracks"])
    return out


def script(source_dir, name, *args, check=True):
    proc = subprocess.run([sys.executable, str(source_dir / "benchmarks" / name), *map(str, args)],
                          capture_output=True, text=True)
    if check and proc.returncode != 0:
        pytest.fail(f"{name} exited {proc.returncode}:\n{proc.stderr}")
    return proc


def test_error_over_time_splits_the_run_into_parts_that_add_up(sequence, run_outputs, source_dir):
    text = script(source_dir, "error_over_time.py", sequence / "groundtruth.tum", run_outputs["tum"],
                  "--after", "1,2").stdout
    matched = int(re.search(r"matched (\d+)", text).group(1))
    whole = float(re.search(r"ATE rmse ([0-9.]+) m", text).group(1))
    splits = re.findall(r"before ([0-9.]+) m \((\d+) poses\), from then on ([0-9.]+) m \((\d+) poses\)", text)
    assert len(splits) == 2
    for before, n_before, after, n_after in splits:
        assert int(n_before) + int(n_after) == matched
        # Each part aligned on itself fits at least as well as the whole run's alignment does it.
        n_b, n_a = int(n_before), int(n_after)
        assert (n_b * float(before) ** 2 + n_a * float(after) ** 2) / matched <= whole ** 2 * (1 + 1e-3) + 1e-8
    assert int(splits[0][1]) < int(splits[1][1])
    bad = script(source_dir, "error_over_time.py", sequence / "groundtruth.tum", run_outputs["tum"], "--after", "x",
                 check=False)
    assert bad.returncode != 0 and "--after" in bad.stderr


def test_state_errors_sees_a_converged_simulated_run(sequence, run_outputs, source_dir):
    text = script(source_dir, "state_errors.py", sequence / "state_groundtruth_estimate0" / "data.csv",
                  run_outputs["states"], "--step", "10").stdout
    rows = [line.split() for line in text.splitlines()[1:] if line.strip()]
    assert len(rows) > 5
    last = rows[-1]
    # t, position error, velocity error, speed: a 5 s hand-held walk, tracked without a reset.
    assert float(last[1]) < 0.05 and float(last[2]) < 0.1 and float(last[3]) > 0.1


def test_track_calibration_fit_finds_no_error_in_an_exact_calibration(sequence, run_outputs, source_dir):
    pytest.importorskip("scipy")
    text = script(source_dir, "track_calibration_fit.py", sequence, run_outputs["tracks"], "--samples", "4000").stdout
    none = re.search(r"\| none \| ([0-9.]+) \|", text)
    rot = re.search(r"\| rot \| ([0-9.]+) \| [0-9.]+ \| rotation \(([-0-9., ]+)\)°", text)
    assert none and rot, text
    # Rendered tracks against an exact calibration: sub-pixel, and no rotation to take out.
    assert float(none.group(1)) < 1.0
    assert max(abs(float(x)) for x in rot.group(2).split(",")) < 0.2  # fr1_rpy: 1.1°
    assert "error by image speed" in text

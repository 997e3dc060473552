"""rgbdvio.run: a whole run gives the trajectory rgbdvio_run writes, byte for byte, in every mode
and with faults, and the same summary and evaluation."""
import json

import numpy as np
import pytest

import rgbdvio


# No wall-clock cap on a solve in the runs compared byte for byte: under load the cap would stop
# the two at different iterations.
UNCAPPED = {"max_solver_time_s": 1000.0}


def cli_run(tool, sequence, out, *args):
    json_path = out.with_suffix(".json")
    tool("rgbdvio_run", sequence, "--out", out, "--json", json_path, "--quiet", "--set", "max_solver_time_s=1000", *args)
    return json.loads(json_path.read_text())


@pytest.mark.parametrize("mode", ["rgbdvio", "no_depth"])
def test_run_writes_the_trajectory_and_summary_of_rgbdvio_run(sequence, tmp_root, tool, mode):
    cli_out = tmp_root / f"run_cli_{mode}.tum"
    summary = cli_run(tool, sequence, cli_out, "--mode", mode)
    result = rgbdvio.run(sequence, UNCAPPED, mode=mode)
    py_out = tmp_root / f"run_py_{mode}.tum"
    result.trajectory.save(py_out)
    assert py_out.read_bytes() == cli_out.read_bytes()
    assert len(result.trajectory) == summary["poses"] > 50

    assert result.mode == summary["mode"] == mode
    assert result.options["mode"] == mode
    f = result.frames
    assert len(f["t_ns"]) == summary["frames"]
    for status in set(f["status"]):
        assert summary[f"status_{status}"] == int(np.sum(f["status"] == status))
    assert result.stats["keyframes"] == summary["keyframes"] == int(np.sum(f["keyframe"]))
    assert result.stats["resets"] == summary["resets"]
    assert result.stats["window_solves"] == summary["window_solves"]
    # Per-frame states: the poses of the trajectory are those of the frames with a pose.
    with_pose = f["has_pose"]
    assert np.array_equal(f["p_w_b"][with_pose], result.trajectory.positions)
    assert np.all(np.isnan(f["p_w_b"][~with_pose]))
    assert f["q_w_b"].shape == (len(f["t_ns"]), 4) and f["accel_bias"].shape == (len(f["t_ns"]), 3)
    assert np.all(f["total_ms"] >= f["frontend_ms"]) and np.all(f["frontend_ms"] > 0)

    # The evaluation against the dataset's ground truth: every figure of rgbdvio_run's.
    ev, cli_ev = result.evaluation, summary["evaluation"]
    assert result.evaluation_error is None
    for key, value in cli_ev.items():
        if key not in ("gt_file", "est_file"):
            assert ev[key] == value, key
    assert ev["ate_rmse_m"] < 0.1


def test_modes_give_different_trajectories(tmp_root):
    a = (tmp_root / "run_py_rgbdvio.tum").read_bytes()
    b = (tmp_root / "run_py_no_depth.tum").read_bytes()
    assert a != b


def test_a_dataset_object_with_faults_and_a_frame_limit(sequence, tmp_root, tool):
    cli_out = tmp_root / "run_cli_faults.tum"
    summary = cli_run(tool, sequence, cli_out, "--faults", "drop=2:2.5,depth_outage=3:3.5", "--max-frames", "130",
                      "--no-prefetch", "--no-gt")
    ds = rgbdvio.open_dataset(sequence)
    result = rgbdvio.run(ds, UNCAPPED, faults="drop=2:2.5,depth_outage=3:3.5", max_frames=130, prefetch=False, gt=False)
    py_out = tmp_root / "run_py_faults.tum"
    result.trajectory.save(py_out)
    assert py_out.read_bytes() == cli_out.read_bytes()
    assert len(result.frames["t_ns"]) == summary["frames"] == 130
    assert result.evaluation is None
    assert summary["faults_injected"]["frames_dropped"] > 0


def test_run_raises_the_messages_of_rgbdvio_run(sequence, tmp_root, tool):
    proc = tool("rgbdvio_run", sequence, "--out", tmp_root / "unused.tum", "--mode", "bogus", check=False)
    assert proc.returncode == 2
    expected = proc.stderr.removeprefix("rgbdvio_run: ").rstrip("\n")
    with pytest.raises(rgbdvio.ConfigError) as info:
        rgbdvio.run(sequence, mode="bogus")
    assert str(info.value) == expected and "bogus" in expected

    proc = tool("rgbdvio_run", sequence, "--out", tmp_root / "unused.tum", "--faults", "nonsense=1", check=False)
    expected = proc.stderr.removeprefix("rgbdvio_run: ").rstrip("\n")
    with pytest.raises(rgbdvio.Error) as info:
        rgbdvio.run(sequence, faults="nonsense=1")
    assert str(info.value) == expected

import numpy as np

from pintrack.bench import METHODS, run_one, table
from pintrack.synth.motion import taichi_motion
from pintrack.synth.render import RenderOptions


def test_bench_scores_both_methods_and_ours_is_closer(body):
    m = taichi_motion(body, 15)
    rows = [run_one(body, m, RenderOptions(), method, repeats=1) for method in ("pintrack", "paper-single-solve")]
    assert rows[0].median_px < rows[1].median_px and rows[0].fps > 0
    text = table(rows)
    assert text.count("\n") == 4 and "| taichi | all | 320x240 | pintrack | 15 |" in text


def test_every_baseline_runs_and_holding_the_pose_is_the_floor(body):
    m = taichi_motion(body, 12)
    rows = {meth: run_one(body, m, RenderOptions(), meth, repeats=1) for meth in METHODS}
    assert rows["static"].median_px > rows["pintrack"].median_px
    assert rows["static"].median_px > rows["two-stage-dis"].median_px


def test_conditions_sizes_and_plots_from_the_command_line(tmp_path):
    from pintrack.cli import main

    out, plots = tmp_path / "b.md", tmp_path / "plots"
    assert main(["bench", "--frames", "6", "--repeats", "1", "--methods", "pintrack,static", "--conditions",
                 "clean,fast (2x),self-occlusion", "--sizes", "160x120", "--plots", str(plots), "--out", str(out),
                 "--peak-memory", "--joints"]) == 0
    text = out.read_text()
    # six groups (three conditions, two methods), so each column names its condition and size too
    assert "| joint angle [deg] | pintrack, clean, 160x120 |" in text
    assert text.count("| left_elbow_pronation | ") == 1
    for row in ("| taichi | clean | 160x120 | pintrack | 6 |", "| taichi | fast (2x) | 160x120 | static | 6 |",
                "| crossing | self-occlusion | 160x120 | pintrack | 6 |"):
        assert row in text
    assert sorted(p.name for p in plots.iterdir()) == ["crossing.png", "taichi.png"]
    assert " - |" not in text  # every row has its peak memory
    assert main(["bench", "--conditions", "sunny"]) == 2


def test_each_seed_renders_the_sequence_anew(tmp_path, capsys):
    from pintrack.cli import main

    out = tmp_path / "b.md"
    assert main(["bench", "--frames", "6", "--repeats", "1", "--methods", "pintrack", "--sizes", "160x120",
                 "--seeds", "0,5", "--out", str(out)]) == 0
    rows = [line for line in out.read_text().splitlines() if line.startswith("| taichi, seed")]
    assert [r.split(" | ")[0] for r in rows] == ["| taichi, seed 0", "| taichi, seed 5"]
    # other textures and noise give the tracker other pixels, so its errors differ (median, worst, 3D)
    assert rows[0].split(" | ")[5:8] != rows[1].split(" | ")[5:8]
    assert main(["bench", "--seeds", "0,x"]) == 2
    assert "seeds '0,x' must be comma-separated integers" in capsys.readouterr().err


def test_renderings_tracked_in_parallel_give_the_errors_of_one_at_a_time(tmp_path, capsys):
    from pintrack.cli import main

    args = ["bench", "--frames", "6", "--repeats", "1", "--methods", "pintrack,static", "--sizes", "160x120"]
    serial, parallel = tmp_path / "serial.md", tmp_path / "parallel.md"
    assert main([*args, "--seeds", "0,1,2", "--out", str(serial)]) == 0
    assert main([*args, "--seeds", "0-2", "--jobs", "2", "--out", str(parallel)]) == 0
    assert "the fps column is not a speed figure" in capsys.readouterr().err

    def without_fps(path):  # every column but the frame rate, which a shared machine changes
        return [line.split(" | ")[:12] for line in path.read_text().splitlines() if line.startswith("| taichi")]

    rows = without_fps(serial)
    assert len(rows) == 6 + 2 and [r[0] for r in rows[:6:2]] == ["| taichi, seed 0", "| taichi, seed 1",
                                                                  "| taichi, seed 2"]
    assert rows == without_fps(parallel)
    for bad, message in ((["--seeds", "3-1"], "seeds '3-1' must be comma-separated integers or ranges"),
                         (["--seeds", "-1"], "seeds '-1' must be"), (["--jobs", "0"], "jobs 0 must be 1 or more")):
        assert main(["bench", *bad]) == 2
        assert message in capsys.readouterr().err


def test_a_variant_runs_beside_its_method_and_is_compared_rendering_by_rendering(tmp_path, capsys):
    import pytest

    from pintrack.bench import split_variant, variant_of
    from pintrack.cli import main
    from pintrack.errors import NameNotFoundError, OptionError

    label = variant_of("pintrack", " fine_iterations=1   iterations=1 ")
    assert label == "pintrack [fine_iterations=1 iterations=1]"
    assert split_variant(label) == ("pintrack", "fine_iterations=1 iterations=1")
    assert split_variant("static") == ("static", "")
    with pytest.raises(NameNotFoundError, match="'static' not in"):
        variant_of("static", "seed=7")
    with pytest.raises(OptionError):
        variant_of("pintrack", "fine_iterations")
    out = tmp_path / "b.md"
    assert main(["bench", "--frames", "6", "--repeats", "1", "--methods", "pintrack,static", "--sizes", "160x120",
                 "--seeds", "0,5", "--variant", "fine_iterations=1 iterations=1", "--out", str(out)]) == 0
    text = out.read_text()
    # the static baseline takes no tracker options, so it has no variant; the variant's rows sit beside the method's
    assert "| taichi, seed 5 | all | 160x120 | pintrack [fine_iterations=1 iterations=1] | 6 |" in text
    assert "static [" not in text
    paired = [r for r in text.splitlines() if r.startswith("| all | 160x120 | pintrack | fine_iterations=1")]
    # one Gauss-Newton iteration per level leaves each frame's solve short: worse on both renderings
    assert len(paired) == 1 and paired[0].split(" | ")[4] == "2"
    assert paired[0].endswith("| 0 / 2 (p 0.5) | 0 / 2 (p 0.5) |")
    assert main(["bench", "--methods", "static", "--variant", "seed=7"]) == 2
    assert "--variant needs one of the methods that run pintrack's tracker" in capsys.readouterr().err
    assert main(["bench", "--variant", "seed=-1"]) == 2
    assert "seed=-1 must be within" in capsys.readouterr().err


def test_the_sign_test_gives_the_binomial_tail_of_an_even_coin():
    from math import comb

    from pintrack.bench import sign_test_p

    # 2 * P(X <= 2) for X ~ Binomial(10, 1/2), written out
    assert abs(sign_test_p(2, 8) - 2 * sum(comb(10, k) for k in range(3)) / 2**10) < 1e-12
    assert sign_test_p(8, 2) == sign_test_p(2, 8)
    assert sign_test_p(5, 5) == 1.0 and sign_test_p(0, 0) == 1.0
    assert sign_test_p(29, 23) > 0.4  # the twist torso against pintrack's on 52 renderings: chance


def test_tracker_options_set_from_the_command_line_and_a_seed_summary(tmp_path, capsys):
    from pintrack.cli import main

    out = tmp_path / "b.md"
    args = ["bench", "--frames", "6", "--repeats", "1", "--methods", "pintrack", "--sizes", "160x120", "--seeds", "0,5"]
    assert main([*args, "--out", str(out)]) == 0
    plain = out.read_text()
    assert main([*args, "--out", str(out), "--set", "fine_iterations=1", "--set", "iterations=1"]) == 0
    fewer = out.read_text()
    # one iteration per level leaves the solve short, so the rows change; the summary pools the seeds
    rows = [[r for r in text.splitlines() if r.startswith("| taichi, seed 0")][0] for text in (plain, fewer)]
    assert rows[0].split(" | ")[5] != rows[1].split(" | ")[5]
    summary = [r for r in fewer.splitlines() if r.startswith("| taichi | all | 160x120 | pintrack | 2 |")]
    every = [r for r in fewer.splitlines() if r.startswith("| every sequence | all | 160x120 | pintrack | 2 |")]
    assert len(summary) == 1 and len(every) == 1
    capsys.readouterr()
    assert main([*args, "--set", "gain_range=2,3"]) == 2
    assert "gain_range (2.0, 3.0) must hold 1" in capsys.readouterr().err


def test_a_jittered_start_moves_no_pixel_and_is_summarised_as_a_run(body, tmp_path, capsys):
    import numpy as np

    from pintrack.bench import JITTER_RAD, jittered
    from pintrack.cli import main
    from pintrack.pose import Pose

    start = Pose(body.neutral(), 100.0)
    assert jittered(start, 0) is start
    one, two = jittered(start, 1), jittered(start, 2)
    assert np.array_equal(one.q[:7], start.q[:7]) and one.scale_px_per_m == start.scale_px_per_m
    assert 0 < np.max(np.abs(one.q - start.q)) < 10 * JITTER_RAD
    assert not np.array_equal(one.q, two.q)
    assert np.array_equal(jittered(start, 1).q, one.q)  # reproducible
    out = tmp_path / "b.md"
    assert main(["bench", "--frames", "6", "--repeats", "1", "--methods", "pintrack", "--sizes", "160x120",
                 "--jitter", "2", "--out", str(out)]) == 0
    text = out.read_text()
    rows = [line.split(" | ")[0] for line in text.splitlines() if line.startswith("| taichi")]
    assert rows[:3] == ["| taichi", "| taichi, jitter 1", "| taichi, jitter 2"]
    assert "| taichi | all | 160x120 | pintrack | 3 |" in text  # the summary pools the three runs
    assert main(["bench", "--jitter", "-1"]) == 2
    assert "--jitter -1 must be 0 or more" in capsys.readouterr().err


def _row(method, size, error_px):
    from pintrack.bench import BenchRow

    err = np.asarray(error_px, dtype=float)
    return BenchRow(sequence="taichi", method=method, frames=len(err), median_px=float(np.median(err)),
                    worst_px=float(err.max()), median_mm=0.0, median_deg=0.0, drift_px_per_frame=0.0, fps=1.0,
                    size=size, error_px=err)


def test_the_error_plot_shows_the_range_that_matters_and_marks_the_lost_threshold():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pintrack.bench import PLOT_FLOOR_PX, error_figure, lost_px

    # frame 0 is the given pose (error 1e-14 px): the axis must not reach down to it
    rows = [_row("pintrack", "320x240", [1e-14, 0.5, 2.0, 31.0]), _row("static", "320x240", [1e-14, 4.0, 8.0, 9.0]),
            _row("pintrack", "640x480", [1e-14, 0.3, 0.4, 0.6])]
    fig = error_figure(rows)
    try:
        (small, large) = fig.axes
        for ax, width, worst in ((small, 320, 31.0), (large, 640, 0.6)):
            bottom, top = ax.get_ylim()
            assert bottom == PLOT_FLOOR_PX and top >= max(worst, lost_px(width))
            flat = [line.get_ydata() for line in ax.get_lines() if len(set(line.get_ydata())) == 1]
            assert [float(y[0]) for y in flat] == [lost_px(width)]
        assert lost_px(640) == 2 * lost_px(320) == 20.0
    finally:
        plt.close(fig)


def test_the_joint_table_gives_each_angle_the_median_over_renderings_per_method():
    from dataclasses import replace

    from pintrack.bench import joint_table

    names = ("elbow_flexion", "elbow_pronation")
    rows = [replace(_row("pintrack", "320x240", [0.0, 1.0]), joint_median_deg=np.array([a, b]), median_deg=m)
            for a, b, m in ((1.0, 10.0, 5.0), (2.0, 30.0, 6.0), (9.0, 20.0, 7.0))]
    rows.append(replace(_row("static", "320x240", [0.0, 1.0]), joint_median_deg=np.array([4.0, 5.0]), median_deg=4.5))
    rows.append(_row("two-stage-dis", "320x240", [0.0, 1.0]))  # a row without per-joint figures is left out
    lines = joint_table(rows, names).splitlines()
    assert lines[0] == "| joint angle [deg] | pintrack, 3 renderings | static |"
    assert lines[2:] == ["| elbow_flexion | 2.0 | 4.0 |", "| elbow_pronation | 20.0 | 5.0 |",
                         "| mean over joints | 6.0 | 4.5 |"]
    assert joint_table([_row("static", "320x240", [0.0])], names) == ""

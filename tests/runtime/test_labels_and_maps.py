"""What the user reads names what is really solved; the map's singularity curves are
where two real modes merge; long jobs draw progress bars on a terminal only."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast import load_mechanism, mechanism_from_dict, solve
from ppsfda_fast.api.workmap import count_map
from ppsfda_fast.cli.main import main
from ppsfda_fast.generated.contracts import BISECTION_STEPS
from tests.helpers.mechanisms import T_ACTUATED
from tests.helpers.terminal import run_on_a_terminal


def test_t_actuated_table_and_json_name_the_l_unknown(tmp_path):
    path = tmp_path / "t.toml"
    path.write_text("\n".join(f"{k} = {json.dumps(v)}" for k, v in T_ACTUATED.items()) + "\n")
    table = CliRunner().invoke(main, ["solve", str(path)])
    assert table.exit_code == 0, table.output
    assert "roots l2:" in table.stdout and "roots t2:" not in table.stdout
    doc = json.loads(CliRunner().invoke(main, ["solve", str(path), "--json"]).stdout)
    assert doc["unknown"] == "l2" and doc["actuated"] == "t"
    # the roots are the l2 of the modes, not the (fixed) t2
    solution = solve(mechanism_from_dict(T_ACTUATED))
    np.testing.assert_allclose(
        sorted(p.l[1] for p in solution.poses), sorted(r.real for r in solution.roots[: len(solution.poses)])
    )
    assert all(p.t[1] == T_ACTUATED["t"][1] for p in solution.poses)


def test_l_actuated_table_names_t2():
    assert "roots t2:" in CliRunner().invoke(main, ["solve", "example2"]).stdout


def test_plot_titles_name_the_passive_joints_and_the_legend_the_limbs(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    from ppsfda_fast.viz import plot

    figures = []
    monkeypatch.setattr(plot, "save_png", lambda fig, out: figures.append(fig) or plot.Picture(0, 0, 0))
    mech = mechanism_from_dict(T_ACTUATED)
    plot.plot_modes(mech, tmp_path / "x.png")
    fig = figures[0]
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    modes = solve(mech).poses
    assert len(titles) == len(modes)
    for title, pose in zip(titles, modes):  # l differs between the modes; t is the input, the same for all
        assert title.startswith(f"mode {titles.index(title) + 1}: l = ({pose.l[0]:.3f}")
    labels = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    assert {"limb 1", "limb 2", "limb 3"} <= set(labels) and "actuated joint t" in labels


@pytest.fixture(scope="module")
def example1_map():
    mech = load_mechanism("example1")
    x = np.linspace(0, 18, 41)
    return mech, count_map(mech, (0, 1), x, x, 5.0)


def test_map_boundary_points_are_where_two_modes_merge(example1_map):
    """Every boundary point lies within one bisection interval of a pose whose passive
    Jacobian is nearly singular (sigma_min about 1e-3 there, 1 to 10 away from folds)."""
    mech, wm = example1_map
    assert len(wm.boundary) > 50 and len(wm.segments) > 50
    h = (18 / 40) * 2.0**-BISECTION_STEPS
    smallest = []
    for p in wm.boundary[::5]:
        best = np.inf
        for dx in (-h, 0.0, h):
            for dy in (-h, 0.0, h):
                s = solve(mech, [p[0] + dx, p[1] + dy, 5.0])
                if s.poses:
                    best = min(best, float(s.jacobians.sigma_min.min()))
        smallest.append(best)
    assert max(smallest) < 1e-2


def test_map_curves_do_not_depend_on_the_grid(example1_map):
    """The curves of a coarse grid lie on those of a finer one: every coarse boundary point
    is within a tenth of a fine cell of a fine segment (a staircase at the grid's resolution
    is half a cell off; the rest is the chords' sagitta near the cusp)."""
    mech, coarse = example1_map
    fine = count_map(mech, (0, 1), np.linspace(0, 18, 97), np.linspace(0, 18, 97), 5.0)
    a, b = fine.segments[:, 0], fine.segments[:, 1]
    for p in coarse.boundary:
        d = b - a
        t = np.clip(np.einsum("ij,ij->i", p - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300), 0, 1)
        distance = np.linalg.norm(a + t[:, None] * d - p, axis=1).min()
        assert distance < 0.1 * (18 / 96), p


def test_map_axes_carry_the_length_unit(tmp_path):
    pytest.importorskip("matplotlib")
    from ppsfda_fast.viz import maps

    design = {k: v for k, v in T_ACTUATED.items() if k not in ("t", "actuated", "name")}
    mech = mechanism_from_dict({**design, "l": [5, 5, 5], "length_unit": "mm"})
    wm = count_map(mech, (0, 1), np.linspace(0, 18, 11), np.linspace(0, 18, 11), 5.0)
    captured = []
    original = maps.save_png
    try:
        maps.save_png = lambda fig, out: captured.append(fig) or None
        maps.render_map(wm, tmp_path / "m.png")
    finally:
        maps.save_png = original
    ax = captured[0].axes[0]
    assert ax.get_xlabel() == "l1 (mm)" and ax.get_ylabel() == "l2 (mm)"


PROGRESS = [sys.executable, "-m", "ppsfda_fast", "map", "example1", "--l1", "0:18:161", "--l2", "0:18:161"]


def test_progress_bar_on_a_terminal_only(tmp_path):
    """A long map draws a bar on stderr when stderr is a terminal (a pseudo-terminal here),
    and none when it is not."""
    pytest.importorskip("matplotlib")
    code, seen = run_on_a_terminal([*PROGRESS[1:], "-o", str(tmp_path / "m.png")])
    assert code == 0, seen
    assert b"mapping" in seen and b"%" in seen
    piped = subprocess.run([*PROGRESS, "-o", str(tmp_path / "n.png")], capture_output=True, text=True)
    assert piped.returncode == 0 and "mapping" not in piped.stderr and piped.stderr == ""


def test_long_batch_draws_a_bar_on_a_terminal(tmp_path):
    rows = tmp_path / "rows.npy"
    np.save(rows, 5 + np.random.default_rng(0).uniform(-1, 1, (60_000, 3)))
    args = [sys.executable, "-m", "ppsfda_fast", "batch", "example1", "--inputs", str(rows), "--out"]
    code, seen = run_on_a_terminal([*args[1:], str(tmp_path / "a.npz")])
    assert code == 0, seen
    assert b"solving" in seen and b"%" in seen
    piped = subprocess.run([*args, str(tmp_path / "b.npz")], capture_output=True, text=True)
    assert piped.returncode == 0 and piped.stderr == ""

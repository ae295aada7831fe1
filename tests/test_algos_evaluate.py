"""Displacement evaluation from a checkpoint: CSV, bar chart, MP4; the CLI's one-line errors."""

import csv
import subprocess
import sys
from pathlib import Path

import pytest
from algos_helpers import tiny_config

from algos.evaluate import evaluate_checkpoint
from algos.trainer import Trainer

ROOT = Path(__file__).resolve().parents[1]


def test_evaluate_writes_csv_plot_video_and_icnn_is_translation_invariant(tmp_path):
    Trainer(tiny_config(tmp_path, "policy=icnn", "total_frames=100")).train()
    rows = evaluate_checkpoint(
        tmp_path / "checkpoints" / "last.pt", [0.0, 0.5, 5.0], trials=6, out_dir=tmp_path / "eval", video=True
    )
    assert [r["displacement"] for r in rows] == [0.0, 0.5, 5.0]
    assert all(r["success_rate"] <= r["reached_rate"] for r in rows)  # success = reached and no collision
    # consensus ICNN sees only relative positions: a translated team behaves identically
    assert rows[0]["success_rate"] == rows[1]["success_rate"] == rows[2]["success_rate"]
    assert abs(rows[0]["return"] - rows[2]["return"]) < 1e-3
    with open(tmp_path / "eval" / "eval.csv") as fh:
        assert len(list(csv.DictReader(fh))) == 3
    assert (tmp_path / "eval" / "success.png").stat().st_size > 0
    assert (tmp_path / "eval" / "episode.mp4").stat().st_size > 0


@pytest.mark.slow
def test_evaluate_cli_missing_checkpoint_is_one_line(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "algos.evaluate", f"checkpoint={tmp_path}/none.pt"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2 and lines == [f"error: no checkpoint at {tmp_path}/none.pt"]


def test_incompatible_checkpoint_is_one_clear_error(tmp_path):
    import pytest
    import torch

    from algos import files
    from algos.config import ConfigError
    from algos.evaluate import load_policy

    Trainer(tiny_config(tmp_path, "policy=icnn", "total_frames=100")).train()
    path = tmp_path / "checkpoints" / "last.pt"
    state = torch.load(path, weights_only=True)
    state["policy"] = {k.replace("quad_factor", "gain_raw"): v for k, v in state["policy"].items()}  # an older model
    files.save_checkpoint(path, state)
    with pytest.raises(ConfigError, match="does not fit this version's model"):
        load_policy(path)


def test_stochastic_evaluation_is_seeded_noisy_and_translation_invariant(tmp_path):
    """modes=[stochastic] acts with the trained noise: reproducible for a seed, different from the mean law,
    and (gSDE reads y_i, white noise is state-free) still blind to where the team is."""
    import torch

    from algos.evaluate import load_policy

    Trainer(tiny_config(tmp_path, "policy=icnn", "exploration=gsde", "total_frames=100")).train()
    path = tmp_path / "checkpoints" / "last.pt"
    runs = [
        evaluate_checkpoint(path, [0.0, 5.0], trials=6, out_dir=tmp_path / f"e{i}", video=False, modes=["stochastic"])
        for i in range(2)
    ]
    assert runs[0] == runs[1] and all(r["mode"] == "stochastic" for r in runs[0])
    here, there = (
        evaluate_checkpoint(path, [d], trials=6, out_dir=tmp_path / f"d{d}", video=False, modes=["stochastic"])[0]
        for d in (0.0, 5.0)
    )  # same seed, same noise stream
    assert here["success_rate"] == there["success_rate"] and abs(here["return"] - there["return"]) < 1e-3
    _, policy = load_policy(path)
    g = torch.Generator().manual_seed(3)
    obs = torch.randn(4, 3, policy.mean_head.layout.size)
    draw = policy.act(obs, stochastic=True, generator=g, episode_noise=policy.draw_episode_noise(4, g))
    assert (draw - policy.act(obs)).abs().max() > 1e-4


def test_displacement_in_several_directions_same_starts(tmp_path):
    """directions=4: a row per (d, direction) for d > 0, one row at d = 0; an invariant policy succeeds alike in every
    direction."""
    Trainer(tiny_config(tmp_path, "policy=icnn", "total_frames=100")).train()
    rows = evaluate_checkpoint(
        tmp_path / "checkpoints" / "last.pt", [0.0, 2.0], 8, tmp_path / "eval", video=False, directions=4
    )
    assert [(r["displacement"], r["direction_deg"]) for r in rows] == [
        (0.0, 0.0),
        (2.0, 0.0),
        (2.0, 90.0),
        (2.0, 180.0),
        (2.0, 270.0),
    ]
    assert len({(r["success_rate"], round(r["return"], 6)) for r in rows}) == 1  # translation invariant: same episodes
    with open(tmp_path / "eval" / "eval.csv") as fh:
        assert len(list(csv.DictReader(fh))) == 5


def test_episodes_act_on_one_torch_thread_and_restore_the_callers_count():
    """Rollouts act on one torch thread (small batches; spare threads stall on busy cores), and hand the caller's
    thread count back, also when an episode raises."""
    import pytest
    import torch

    from algos.evaluate import acting_threads, run_episodes

    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        with acting_threads():
            assert torch.get_num_threads() == 1
        assert torch.get_num_threads() == 2

        class Core:  # stops at its first reset: run_episodes' thread count is read there
            def reset(self, seed, options):
                raise RuntimeError(f"{torch.get_num_threads()} thread")

        with pytest.raises(RuntimeError, match="^1 thread$"):
            run_episodes(Core(), None, None, 0)
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)

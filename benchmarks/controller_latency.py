"""Per-robot, single-sample latency of the ICNN consensus controller.

Three ways to compute one robot's action from its observation, interleaved,
medians reported:
  numpy_export   - the exported numpy-only controller (marl_consensus.standalone)
  torch_closed   - the training-time head (closed-form gradient in torch)
  torch_autograd - a plain torch autograd call: u = -d/dy P(y) via torch.autograd.grad
for a first-order (formation, velocity) and a second-order (multi_insertion, force)
observation. Writes benchmarks/results/controller_latency.csv.

    python benchmarks/controller_latency.py [--repeats 3000] [--checkpoint PATH]
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import tempfile
from pathlib import Path

import numpy as np
import torch

import pz_envs
from algos.bench.timing import call_seconds
from algos.files import write_csv
from marl_consensus import make_policy
from marl_consensus.export import export_controller
from marl_consensus.laws import apply_damping, local_aggregate


def autograd_action(head, obs):
    """The same law with grad P from torch.autograd (what a naive deployment would run)."""
    o = head.layout.split(obs)

    def grad_p(y):
        with torch.enable_grad():
            y = y.detach().requires_grad_(True)
            return torch.autograd.grad(head.potential(y).sum(), y)[0]

    g_i = grad_p(local_aggregate(o["rel"], o["mask"]))
    if not head.layout.second_order:
        return -g_i
    g_j = grad_p(o["nbr_aggregate"])
    return -apply_damping(head.damping, o["vel"]) - ((g_i.unsqueeze(-2) - g_j) * o["mask"].unsqueeze(-1)).sum(-2)


def median_us(fn, repeats):
    return statistics.median(call_seconds(fn, repeats, warmup=20)) * 1e6


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3000)
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "controller_latency.csv"))
    args = parser.parse_args()
    torch.set_num_threads(1)
    rows = []
    for task, kwargs in (
        ("formation", {"control": "velocity", "n_robots": 6, "topology": "ring"}),
        ("multi_insertion", {"n_robots": 3, "topology": "complete"}),
    ):
        core = pz_envs.make_batched(task, num_envs=1, seed=0, **kwargs)
        torch.manual_seed(0)
        head = make_policy("icnn", core.layout)  # default (64, 64) softplus ICNN
        obs, _ = core.reset(seed=0)
        obs_t = torch.from_numpy(obs[0, 0])
        with tempfile.TemporaryDirectory() as tmp:
            npz = export_controller(head, tmp)
            spec = importlib.util.spec_from_file_location("standalone_bench", Path(tmp) / "standalone.py")
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
            ctrl = module.ConsensusController.load(npz)
        obs_np = obs[0, 0].astype(np.float64)
        with torch.no_grad():
            ref = head(obs_t).numpy()
        assert np.allclose(ctrl.act(obs_np), ref, atol=1e-5) and np.allclose(
            autograd_action(head, obs_t).detach().numpy(), ref, atol=1e-5
        )
        methods = {
            "numpy_export": lambda: ctrl.act(obs_np),
            "torch_closed": lambda: head(obs_t),
            "torch_autograd": lambda: autograd_action(head, obs_t),
        }
        times = {name: [] for name in methods}
        with torch.no_grad():
            for _ in range(5):  # interleaved rounds
                for name, fn in methods.items():
                    times[name].append(median_us(fn, args.repeats // 5))
        for name, meds in times.items():
            rows.append(
                {
                    "task": task,
                    "law": "eq8_velocity" if not core.layout.second_order else "eq4_force",
                    "method": name,
                    "median_us": round(statistics.median(meds), 2),
                }
            )
        core.close()
    write_csv(args.out, rows, list(rows[0]))
    for r in rows:
        print(f"{r['task']:>16} {r['law']:>13} {r['method']:>15} {r['median_us']:>9.1f} us")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

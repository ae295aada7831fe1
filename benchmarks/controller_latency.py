"""Per-robot, single-sample latency of the ICNN consensus controller.

Three ways to compute one robot's action from its observation, interleaved,
medians reported:
  numpy_export   - the exported numpy-only controller (marl_consensus.standalone), in float64
  numpy_export_float32 - the same controller computing in float32 (``load(..., dtype=np.float32)``: the precision
                   the policy trained in)
  torch_closed   - the training-time head (closed-form gradient in torch)
  torch_autograd - a plain torch autograd call: u = -d/dy P(y) via torch.autograd.grad
for a first-order (formation, velocity) and a second-order (multi_insertion, force)
observation, at graph degree 2 and 5 (a robot with 5 neighbours: eq. (4) evaluates
grad P at 6 points). ``--baseline REF`` also times the numpy runtime of git revision REF
(``numpy_export@REF``, the same weights), interleaved with the others.
Writes controller_latency.csv in the current folder, ``--out PATH``, or with ``--publish`` the shipped
benchmarks/results/controller_latency.csv.

    python benchmarks/controller_latency.py [--repeats 3000] [--baseline REF] --publish
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import torch

import pz_envs
from algos.bench.outputs import add_output_options, output_path
from algos.bench.timing import call_seconds
from algos.files import write_csv
from marl_consensus import make_policy
from marl_consensus.export import export_controller
from marl_consensus.laws import apply_damping, local_aggregate

SHIPPED = Path(__file__).resolve().parent / "results" / "controller_latency.csv"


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


def load_runtime(path: Path, name: str):
    """The numpy runtime at ``path`` as a module."""
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


SETTINGS = (  # (task, keywords): velocity and force laws at degree 2 and 5
    ("formation", {"control": "velocity", "n_robots": 6, "topology": "ring"}),
    ("multi_insertion", {"n_robots": 3, "topology": "complete"}),
    ("formation", {"control": "velocity", "n_robots": 6, "topology": "complete"}),
    ("multi_insertion", {"n_robots": 6, "topology": "complete"}),
)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3000)
    parser.add_argument("--baseline", help="a git revision whose marl_consensus/standalone.py is timed too")
    add_output_options(parser, SHIPPED)
    args = parser.parse_args()
    args.out = output_path(parser, args, SHIPPED)
    torch.set_num_threads(1)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        baseline = None
        if args.baseline:
            code = subprocess.run(
                ["git", "show", f"{args.baseline}:marl_consensus/standalone.py"],
                cwd=Path(__file__).parents[1],
                capture_output=True,
                text=True,
                check=True,
            ).stdout
            (Path(tmp) / "baseline.py").write_text(code)
            baseline = load_runtime(Path(tmp) / "baseline.py", "standalone_baseline")
        for task, kwargs in SETTINGS:
            core = pz_envs.make_batched(task, num_envs=1, seed=0, **kwargs)
            torch.manual_seed(0)
            head = make_policy("icnn", core.layout)  # default (64, 64) softplus ICNN
            obs, _ = core.reset(seed=0)
            obs_t = torch.from_numpy(obs[0, 0])
            npz = export_controller(head, Path(tmp) / f"{task}_{core.layout.max_degree}")
            runtimes = {"numpy_export": load_runtime(npz.parent / "standalone.py", "standalone_bench")}
            if baseline is not None:
                runtimes[f"numpy_export@{args.baseline}"] = baseline
            obs_np = obs[0, 0].astype(np.float64)
            with torch.no_grad():
                ref = head(obs_t).numpy()
            methods = {}
            for name, runtime in runtimes.items():
                ctrl = runtime.ConsensusController.load(npz)
                assert np.allclose(ctrl.act(obs_np), ref, atol=1e-5), name
                methods[name] = lambda ctrl=ctrl: ctrl.act(obs_np)
            fast = runtimes["numpy_export"].ConsensusController.load(npz, dtype=np.float32)
            assert np.allclose(fast.act(obs_np), ref, rtol=1e-4, atol=1e-5)
            methods["numpy_export_float32"] = lambda: fast.act(obs_np)
            assert np.allclose(autograd_action(head, obs_t).detach().numpy(), ref, atol=1e-5)
            methods["torch_closed"] = lambda: head(obs_t)
            methods["torch_autograd"] = lambda: autograd_action(head, obs_t)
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
                        "degree": core.layout.max_degree,
                        "method": name,
                        "median_us": round(statistics.median(meds), 2),
                    }
                )
            core.close()
    write_csv(args.out, rows, list(rows[0]))
    for r in rows:
        print(f"{r['task']:>16} {r['law']:>13} K={r['degree']} {r['method']:>24} {r['median_us']:>9.1f} us")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

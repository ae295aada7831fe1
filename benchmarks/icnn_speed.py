"""Time the ICNN consensus action (forward + gradient of P) per agent.

Compares the closed-form gradient used by ``ICNNPotential.gradient`` against a
plain ``torch.autograd.grad`` call of the same potential, for a batch of 4096
agents and for a single agent. Interleaves the two and reports medians (the
machine is noisy). Writes ``icnn_speed.csv`` in the current folder, ``--out PATH``, or with ``--publish`` the
shipped ``benchmarks/results/icnn_speed.csv``.

    python benchmarks/icnn_speed.py [--repeats 200] [--threads 1] --publish
"""

from __future__ import annotations

import argparse
import platform
import statistics
from pathlib import Path

import torch

from algos.bench.outputs import add_output_options, output_path
from algos.bench.timing import call_seconds
from algos.files import write_csv
from marl_consensus import ICNNPotential

SHIPPED = Path(__file__).resolve().parent / "results" / "icnn_speed.csv"


def autograd_gradient(potential, y):
    with torch.enable_grad():
        y = y.detach().requires_grad_(True)
        return torch.autograd.grad(potential(y).sum(), y, create_graph=torch.is_grad_enabled())[0]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--dim", type=int, default=3)
    add_output_options(parser, SHIPPED)
    args = parser.parse_args()
    args.out = output_path(parser, args, SHIPPED)
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    potential = ICNNPotential(args.dim)  # default (64, 64) softplus
    rows = []
    for batch in (4096, 1):
        y = torch.randn(batch, args.dim)
        methods = {"closed_form": lambda: potential.gradient(y), "autograd": lambda: autograd_gradient(potential, y)}
        for grad_mode in ("no_grad", "with_graph"):
            times = {name: [] for name in methods}
            ctx = torch.no_grad if grad_mode == "no_grad" else torch.enable_grad
            with ctx():
                for fn in methods.values():
                    fn()  # warm up
                for _ in range(5):  # interleave A/B rounds
                    for name, fn in methods.items():
                        times[name] += call_seconds(fn, args.repeats // 5)
            for name, samples in times.items():
                med = statistics.median(samples)
                rows.append(
                    {
                        "batch": batch,
                        "grad_mode": grad_mode,
                        "method": name,
                        "median_call_us": round(med * 1e6, 2),
                        "median_us_per_agent": round(med * 1e6 / batch, 3),
                        "threads": args.threads,
                        "torch": torch.__version__,
                        "cpu": platform.processor() or platform.machine(),
                    }
                )
    write_csv(args.out, rows, list(rows[0]))
    print(f"{'batch':>6} {'mode':>10} {'method':>12} {'us/call':>10} {'us/agent':>10}")
    for r in rows:
        print(
            f"{r['batch']:>6} {r['grad_mode']:>10} {r['method']:>12} {r['median_call_us']:>10} {r['median_us_per_agent']:>10}"
        )
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

"""End-to-end MAPPO training speed: how the trainer scales with the team, where its time goes, and the anchors.

Sections (each measurement runs in a fresh process, so its peak RSS is its own; runs are interleaved
because the machine is noisy; the first iteration of every run is dropped as warm-up; medians quoted):

    python benchmarks/trainer_speed.py --section scaling --publish  # robot-frames/s vs n: tasks x graphs x n
    python benchmarks/trainer_speed.py --section profile            # where one iteration's time goes (n=3)
    python benchmarks/trainer_speed.py --section anchor --publish   # TorchRL's own MAPPO on VMAS navigation vs ours
    python benchmarks/trainer_speed.py --section paths --task formation --publish   # native face vs PettingZooWrapper
    python benchmarks/trainer_speed.py --section commits --commits 4d745a5 HEAD --publish   # one run at two commits

``scaling`` writes ``trainer_scaling.csv``, its runs ``trainer_scaling_runs.csv`` beside it and
``trainer_scaling.png`` (``--figure PATH``); ``anchor`` writes ``trainer_anchor.csv`` (needs
``pip install -e ".[bench]"`` for vmas); ``paths`` writes ``trainer_speed.csv``; ``commits`` writes
``trainer_commits_<task>_n<n>[_<overrides>].csv``; ``profile`` prints a Markdown table. Each goes to the current
folder, to ``--out PATH``, or with ``--publish`` to the shipped ``benchmarks/results/`` (the figure:
``benchmarks/figures/``).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import torch

from algos.bench.outputs import add_output_options, output_path, shown
from algos.bench.timing import measure_training, rates
from algos.config import compose_config
from algos.files import read_csv, write_csv
from algos.loggers import read_scalars
from algos.trainer import Trainer

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
FIGURES = ROOT / "benchmarks" / "figures"

# task name -> Hydra overrides (formation is swept with force control, as the issue asks)
TASKS = {"multi_insertion": ["task=multi_insertion"], "formation": ["task=formation", "task.control=force"]}


def vmas_worker(
    n_agents: int, frames_per_batch: int, max_steps: int, epochs: int, minibatch: int, iterations: int, seed: int = 0
) -> dict:
    """TorchRL's own multi-agent PPO recipe (sota-implementations/multiagent/mappo_ippo.py: MultiAgentMLP
    actor and centralised critic, 2 x 256 tanh, TanhNormal, ClipPPOLoss, GAE, DoneTransform) on VMAS
    ``navigation``, written here from the library's parts; times collection and update per iteration."""
    # here, not at the top: vmas is optional (the bench extra) and this runs in its own worker process
    from tensordict.nn import NormalParamExtractor, TensorDictModule
    from torch import nn
    from torchrl.collectors import Collector
    from torchrl.data import LazyTensorStorage, ReplayBuffer, SamplerWithoutReplacement
    from torchrl.envs import VmasEnv
    from torchrl.modules import MultiAgentMLP, ProbabilisticActor, TanhNormal, ValueOperator
    from torchrl.objectives import ClipPPOLoss, ValueEstimators

    torch.manual_seed(seed)  # threads: torch's default (every core), as the recipe runs
    env = VmasEnv(
        "navigation",
        num_envs=frames_per_batch // max_steps,
        continuous_actions=True,
        max_steps=max_steps,
        seed=seed,
        n_agents=n_agents,
    )
    obs_dim = env.observation_spec["agents", "observation"].shape[-1]
    act_spec = env.full_action_spec_unbatched[env.action_key]

    def net(outputs, centralised):
        return MultiAgentMLP(
            n_agent_inputs=obs_dim,
            n_agent_outputs=outputs,
            n_agents=env.n_agents,
            centralised=centralised,
            share_params=True,
            depth=2,
            num_cells=256,
            activation_class=nn.Tanh,
        )

    actor = ProbabilisticActor(
        TensorDictModule(
            nn.Sequential(net(2 * act_spec.shape[-1], False), NormalParamExtractor()),
            in_keys=[("agents", "observation")],
            out_keys=[("agents", "loc"), ("agents", "scale")],
        ),
        in_keys=[("agents", "loc"), ("agents", "scale")],
        out_keys=[env.action_key],
        spec=act_spec,
        distribution_class=TanhNormal,
        distribution_kwargs={"low": act_spec.space.low, "high": act_spec.space.high},
        return_log_prob=True,
    )
    critic = ValueOperator(net(1, True), in_keys=[("agents", "observation")])
    loss = ClipPPOLoss(actor, critic, clip_epsilon=0.2, entropy_coeff=0.0, normalize_advantage=False)
    loss.set_keys(
        reward=env.reward_key, action=env.action_key, done=("agents", "done"), terminated=("agents", "terminated")
    )
    loss.make_value_estimator(ValueEstimators.GAE, gamma=0.9, lmbda=0.9)
    optim = torch.optim.Adam(loss.parameters(), 5e-5)
    collector = Collector(
        env,
        actor,
        frames_per_batch=frames_per_batch,
        total_frames=-1,
        postproc=_done_to_agents(env),
        auto_register_policy_transforms=False,
    )
    buffer = ReplayBuffer(
        storage=LazyTensorStorage(frames_per_batch), sampler=SamplerWithoutReplacement(), batch_size=minibatch
    )
    collect, update = [], []
    start = time.perf_counter()
    for i, batch in enumerate(collector):
        t1 = time.perf_counter()
        with torch.no_grad():
            loss.value_estimator(
                batch, params=loss.critic_network_params, target_params=loss.target_critic_network_params
            )
        buffer.extend(batch.reshape(-1))
        for _ in range(epochs):
            for _ in range(frames_per_batch // minibatch):
                out = loss(buffer.sample())
                (out["loss_objective"] + out["loss_critic"] + out["loss_entropy"]).backward()
                torch.nn.utils.clip_grad_norm_(loss.parameters(), 40.0)
                optim.step()
                optim.zero_grad()
        collector.update_policy_weights_()
        t2 = time.perf_counter()
        collect.append(t1 - start)
        update.append(t2 - t1)
        start = time.perf_counter()
        if i + 1 == iterations:
            break
    collector.shutdown()
    return rates(frames_per_batch, n_agents, collect[1:], update[1:])


def _done_to_agents(env):
    """The example's DoneTransform: the team's done/terminated copied to every agent (GAE needs them per agent)."""

    def postproc(td):
        for key in ("done", "terminated"):
            td.set(
                ("next", "agents", key),
                td.get(("next", key)).unsqueeze(-1).expand(td.get(("next", env.reward_key)).shape),
            )
        return td

    return postproc


# Runs at any commit of this repository (only APIs that have not changed): train a few iterations, print the rates.
COMMIT_WORKER = """
import json, sys, tempfile, time
from hydra import compose, initialize_config_dir
from algos.config import CONF_DIR, register_schema
from algos.loggers import read_scalars
from algos.trainer import Trainer
register_schema()
overrides, iterations = json.loads(sys.argv[1]), int(sys.argv[2])
with tempfile.TemporaryDirectory() as tmp:
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=[*overrides, "wandb.mode=disabled", "progress=false", "run_dir=" + tmp])
    trainer = Trainer(cfg)
    trainer.iterations = iterations
    cpu = time.process_time()
    trainer.train()
    cpu = time.process_time() - cpu  # CPU seconds of this process and its threads: blind to other jobs' load
    s = read_scalars(tmp)
c, u = [v for _, v in s["time/collect_s"]][1:], [v for _, v in s["time/update_s"]][1:]
print(json.dumps({"frames_per_s": trainer.frames_per_batch * len(c) / (sum(c) + sum(u)),
                  "frames_per_cpu_s": trainer.frames_per_batch * iterations / cpu,
                  "collect_s": sum(c) / len(c), "update_s": sum(u) / len(u)}))
"""


def section_commits(args) -> None:
    """The same training at two (or more) commits, interleaved, each from its own git worktree."""
    overrides = [*TASKS[args.task], "policy=icnn", f"n_robots={args.n_robots}", *args.overrides]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        trees = {}
        for rev in args.commits:
            sha = subprocess.run(
                ["git", "rev-parse", "--short=12", rev], cwd=ROOT, capture_output=True, text=True, check=True
            ).stdout.strip()
            trees[sha] = Path(tmp) / sha
            subprocess.run(
                ["git", "worktree", "add", "--detach", str(trees[sha]), sha], cwd=ROOT, check=True, capture_output=True
            )
        try:
            for r in range(args.repeats):
                for sha, tree in trees.items():
                    out = subprocess.run(
                        [sys.executable, "-c", COMMIT_WORKER, json.dumps(overrides), str(args.iterations)],
                        cwd=tree,
                        env={**os.environ, "PYTHONPATH": str(tree)},
                        capture_output=True,
                        text=True,
                    )
                    if out.returncode != 0:
                        raise RuntimeError(f"commit {sha} failed:\n{out.stderr[-3000:]}")
                    res = json.loads(out.stdout.strip().splitlines()[-1])
                    rows.append({"commit": sha, "repeat": r, "task": args.task, "n_robots": args.n_robots, **res})
                    print(
                        f"repeat {r} {sha}: {res['frames_per_s']:.0f} frames/s, {res['frames_per_cpu_s']:.0f} "
                        f"frames per CPU second",
                        flush=True,
                    )
        finally:
            for tree in trees.values():
                subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT, capture_output=True)
    _write_rows(args.out, rows)
    med = {
        sha: {
            k: statistics.median(r[k] for r in rows if r["commit"] == sha) for k in ("frames_per_s", "frames_per_cpu_s")
        }
        for sha in trees
    }
    first = next(iter(med.values()))
    print(
        f"\n{args.task}, n={args.n_robots}, icnn, MAPPO, default PPO settings {' '.join(args.overrides)}; "
        f"medians of {args.repeats} interleaved runs"
    )
    print("| commit | frames/s (wall) | vs first | frames per CPU second | vs first |\n|---|---|---|---|---|")
    for sha, m in med.items():
        print(
            f"| {sha} | {m['frames_per_s']:.0f} | {m['frames_per_s'] / first['frames_per_s']:.2f}x | "
            f"{m['frames_per_cpu_s']:.0f} | {m['frames_per_cpu_s'] / first['frames_per_cpu_s']:.2f}x |"
        )


def _shipped(args) -> Path | None:
    """The shipped CSV of ``args.section`` (None: profile, which writes nothing)."""
    tag = "".join(f"_{o.replace('=', '')}" for o in args.overrides)
    return {
        "scaling": RESULTS / "trainer_scaling.csv",
        "anchor": RESULTS / "trainer_anchor.csv",
        "paths": RESULTS / "trainer_speed.csv",
        "commits": RESULTS / f"trainer_commits_{args.task}_n{args.n_robots}{tag}.csv",
    }.get(args.section)


def _runs_csv(out: Path) -> Path:
    """The scaling section's per-run rows, beside its medians: trainer_scaling_runs.csv."""
    return out.with_name(f"{out.stem}_runs.csv")


def run_isolated(kind: str, **kwargs) -> dict:
    """One measurement in a fresh Python process (its peak RSS is the run's own)."""
    out = subprocess.run(
        [sys.executable, __file__, "--worker", json.dumps({"kind": kind, **kwargs})],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    if out.returncode != 0:
        raise RuntimeError(f"{kind} worker failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def _write_rows(path: Path, rows: list[dict], quiet: bool = False) -> None:
    write_csv(path, rows, list(rows[0]))
    if not quiet:
        print(f"written: {shown(path)}")


def _read_rows(path: Path) -> list[dict]:
    """Rows written by :func:`_write_rows` (numbers back as floats, n_robots and repeat as ints)."""
    if not path.is_file():
        return []
    rows = [cells for _, cells in read_csv(path, ["task", "graph", "n_robots", "repeat"])]
    for row in rows:
        for key, value in row.items():
            if key in ("n_robots", "repeat"):
                row[key] = int(value)
            elif key not in ("task", "graph"):
                row[key] = float(value)
    return rows


def _median_rows(rows: list[dict], keys: tuple[str, ...]) -> list[dict]:
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(tuple(r[k] for k in keys), []).append(r)
    metrics = ("frames_per_s", "robot_frames_per_s", "collect_s", "update_s", "peak_rss_mb")
    return [
        {**dict(zip(keys, k)), **{m: statistics.median(r[m] for r in g) for m in metrics}, "repeats": len(g)}
        for k, g in groups.items()
    ]


def section_scaling(args) -> None:
    from tqdm import tqdm

    cells = [(t, g, n) for t in args.tasks for g in args.graphs for n in args.n]
    runs_csv = _runs_csv(args.out)
    if args.plot:  # table and figure again from the rows written
        if not runs_csv.is_file():
            raise SystemExit(f"no rows to plot: {shown(runs_csv)} does not exist (--publish: the shipped rows)")
        return _summarise_scaling(_read_rows(runs_csv), cells, args)
    rows = _read_rows(runs_csv) if args.resume else []  # an interrupted benchmark continues where it stopped
    done = {(r["task"], r["graph"], int(r["n_robots"]), int(r["repeat"])) for r in rows}
    bar = tqdm(total=len(cells) * args.repeats, initial=len(done), desc="scaling runs")
    for r in range(args.repeats):
        for task, graph, n in cells:
            if (task, graph, n, r) in done:
                continue
            res = run_isolated(
                "train",
                overrides=[*TASKS[task], "policy=icnn", f"n_robots={n}", f"topology={graph}"],
                iterations=args.iterations,
            )
            rows.append({"task": task, "graph": graph, "n_robots": n, "repeat": r, **res})
            _write_rows(runs_csv, rows, quiet=True)
            bar.update()
            bar.write(
                f"{task} {graph} n={n} r={r}: {res['robot_frames_per_s']:.0f} robot-frames/s, "
                f"{res['peak_rss_mb']:.0f} MB"
            )
    bar.close()
    _summarise_scaling(rows, cells, args)


def _summarise_scaling(rows: list[dict], cells: list[tuple], args) -> None:
    rows = [r for r in rows if (r["task"], r["graph"], int(r["n_robots"])) in set(cells)]
    med = _median_rows(rows, ("task", "graph", "n_robots"))
    _write_rows(args.out, med)
    print(
        f"\nicnn, MAPPO, default PPO settings, medians of {args.repeats} interleaved runs "
        f"({args.iterations - 1} timed iterations each)"
    )
    print("| task | graph | n | frames/s | robot-frames/s | vs n=3 | collect s | update s | peak RSS MB |")
    print("|---|---|---|---|---|---|---|---|---|")
    base = {(m["task"], m["graph"]): m["robot_frames_per_s"] for m in med if m["n_robots"] == min(args.n)}
    for m in med:
        ratio = m["robot_frames_per_s"] / base[(m["task"], m["graph"])]
        print(
            f"| {m['task']} | {m['graph']} | {m['n_robots']} | {m['frames_per_s']:.0f} | "
            f"{m['robot_frames_per_s']:.0f} | {ratio:.2f} | {m['collect_s']:.2f} | {m['update_s']:.2f} | "
            f"{m['peak_rss_mb']:.0f} |"
        )
    _scaling_figure(med, args.figure)


def _scaling_figure(med: list[dict], path: Path) -> None:
    import matplotlib  # slow to import: only when a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for task in dict.fromkeys(m["task"] for m in med):
        for graph, style in zip(dict.fromkeys(m["graph"] for m in med), ("-o", "--s", ":^")):
            pts = sorted(
                (m["n_robots"], m["robot_frames_per_s"]) for m in med if m["task"] == task and m["graph"] == graph
            )
            if pts:
                ax.plot(*zip(*pts), style, label=f"{task}, {graph}")
    ns = sorted({int(m["n_robots"]) for m in med})
    ax.set_xscale("log", base=2)
    ax.set_xticks(ns, [str(n) for n in ns])
    ax.minorticks_off()
    ax.set_xlabel("robots n")
    ax.set_ylabel("robot-frames / s (collect + update)")
    ax.set_ylim(bottom=0)
    ax.set_title("MAPPO + ICNN training speed vs team size (2 CPU cores)", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    print(f"figure:  {shown(path)}")


def section_anchor(args) -> None:
    """Same robots, PPO epochs, minibatch and frames per batch for both trainers; interleaved."""
    n, fpb, ep, mb = args.n_robots, args.frames_per_batch, args.epochs, args.minibatch
    ours = [
        *TASKS["formation"],
        "policy=icnn",
        f"n_robots={n}",
        "topology=complete",
        f"num_envs={fpb // 200}",
        f"algo.epochs={ep}",
        f"algo.minibatch_size={mb}",
    ]
    rows = []
    for r in range(args.repeats):
        rows.append(
            {
                "trainer": "torchrl mappo_ippo recipe, VMAS navigation",
                "repeat": r,
                **run_isolated(
                    "vmas",
                    n_agents=n,
                    frames_per_batch=fpb,
                    max_steps=100,
                    epochs=ep,
                    minibatch=mb,
                    iterations=args.iterations,
                ),
            }
        )
        rows.append(
            {
                "trainer": "ours (algos.trainer), formation force, icnn",
                "repeat": r,
                **run_isolated("train", overrides=ours, iterations=args.iterations),
            }
        )
        print(
            f"repeat {r}: VMAS {rows[-2]['frames_per_s']:.0f} frames/s, ours {rows[-1]['frames_per_s']:.0f}", flush=True
        )
    for row in rows:
        row.update(n_robots=n, epochs=ep, minibatch=mb)
    _write_rows(args.out, rows)
    med = _median_rows(rows, ("trainer",))
    print(f"\nn={n} robots, {fpb} frames per batch, {ep} epochs x minibatches of {mb}, medians of {args.repeats}")
    print("| trainer | frames/s | collect s | update s | peak RSS MB |")
    print("|---|---|---|---|---|")
    for m in med:
        print(
            f"| {m['trainer']} | {m['frames_per_s']:.0f} | {m['collect_s']:.2f} | {m['update_s']:.2f} | "
            f"{m['peak_rss_mb']:.0f} |"
        )


class _Timers:
    """Wall time spent inside wrapped callables, by part name (perf_counter; ~1 us of overhead per call)."""

    def __init__(self):
        self.seconds: dict[str, float] = {}

    def wrap(self, owner, attr: str, part, grad_split: bool = False):
        fn = getattr(owner, attr)

        def timed(*a, **k):
            name = part if not grad_split else f"{part} ({'update' if torch.is_grad_enabled() else 'collect'})"
            t0 = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - t0

        setattr(owner, attr, timed)


def section_profile(args) -> None:
    """Where one iteration's time goes: the loop's parts timed by wrapping them (no profiler overhead)."""
    with tempfile.TemporaryDirectory() as tmp:
        cfg = compose_config(
            [
                *TASKS[args.task],
                "policy=icnn",
                f"n_robots={args.n_robots}",
                "wandb.mode=disabled",
                "progress=false",
                f"run_dir={tmp}",
            ]
        )
        trainer = Trainer(cfg)
        timers = _Timers()
        timers.wrap(trainer.env_info.env, "_step", "env step (core + TorchRL face)")
        timers.wrap(trainer.env_info.core, "step", "  of which the core (physics + observations + reward)")
        timers.wrap(trainer.env_info.core.batch, "step", "  of which MuJoCo physics")
        timers.wrap(trainer.actor, "forward", "actor", grad_split=True)
        timers.wrap(trainer.critic, "forward", "critic", grad_split=True)
        timers.wrap(trainer.loss.value_estimator, "forward", "GAE")
        timers.wrap(trainer.loss, "forward", "PPO loss forward (actor + critic)")
        timers.wrap(torch.autograd, "backward", "backward")
        timers.wrap(trainer.optimizer, "step", "Adam step")
        trainer.iterations = args.iterations
        trainer.train()
        s = read_scalars(tmp)
    k = args.iterations - 1  # the warm-up iteration is in the timers too: scale by its share of the wall time
    collect = [v for _, v in s["time/collect_s"]]
    update = [v for _, v in s["time/update_s"]]
    total = sum(collect) + sum(update)
    per_iter = (sum(collect[1:]) + sum(update[1:])) / k
    print(
        f"{args.task}, n={args.n_robots}, icnn, MAPPO, default PPO settings; seconds per iteration "
        f"(mean of {args.iterations} incl. warm-up: {total / args.iterations:.2f} s; without: {per_iter:.2f} s)"
    )
    print("| part | s per iteration | share |")
    print("|---|---|---|")
    rows = [("collect (Collector rollout)", sum(collect)), ("update (GAE + PPO epochs)", sum(update))]
    rows += sorted(timers.seconds.items())
    for name, value in rows:
        print(f"| {name} | {value / args.iterations:.3f} | {value / total:.0%} |")
    other = (
        sum(collect)
        - timers.seconds.get("env step (core + TorchRL face)", 0)
        - timers.seconds.get("actor (collect)", 0)
    )
    print(
        f"| collector's own overhead (collect - env step - actor) | {other / args.iterations:.3f} | {other / total:.0%} |"
    )


def section_paths(args) -> None:
    results = {"native": [], "pettingzoo": []}
    for r in range(args.repeats):
        for backend in results:
            res = run_isolated(
                "train",
                overrides=[
                    f"task={args.task}",
                    "policy=icnn",
                    f"n_robots={args.n_robots}",
                    f"backend={backend}",
                    "num_envs=16",
                ],
                iterations=args.iterations,
            )
            results[backend].append({"task": args.task, "backend": backend, "repeat": r, **res})
            print(f"repeat {r} {backend:10s} {res['frames_per_s']:8.0f} frames/s", flush=True)
    rows = results["native"] + results["pettingzoo"]
    _write_rows(args.out, rows)
    nat, pz = (statistics.median(x["frames_per_s"] for x in results[b]) for b in results)
    print(f"native {nat:.0f} frames/s, PettingZooWrapper {pz:.0f} frames/s: {nat / pz:.1f}x")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--section", choices=("scaling", "profile", "anchor", "paths", "commits"), default="scaling")
    parser.add_argument("--commits", nargs="+", default=["4d745a5", "HEAD"], help="commits: the revisions to compare")
    parser.add_argument("--overrides", nargs="*", default=[], help="commits: extra config overrides for both")
    parser.add_argument("--tasks", nargs="+", choices=tuple(TASKS), default=list(TASKS))
    parser.add_argument("--graphs", nargs="+", default=["complete", "ring"])
    parser.add_argument("--n", nargs="+", type=int, default=[3, 5, 9, 17, 33])
    parser.add_argument("--task", default="multi_insertion", help="profile / paths: the task")
    parser.add_argument("--n-robots", type=int, default=3, help="profile / anchor / paths: robots")
    parser.add_argument("--frames-per-batch", type=int, default=6000, help="anchor: frames per PPO iteration")
    parser.add_argument("--epochs", type=int, default=4, help="anchor: PPO epochs")
    parser.add_argument("--minibatch", type=int, default=1000, help="anchor: minibatch size (frames)")
    parser.add_argument("--iterations", type=int, default=3, help="iterations per run (the first is dropped)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--resume", action="store_true", help="scaling: keep the rows of an interrupted run")
    parser.add_argument("--plot", action="store_true", help="scaling: table and figure from the rows already written")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    add_output_options(parser, RESULTS / "<the section's CSV>", figure=FIGURES / "trainer_scaling.png")
    args = parser.parse_args()
    if args.worker:
        job = json.loads(args.worker)
        kind = job.pop("kind")
        print(json.dumps(measure_training(**job) if kind == "train" else vmas_worker(**job)))
        return
    shipped = _shipped(args)
    if shipped is None and (args.out or args.publish):
        parser.error(f"--section {args.section} writes nothing: no --out or --publish")
    if args.figure is not None and args.section != "scaling":
        parser.error("--figure: only --section scaling draws a figure")
    if shipped is not None:
        args.out = output_path(parser, args, shipped)
    if args.section == "scaling":
        args.figure = output_path(parser, args, FIGURES / "trainer_scaling.png", "figure")
    {
        "scaling": section_scaling,
        "profile": section_profile,
        "anchor": section_anchor,
        "paths": section_paths,
        "commits": section_commits,
    }[args.section](args)


if __name__ == "__main__":
    main()

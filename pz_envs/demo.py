"""``python -m pz_envs.<task>``: look at one episode under the linear consensus law.

Writes a PNG strip of frames (start ... end) and an MP4 of the whole episode
(``--no-video`` skips it; software EGL renders ~4 frames/s, so a Franka episode
takes about a minute).
Rendering is headless (EGL, see :mod:`pz_envs`). The law's gains are the
task's ``linear_law``; ``--scripted`` uses the fixture tasks' hand-written
controller instead.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import imageio.v3 as iio
import numpy as np

import pz_envs
from pz_envs.controllers import linear_consensus


def main(task: str, argv=None):
    parser = argparse.ArgumentParser(prog=f"python -m pz_envs.{task}", description=__doc__.splitlines()[0])
    parser.add_argument("--n-robots", type=int, default=3)
    parser.add_argument("--topology", default="complete")
    parser.add_argument("--control", default=None)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--frames", type=int, default=4, help="frames in the PNG strip")
    parser.add_argument("--out", default=f"{task}.png")
    parser.add_argument("--video", default=None, help="MP4 path (default: --out with .mp4)")
    parser.add_argument("--no-video", action="store_true", help="write the PNG strip only")
    parser.add_argument("--scripted", action="store_true")
    args = parser.parse_args(argv)
    if args.no_video:
        args.video = None
    elif args.video is None:
        args.video = str(Path(args.out).with_suffix(".mp4"))
    core = pz_envs.make_batched(
        task, n_robots=args.n_robots, topology=args.topology, control=args.control, seed=args.seed
    )
    obs, _ = core.reset(seed=args.seed)
    gain, damping = core.linear_law
    keep = set(np.linspace(0, core.episode_length, args.frames).round().astype(int).tolist())
    strip, video = [], []
    for t in range(core.episode_length + 1):
        if t in keep:
            strip.append(core.render())
        if args.video:
            video.append(core.render())
        if t == core.episode_length:
            break
        action = core.scripted_actions() if args.scripted else linear_consensus(obs, core.layout, gain, damping)
        obs, _, _, _, _, info = core.step(action)
    iio.imwrite(args.out, np.concatenate(strip, axis=1))
    if args.video:
        iio.imwrite(args.video, np.stack(video), fps=round(1 / core.control_period), codec="libx264")
    print(
        f"{task}: success={bool(info['success'][0])} collided={bool(info['collided'][0])} "
        f"max error={float(info['errors'][0].max()):.4f} m -> {args.out}" + (f", {args.video}" if args.video else "")
    )

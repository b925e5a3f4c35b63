"""Benchmark of the pybullet cell: real-time factor of stepping with N objects, render time.

Usage: python bench/bench_sim.py [--objects 0 10 30 60] [--sim-s 10] [--frames 20]
       [--trial-s 60] [--json]

The real-time factor is sim seconds per wall second of ``SimWorld.step`` at 240 Hz with N
objects spread along the belt (the UR5e with the vacuum gripper mounted, holding home), camera
off. Render time is the mean and 95th percentile of ``SimWorld.render`` (640x480 TinyRenderer)
with objects under the camera. The trial rows run the sim node's loop without ROS: Poisson
arrivals at PR 20/min, camera at 5 Hz or off.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from raapwaste_robots import load_cell, load_robot
from raapwaste_robots.materials import SORTED_MATERIALS
from raapwaste_runtime.scoped import stdout_fd_to
from raapwaste_sim.config import SimConfig, SpawnConfig, belt_config_from_cell
from raapwaste_sim.mount import mount_from_model
from raapwaste_sim.world import SimWorld


def make_world(seed: int, rate_per_min: float = 0.0) -> SimWorld:
    cell = load_cell()
    config = SimConfig(belt=belt_config_from_cell(cell),
                       spawn=SpawnConfig(rate_per_min=rate_per_min),
                       remove_finished_objects=True)
    return SimWorld(config, mount_from_model(load_robot('ur5e', 'vacuum')), cell,
                    np.random.default_rng(seed))


def populate(world: SimWorld, n: int, x_from_m: float) -> None:
    """N pieces in two lanes (y = +-0.15 m), 0.2 m apart along x from ``x_from_m``."""
    rng = np.random.default_rng(1)
    materials = SORTED_MATERIALS
    for i in range(n):
        spec = world.make_object(materials[i % 3], y_m=0.15 if i % 2 else -0.15,
                                 yaw_rad=float(rng.uniform(-3.0, 3.0)))
        world.spawn(spec, x_m=x_from_m + 0.2 * (i // 2))


def bench_step(n: int, sim_s: float) -> dict[str, float]:
    with make_world(0) as world:
        populate(world, n, -4.8)  # 60 objects span 6 m: all stay on the belt for 10 s
        world.step(48)  # settle
        steps = int(sim_s / world.config.time_step_s)
        start = time.perf_counter()
        world.step(steps)
        wall = time.perf_counter() - start
    return {'objects': n, 'sim_s': steps * world.config.time_step_s, 'wall_s': wall,
            'rtf': steps * world.config.time_step_s / wall, 'step_us': 1e6 * wall / steps}


def bench_render(frames: int) -> dict[str, float]:
    with make_world(0) as world:
        populate(world, 8, -1.5)
        world.step(24)
        world.render()  # warm-up
        times = []
        for _ in range(frames):
            start = time.perf_counter()
            world.render()
            times.append(time.perf_counter() - start)
    ms = 1e3 * np.array(times)
    k = world.camera.intrinsics
    return {'frames': frames, 'width_px': k.width_px, 'height_px': k.height_px,
            'mean_ms': float(ms.mean()), 'p95_ms': float(np.percentile(ms, 95))}


def bench_trial(rate_per_min: float, sim_s: float, camera: bool) -> dict[str, float]:
    """The node's loop without ROS: Poisson arrivals, stepping, camera at its rate or off."""
    with make_world(1, rate_per_min) as world:
        steps = int(sim_s / world.config.time_step_s)
        frames = 0
        start = time.perf_counter()
        for _ in range(steps):
            world.step()
            if world.camera_due() and camera:
                world.render()
                frames += 1
        wall = time.perf_counter() - start
        on_belt = len(world.object_ids())
    return {'placement_rate_per_min': rate_per_min, 'camera': camera, 'frames': frames,
            'sim_s': sim_s, 'wall_s': wall, 'rtf': sim_s / wall, 'objects_at_end': on_belt}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--objects', type=int, nargs='+', default=[0, 10, 30, 60])
    parser.add_argument('--sim-s', type=float, default=10.0)
    parser.add_argument('--frames', type=int, default=20)
    parser.add_argument('--trial-s', type=float, default=60.0,
                        help='sim seconds of the PR 20/min loop (camera on and off)')
    parser.add_argument('--json', action='store_true', help='one JSON object on stdout')
    args = parser.parse_args(argv)
    with stdout_fd_to(None):  # pybullet's C code prints URDF warnings on fd 1
        steps = [bench_step(n, args.sim_s) for n in args.objects]
        render = bench_render(args.frames)
        trials = [bench_trial(20.0, args.trial_s, camera) for camera in (False, True)]
    if args.json:
        print(json.dumps({'step': steps, 'render': render, 'trial': trials}))
        return 0
    print(f"{'objects':>8} {'sim s':>7} {'wall s':>7} {'RTF':>7} {'us/step':>8}")
    for row in steps:
        print(f"{row['objects']:>8d} {row['sim_s']:>7.1f} {row['wall_s']:>7.2f} "
              f"{row['rtf']:>7.1f} {row['step_us']:>8.0f}")
    print(f"render {render['width_px']}x{render['height_px']} TinyRenderer: "
          f"mean {render['mean_ms']:.1f} ms, p95 {render['p95_ms']:.1f} ms "
          f"over {render['frames']} frames")
    for row in trials:
        print(f"PR {row['placement_rate_per_min']:g}/min loop, camera "
              f"{'5 Hz' if row['camera'] else 'off'}: RTF {row['rtf']:.1f} over "
              f"{row['sim_s']:g} sim s ({row['frames']} frames)")
    return 0


if __name__ == '__main__':
    sys.exit(main())

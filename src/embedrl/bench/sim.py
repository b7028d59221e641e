"""``python -m embedrl.bench sim``: robots per second of the sonar and of whole steps,
with VMAS's ``Lidar`` on the same scene as the peer (``pip install -e .[bench]``)."""

from __future__ import annotations

import argparse

import torch

from embedrl.bench.timing import best_time, table
from embedrl.sim import Arena, Physics, bumped, cast_sonar, move, random_free_poses


def vmas_lidar(arena: Arena, poses: torch.Tensor, n_rays: int, device):
    """A VMAS world with the arena's rectangles as Box landmarks and one Sphere agent
    (radius 0.3) carrying a 72-ray Lidar of range 1.8 from the centre, placed at ``poses``.
    Returns the measure function, or None when VMAS is not installed."""
    try:
        # lazy: vmas comes with the bench extra; without it, a line says what to install
        from vmas.simulator.core import Agent, Box, Landmark, Sphere, World
        from vmas.simulator.sensors import Lidar
    except ImportError:
        return None
    B = poses.shape[0]
    world = World(batch_dim=B, device=torch.device(device))
    agent = Agent(name="robot", shape=Sphere(0.3), sensors=[
        Lidar(world, n_rays=n_rays, max_range=1.8, entity_filter=lambda e: e.name != "robot")])
    world.add_agent(agent)
    boxes = []
    for i, (x0, y0, x1, y1) in enumerate(arena.rects.cpu().tolist()):
        box = Landmark(name=f"box{i}", shape=Box(length=x1 - x0, width=y1 - y0), collide=True)
        world.add_landmark(box)
        boxes.append((box, (x0 + x1) / 2, (y0 + y1) / 2))
    for box, cx, cy in boxes:
        box.set_pos(torch.tensor([[cx, cy]], device=device).expand(B, 2), batch_index=None)
        box.set_rot(torch.zeros(B, 1, device=device), batch_index=None)
    agent.set_pos(poses[:, :2].to(device), batch_index=None)
    agent.set_rot(poses[:, 2:3].to(device), batch_index=None)
    return agent.sensors[0].measure


def bench_sim(batches=(64, 1024, 8192), sensors: int = 72, device="cpu", arena_name="collect",
              vmas: bool = True) -> list[dict]:
    arena = Arena.load(arena_name, device=device)
    physics = Physics()
    rows = []
    for B in batches:
        poses = random_free_poses(arena, B, torch.Generator().manual_seed(B)).to(device)
        pos, heading = poses[:, :2].contiguous(), poses[:, 2].contiguous()
        action = torch.full((B,), 0.7, device=device)

        def whole_step(pos=pos, heading=heading, poses=poses, action=action):
            readings = cast_sonar(arena, pos, heading, sensors)
            fires = (readings < physics.max_range).any(dim=1)
            new = move(poses, action, fires, physics)
            return bumped(arena, new[:, :2]), new[:, 0] <= arena.goal_x

        t_cast = best_time(lambda p=pos, h=heading: cast_sonar(arena, p, h, sensors), device)
        t_step = best_time(whole_step, device)
        row = {"B": B, "cast robots/s": B / t_cast, "step robots/s": B / t_step}
        measure = vmas_lidar(arena, poses, sensors, device) if vmas else None
        if measure is not None:
            t_vmas = best_time(measure, device, repeat=3)
            row["VMAS Lidar robots/s"] = B / t_vmas
            row["cast / VMAS"] = t_vmas / t_cast
            ours = cast_sonar(arena, pos, heading, sensors) + 0.3
            theirs = measure().to(ours.device)
            # VMAS's Lidar counts from the centre and saturates at 1.8 m: same scene, same rays
            row["max |ours - VMAS| m"] = (ours.clamp(max=1.8) - theirs).abs().max().item()
        rows.append(row)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m embedrl.bench sim", description=__doc__)
    ap.add_argument("--batches", type=int, nargs="+", default=[64, 1024, 8192])
    ap.add_argument("--sensors", type=int, default=72)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--arena", default="collect")
    ap.add_argument("--no-vmas", action="store_true")
    args = ap.parse_args(argv)
    rows = bench_sim(args.batches, args.sensors, args.device, args.arena, not args.no_vmas)
    print(f"sonar bench: {args.sensors} sonars, arena {args.arena}, device {args.device}, "
          f"torch threads {torch.get_num_threads()}")
    cols = ["B", "cast robots/s", "step robots/s", "VMAS Lidar robots/s", "cast / VMAS",
            "max |ours - VMAS| m"]
    print(table(rows, [c for c in cols if any(c in r for r in rows)]))


if __name__ == "__main__":
    main()

"""How fast the simulator runs: bare engine, full episode loop on land and in water, workers.

Prints one JSON object:

- ``bare_engine_steps_per_s``: ``stepSimulation`` alone on the robot model: standing on
  land, and timed inside the loop runs below (``same_motion``: the same contacts, walking or
  swimming, that the loop's steps have);
- ``full_loop_steps_per_s``: physics steps per second of the whole episode loop (observe,
  guidance, gait, actuate, hydrodynamics in water, trajectory logging), land and water;
- ``full_loop_vs_bare``: the loop's rate over the bare engine's in the same motion, i.e. the
  share of the loop's wall time spent inside ``stepSimulation`` (target >= 0.8);
  ``full_loop_vs_bare_standing`` divides by the standing robot's rate instead (in water the
  floating robot's steps are cheaper than the standing one's: no contacts);
- ``real_time_factor``: simulated seconds per wall-clock second of the full loop, one core
  (target >= 30 at 240 Hz);
- ``two_worker_speedup``: aggregate steps/s of two worker processes over one (target >= 1.8).

Run: ``.venv/bin/python benchmarks/sim_speed.py [--seconds 20] [--trials 3]``; each figure
is the best of the trials. On a loaded machine the figures drop (the worker speed-up most of
all); ``load_average`` is reported beside them.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import time

GAIT = {"A_K": 30.0, "A_B": 20.0, "T": 2.5}
SWIM = {"A_B": 30.0, "T": 2.0}


def _terrain(name: str, seconds: float):
    import yaml

    from allibot_cli.config.loading import terrain_text
    from allibot_cli.config.terrain import TerrainConfig

    data = yaml.safe_load(terrain_text(name))
    # A goal far away: the episode runs for exactly ``seconds`` of simulated time.
    data["course"].update({"goal_xy_m": [100.0, 0.0], "timeout_s": seconds})
    return TerrainConfig.model_validate(data)


def bare_engine(seconds: float) -> float:
    from allibot_cli.backends import load_backend

    terrain = _terrain("flat-high-friction", seconds)
    plant = load_backend("sim").create_plant(terrain)
    try:
        plant.reset(0)
        p, cid = plant._p, plant._cid
        n = round(seconds * 240)
        t0 = time.perf_counter()
        for _ in range(n):
            p.stepSimulation(cid)
        return n / (time.perf_counter() - t0)
    finally:
        plant.close()


def full_loop(
    name: str, seconds: float, seed: int = 0, before_run=None, share: bool = False
) -> dict[str, float]:
    from allibot_cli.backends import load_backend
    from allibot_cli.core.episode import run_episode
    from allibot_cli.core.params import GaitParams

    terrain = _terrain(name, seconds)
    plant = load_backend("sim").create_plant(terrain)
    try:
        point = SWIM if terrain.is_swimming else GAIT
        params = GaitParams.from_symbols(terrain.gait_point(point))
        p, cid = plant._p, plant._cid
        in_step = 0.0
        physics_step = plant._physics_step
        if share:
            # The plant's physics step with the engine's own share timed (same work).
            def timed_physics_step() -> None:
                nonlocal in_step
                if plant._hydro is not None:
                    plant._hydro.apply()
                t = time.perf_counter()
                p.stepSimulation(cid)
                in_step += time.perf_counter() - t
                plant.physics_steps += 1

            plant._physics_step = timed_physics_step
        if before_run is not None:
            before_run()
        before = plant.physics_steps
        t0 = time.perf_counter()
        result = run_episode(plant, terrain, params, seed)
        wall = time.perf_counter() - t0
        steps = plant.physics_steps - before
        plant._physics_step = physics_step
        return {
            "steps": steps,
            "steps_per_s": steps / wall,
            "step_share": in_step / wall,
            "simulated_s": result.travel_time_s,
            "wall_s": wall,
        }
    finally:
        plant.close()


def _worker(name: str, seconds: float, seed: int, ready, go, results) -> None:
    def wait_for_go() -> None:
        ready.put(seed)
        go.wait()

    results.put(full_loop(name, seconds, seed, before_run=wait_for_go))


def workers(seconds: float, n: int) -> float:
    """Aggregate physics steps/s of ``n`` worker processes started together (after each
    has imported everything and built its plant)."""
    ctx = mp.get_context("spawn")
    ready, results, go = ctx.Queue(), ctx.Queue(), ctx.Event()
    procs = [
        ctx.Process(target=_worker, args=("flat-high-friction", seconds, k, ready, go, results))
        for k in range(n)
    ]
    for proc in procs:
        proc.start()
    for _ in procs:
        ready.get()
    t0 = time.perf_counter()
    go.set()
    runs = [results.get() for _ in procs]
    wall = time.perf_counter() - t0
    for proc in procs:
        proc.join()
    return sum(r["steps"] for r in runs) / wall


def _rate(run: dict[str, float]) -> float:
    return run["steps_per_s"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per run")
    parser.add_argument("--trials", type=int, default=3, help="best of this many runs each")
    args = parser.parse_args()
    n = max(1, args.trials)
    # Best of n: other processes on the machine only ever slow a run down.
    bare = max(bare_engine(args.seconds) for _ in range(n))
    land = max((full_loop("flat-high-friction", args.seconds) for _ in range(n)), key=_rate)
    water = max((full_loop("swim", args.seconds) for _ in range(n)), key=_rate)
    # The engine's share of the loop, timed in separate runs so the timing costs nothing above.
    land_timed = full_loop("flat-high-friction", args.seconds, share=True)
    water_timed = full_loop("swim", args.seconds, share=True)
    one = max(workers(args.seconds, 1) for _ in range(n))
    two = max(workers(args.seconds, 2) for _ in range(n))
    print(
        json.dumps(
            {
                "physics_hz": 240,
                "simulated_seconds_per_run": args.seconds,
                "bare_engine_steps_per_s": {
                    "standing_on_land": round(bare),
                    "same_motion": {
                        "land": round(land_timed["steps_per_s"] / land_timed["step_share"]),
                        "water": round(water_timed["steps_per_s"] / water_timed["step_share"]),
                    },
                },
                "full_loop_steps_per_s": {
                    "land": round(land["steps_per_s"]),
                    "water": round(water["steps_per_s"]),
                },
                "full_loop_vs_bare": {
                    "land": round(land_timed["step_share"], 3),
                    "water": round(water_timed["step_share"], 3),
                },
                "full_loop_vs_bare_standing": {
                    "land": round(land["steps_per_s"] / bare, 3),
                    "water": round(water["steps_per_s"] / bare, 3),
                },
                "real_time_factor": {
                    "land": round(land["steps_per_s"] / 240, 1),
                    "water": round(water["steps_per_s"] / 240, 1),
                },
                "one_worker_steps_per_s": round(one),
                "two_workers_steps_per_s": round(two),
                "two_worker_speedup": round(two / one, 2),
                "cpu_count": os.cpu_count(),
                "load_average": [round(x, 2) for x in os.getloadavg()],
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""The goal frames of nuno demonstration files (a run folder's demonstrations.bin), any task:
per file, each goal-labelled state as trajectory:step with a short MD5 of its image, and how
many distinct images they are. results.md's "the goal frames are one picture" (pick-and-place,
where the goal-label methods "all goal states" and "one best goal state" then give one run):

  python3 docs/results/goal-frames.py runs/pick-and-place-*/*/seed-*/demonstrations.bin

Plain Python 3, no torch; the reader is twice-reaching-memory.py's, beside this script."""
import hashlib
import importlib.util
import os
import sys

_spec = importlib.util.spec_from_file_location(
    "twice_reaching_memory", os.path.join(os.path.dirname(os.path.abspath(__file__)), "twice-reaching-memory.py"))
memory = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(memory)


def main():
    if len(sys.argv) < 2 or sys.argv[1] in ("-h", "--help"):
        sys.exit(__doc__)
    n = memory.OBSERVATION_BYTES
    for path in sys.argv[1:]:
        frames = []
        for k, (_steps, states, _rewards, goals) in enumerate(memory.trajectories(path, goal_flags=True), start=1):
            frames += [(k, t, hashlib.md5(states[t * n:(t + 1) * n]).hexdigest()[:8]) for t, g in enumerate(goals) if g]
        listed = ", ".join(f"{k}:{t} {h}" for k, t, h in frames)
        print(f"{path}: {len(frames)} goal frames ({listed}), {len(set(h for _, _, h in frames))} distinct images")


if __name__ == "__main__":
    main()

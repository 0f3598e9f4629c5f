#!/usr/bin/env python3
"""Where a twice-reaching run's generated episodes went: reads the memory.bin of checkpoints
(the last iteration's M episodes, learner/src/demonstrations.cpp's format) and prints, per
file, how many episodes reach the goal (an evaluation reward with the +5 bonus), the steps
spent there, the share of frames after the switch (the lit background) and the mean return.
A run folder's demonstrations.bin (the same format) reads the same way.

  python3 docs/results/twice-reaching-memory.py runs/twice-reaching-*/*/seed-*/checkpoint/iteration-40/memory.bin
  python3 docs/results/twice-reaching-memory.py --each FILE...   # also a line per episode:
      the step it touched the switch (- never) and its steps at the goal

Plain Python 3, no torch. Twice-reaching only: its reward is positive only at the goal."""
import struct
import sys

OBSERVATION_BYTES = 84 * 84 * 3
DARK = bytes((25, 25, 30))  # the background before the switch (twice_reaching.cpp, kDark)


def trajectories(path, goal_flags=False):
    """(steps, states, rewards) of every trajectory in a nuno demonstration/memory file:
    states the (steps + 1) images as bytes, rewards the (steps + 1) evaluation rewards; with
    goal_flags, (steps, states, rewards, goals): goals the (steps + 1) goal-test flags as bytes.
    The format is the same for every task."""
    with open(path, "rb") as f:
        if f.read(8) != b"NUNODEMO":
            sys.exit(f"{path}: not a nuno demonstration/memory file")
        _version, count = struct.unpack("<II", f.read(8))
        for _ in range(count):
            (steps,) = struct.unpack("<I", f.read(4))
            f.read(1)  # terminal
            states = f.read((steps + 1) * OBSERVATION_BYTES)
            f.read(4 * steps)  # actions
            goals = f.read(steps + 1)  # 0 for generated states
            rewards = struct.unpack(f"<{steps + 1}d", f.read(8 * (steps + 1)))
            yield (steps, states, rewards, goals) if goal_flags else (steps, states, rewards)


def is_lit(states, i):
    """Whether image i of `states` is after the switch. The corner pixel is background in
    every frame: the arm reaches 1.0, the view 1.1, and the step count starts 2 px in."""
    return states[i * OBSERVATION_BYTES:i * OBSERVATION_BYTES + 3] != DARK


def episodes(path):
    for steps, states, rewards in trajectories(path):
        lit_steps = [i for i in range(1, steps + 1) if is_lit(states, i)]
        yield steps, rewards[1:], len(lit_steps), (lit_steps[0] if lit_steps else None)


def main():
    each = "--each" in sys.argv
    paths = [a for a in sys.argv[1:] if a != "--each"]
    if not paths or paths[0] in ("-h", "--help"):
        sys.exit(__doc__)
    print("file | episodes | reaching the goal | steps at the goal | frames after the switch | mean return")
    for path in paths:
        runs = list(episodes(path))
        reaching = sum(any(r > 0 for r in rewards) for _, rewards, _, _ in runs)
        at_goal = sum(sum(r > 0 for r in rewards) for _, rewards, _, _ in runs)
        steps = sum(n for n, _, _, _ in runs)
        lit = sum(l for _, _, l, _ in runs)
        mean_return = sum(sum(rewards) for _, rewards, _, _ in runs) / len(runs)
        print(f"{path} | {len(runs)} | {reaching} | {at_goal} | {lit / steps:.0%} | {mean_return:.0f}")
        if each:
            for k, (_, rewards, _, switch) in enumerate(runs, 1):
                goal = [i for i, r in enumerate(rewards, 1) if r > 0]
                print(f"  episode {k}: switch at {switch if switch else '-'}, at the goal at steps {goal or '-'}")


if __name__ == "__main__":
    main()

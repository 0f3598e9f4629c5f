#!/usr/bin/env python3
"""What a twice-reaching GA-GAIL checkpoint's discriminators reward: D_D's and D_G's terms of
Eq. 19, -log(1 - D) = softplus(logit), on the frames of its memory (the last iteration's
generated episodes) and of its run's demonstrations, split by where the arm is.

  /usr/bin/python3 docs/results/twice-reaching-rewards.py RUN [RUN...]

RUN is a run folder (runs/<experiment>/ga-gail/seed-1) holding checkpoint/iteration-N/ (the
last N is read) and demonstrations.bin (folders made before commit 5ba8a62 have none). Debian's python3 with python3-torch (the python3
first on PATH may lack torch). The groups come from each frame's evaluation reward and its
background: "dark" before the switch, "lit" after it; "near" within 0.4 (L1) of the current
target, "goal" within 0.2 of the true target (the +5). For frames from episodes longer than the
demonstrations' 30 steps a second line splits the terms by step: 1-30 against the rest."""
import importlib.util
import os
import sys

import numpy as np
import torch

DEMONSTRATION_STEPS = 30  # the paper's demonstrations: 5 trajectories of 30 steps

# The file reader and the switch test of twice-reaching-memory.py, beside this script.
_spec = importlib.util.spec_from_file_location(
    "twice_reaching_memory", os.path.join(os.path.dirname(os.path.abspath(__file__)), "twice-reaching-memory.py"))
memory = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(memory)


def frames(path):
    """Every state s_1..s_n of every trajectory in a nuno demonstration/memory file, with its
    group name and its step t."""
    states, groups, step = [], [], []
    for steps, images, reward in memory.trajectories(path):
        step.extend(range(1, steps + 1))
        for t in range(1, steps + 1):
            if reward[t] > 0:
                groups.append("lit, goal")
            else:
                groups.append(("lit" if memory.is_lit(images, t) else "dark") + (", near" if reward[t] > -0.4 else ", far"))
        states.append(np.frombuffer(images, np.uint8).reshape(steps + 1, 84, 84, 3)[1:])
    return np.concatenate(states), groups, np.array(step)


def terms(params, states):
    conv = torch.nn.functional.conv2d

    def trunk(x, name):
        x = torch.relu(conv(x, params[f"{name}.conv1.weight"], params[f"{name}.conv1.bias"], stride=4))
        x = torch.relu(conv(x, params[f"{name}.conv2.weight"], params[f"{name}.conv2.bias"], stride=2))
        return torch.relu(conv(x, params[f"{name}.conv3.weight"], params[f"{name}.conv3.bias"], stride=1)).flatten(1)

    out = {"D_D": [], "D_G": []}
    with torch.no_grad():
        for i in range(0, len(states), 256):
            images = torch.from_numpy(states[i:i + 256]).float().permute(0, 3, 1, 2) / 255
            for name, head, own in (("D_D", "head_d", "conv_d"), ("D_G", "head_g", "conv_g")):
                if f"{head}.hidden.weight" not in params:
                    continue  # GA-GAIL w/o D_D, GAIL (EDPN)
                # D_G's own trunk when it has one (w/o D_D), else the trunk both share.
                x = trunk(images, own if f"{own}.conv1.weight" in params else "conv_d")
                h = torch.relu(x @ params[f"{head}.hidden.weight"].T + params[f"{head}.hidden.bias"])
                logit = h @ params[f"{head}.out.weight"].T + params[f"{head}.out.bias"]
                out[name].append(torch.nn.functional.softplus(logit).squeeze(1))
    return {k: torch.cat(v).numpy() for k, v in out.items() if v}


def main():
    if len(sys.argv) < 2 or sys.argv[1] in ("-h", "--help"):
        sys.exit(__doc__)
    order = ["dark, far", "dark, near", "lit, far", "lit, near", "lit, goal"]
    print("run | frames | " + " | ".join(order) + "   (share of frames; mean D_D term / D_G term)")
    for run in sys.argv[1:]:
        iterations = sorted(int(d.split("-")[1]) for d in os.listdir(f"{run}/checkpoint") if d.startswith("iteration-"))
        checkpoint = f"{run}/checkpoint/iteration-{iterations[-1]}"
        params = dict(torch.jit.load(f"{checkpoint}/discriminators.pt").named_parameters())
        for name, path in (("generated", f"{checkpoint}/memory.bin"), ("demonstrations", f"{run}/demonstrations.bin")):
            if not os.path.exists(path):
                print(f"{run}: no {os.path.basename(path)} (run folders keep it from commit 5ba8a62)")
                continue
            states, groups, step = frames(path)
            values = terms(params, states)
            cells = []
            for g in order:
                mask = np.array([x == g for x in groups])
                if not mask.any():
                    cells.append("–")
                    continue
                cell = f"{mask.mean():.0%}: " + " / ".join(f"{values[k][mask].mean():.2f}" if k in values else "–" for k in ("D_D", "D_G"))
                cells.append(cell)
            print(f"{run} @ {iterations[-1]}, {name} | {len(states)} | " + " | ".join(cells))
            if step.max() > DEMONSTRATION_STEPS:
                # The demonstrations' steps against the rest: with draw_step_count the frames
                # tell them apart by the number alone.
                early = step <= DEMONSTRATION_STEPS
                print(f"    steps 1-{DEMONSTRATION_STEPS}: " + " / ".join(f"{values[k][early].mean():.2f}" if k in values else "–" for k in ("D_D", "D_G"))
                      + f"; steps {DEMONSTRATION_STEPS + 1}-{step.max()}: "
                      + " / ".join(f"{values[k][~early].mean():.2f}" if k in values else "–" for k in ("D_D", "D_G")))


if __name__ == "__main__":
    main()

"""What a GA-GAIL (EDPN) checkpoint's policy does on the states of its own memory.

Run with Debian's python3 and python3-torch (the python3 first on PATH may lack torch):

    /usr/bin/python3 learner/bench/probe_checkpoint.py RUN/checkpoint/iteration-80 --eta 0.25 --sigma 0.04

It rebuilds the P-network (docs/learner.md: conv 8x8/4x32, 4x4/2x64, 3x3/1x64, FC 512) from
generator.pt, evaluates it on every 10th state of memory.bin (nuno's demonstration format,
learner/src/demonstrations.cpp), and prints the mean policy entropy, the mean probability of
each action and the mean evaluation reward per step of the stored episodes. docs/results.md
quotes it for the collapsed twice-reaching policies.
"""
import argparse
import struct

import numpy as np
import torch

OBSERVATION_BYTES = 84 * 84 * 3


def p_network(params, x):
    conv = torch.nn.functional.conv2d
    x = torch.relu(conv(x, params["online.conv.conv1.weight"], params["online.conv.conv1.bias"], stride=4))
    x = torch.relu(conv(x, params["online.conv.conv2.weight"], params["online.conv.conv2.bias"], stride=2))
    x = torch.relu(conv(x, params["online.conv.conv3.weight"], params["online.conv.conv3.bias"], stride=1))
    h = torch.relu(x.flatten(1) @ params["online.head.hidden.weight"].T + params["online.head.hidden.bias"])
    return h @ params["online.head.out.weight"].T + params["online.head.out.bias"]


def read_memory(path, every):
    """States (every `every`-th) and per-state evaluation rewards of a memory.bin."""
    buf = open(path, "rb").read()
    if buf[:8] != b"NUNODEMO":
        raise SystemExit(f"{path}: not a nuno demonstration file")
    _version, count = struct.unpack_from("<II", buf, 8)
    offset, states, rewards = 16, [], []
    for _ in range(count):
        n, _terminal = struct.unpack_from("<IB", buf, offset)
        offset += 5
        s = np.frombuffer(buf, np.uint8, (n + 1) * OBSERVATION_BYTES, offset).reshape(n + 1, 84, 84, 3)
        offset += (n + 1) * OBSERVATION_BYTES + 4 * n + (n + 1)  # states, actions, goal flags
        rewards.append(np.frombuffer(buf, np.float64, n + 1, offset))
        offset += 8 * (n + 1)
        states.append(s[::every])
    return np.concatenate(states), rewards


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("checkpoint", help="a checkpoint's iteration folder (generator.pt, memory.bin)")
    parser.add_argument("--eta", type=float, required=True, help="the run's eta")
    parser.add_argument("--sigma", type=float, required=True, help="the run's sigma")
    parser.add_argument("--every", type=int, default=10, help="probe every n-th stored state")
    args = parser.parse_args()

    params = dict(torch.jit.load(f"{args.checkpoint}/generator.pt").named_parameters())
    states, rewards = read_memory(f"{args.checkpoint}/memory.bin", args.every)
    with torch.no_grad():
        p = p_network(params, torch.from_numpy(states).float().permute(0, 3, 1, 2) / 255)
    beta = args.eta / (1 + args.sigma * args.eta)  # Eq. 24's inverse temperature
    pi = torch.softmax(beta * p, 1)
    entropy = -(pi * pi.clamp_min(1e-12).log()).sum(1)
    print(f"{len(states)} states of {len(rewards)} episodes; evaluation reward per step "
          f"{np.mean(np.concatenate(rewards)):.3f}")
    print(f"policy entropy {entropy.mean():.3f} nats (uniform {np.log(p.shape[1]):.3f}); "
          f"most likely action's probability {pi.max(1).values.mean():.3f}")
    print("mean probability of each action:", np.round(pi.mean(0).numpy(), 3))


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""The best any EDPN run can converge to on twice-reaching's own reward, computed exactly.

EDPN's fixed point is the entropy-regularised optimum: V(s) = sigma log sum_a exp(Q(s, a) / sigma),
Q(s, a) = r(s') + gamma V(s'), pi = softmax(Q / sigma) (docs/learner.md; the tabular EDPN test
checks it). On twice-reaching the state is the two joints on the 0.0175 rad lattice and the switch
bit, so that optimum can be solved by value iteration over all 361 x 361 x 2 states, and its
expected T-step evaluation return from the reset computed by pushing the state distribution
forward, with no sampling. sigma = 0 gives the greedy optimum; "random" the uniform policy.

The geometry and reward are sim/tasks/src/twice_reaching.cpp's defaults; joints clamp to
+-180 lattice steps (3.15 rad) instead of +-pi, which only matters at the limits.

  /usr/bin/python3 docs/results/twice-reaching-soft-optimum.py [--random R --demonstrator D] [SIGMA ...]

R and D (returns over T = 300) normalise the scores as nuno experiment does; by default the
imperfect RL demonstrations' figures of twice-reaching-edpn-task-reward.conf (-289.98, 769.55).
"""
import argparse

import numpy as np

LINK1 = LINK2 = 0.5
TARGET = (0.6830, 0.0)
SWITCH = (0.466489, 0.498876)
RADIUS = 0.2  # switch and goal
BONUS = 5.0
STEP_RAD = 0.0175
INCREMENTS = (-5, -1, 0, 1, 5)  # lattice steps: -0.0875, -0.0175, 0, 0.0175, 0.0875 rad
LIMIT = 180  # lattice steps either side of 0
N = 2 * LIMIT + 1


def tip(i0, i1):
    q0, q1 = i0 * STEP_RAD, i1 * STEP_RAD
    return LINK1 * np.cos(q0) + LINK2 * np.cos(q0 + q1), LINK1 * np.sin(q0) + LINK2 * np.sin(q0 + q1)


def model():
    """next[a, s] and reward[a, s] (the evaluation reward of s') for s = (switch, i0, i1) flattened."""
    i0, i1 = np.meshgrid(np.arange(-LIMIT, LIMIT + 1), np.arange(-LIMIT, LIMIT + 1), indexing="ij")
    nxt, rew = [], []
    for a in range(10):
        joint, inc = divmod(a, 5)
        j0 = np.clip(i0 + (INCREMENTS[inc] if joint == 0 else 0), -LIMIT, LIMIT)
        j1 = np.clip(i1 + (INCREMENTS[inc] if joint == 1 else 0), -LIMIT, LIMIT)
        x, y = tip(j0, j1)
        near_switch = np.hypot(x - SWITCH[0], y - SWITCH[1]) < RADIUS
        at_goal = np.hypot(x - TARGET[0], y - TARGET[1]) < RADIUS
        cell = (j0 + LIMIT) * N + (j1 + LIMIT)
        per_switch_n, per_switch_r = [], []
        for switched in (False, True):
            sw = np.full_like(near_switch, True) if switched else near_switch
            tx = np.where(sw, TARGET[0], SWITCH[0])
            ty = np.where(sw, TARGET[1], SWITCH[1])
            r = -(np.abs(tx - x) + np.abs(ty - y)) + np.where(sw & at_goal, BONUS, 0.0)
            per_switch_n.append((sw.astype(np.int64) * N * N + cell).ravel())
            per_switch_r.append(r.ravel())
        nxt.append(np.concatenate(per_switch_n))
        rew.append(np.concatenate(per_switch_r))
    return np.stack(nxt), np.stack(rew)


def solve(nxt, rew, sigma, gamma, tolerance=1e-9):
    v = np.zeros(nxt.shape[1])
    while True:
        q = rew + gamma * v[nxt]
        if sigma > 0:
            m = q.max(axis=0)
            v_new = m + sigma * np.log(np.exp((q - m) / sigma).sum(axis=0))
        else:
            v_new = q.max(axis=0)
        if np.abs(v_new - v).max() < tolerance:
            break
        v = v_new
    q = rew + gamma * v_new[nxt]
    if sigma > 0:
        p = np.exp((q - q.max(axis=0)) / sigma)
        return p / p.sum(axis=0)
    p = np.zeros_like(q)
    p[q.argmax(axis=0), np.arange(q.shape[1])] = 1.0
    return p


def evaluate(nxt, rew, policy, steps):
    """Expected T-step return from the reset, the mean share of steps at the goal, and the chance
    of having switched by the end."""
    start = LIMIT * N + LIMIT  # both joints 0, not switched
    d = np.zeros(nxt.shape[1])
    d[start] = 1.0
    total, goal_steps = 0.0, 0.0
    goal_reward = rew > 0  # only the +5 makes a reward positive (distances are below 2.1)
    for _ in range(steps):
        flow = d * policy  # [a, s]
        total += (flow * rew).sum()
        goal_steps += (flow * goal_reward).sum()
        d = np.bincount(nxt.ravel(), weights=flow.ravel(), minlength=nxt.shape[1])
    return total, goal_steps / steps, d[N * N:].sum()


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("sigma", nargs="*", type=float, default=[0.04, 0.004, 0.0])
    parser.add_argument("--gamma", type=float, default=0.99, help="discount (GA-GAIL's default 0.99)")
    parser.add_argument("--steps", type=int, default=300, help="T (the table's 300)")
    parser.add_argument("--random", type=float, default=-289.976336)
    parser.add_argument("--demonstrator", type=float, default=769.546516)
    args = parser.parse_args()
    nxt, rew = model()
    rows = [("random", np.full(nxt.shape, 0.1))] + [(f"sigma {s:g}", solve(nxt, rew, s, args.gamma)) for s in args.sigma]
    print(f"gamma {args.gamma:g}, T {args.steps}; normalised with random {args.random:g}, demonstrator {args.demonstrator:g}")
    print("policy | expected return | normalised | share of steps at the goal | switched by T | entropy at the reset")
    for name, policy in rows:
        total, goal, switched = evaluate(nxt, rew, policy, args.steps)
        p0 = policy[:, LIMIT * N + LIMIT]
        entropy = -(p0[p0 > 0] * np.log(p0[p0 > 0])).sum()
        score = (total - args.random) / (args.demonstrator - args.random)
        print(f"{name} | {total:.1f} | {score:.2f} | {goal:.3f} | {switched:.3f} | {entropy:.2f}")


if __name__ == "__main__":
    main()

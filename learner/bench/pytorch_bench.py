#!/usr/bin/python3
"""The learner's networks and optimiser in PyTorch, for nuno_learner_bench's comparison.

Same shapes and the same update as learner/src/*.cpp: the DQN trunk on 84x84x3 uint8
observations scaled to [0, 1]; GA-GAIL discriminators with a shared conv trunk and one
FC 512 + logit head each; the EDPN P-network with 10 actions; Graves' RMSProp (eps inside
the square root, momentum 0.95) with global-norm clipping at 5. Prints
"<name> <steps per second>" lines. Run with Debian's /usr/bin/python3 (python3-torch).
"""
import argparse
import time

import torch
import torch.nn as nn
import torch.nn.functional as F

BATCH = 32
ACTIONS = 10


def trunk():
    return nn.Sequential(nn.Conv2d(3, 32, 8, stride=4), nn.ReLU(), nn.Conv2d(32, 64, 4, stride=2), nn.ReLU(),
                         nn.Conv2d(64, 64, 3, stride=1), nn.ReLU(), nn.Flatten())


def head(outputs):
    return nn.Sequential(nn.Linear(3136, 512), nn.ReLU(), nn.Linear(512, outputs))


class GravesRmsProp:
    def __init__(self, params, lr=0.00025, decay=0.95, momentum=0.95, eps=0.01, clip=5.0):
        self.params = list(params)
        self.lr, self.decay, self.momentum, self.eps, self.clip = lr, decay, momentum, eps, clip
        self.n = [torch.zeros_like(p) for p in self.params]
        self.m = [torch.zeros_like(p) for p in self.params]
        self.d = [torch.zeros_like(p) for p in self.params]
        self.s = [torch.empty_like(p) for p in self.params]

    def zero_grad(self):
        for p in self.params:
            if p.grad is not None:
                p.grad.zero_()

    @torch.no_grad()
    def step(self):
        nn.utils.clip_grad_norm_(self.params, self.clip)
        a = self.decay
        for p, n, m, d, s in zip(self.params, self.n, self.m, self.d, self.s):
            g = p.grad
            n.mul_(a).addcmul_(g, g, value=1 - a)
            m.mul_(a).add_(g, alpha=1 - a)
            torch.addcmul(n, m, m, value=-1.0, out=s)
            s.add_(self.eps).sqrt_()
            d.mul_(self.momentum).addcdiv_(g, s, value=-self.lr)
            p.add_(d)


def to_input(pool, index):
    hwc = pool[index]
    x = torch.empty((hwc.shape[0], 3, 84, 84), dtype=torch.float32)
    x.copy_(hwc.permute(0, 3, 1, 2))
    return x.mul_(1.0 / 255.0)


def timed(warmup, steps, step):
    for _ in range(warmup):
        step()
    start = time.perf_counter()
    for _ in range(steps):
        step()
    return steps / (time.perf_counter() - start)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--steps", type=int, default=40)
    parser.add_argument("--warmup", type=int, default=5)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(1)
    pool = torch.randint(0, 256, (512, 84, 84, 3), dtype=torch.uint8)

    def batch():
        return torch.randint(0, pool.shape[0], (BATCH,))

    # GA-GAIL: shared conv, two heads, one step on J_D + J_G.
    conv, head_d, head_g = trunk(), head(1), head(1)
    opt = GravesRmsProp(list(conv.parameters()) + list(head_d.parameters()) + list(head_g.parameters()))

    def ga_gail_step():
        opt.zero_grad()
        f = conv(to_input(pool, torch.cat([batch(), batch(), batch()])))
        x_d = head_d(f[: 2 * BATCH]).squeeze(1)
        x_g = head_g(torch.cat([f[:BATCH], f[2 * BATCH:]])).squeeze(1)
        loss = (F.softplus(x_d[:BATCH]).mean() + F.softplus(-x_d[BATCH:]).mean() +
                F.softplus(x_g[:BATCH]).mean() + F.softplus(-x_g[BATCH:]).mean())
        loss.backward()
        opt.step()

    print("ga_gail_discriminator", timed(args.warmup, args.steps, ga_gail_step), flush=True)

    conv1, head1 = trunk(), head(1)
    opt1 = GravesRmsProp(list(conv1.parameters()) + list(head1.parameters()))

    def gail_step():
        opt1.zero_grad()
        x = head1(conv1(to_input(pool, torch.cat([batch(), batch()])))).squeeze(1)
        loss = F.softplus(x[:BATCH]).mean() + F.softplus(-x[BATCH:]).mean()
        loss.backward()
        opt1.step()

    print("gail_discriminator", timed(args.warmup, args.steps, gail_step), flush=True)

    online = nn.Sequential(trunk(), head(ACTIONS))
    target = nn.Sequential(trunk(), head(ACTIONS))
    target.load_state_dict(online.state_dict())
    for p in target.parameters():
        p.requires_grad_(False)
    opt2 = GravesRmsProp(online.parameters())
    eta, sigma, gamma = 0.25, 0.04, 0.99
    beta, gap_weight = eta / (1 + sigma * eta), 1 / (1 + sigma * eta)

    def edpn_step():
        s, s2 = batch(), batch()
        a = torch.randint(0, ACTIONS, (BATCH,))
        r = torch.rand(BATCH)
        with torch.no_grad():
            both = target(to_input(pool, torch.cat([s, s2])))
            p_s, p_n = both[:BATCH], both[BATCH:]
            v_s = torch.logsumexp(p_s * beta, 1) / beta
            v_n = torch.logsumexp(p_n * beta, 1) / beta
            y = (p_s.gather(1, a.unsqueeze(1)).squeeze(1) - v_s) * gap_weight + r + v_n * gamma
        opt2.zero_grad()
        p = online(to_input(pool, s)).gather(1, a.unsqueeze(1)).squeeze(1)
        loss = (y - p).pow(2).mean()
        loss.backward()
        opt2.step()

    print("edpn", timed(args.warmup, args.steps, edpn_step), flush=True)


if __name__ == "__main__":
    main()

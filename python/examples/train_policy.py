#!/usr/bin/python3
"""A small PyTorch policy trained on a datnav.VectorEnv, then evaluated with
datnav.evaluate (docs/python.md walks through it).

The policy sees what the DAT code's detector branch sees, without images: the
detector's 22 rows (confidence and box), the target category and the pose
relative to the start. It is trained with advantage actor-critic on the
training protocol's reward (+5 for a successful Done, -0.01 a step, +0.01 for
a MoveAhead), 30-step episodes as in training, for --minutes of wall time.

usage: PYTHONPATH=build/python python3 python/examples/train_policy.py \
           --cache CACHE --episodes test.json.gz --out run [--minutes 3] [--envs 16]
"""
import argparse
import json
import os
import time

import numpy as np
import torch
import torch.nn as nn

import datnav


def features(obs):
    """[B, 22 * 5 + 22 + 4 + 1] floats from a (stacked) observation dict."""
    det = torch.as_tensor(obs["detections"]).reshape(-1, 22 * 5).clone()
    det[:, 1::5] /= 300.0  # boxes in pixels of a 300 px image -> about 0..1
    det[:, 2::5] /= 300.0
    det[:, 3::5] /= 300.0
    det[:, 4::5] /= 300.0
    target = torch.nn.functional.one_hot(torch.as_tensor(obs["target"]).reshape(-1), 22).float()
    pose = torch.as_tensor(obs["pose"]).reshape(-1, 4) / torch.tensor([5.0, 5.0, 360.0, 30.0])
    ok = torch.as_tensor(obs["last_action_success"]).reshape(-1, 1).float()
    return torch.cat([det, target, pose, ok], dim=1)


class Policy(nn.Module):
    def __init__(self, width=128):
        super().__init__()
        self.body = nn.Sequential(nn.Linear(22 * 5 + 22 + 4 + 1, width), nn.ReLU(),
                                  nn.Linear(width, width), nn.ReLU())
        self.logits = nn.Linear(width, 6)
        self.value = nn.Linear(width, 1)

    def forward(self, x):
        h = self.body(x)
        return self.logits(h), self.value(h).squeeze(-1)


class PolicyAgent:
    """The trained policy as a datnav agent: act(obs) -> action index."""
    name = "mlp-a2c"

    def __init__(self, policy):
        self.policy = policy

    def reset(self, episode):
        pass

    def act(self, obs):
        with torch.no_grad():
            logits, _ = self.policy(features(obs))
        return int(torch.argmax(logits, dim=1)[0])


def train(cache, minutes, envs, workers, seed):
    torch.manual_seed(seed)
    scenes = sorted(os.path.join(cache, d) for d in os.listdir(cache)
                    if os.path.exists(os.path.join(cache, d, "cache.json")))
    size = json.load(open(os.path.join(scenes[0], "cache.json")))["render_size"]
    specs = [scenes[i % len(scenes)] for i in range(envs)]
    venv = datnav.VectorEnv(specs, workers=workers, size=size, seed=seed, max_steps=30)
    policy = Policy()
    optimiser = torch.optim.Adam(policy.parameters(), lr=1e-3)
    obs, _ = venv.reset()
    rollout, gamma = 16, 0.99
    start, updates, steps, returns, successes, episodes = time.time(), 0, 0, 0.0, 0, 0
    while time.time() - start < minutes * 60:
        log_probs, values, rewards, dones, entropies = [], [], [], [], []
        for _ in range(rollout):
            logits, value = policy(features(obs))
            dist = torch.distributions.Categorical(logits=logits)
            action = dist.sample()
            obs, reward, terminated, truncated, info = venv.step(action.numpy())
            log_probs.append(dist.log_prob(action))
            entropies.append(dist.entropy())
            values.append(value)
            rewards.append(torch.as_tensor(reward))
            done = np.logical_or(terminated, truncated)
            dones.append(torch.as_tensor(done, dtype=torch.float32))
            successes += int(info["success"].sum())
            episodes += int(done.sum())
            steps += envs
        with torch.no_grad():
            _, next_value = policy(features(obs))
        ret, loss = next_value, 0.0
        for t in reversed(range(rollout)):
            ret = rewards[t] + gamma * ret * (1 - dones[t])
            advantage = ret - values[t]
            loss = loss - (log_probs[t] * advantage.detach()).mean() \
                + 0.5 * advantage.pow(2).mean() - 0.01 * entropies[t].mean()
        optimiser.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(policy.parameters(), 0.5)
        optimiser.step()
        updates += 1
        if updates % 50 == 0:
            print("update %d  %d steps  %.0f steps/s  training SR %.1f%% over %d episodes"
                  % (updates, steps, steps / (time.time() - start),
                     100.0 * successes / max(episodes, 1), episodes), flush=True)
            successes = episodes = 0
    venv.close()
    return policy, size, steps, time.time() - start


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--cache", required=True, help="state cache (datnav cache) of training rooms")
    p.add_argument("--episodes", required=True, help="episode file to evaluate on")
    p.add_argument("--eval-cache", default="", help="cache holding the episodes' rooms "
                   "(default: --cache)")
    p.add_argument("--out", required=True)
    p.add_argument("--minutes", type=float, default=3)
    p.add_argument("--envs", type=int, default=16)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--seed", type=int, default=1)
    args = p.parse_args()
    os.makedirs(args.out, exist_ok=True)
    policy, size, steps, seconds = train(args.cache, args.minutes, args.envs, args.workers,
                                         args.seed)
    torch.save(policy.state_dict(), os.path.join(args.out, "policy.pt"))
    print("trained %d steps in %.0f s" % (steps, seconds))
    for name, agent in [("policy", PolicyAgent(policy)), ("random", "random")]:
        out = os.path.join(args.out, name + ".jsonl")
        if os.path.exists(out):
            os.remove(out)
        datnav.evaluate(agent, args.eval_cache or args.cache, args.episodes, out, size=size,
                        seed=args.seed, workers=args.workers)
        m = datnav.metrics(out)["all"]
        print("%-7s SR %.1f%%  SPL %.1f%%  over %d episodes -> %s"
              % (name, 100 * m["SR"], 100 * m["SPL"], m["episodes"], out))


if __name__ == "__main__":
    main()

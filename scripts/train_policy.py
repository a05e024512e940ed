#!/usr/bin/python3
"""Trains a learned baseline for a usvs scene: a small policy imitating the scene's moment law.

    PYTHONPATH=build/python /usr/bin/python3 scripts/train_policy.py [--scene anatomy-single-plane]
        [--minutes 12] [--envs 64] [--threads 2] [--out out/policy/anatomy.pt] [--seed 0]

The policy sees what usvs.Env observes (the features s and the error s - s*, 12 numbers) and
outputs the probe twist. It is trained by DAgger (Ross et al. 2011): the first round rolls the
scene's law out (usvs.VecEnv.expert_actions()), each later round rolls the current policy out (with
a share --beta of the law's actions, halved every round) and labels every state it visits with the
law's twist, so that the policy learns to recover from its own mistakes. Each round refits the
network on the law's own rollouts and the newest --max-samples policy states (Huber loss on twists
scaled to the law's spread; for the gain policy, relative to the error's size). Architectures:
"gain" (default), twist = M(s, s*) e with M from a 12 -> 128 -> 128 -> 36 tanh network, linear in
the error like the moment laws; "mlp", twist = f(s, e), 12 -> 128 -> 128 -> 6. PyTorch from
Debian's python3-torch (`apt install python3-torch`).

Training organs are procedural organs with seeds from --organ-seed-base (10000) on, one VecEnv
per organ (the envs of a VecEnv share its world); the round kept is the one whose policy, alone,
converges most episodes on validation organs (from --organ-seed-base + 5000). The organs the
evaluator scores (scripts/evaluate_policy.py: seeds 0-19, like `usvs bench anatomy`) are never
seen in training or validation.
The file written holds the weights, the observation and action normalisation and how it was
trained; scripts/evaluate_policy.py reads it.
"""
import argparse
import json
import os
import sys
import time

try:
    import numpy as np
    import torch
    from torch import nn
except ImportError as e:  # a python3 other than Debian's, or python3-torch not installed
    if __name__ != "__main__":
        raise
    print(f"train_policy.py: {e}: run with /usr/bin/python3 after `apt install python3-torch python3-numpy`",
          file=sys.stderr)
    sys.exit(2)

OBSERVATION_SIZE, ACTION_SIZE = 12, 6


def network_input(obs, architecture):
    """numpy (n, 12) observations -> the network's input before normalisation: (s, e) for mlp,
    (s, s*) with s* = s - e for gain."""
    obs = np.asarray(obs, dtype=np.float64)
    return np.concatenate([obs[:, :6], obs[:, :6] - obs[:, 6:]], axis=1) if architecture == "gain" else obs


class Policy(nn.Module):
    """The twist from the observation (s, e), normalised by statistics of the law's own rollouts.

    architecture "gain" (default): twist = M(s, s*) e, a 6x6 gain the network computes from the
    features and the target's (s* = s - e): linear in the error like the moment laws (whose gain
    is -lambda L_hat^+), so the twist vanishes at the target and the policy can settle within the
    convergence tolerance. "mlp": twist = f(s, e), the plain network RL papers use; it learns the
    twist's size too, and its error near e = 0 keeps the probe moving.
    """

    def __init__(self, hidden=128, architecture="gain"):
        super().__init__()
        if architecture not in ("gain", "mlp"):
            raise ValueError(f"architecture = {architecture!r}: expected 'gain' or 'mlp'")
        self.architecture = architecture
        out = ACTION_SIZE * ACTION_SIZE if architecture == "gain" else ACTION_SIZE
        self.net = nn.Sequential(nn.Linear(OBSERVATION_SIZE, hidden), nn.Tanh(), nn.Linear(hidden, hidden), nn.Tanh(),
                                 nn.Linear(hidden, out))
        for name in ("obs_mean", "obs_std", "err_std", "act_std"):
            self.register_buffer(name, torch.ones(OBSERVATION_SIZE if name.startswith("obs") else ACTION_SIZE))
        self.obs_mean.zero_()
        self._numpy = None

    def inputs(self, obs):
        """The network's input: (s, e) for mlp, (s, s*) for gain, normalised."""
        if self.architecture == "gain":
            obs = torch.cat([obs[:, :6], obs[:, :6] - obs[:, 6:]], dim=1)
        return (obs - self.obs_mean) / self.obs_std

    def forward(self, obs):  # normalised twist
        out = self.net(self.inputs(obs))
        if self.architecture == "mlp":
            return out
        gain = out.reshape(-1, ACTION_SIZE, ACTION_SIZE)
        error = obs[:, 6:] / self.err_std  # the error in units of its spread under the law
        return torch.bmm(gain, error.unsqueeze(2)).squeeze(2)

    def refresh(self):
        """Caches the weights as numpy arrays for twist(): a torch call per step on a batch of 64
        costs ~2 ms, the same product in numpy ~0.05 ms."""
        layers = [m for m in self.net if isinstance(m, nn.Linear)]
        self._numpy = ([(m.weight.detach().double().numpy().T.copy(), m.bias.detach().double().numpy().copy())
                        for m in layers], self.obs_mean.double().numpy().copy(), self.obs_std.double().numpy().copy(),
                       self.err_std.double().numpy().copy(), self.act_std.double().numpy().copy())

    def twist(self, obs):
        """numpy (n, 12) -> numpy (n, 6) probe twists (m/s, rad/s)."""
        if self._numpy is None:
            self.refresh()
        layers, mean, std, err_std, act_std = self._numpy
        obs = np.asarray(obs, dtype=np.float64)
        x = (network_input(obs, self.architecture) - mean) / std
        for k, (w, b) in enumerate(layers):
            x = x @ w + b
            if k + 1 < len(layers):
                x = np.tanh(x)
        if self.architecture == "gain":
            x = np.einsum("nij,nj->ni", x.reshape(-1, ACTION_SIZE, ACTION_SIZE), obs[:, 6:] / err_std)
        return x * act_std


def save(policy, path, meta):
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    torch.save({"state_dict": policy.state_dict(), "hidden": policy.net[0].out_features,
                "architecture": policy.architecture, "meta": meta}, path)


def load(path):
    data = torch.load(path)
    policy = Policy(data["hidden"], data.get("architecture", "mlp"))
    policy.load_state_dict(data["state_dict"])
    policy.eval()
    policy.refresh()
    return policy, data["meta"]


def rollout(vec, policy, steps, rng, beta, keep_every, bound):
    """Steps `vec` for `steps` steps acting with the law (probability beta per step and env) or the
    policy; returns every keep_every-th step's observations with the law's twists there (clipped to
    the env's action bounds, what the env would apply), and episode counts."""
    obs, _ = vec.reset(seed=int(rng.integers(2**62)))
    xs, ys = [], []
    fresh = np.ones(vec.num_envs, dtype=bool)  # obs is an episode's (not an autoreset's ignored step)
    ended = converged = 0
    for k in range(steps):
        expert = np.clip(vec.expert_actions(), -bound, bound)
        if k % keep_every == 0:
            xs.append(obs[fresh])
            ys.append(expert[fresh])
        act = expert if policy is None else policy.twist(obs)
        if policy is not None and beta > 0:
            use_expert = rng.random(vec.num_envs) < beta
            act[use_expert] = expert[use_expert]
        obs, _, terminated, truncated, infos = vec.step(act)
        done = terminated | truncated
        ended += int(done.sum())
        converged += int((done & infos["converged"]).sum())
        # The step after an end is the autoreset: its action is ignored, its obs a new episode's.
        fresh = ~done
    return np.concatenate(xs), np.concatenate(ys), ended, converged


def validate(vecs, policy, steps, rng):
    """Episodes the policy alone brings to convergence on the validation VecEnvs in `steps` steps."""
    converged = 0
    for vec in vecs:
        obs, _ = vec.reset(seed=int(rng.integers(2**62)))
        for _ in range(steps):
            obs, _, terminated, truncated, infos = vec.step(policy.twist(obs))
            converged += int((terminated & infos["converged"]).sum())
    return converged


def fit(policy, xs, ys, epochs, rng, batch=1024, lr=1e-3):
    x = torch.as_tensor(xs, dtype=torch.float32)
    y = torch.as_tensor(ys, dtype=torch.float32) / policy.act_std
    opt = torch.optim.Adam(policy.parameters(), lr=lr)
    n = len(x)
    total, batches = 0.0, 0
    for _ in range(epochs):
        order = torch.as_tensor(rng.permutation(n))
        for k in range(0, n, batch):
            idx = order[k:k + batch]
            opt.zero_grad()
            residual = policy(x[idx]) - y[idx]
            if policy.architecture == "gain":
                # The gain itself is what must be right: a residual relative to the error's size, so
                # that the states near the target (small twists, where precision is decided) weigh as
                # much as the far ones.
                size = (x[idx, 6:] / policy.err_std).norm(dim=1, keepdim=True)
                residual = residual / (size + 0.05)
            # Huber: the law's twist is large and rare far from the target; squares would let those
            # few samples set the fit.
            loss = nn.functional.smooth_l1_loss(residual, torch.zeros_like(residual))
            loss.backward()
            opt.step()
            total, batches = total + float(loss), batches + 1
    policy.refresh()
    return total / max(batches, 1)


def main():
    import usvs

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", default="anatomy-single-plane")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="scene overrides")
    ap.add_argument("--minutes", type=float, default=12.0, help="wall-time budget (default 12)")
    ap.add_argument("--envs", type=int, default=64)
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--organs", type=int, default=16, help="training organs, one VecEnv each (default 16)")
    ap.add_argument("--organ-seed-base", type=int, default=10000,
                    help="training organs from this seed on, validation organs from it + 5000 (default 10000)")
    ap.add_argument("--validation-organs", type=int, default=2, help="organs the kept round is chosen on (default 2)")
    ap.add_argument("--steps", type=int, default=300, help="steps per VecEnv per round (default 300)")
    ap.add_argument("--epochs", type=int, default=2, help="passes over the data per round (default 2)")
    ap.add_argument("--keep-every", type=int, default=4, help="label every k-th step (default 4)")
    ap.add_argument("--max-samples", type=int, default=1000000,
                    help="policy-state samples kept besides the law's own, the newest (default 1000000)")
    ap.add_argument("--beta", type=float, default=0.5, help="law's share of actions after round 1 (decays x0.5)")
    ap.add_argument("--architecture", default="gain", choices=["gain", "mlp"],
                    help="gain: twist = M(s, s*) e (default); mlp: twist = f(s, e)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="out/policy/anatomy.pt")
    args = ap.parse_args()

    torch.manual_seed(args.seed)
    torch.set_num_threads(max(1, args.threads))
    rng = np.random.default_rng(args.seed)
    overrides = dict(kv.split("=", 1) for kv in args.set)
    started = time.time()
    vecs = []
    for k in range(args.organs):
        o = dict(overrides)
        o["object.organ.seed"] = str(args.organ_seed_base + k)
        vecs.append(usvs.VecEnv(args.scene, args.envs, overrides=o, threads=args.threads))
    print(f"train_policy: {args.organs} organs x {args.envs} envs of {args.scene}, budget {args.minutes:g} min",
          flush=True)

    validation = []
    for k in range(args.validation_organs):
        o = dict(overrides)
        o["object.organ.seed"] = str(args.organ_seed_base + 5000 + k)
        validation.append(usvs.VecEnv(args.scene, args.envs, overrides=o, threads=args.threads))
    best_score, best_round, best_state = -1, 0, None
    policy = Policy(architecture=args.architecture)
    bound = np.array([0.1] * 3 + [1.0] * 3)  # usvs.Env's default action bounds (m/s, rad/s)
    xs_all, ys_all = [], []
    beta, rnd = 1.0, 0
    history = []
    while True:
        rnd += 1
        t0 = time.time()
        ended = converged = 0
        gathered_x, gathered_y = [], []
        for vec in vecs:
            x, y, e, c = rollout(vec, None if rnd == 1 else policy, args.steps, rng, beta, args.keep_every, bound)
            gathered_x.append(x), gathered_y.append(y)
            ended, converged = ended + e, converged + c
        if rnd == 1:  # the law's own rollouts: always kept
            law_x, law_y = np.concatenate(gathered_x), np.concatenate(gathered_y)
            inputs = network_input(law_x, args.architecture)
            # normalisation from the law's own states and twists
            policy.obs_mean.copy_(torch.as_tensor(inputs.mean(0), dtype=torch.float32))
            policy.obs_std.copy_(torch.as_tensor(inputs.std(0) + 1e-9, dtype=torch.float32))
            policy.err_std.copy_(torch.as_tensor(law_x[:, 6:].std(0) + 1e-9, dtype=torch.float32))
            policy.act_std.copy_(torch.as_tensor(law_y.std(0) + 1e-12, dtype=torch.float32))
        else:  # DAgger aggregates: the policy's states, labelled by the law, the newest up to the cap
            xs_all.extend(gathered_x), ys_all.extend(gathered_y)
            if sum(len(x) for x in xs_all) > args.max_samples:
                px, py = np.concatenate(xs_all)[-args.max_samples:], np.concatenate(ys_all)[-args.max_samples:]
                xs_all, ys_all = [px], [py]
        xs = np.concatenate([law_x] + xs_all)
        ys = np.concatenate([law_y] + ys_all)
        loss = fit(policy, xs, ys, args.epochs, rng)
        # Model selection on validation organs (seeds apart from the training and the evaluation
        # ones): the policy alone, the round whose policy converges most is kept.
        score = validate(validation, policy, args.steps, np.random.default_rng(args.seed + 7))
        if score > best_score:
            best_score, best_round = score, rnd
            best_state = {k: v.clone() for k, v in policy.state_dict().items()}
        rate = converged / ended if ended else float("nan")
        history.append({"round": rnd, "samples": len(xs), "beta": beta, "episodes_ended": ended,
                        "converged_rate": rate, "loss": loss, "validation_converged": score,
                        "seconds": time.time() - t0})
        print(f"  round {rnd}: {'law' if rnd == 1 else 'policy (law %.0f %%)' % (100 * beta)} rollouts, "
              f"{ended} episodes ended, {100 * rate:.0f} % converged; {len(xs)} samples, loss {loss:.4f}; "
              f"validation: the policy alone converged {score} episodes; {time.time() - t0:.0f} s", flush=True)
        beta = args.beta if rnd == 1 else beta * 0.5
        elapsed = (time.time() - started) / 60
        longest = max(h["seconds"] for h in history) / 60
        if elapsed + longest > args.minutes:
            break
    policy.load_state_dict(best_state)
    policy.refresh()
    meta = {"scene": args.scene, "overrides": overrides, "architecture": args.architecture,
            "organ_seeds": [args.organ_seed_base, args.organ_seed_base + args.organs - 1],
            "validation_organ_seeds": [args.organ_seed_base + 5000, args.organ_seed_base + 5000 + args.validation_organs - 1],
            "kept_round": best_round, "envs": args.envs, "rounds": history, "minutes": (time.time() - started) / 60,
            "seed": args.seed, "observation": "usvs.Env's 12: features s then the error s - s*",
            "action": "probe twist, m/s and rad/s"}
    save(policy, args.out, meta)
    print(f"wrote {args.out} after {meta['minutes']:.1f} min ({rnd} rounds, {len(xs)} samples; kept round "
          f"{best_round}, whose policy converged {best_score} validation episodes)")
    print(json.dumps(history[-1]))


if __name__ == "__main__":
    main()

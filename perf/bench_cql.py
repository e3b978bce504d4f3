"""CQL updates/s: the fused learner (eager, compiled, bf16), a plain reference, the roofline.

    python perf/bench_cql.py [--threads 2] [--device cpu|cuda] [--out runs/perf/cql.json]
    LD_PRELOAD=/usr/lib/x86_64-linux-gnu/libtcmalloc_minimal.so.4 python perf/bench_cql.py

Setting (door/drawer): batch 256, state 39 + 4 one-hot = 43, action 4, 3x256 MLPs, 2 critics,
16 samples per logsumexp source (baselines.learners.cql.Config defaults); ``--hidden 256,256
--samples 4`` is the setting the cpu profile trains with (baselines/configs/doordrawer-cpu.toml).

(b) ``ReferenceCQL`` below is CQL as common single-file implementations write it (CORL
offline/cql.py, rlkit sac/cql.py): two critic nn.Modules called one by one, one forward per source
(data, uniform, pi(s), pi(s'), target, actor) on repeated observations, two backward passes, default
Adam, a Python loop for the target update. It computes the same losses as the learner
(tests/baselines/test_cql_learner.py checks it on shared weights and noise): like for like.

(c) The roofline: measured SGEMM GFLOP/s (torch matmul) and an analytic count of every matmul's
FLOPs in one update (forward 2mnk; backward 2mnk for dW where a weight learns, 2mnk for dX where the
input needs a gradient). Achieved = updates/s x FLOPs / SGEMM rate (elementwise work: free).

Variants are warmed up (compiled) first, then timed round-robin, so load from other processes hits
all alike; "x reference" is the median of per-round ratios.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import os
import platform
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import torch
from torch import nn

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from anywhere without install

from baselines.learners.cql import CQL, Config, tanh_gaussian_sample  # noqa: E402
from benchmark.provenance import hardware  # noqa: E402

LOG_HALF = math.log(0.5)


# ------------------------------------------------------------------------------------------------
# (b) the straightforward reference


def mlp(dims: list[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(dims[:-1], dims[1:], strict=True)):
        layers.append(nn.Linear(a, b))
        if i < len(dims) - 2:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class RefCritic(nn.Module):
    def __init__(self, obs_dim: int, act_dim: int, hidden: tuple[int, ...]):
        super().__init__()
        self.net = mlp([obs_dim + act_dim, *hidden, 1])

    def forward(self, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([obs, actions], dim=-1)).squeeze(-1)


class RefActor(nn.Module):
    def __init__(self, obs_dim: int, act_dim: int, hidden: tuple[int, ...], cfg: Config):
        super().__init__()
        self.net = mlp([obs_dim, *hidden, 2 * act_dim])
        self.cfg = cfg

    def forward(self, obs: torch.Tensor, eps: torch.Tensor | None = None):
        mean, log_std = self.net(obs).chunk(2, dim=-1)
        log_std = log_std.clamp(self.cfg.log_std_min, self.cfg.log_std_max)
        if eps is None:
            eps = torch.randn_like(mean)
        return tanh_gaussian_sample(mean, log_std, eps)


class ReferenceCQL:
    """CQL written the common way (default config: fixed entropy coefficient, no Lagrange)."""

    def __init__(self, obs_dim: int, act_dim: int, cfg: Config | None = None, device: str = "cpu"):
        cfg = cfg or Config()
        self.cfg, self.act_dim = cfg, act_dim
        h = cfg.hidden_dims
        self.actor = RefActor(obs_dim, act_dim, h, cfg).to(device)
        self.critic_1 = RefCritic(obs_dim, act_dim, h).to(device)
        self.critic_2 = RefCritic(obs_dim, act_dim, h).to(device)
        self.target_critic_1 = copy.deepcopy(self.critic_1).requires_grad_(False)
        self.target_critic_2 = copy.deepcopy(self.critic_2).requires_grad_(False)
        self.actor_optimizer = torch.optim.Adam(self.actor.parameters(), lr=cfg.actor_lr)
        self.critic_optimizer = torch.optim.Adam(
            list(self.critic_1.parameters()) + list(self.critic_2.parameters()), lr=cfg.critic_lr)

    @classmethod
    def from_learner(cls, learner: CQL) -> ReferenceCQL:
        """A reference with exactly the learner's current weights (critic e = ensemble member e)."""
        ref = cls(learner.obs_dim, learner.act_dim, learner.config, str(learner.device))
        with torch.no_grad():
            for src, dst in zip(learner.actor.layers, ref.actor.net[::2], strict=True):
                dst.weight.copy_(src.weight)
                dst.bias.copy_(src.bias)
            for ens, nets in ((learner.critic, (ref.critic_1, ref.critic_2)),
                              (learner.target_critic, (ref.target_critic_1, ref.target_critic_2))):
                for e, net in enumerate(nets):
                    for layer, w, b in zip(net.net[::2], ens.weights, ens.biases, strict=True):
                        layer.weight.copy_(w[e].T)
                        layer.bias.copy_(b[e, 0])
        return ref

    def losses(self, batch: dict[str, torch.Tensor], noise: dict[str, torch.Tensor] | None = None):
        """(actor loss, critic loss summed over critics, info); ``noise`` as CQL.sample_noise."""
        cfg, n = self.cfg, self.cfg.num_samples
        obs, actions = batch["observations"], batch["actions"]
        rewards, next_obs = batch["rewards"], batch["next_observations"]
        terminated = batch["terminated"]
        b = obs.shape[0]
        w = batch.get("weights", torch.ones_like(rewards))
        nz = noise or {}

        def eps(key, cols):  # the learner's noise layout, or fresh noise as usual code draws it
            return nz[key][:, cols].reshape(-1, self.act_dim) if nz else None

        # actor
        new_actions, log_pi = self.actor(obs, eps("obs_eps", 0))
        q_new = torch.min(self.critic_1(obs, new_actions), self.critic_2(obs, new_actions))
        actor_loss = (w * (cfg.entropy_coef * log_pi - q_new)).mean()

        # TD
        q1_pred, q2_pred = self.critic_1(obs, actions), self.critic_2(obs, actions)
        with torch.no_grad():
            next_actions, _ = self.actor(next_obs, eps("next_obs_eps", 0))
            target_q = torch.min(self.target_critic_1(next_obs, next_actions),
                                 self.target_critic_2(next_obs, next_actions))
            target_q = rewards + (1.0 - terminated) * cfg.discount * target_q
        td1 = (w * (q1_pred - target_q) ** 2).mean()
        td2 = (w * (q2_pred - target_q) ** 2).mean()

        # conservative term: one forward per source and critic, on repeated observations
        obs_rep = obs.unsqueeze(1).repeat(1, n, 1).view(b * n, -1)
        next_obs_rep = next_obs.unsqueeze(1).repeat(1, n, 1).view(b * n, -1)
        if nz:
            random_actions = nz["uniform"].reshape(b * n, -1)
        else:
            random_actions = torch.empty(b * n, self.act_dim, device=obs.device).uniform_(-1, 1)
        with torch.no_grad():
            curr_actions, curr_log_pi = self.actor(obs_rep, eps("obs_eps", slice(1, None)))
            next_curr_actions, next_log_pi = self.actor(next_obs_rep,
                                                        eps("next_obs_eps", slice(1, None)))
        random_density = self.act_dim * LOG_HALF
        cat_qs = []
        for critic in (self.critic_1, self.critic_2):
            q_rand = critic(obs_rep, random_actions).view(b, n)
            q_curr = critic(obs_rep, curr_actions).view(b, n)
            q_next = critic(obs_rep, next_curr_actions).view(b, n)
            cat_qs.append(torch.cat([q_rand - random_density, q_curr - curr_log_pi.view(b, n),
                                     q_next - next_log_pi.view(b, n)], dim=1))
        t = cfg.temperature
        gap1 = (w * (t * torch.logsumexp(cat_qs[0] / t, dim=1) - q1_pred)).mean()
        gap2 = (w * (t * torch.logsumexp(cat_qs[1] / t, dim=1) - q2_pred)).mean()
        critic_loss = td1 + td2 + cfg.cql_alpha * (gap1 + gap2)
        info = {"critic/td_loss": (td1 + td2) / 2, "critic/cql_gap": (gap1 + gap2) / 2,
                "actor/loss": actor_loss}
        return actor_loss, critic_loss, info

    def update(self, batch: dict[str, torch.Tensor]) -> dict[str, float]:
        actor_loss, critic_loss, info = self.losses(batch)
        self.actor_optimizer.zero_grad()
        actor_loss.backward()
        self.actor_optimizer.step()
        self.critic_optimizer.zero_grad()
        critic_loss.backward()
        self.critic_optimizer.step()
        with torch.no_grad():
            for net, tgt in ((self.critic_1, self.target_critic_1),
                             (self.critic_2, self.target_critic_2)):
                for p, tp in zip(net.parameters(), tgt.parameters(), strict=True):
                    tp.data.copy_(self.cfg.tau * p.data + (1 - self.cfg.tau) * tp.data)
        return {k: v.item() for k, v in info.items()}


# ------------------------------------------------------------------------------------------------
# (c) FLOPs and the machine


def mlp_flops(rows: int, dims: list[int], dw: bool, dx_first: bool, dx: bool = True) -> int:
    """Forward + backward matmul FLOPs of an MLP on ``rows`` rows."""
    total = 0
    for i, (k, n) in enumerate(zip(dims[:-1], dims[1:], strict=True)):
        f = 2 * rows * k * n
        total += f + (f if dw else 0) + (f if dx and (i > 0 or dx_first) else 0)
    return total


def cql_flops(b: int, ds: int, da: int, hidden: tuple[int, ...], n: int, e: int,
              fused: bool) -> int:
    """Matmul FLOPs of one CQL update; ``fused``: the learner (split first layer, no wasted dW)."""
    cdims, adims = [ds + da, *hidden, 1], [ds, *hidden, 2 * da]
    k = 1 + 3 * n  # data action + uniform, pi(s), pi(s') samples
    actor = mlp_flops(b, adims, dw=True, dx_first=False)  # actor loss
    if fused:
        actor += mlp_flops(b, adims, dw=False, dx_first=False, dx=False)  # pi(s') once
        h0 = hidden[0]
        main = 2 * b * ds * h0 * 2 + 2 * b * k * da * h0 * 2  # W_s s per state, W_a a per action
        main += mlp_flops(b * k, [h0, *hidden[1:], 1], dw=True, dx_first=True)
        # actor-loss pass, critics as constants: forward, and dX down to the action input
        pol = 2 * b * ds * h0 + 2 * b * da * h0 * 2 + mlp_flops(b, [h0, *hidden[1:], 1], dw=False,
                                                                  dx_first=True)
        target = mlp_flops(b, cdims, dw=False, dx_first=False, dx=False)
        return actor + e * (main + pol + target)
    # reference: pi(s') for the backup, pi on B*N repeated s and s' (forward only)
    actor += mlp_flops(b + 2 * b * n, adims, dw=False, dx_first=False, dx=False)
    main = mlp_flops(b * k, cdims, dw=True, dx_first=False)
    pol = mlp_flops(b, cdims, dw=True, dx_first=True)  # critic dW from the actor loss: wasted
    target = mlp_flops(b, cdims, dw=False, dx_first=False, dx=False)
    return actor + e * (main + pol + target)


def gemm_gflops(device: str, dtype: torch.dtype, shape: tuple[int, int, int],
                seconds: float = 1.0) -> float:
    m, k, n = shape
    a = torch.randn(m, k, device=device, dtype=dtype)
    b = torch.randn(k, n, device=device, dtype=dtype)
    best = 0.0
    for _ in range(3):
        (a @ b).sum()
    deadline = time.perf_counter() + seconds
    while time.perf_counter() < deadline:
        sync(device)
        t = time.perf_counter()
        for _ in range(5):
            c = a @ b
        sync(device)
        best = max(best, 5 * 2 * m * k * n / (time.perf_counter() - t) / 1e9)
    del c
    return best


def sync(device: str) -> None:
    if device.startswith("cuda"):
        torch.cuda.synchronize()


def machine(device: str) -> dict[str, object]:
    cpu = platform.processor() or "unknown"
    flags = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
            if line.startswith("flags"):
                flags = line
                break
    except OSError:
        pass
    info = {
        "cpu": cpu, "cpu_count": os.cpu_count(), "threads": torch.get_num_threads(),
        "avx512_bf16": "avx512_bf16" in flags, "amx_bf16": "amx_bf16" in flags,
        "cpu_id": hardware()["cpu_id"],
        "torch": torch.__version__, "device": device,
        "python": platform.python_version(), "ld_preload": os.environ.get("LD_PRELOAD", ""),
        "load_avg": os.getloadavg() if hasattr(os, "getloadavg") else None,
    }
    if device.startswith("cuda"):
        info["gpu"] = torch.cuda.get_device_name(device)
    return info


# ------------------------------------------------------------------------------------------------
# timing


def make_batch(b: int, ds: int, da: int, device: str, seed: int = 0) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    batch = {
        "observations": torch.randn(b, ds, generator=g),
        "actions": torch.rand(b, da, generator=g) * 2 - 1,
        "rewards": (torch.rand(b, generator=g) < 0.1).float(),
        "next_observations": torch.randn(b, ds, generator=g),
        "terminated": torch.zeros(b),
    }
    return {k: v.to(device) for k, v in batch.items()}


def build(name: str, cfg: Config, ds: int, da: int, device: str):
    if name == "reference":
        torch.manual_seed(0)
        return ReferenceCQL(ds, da, cfg, device).update
    dtype = "bfloat16" if name.endswith("bf16") else "float32"
    vcfg = replace(cfg, compile=name.startswith("compiled"), critic_matmul_dtype=dtype)
    return CQL(ds, da, vcfg, seed=0, device=device).update


MATMUL_OPS = ("aten::bmm", "aten::baddbmm", "aten::addmm", "aten::mm", "aten::matmul",
              "aten::linear", "aten::addbmm")


def op_breakdown(update, batch, n: int = 10) -> dict[str, float]:
    """Share of an update's self CPU time per op kind (torch.profiler over `n` updates).

    ``matmul``: the GEMM ops (`MATMUL_OPS`); ``optimizer``: Adam; ``elementwise``: the rest of
    the aten ops (activations, their backward, casts, copies, reductions); ``top``: the five
    largest ops by self time.
    """
    from torch.profiler import ProfilerActivity, profile

    with profile(activities=[ProfilerActivity.CPU]) as prof:
        for _ in range(n):
            update(batch)
    events = [e for e in prof.key_averages() if e.key.startswith("aten::")]
    total = sum(e.self_cpu_time_total for e in events) or 1.0
    matmul = sum(e.self_cpu_time_total for e in events if e.key in MATMUL_OPS)
    adam = sum(e.self_cpu_time_total for e in events if "adam" in e.key.lower())
    top = sorted(events, key=lambda e: -e.self_cpu_time_total)[:5]
    return {"matmul": matmul / total, "optimizer": adam / total,
            "elementwise": (total - matmul - adam) / total,
            "top": {e.key: e.self_cpu_time_total / total for e in top}}


def timed(update, batch, device: str, seconds: float) -> tuple[float, float]:
    """(updates per wall second, CPU seconds per update) over at least ``seconds``."""
    n, t, c = 0, time.perf_counter(), time.process_time()
    while True:
        update(batch)
        n += 1
        sync(device)
        dt = time.perf_counter() - t
        if dt >= seconds and n >= 3:
            return n / dt, (time.process_time() - c) / n


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--device", default="cpu")
    p.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's)")
    p.add_argument("--batch", type=int, default=256)
    p.add_argument("--obs-dim", type=int, default=43)
    p.add_argument("--act-dim", type=int, default=4)
    p.add_argument("--samples", type=int, default=Config().num_samples)
    p.add_argument("--hidden", default=",".join(map(str, Config().hidden_dims)),
                   help="hidden sizes, comma-separated (cpu profile: 256,256)")
    p.add_argument("--repeats", type=int, default=3, help="rounds over all variants")
    p.add_argument("--seconds", type=float, default=5.0, help="per variant and round")
    p.add_argument("--variants",
                   default="reference,eager,compiled,eager-bf16,compiled-bf16")
    p.add_argument("--gemm-size", type=int, default=4096, help="the square SGEMM of the roofline")
    p.add_argument("--gemm-seconds", type=float, default=1.0, help="per GEMM shape timed")
    p.add_argument("--out", default="runs/perf/cql.json")
    args = p.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    dev = args.device
    cfg = replace(Config(), num_samples=args.samples,
                  hidden_dims=tuple(int(h) for h in args.hidden.split(",")))
    b, ds, da = args.batch, args.obs_dim, args.act_dim
    batch = make_batch(b, ds, da, dev)
    info = machine(dev)

    h, rows = cfg.hidden_dims[0], b * (1 + 3 * cfg.num_samples)
    n_sq, gs = args.gemm_size, args.gemm_seconds
    gemm = {
        f"fp32_{n_sq}": gemm_gflops(dev, torch.float32, (n_sq, n_sq, n_sq), gs),
        "fp32_cql_shape": gemm_gflops(dev, torch.float32, (rows, h, h), gs),
        "bf16_cql_shape": gemm_gflops(dev, torch.bfloat16, (rows, h, h), gs),
    }
    sgemm = max(gemm[f"fp32_{n_sq}"], gemm["fp32_cql_shape"])
    n, e = cfg.num_samples, cfg.num_critics
    flops = {"reference": cql_flops(b, ds, da, cfg.hidden_dims, n, e, fused=False),
             "fused": cql_flops(b, ds, da, cfg.hidden_dims, n, e, fused=True)}

    # Build and warm up every variant (compilation happens here), then time them round-robin so
    # that load from other processes hits all variants alike.
    names = args.variants.split(",")
    updates, warmup = {}, {}
    for name in names:
        t = time.perf_counter()
        updates[name] = build(name, cfg, ds, da, dev)
        for _ in range(3):
            updates[name](batch)
        sync(dev)
        warmup[name] = time.perf_counter() - t
        print(f"{name}: built and warmed up in {warmup[name]:.1f} s", flush=True)
    rates: dict[str, list[float]] = {k: [] for k in names}
    cpu: dict[str, list[float]] = {k: [] for k in names}
    for r in range(args.repeats):
        for name in names:
            rate, cpu_s = timed(updates[name], batch, dev, args.seconds)
            rates[name].append(rate)
            cpu[name].append(cpu_s)
        print(f"round {r + 1}: " + ", ".join(f"{k} {v[-1]:.2f}" for k, v in rates.items()),
              flush=True)

    results = {}
    for name in names:
        f = flops["reference" if name == "reference" else "fused"]
        med = statistics.median(rates[name])
        res = {"updates_per_s": med, "min": min(rates[name]), "max": max(rates[name]),
               "rounds": rates[name], "cpu_s_per_update": statistics.median(cpu[name]),
               "warmup_s": warmup[name], "gflop_per_update": f / 1e9,
               "achieved_gflops": med * f / 1e9, "roofline_fraction": med * f / 1e9 / sgemm}
        if "reference" in rates:  # per-round ratios cancel load that changes between rounds
            ratios = [x / y for x, y in zip(rates[name], rates["reference"], strict=True)]
            res["speedup_vs_reference"] = statistics.median(ratios)
        if dev == "cpu":
            res["time_share"] = op_breakdown(updates[name], batch)
        results[name] = res

    out = {"machine": info,
           "setting": {"batch": b, "obs_dim": ds, "act_dim": da, "hidden": list(cfg.hidden_dims),
                       "critics": e, "samples_per_source": n},
           "gemm_gflops": gemm, "flops_per_update": flops,
           "roofline_updates_per_s_fp32": sgemm * 1e9 / flops["fused"], "results": results}
    out["machine"]["load_avg_end"] = os.getloadavg()
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2))
    _print_table(out)
    print(f"wrote {path}")


def _print_table(out: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    m, g, fl = out["machine"], out["gemm_gflops"], out["flops_per_update"]
    alloc = "tcmalloc" if "tcmalloc" in m["ld_preload"] else "glibc malloc"
    console = Console(width=120)
    console.print(f"[bold]CQL update[/bold]  cpu {m['cpu']} ({m.get('cpu_id', '?')}) "
                  f"x{m['cpu_count']} (avx512_bf16 {m['avx512_bf16']}, amx {m['amx_bf16']}), "
                  f"{m['threads']} threads, torch {m['torch']}, "
                  f"device {m.get('gpu', m['device'])}, {alloc}, "
                  f"load {m['load_avg'][0]:.1f} -> {m['load_avg_end'][0]:.1f}")
    square = next(k for k in g if k.startswith("fp32_") and k != "fp32_cql_shape")
    console.print(f"GEMM GFLOP/s: fp32 {square[5:]}^3 {g[square]:.0f}, fp32 CQL shape "
                  f"{g['fp32_cql_shape']:.0f}, bf16 CQL shape {g['bf16_cql_shape']:.0f}. "
                  f"GFLOP/update: reference {fl['reference'] / 1e9:.1f}, fused "
                  f"{fl['fused'] / 1e9:.1f}. fp32 roofline "
                  f"{out['roofline_updates_per_s_fp32']:.1f} updates/s")
    t = Table()
    for col in ("variant", "updates/s", "min..max", "x reference", "CPU s/update", "GFLOP/s",
                "of fp32 SGEMM", "matmul time", "warm-up s"):
        t.add_column(col, justify="right")
    for name, r in out["results"].items():
        sp = r.get("speedup_vs_reference")
        t.add_row(name, f"{r['updates_per_s']:.2f}", f"{r['min']:.2f}..{r['max']:.2f}",
                  f"{sp:.2f}" if sp else "-", f"{r['cpu_s_per_update']:.3f}",
                  f"{r['achieved_gflops']:.0f}", f"{100 * r['roofline_fraction']:.0f}%",
                  f"{100 * r['time_share']['matmul']:.0f}%" if "time_share" in r else "-",
                  f"{r['warmup_s']:.1f}")
    console.print(t)


if __name__ == "__main__":
    main()

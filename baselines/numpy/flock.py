#!/usr/bin/env python3
"""A vectorised NumPy implementation of La & Sheng's flocking control, written from the paper's
equations: the regular law (8)-(20) and the adaptive law (22)-(32), for one target, in the
paper's model where every sensor knows its neighbours' current positions and velocities
(flocknet's `sensing = "ideal"`).

It is the reference the Rust sensors are checked against (`launch/tests/numpy_baseline.rs`)
and the baseline the speed study times. It reads the same scenario file as `flock sim` and
refuses whatever it does not model (several targets, targets that appear or disappear,
faults, beacon sensing). Each reading of the paper it makes is listed in docs/model.md,
"The NumPy baseline".

    flock.py SCENARIO [--steps N] [--out FILE]   # final states and the control at t = 0
    flock.py SCENARIO --time [--steps N]         # agent-steps per second, on stdout

Every pairwise quantity is an n x n array: O(n^2) per step, as a vectorised implementation of
the equations is written; the Rust runtimes use spatial grids instead.
"""

import argparse
import csv
import math
import sys
import time
import tomllib
from pathlib import Path

import numpy as np


class Refused(Exception):
    """A scenario field this baseline does not model."""


def sigma_norm_of_length(s, eps):
    """(8): the sigma-norm of a vector of Euclidean length s."""
    return (np.sqrt(1.0 + eps * s * s) - 1.0) / eps


def sigma_inverse(s, eps):
    """The length whose sigma-norm is s, used by (23)-(24)."""
    e = eps * s + 1.0
    return np.sqrt(np.maximum((e * e - 1.0) / eps, 0.0))


def bump(z, h):
    """(11): 1 on [0, h), a half cosine down to 0 on [h, 1], 0 beyond."""
    with np.errstate(invalid="ignore"):
        falling = 0.5 * (1.0 + np.cos(np.pi * (z - h) / (1.0 - h)))
    return np.where((z >= 0.0) & (z < h), 1.0, np.where((z >= h) & (z <= 1.0), falling, 0.0))


def sigma1(z):
    return z / np.sqrt(1.0 + z * z)


class Shape:
    """Parameters of section 2.2 and the derived sigma-norm values."""

    def __init__(self, flocking):
        self.d = flocking["d"]
        self.k = flocking["k"]
        self.eps = flocking.get("epsilon", 0.1)
        self.a = flocking.get("a", 5.0)
        self.b = flocking.get("b", 5.0)
        self.h_alpha = flocking.get("h_alpha", 0.2)
        self.h_beta = flocking.get("h_beta", 0.9)
        self.r_prime = flocking["r_prime"]
        self.c = abs(self.a - self.b) / math.sqrt(4.0 * self.a * self.b)
        self.r = self.k * self.d
        self.d_alpha = sigma_norm_of_length(self.d, self.eps)
        self.r_alpha = sigma_norm_of_length(self.r, self.eps)
        self.d_beta = sigma_norm_of_length(self.r_prime, self.eps)

    def phi(self, z):
        """(10): the uneven sigmoid."""
        return 0.5 * ((self.a + self.b) * sigma1(z + self.c) + (self.a - self.b))

    def phi_beta(self, z):
        """(15)."""
        return bump(z / self.d_beta, self.h_beta) * (sigma1(z - self.d_beta) - 1.0)


def gain_pair(c1, c2=None):
    return (c1, 2.0 * math.sqrt(c1) if c2 is None else c2)


class Target:
    def __init__(self, spec, dt, velocity_mode):
        self.path = spec["path"]
        self.dt = dt
        self.mode = velocity_mode
        if self.path["kind"] not in ("line", "sine"):
            raise Refused(f"targets[0].path.kind = {self.path['kind']!r}: only line and sine")

    def position(self, t):
        p = self.path
        q = np.array(p["start"], float) + np.array(p["velocity"], float) * t
        if p["kind"] == "sine":
            q = q + np.array(p["amplitude"], float) * math.sin(p["frequency"] * t + p.get("phase", 0.0))
        return q

    def velocity(self, t):
        if self.mode == "finite-difference":
            return (self.position(t) - self.position(t - self.dt)) / self.dt
        p = self.path
        v = np.array(p["velocity"], float)
        if p["kind"] == "sine":
            f = p["frequency"]
            v = v + np.array(p["amplitude"], float) * (f * math.cos(f * t + p.get("phase", 0.0)))
        return v


class Flock:
    """The whole network: states, what each sensor last heard, and one step of every law."""

    def __init__(self, scenario, q, p):
        refuse_unmodelled(scenario)
        self.dt = scenario.get("dt", 0.002)
        self.integrator = scenario.get("integrator", "semi-implicit-euler")
        self.adaptive = scenario.get("controller", "adaptive") == "adaptive"
        self.navigation = scenario.get("navigation", "linear")
        self.timeout = scenario.get("beacon_timeout_rounds", 3)
        radio = scenario.get("radio", {})
        self.linger = radio.get("port_linger_rounds", 250)
        self.shape = s = Shape(scenario["flocking"])
        self.radio_range = radio.get("range", 1.25 * s.r)
        options = scenario.get("adaptive", {})
        self.c_a = options.get("c_a", 1.0)
        self.consensus = options.get("consensus", True)
        self.literal_bump = options.get("gradient_bump", "shrunk") == "literal"
        g = scenario["gains"]
        self.alpha = gain_pair(g["c1_alpha"], g.get("c2_alpha"))
        self.beta = gain_pair(g["c1_beta"], g.get("c2_beta"))
        self.target_gains = gain_pair(g["c1_mt"], g.get("c2_mt"))
        self.alpha_weak = gain_pair(g["c1_alpha_weak"]) if "c1_alpha_weak" in g else self.alpha
        self.target_weak = gain_pair(g["c1_mt_weak"]) if "c1_mt_weak" in g else self.target_gains
        self.weak_neighbours = g.get("weak_neighbours", 3)
        self.obstacles = [obstacle(o) for o in scenario.get("obstacles", [])]
        self.target = Target(scenario["targets"][0], self.dt, scenario.get("target_velocity", "analytic"))
        n = len(q)
        self.q, self.p, self.tick = q, p, 0
        nominal = np.array([s.d_alpha, s.r_alpha, s.r])
        # (d_i^alpha, r_i^alpha, r_i) per sensor: every sensor starts with the nominal values.
        self.spacing = np.tile(nominal, (n, 1))
        self.nominal = nominal
        # Listening (docs/protocol.md): i listens to j from the tick j enters its radio range
        # until j has been out of it for more than `linger` ticks, and hears j's beacon of
        # tick k - 1 in tick k if j is in range and i listened before j sent it.
        self.listening = np.zeros((n, n), bool)
        self.opened = np.zeros((n, n), np.int64)
        self.last_in_range = np.zeros((n, n), np.int64)
        self.held = np.tile(nominal, (n, n, 1))
        self.heard_in = np.full((n, n), -(10**9), np.int64)
        # The consensus values every sensor's beacon of the tick before carried.
        self.last_beacons = self.spacing.copy()

    def control(self):
        """u_i of every sensor for the current tick, (20) or (32); updates the adaptive state."""
        s, q, p, k = self.shape, self.q, self.p, self.tick
        n = len(q)
        z = q[None, :, :] - q[:, None, :]  # z[i, j] = q_j - q_i
        dist2 = z[..., 0] * z[..., 0] + z[..., 1] * z[..., 1]
        radio = (dist2 <= self.radio_range * self.radio_range) & ~np.eye(n, dtype=bool)
        self.listen(radio, k)

        beta_force, repulsion = self.beta_term(q, p)
        if self.adaptive:
            d_alpha = s.d_alpha / (self.c_a * (np.abs(repulsion) + 1.0))
            r = s.k * sigma_inverse(d_alpha, s.eps)
            own = np.stack([d_alpha, sigma_norm_of_length(r, s.eps), r], axis=1)
            own[repulsion == 0.0] = self.nominal  # (22): only a sensor that feels an obstacle shrinks
            if self.consensus:
                # (25) over N_i (within the range of the round before) and i itself; a
                # neighbour's values are those of its last beacon heard, nominal before one.
                fresh = (k - self.heard_in) <= self.timeout
                values = np.where(fresh[..., None], self.held, self.nominal)
                within = radio & (dist2 <= (self.spacing[:, 2] ** 2)[:, None])
                total = own + np.sum(np.where(within[..., None], values, 0.0), axis=1)
                self.spacing = total / (1.0 + within.sum(axis=1))[:, None]
            else:
                self.spacing = own
        d_i, r_alpha_i, r_i = self.spacing[:, 0], self.spacing[:, 1], self.spacing[:, 2]
        gradient_range = np.full(n, s.r_alpha) if self.literal_bump or not self.adaptive else r_alpha_i

        # (20) / (29)-(31): alpha terms over the neighbours within the active range r_i.
        active = radio & (dist2 <= (r_i * r_i)[:, None])
        weak = (active.sum(axis=1) < self.weak_neighbours) & self.adaptive  # (27)-(28)
        c1a = np.where(weak, self.alpha_weak[0], self.alpha[0])[:, None]
        c2a = np.where(weak, self.alpha_weak[1], self.alpha[1])[:, None]
        length = np.sqrt(dist2)
        z_sigma = sigma_norm_of_length(length, s.eps)
        a_ij = bump(z_sigma / r_alpha_i[:, None], s.h_alpha)  # (31) adjacency
        phi_alpha = bump(z_sigma / gradient_range[:, None], s.h_alpha) * s.phi(z_sigma - d_i[:, None])  # (9)
        n_ij = z / np.sqrt(1.0 + s.eps * dist2)[..., None]  # (12)
        gradient = np.sum(np.where(active[..., None], n_ij * phi_alpha[..., None], 0.0), axis=1)
        dp = p[None, :, :] - p[:, None, :]
        agreement = np.sum(np.where(active[..., None], dp * a_ij[..., None], 0.0), axis=1)
        alpha = gradient * c1a + agreement * c2a

        t = k * self.dt
        q_t, p_t = self.target.position(t), self.target.velocity(t)
        c1t = np.where(weak, self.target_weak[0], self.target_gains[0])[:, None]
        c2t = np.where(weak, self.target_weak[1], self.target_gains[1])[:, None]
        offset = q - q_t
        if self.navigation == "sigma1":
            offset = offset / np.sqrt(1.0 + np.sum(offset * offset, axis=1))[:, None]
        navigation = -(offset * c1t) - (p - p_t) * c2t
        self.last_beacons = self.spacing.copy()
        return alpha + beta_force + navigation

    def beta_term(self, q, p):
        """(13)-(17): repulsion from each obstacle's beta-agent within r', and its sum of phi_beta."""
        s = self.shape
        force = np.zeros_like(q)
        damping = np.zeros_like(q)
        repulsion = np.zeros(len(q))
        for kind, a, b in self.obstacles:
            if kind == "circle":
                offset = q - a
                dist = np.sqrt(np.sum(offset * offset, axis=1))
                clearance = dist - b
                with np.errstate(invalid="ignore", divide="ignore"):
                    mu = b / dist
                    unit = offset / dist[:, None]
                tangential = p - unit * np.sum(unit * p, axis=1)[:, None]
                beta_q, beta_p = a + offset * mu[:, None], tangential * mu[:, None]
                defined = dist > 0.0
            else:
                depth = (q - a) @ b
                clearance = depth
                beta_q, beta_p = q - b[None, :] * depth[:, None], p - b[None, :] * (p @ b)[:, None]
                defined = np.ones(len(q), bool)
            z = beta_q - q
            z2 = np.sum(z * z, axis=1)
            length = np.sqrt(z2)
            near = defined & (clearance <= s.r_prime) & (length <= s.r_prime)
            z_sigma = sigma_norm_of_length(length, s.eps)
            phi = np.where(near, s.phi_beta(z_sigma), 0.0)
            repulsion += phi
            force += np.where(near[:, None], z / np.sqrt(1.0 + s.eps * z2)[:, None] * phi[:, None], 0.0)
            b_ik = np.where(near, bump(z_sigma / s.d_beta, s.h_beta), 0.0)
            damping += np.where(near[:, None], (beta_p - p) * b_ik[:, None], 0.0)
        return force * self.beta[0] + damping * self.beta[1], repulsion

    def listen(self, radio, k):
        """Brings what every sensor listens to and has heard to tick k (beacons of tick k - 1)."""
        new = radio & ~self.listening
        self.opened[new] = k
        self.listening |= radio
        self.last_in_range[radio] = k
        self.listening &= (k - self.last_in_range) <= self.linger
        if k > 0:
            heard = radio & self.listening & (self.opened < k - 1)
            self.held[heard] = np.broadcast_to(self.last_beacons[None, :, :], self.held.shape)[heard]
            self.heard_in[heard] = k

    def step(self):
        """One tick: every control, then the double integrator (4)."""
        u = self.control()
        if self.integrator == "explicit-euler":
            self.q = self.q + self.p * self.dt
            self.p = self.p + u * self.dt
        else:
            self.p = self.p + u * self.dt
            self.q = self.q + self.p * self.dt
        self.tick += 1
        return u


def obstacle(spec):
    if spec["kind"] == "circle":
        return ("circle", np.array(spec["centre"], float), float(spec["radius"]))
    normal = np.array(spec["normal"], float)
    return ("wall", np.array(spec["point"], float), normal / math.sqrt(normal @ normal))


def refuse_unmodelled(scenario):
    if scenario.get("sensing", "beacon") != "ideal":
        raise Refused("sensing must be \"ideal\": the paper's model, the only one this baseline has")
    targets = scenario.get("targets", [])
    if len(targets) != 1:
        raise Refused(f"targets: {len(targets)} given, exactly one modelled")
    if targets[0].get("appear", 0.0) != 0.0 or "disappear" in targets[0]:
        raise Refused("targets[0]: appear and disappear are not modelled")
    if scenario.get("faults"):
        raise Refused("faults are not modelled")
    if scenario.get("across_groups", "full") != "full":
        raise Refused("across_groups: only one group is modelled")


def initial_states(scenario, scenario_path):
    sensors = scenario["sensors"]
    n = sensors["count"]
    if "initial_state" in sensors:
        path = Path(scenario_path).parent / sensors["initial_state"]
        rows = {int(r["id"]): r for r in csv.DictReader(path.open())}
        q = np.array([[float(rows[i]["qx"]), float(rows[i]["qy"])] for i in range(n)])
        p = np.array([[float(rows[i]["px"]), float(rows[i]["py"])] for i in range(n)])
        return q, p, True
    # Only for timing: the Rust runtimes draw with another generator.
    box = sensors["random_box"]
    rng = np.random.default_rng(scenario.get("seed", 0))
    q = rng.uniform(box["min"], box["max"], size=(n, 2))
    speed = rng.uniform(0.0, sensors.get("max_initial_speed", 0.0), size=n)
    angle = rng.uniform(0.0, 2 * math.pi, size=n)
    return q, np.stack([np.cos(angle), np.sin(angle)], axis=1) * speed[:, None], False


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenario")
    ap.add_argument("--steps", type=int, help="ticks to run (default: the scenario's duration)")
    ap.add_argument("--out", help="CSV of the final states and the control at t = 0")
    ap.add_argument("--time", action="store_true", help="print agent-steps per second and nothing else")
    args = ap.parse_args()
    try:
        scenario = tomllib.loads(Path(args.scenario).read_text())
        q, p, exact = initial_states(scenario, args.scenario)
        flock = Flock(scenario, q, p)
    except KeyError as e:
        print(f"flock.py: {args.scenario}: missing field {e}", file=sys.stderr)
        sys.exit(2)
    except (OSError, tomllib.TOMLDecodeError, Refused) as e:
        print(f"flock.py: {args.scenario}: {e}", file=sys.stderr)
        sys.exit(2)
    steps = args.steps if args.steps is not None else round(scenario["duration"] / flock.dt)
    start = time.perf_counter()
    u0 = flock.step() if steps > 0 else flock.control()
    for _ in range(steps - 1):
        flock.step()
    elapsed = time.perf_counter() - start
    if args.time:
        print(f"{steps * len(q) / elapsed:.6g}")
        return
    if not exact:
        print("flock.py: random initial states are drawn by NumPy, not as flock sim draws them", file=sys.stderr)
    out = open(args.out, "w", newline="") if args.out else sys.stdout
    w = csv.writer(out)
    w.writerow(["id", "qx", "qy", "px", "py", "ux0", "uy0"])
    for i in range(len(q)):
        w.writerow([i, *map(float.__repr__, flock.q[i]), *map(float.__repr__, flock.p[i]), *map(float.__repr__, u0[i])])


if __name__ == "__main__":
    main()

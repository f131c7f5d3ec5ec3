#!/usr/bin/env python3
"""Cross-engine accuracy check: three slip cases in MuJoCo, PyBullet and twmr, against closed forms.

    python3 cross_engine.py --twmr PATH/TO/twmr --out DIR

  a. traction: equal constant wheel torques from rest on level ground (mu = 0.2, 0.7); the
     torque above which the wheels slip (|slip| > 1 cm/s within 1 s), located by bisection,
     against tau* (robot.traction_threshold) and against the tau the engine's own wheel load
     gives. The peers also ramp the torque slowly (tau*/2 per second) as a cross-check.
  b. incline: the robot parked facing up a 10 deg incline, every contact at mu (0.1, 0.15, 0.3):
     held iff mu >= tan a, else sliding down at g (sin a - mu cos a).
  c. combined slip: scenes/combined_slip.toml (2 m circle at 1.5 m/s on mu = 0.15) in twmr,
     and in each peer under the same controller (controller.py, a port of twmr's, checked
     against twmr's recorded torques) from the same start; also twmr's applied torques replayed
     open loop. The trajectories against twmr's, and each engine's sliding friction against
     Coulomb's law (|F| = mu N, opposite the slip velocity).

Writes DIR/results.json (every number) and DIR/results.md (the tables), and prints the tables.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import controller  # noqa: E402
import peers  # noqa: E402
import robot  # noqa: E402
import twmr_side  # noqa: E402
from peers import SLIP_THRESHOLD, Setup  # noqa: E402

DT = 0.001
SETTLE = 0.2            # s at rest before t = 0, as twmr settles
TRACTION_WINDOW = 1.0   # s of constant torque in which a slip counts
TRACTION_MUS = (0.2, 0.7)
INCLINE_DEG = 10.0
INCLINE_MUS = (0.1, 0.15, 0.3)
INCLINE_T = 3.0
INCLINE_FIT = (0.5, 3.0)   # s: window of the velocity fit
BISECT_REL = 0.002         # stop when the bracket is this fraction of tau*

# (label, engine, options): the first two are the main table, the rest the sensitivity rows
CONFIGS = [
    ("MuJoCo", "mujoco", {}),
    ("PyBullet", "pybullet", {}),
    ("MuJoCo, pyramidal cone", "mujoco", {"cone": "pyramidal"}),
    ("MuJoCo, noslip 10 iterations", "mujoco", {"noslip_iterations": 10}),
    ("PyBullet, cone friction off", "pybullet", {"cone": 0}),
    ("MuJoCo, cylinder wheels", "mujoco", {"wheel_shape": "cylinder"}),
    ("PyBullet, cylinder wheels", "pybullet", {"wheel_shape": "cylinder"}),
]


def build(cfg, rb, **setup):
    _, engine, opts = cfg
    opts = dict(opts)
    shape = opts.pop("wheel_shape", "sphere")
    return peers.make(engine, rb, Setup(dt=DT, wheel_shape=shape, **setup), **opts)


def close(sim):
    if hasattr(sim, "close"):
        sim.close()


def bisect(slips, lo, hi, tol):
    """slips(tau) -> (bool, info). Returns (lo, hi, info_lo, info_hi) with lo not slipping and
    hi slipping, hi - lo <= tol."""
    s_lo, i_lo = slips(lo)
    for _ in range(6):
        if not s_lo:
            break
        lo /= 2
        s_lo, i_lo = slips(lo)
    s_hi, i_hi = slips(hi)
    for _ in range(6):
        if s_hi:
            break
        hi *= 1.5
        s_hi, i_hi = slips(hi)
    if s_lo or not s_hi:
        return None
    while hi - lo > tol:
        mid = (lo + hi) / 2
        s, i = slips(mid)
        if s:
            hi, i_hi = mid, i
        else:
            lo, i_lo = mid, i
    return lo, hi, i_lo, i_hi


def mean(xs):
    return sum(xs) / len(xs) if xs else float("nan")


def pct(xs, q):
    if not xs:
        return float("nan")
    xs = sorted(xs)
    k = (len(xs) - 1) * q
    f = math.floor(k)
    c = min(f + 1, len(xs) - 1)
    return xs[f] + (xs[c] - xs[f]) * (k - f)


# ============================================================================ a. traction
SUSTAINED = 0.05   # m/s of slip at the end of the window: the wheel is spinning up for good


def traction_outcome(slip, loads, lat=None):
    """slip, loads: per step after t = 0. The first step above the slip threshold, the slip at
    the window's end (mean of its last 10 ms), the largest slip, the mean wheel load (after
    the first fifth of the window)."""
    first = next((k for k, s in enumerate(slip) if s > SLIP_THRESHOLD), None)
    return {"first_slip_t": None if first is None else (first + 1) * DT,
            "end_slip": mean(slip[-10:]), "max_slip": max(slip),
            "N": mean(loads[len(loads) // 5:]),
            "lat_force": mean(lat[len(lat) // 5:]) if lat else None}


def peer_traction_run(cfg, rb, mu, tau, duration):
    sim = build(cfg, rb, mu=mu)
    sim.settle(SETTLE)
    slip, loads, lat = [], [], []
    for _ in range(int(round(duration / DT))):
        sim.step(tau, tau)
        st = sim.read()
        slip.append(max(w.slip for w in st.wheels))
        loads.append(mean([w.normal for w in st.wheels]))
        lat.append(mean([abs(w.f_lat) for w in st.wheels]))
    close(sim)
    return traction_outcome(slip, loads, lat)


def peer_ramp_run(cfg, rb, mu, rate, duration):
    """tau = rate * t: the torque and the wheel load at the first slip."""
    sim = build(cfg, rb, mu=mu)
    sim.settle(SETTLE)
    out = None
    loads = []
    for k in range(int(round(duration / DT))):
        tau = rate * k * DT
        sim.step(tau, tau)
        st = sim.read()
        loads.append(mean([w.normal for w in st.wheels]))
        if max(w.slip for w in st.wheels) > SLIP_THRESHOLD:
            out = (tau, mean(loads[-5:]))
            break
    close(sim)
    return out


def ramp_lag(rb, rate):
    """Torque the ramp adds after saturation before the slip reaches the threshold: past tau*
    the wheel spins up at R (tau - tau*) / I_w, so the slip is R rate t^2 / (2 I_w) and reaches
    s_th after the torque has grown by sqrt(2 s_th rate I_w / R)."""
    return math.sqrt(2 * SLIP_THRESHOLD * rate * rb.wheel_spin_inertia / rb.wheel_radius)


def locate(run, tau_star, tol):
    """Both thresholds from one set of runs: the first slip above 1 cm/s anywhere in the window
    (the project's criterion) and a sustained slip (> SUSTAINED at the window's end)."""
    cache = {}

    def outcome(tau):
        if tau not in cache:
            cache[tau] = run(tau)
        return cache[tau]

    res = {}
    for key, test in (("first", lambda o: o["first_slip_t"] is not None),
                      ("sustained", lambda o: o["end_slip"] > SUSTAINED)):
        b = bisect(lambda tau: (test(outcome(tau)), outcome(tau)), 0.5 * tau_star, 1.5 * tau_star, tol)
        if b is None:
            res[key] = None
            continue
        lo, hi, olo, ohi = b
        res[key] = {"tau": (lo + hi) / 2, "bracket": [lo, hi], "N": olo["N"], "lat_force": olo["lat_force"],
                    "max_slip_below": olo["max_slip"], "first_slip_t_above": ohi["first_slip_t"]}
    return res


def case_traction(rb, twmr, out, configs):
    rows = []
    for mu in TRACTION_MUS:
        tau_star, a_star, n_star = robot.traction_threshold(rb, mu)
        tol = BISECT_REL * tau_star
        row = {"mu": mu, "tau_closed": tau_star, "a_closed": a_star, "N_closed": n_star, "engines": {}}
        rate = tau_star / 2
        for cfg in configs:
            e = locate(lambda tau, cfg=cfg: peer_traction_run(cfg, rb, mu, tau, TRACTION_WINDOW), tau_star, tol)
            ramp = peer_ramp_run(cfg, rb, mu, rate, 3 * tau_star / rate)
            e["ramp"] = None if ramp is None else {
                "rate": rate, "tau": ramp[0], "N": ramp[1], "lag": ramp_lag(rb, rate),
                "tau_corrected": ramp[0] - ramp_lag(rb, rate)}
            finish_traction(rb, mu, e)
            row["engines"][cfg[0]] = e
            print(f"# traction mu={mu} {cfg[0]}: {e}", flush=True)
        row["engines"]["twmr"] = twmr_traction(rb, twmr, out, mu, tau_star, tol)
        print(f"# traction mu={mu} twmr: {row['engines']['twmr']}", flush=True)
        rows.append(row)
    return rows


def finish_traction(rb, mu, e):
    for key in ("first", "sustained"):
        if e.get(key):
            e[key]["tau_from_N"] = robot.torque_from_load(rb, mu, e[key]["N"])


def twmr_traction(rb, twmr, out, mu, tau_star, tol):
    scene = twmr_side.traction_scene(out, mu, TRACTION_WINDOW)
    per_accel = rb.wheel_radius * rb.effective_mass / 2    # tau per unit a_max (paper law)
    spread = [0.0]

    def run(tau):
        _, c = twmr_side.run(twmr, scene, out, f"traction_mu{mu}", [f"controller.a_max={tau / per_accel!r}"])
        k0 = 1   # row 0 is t = 0, the state before the first step under torque
        slip = [max(math.hypot(c["slip_long_right"][k], c["slip_lat_right"][k]),
                    math.hypot(c["slip_long_left"][k], c["slip_lat_left"][k])) for k in range(k0, len(c["t"]))]
        loads = [(c["normal_force_right"][k] + c["normal_force_left"][k]) / 2 for k in range(k0, len(c["t"]))]
        lat = [(abs(c["friction_lat_right"][k]) + abs(c["friction_lat_left"][k])) / 2 for k in range(k0, len(c["t"]))]
        taus = c["torque_applied_right"][:-1] + c["torque_applied_left"][:-1]   # row k: step k -> k+1
        spread[0] = max(spread[0], max(abs(t - tau) for t in taus))
        return traction_outcome(slip, loads, lat)

    e = locate(run, tau_star, tol)
    e["ramp"] = None
    e["applied_torque_max_deviation"] = spread[0]
    finish_traction(rb, mu, e)
    return e


# ============================================================================ b. incline
def fit_slope(ts, vs):
    mt, mv = mean(ts), mean(vs)
    num = sum((t - mt) * (v - mv) for t, v in zip(ts, vs))
    den = sum((t - mt) ** 2 for t in ts)
    return num / den


def incline_metrics(ts, x_down, v_down):
    sel = [i for i, t in enumerate(ts) if INCLINE_FIT[0] <= t <= INCLINE_FIT[1]]
    a = fit_slope([ts[i] for i in sel], [v_down[i] for i in sel])
    i0, i1 = sel[0], sel[-1]
    creep = (x_down[i1] - x_down[i0]) / (ts[i1] - ts[i0])
    return {"a": a, "mean_speed_fit_window": creep, "slid_m": x_down[-1] - x_down[0]}


def case_incline(rb, twmr, out, configs):
    rows = []
    for mu in INCLINE_MUS:
        row = {"mu": mu, "alpha_deg": INCLINE_DEG, "a_closed": robot.incline_acceleration(mu, INCLINE_DEG),
               "held_closed": mu >= math.tan(math.radians(INCLINE_DEG)), "engines": {}}
        for cfg in configs:
            sim = build(cfg, rb, mu=mu, caster_mu=mu, slope_deg=INCLINE_DEG, wheels_locked=True)
            sim.settle(SETTLE)
            sim.set_motion(0.0, 0.0)
            ts, xs, vs = [], [], []
            for k in range(int(round(INCLINE_T / DT)) + 1):
                st = sim.read()
                ts.append(k * DT)
                xs.append(-st.x)
                vs.append(-st.vx)
                sim.step(0.0, 0.0)
            close(sim)
            row["engines"][cfg[0]] = incline_metrics(ts, xs, vs)
            print(f"# incline mu={mu} {cfg[0]}: {row['engines'][cfg[0]]}", flush=True)
        summ, c = twmr_side.run(twmr, twmr_side.scene("slope_hold.toml"), out, f"incline_mu{mu}",
                                [f"ground.mu={mu}", f"ground.slope={{ angle_deg = {INCLINE_DEG} }}",
                                 f"duration={INCLINE_T}", "record.rate=1000.0"])
        e = incline_metrics(c["t"], [-x for x in c["x"]], [-v for v in c["v"]])
        e["wheel_slip_time"] = summ["metrics"]["slip_time"]
        row["engines"]["twmr"] = e
        print(f"# incline mu={mu} twmr: {e}", flush=True)
        rows.append(row)
    return rows


# ============================================================================ c. combined slip
def friction_stats(samples, mu):
    """samples: (s_long, s_lat, f_long, f_lat, N) of a wheel per step. While sliding
    (|s| > threshold): the angle of F from -(contact velocity) = (s_long, -s_lat) and |F|/(mu N)."""
    errs, ratios, n = [], [], 0
    for sl, sy, fl, fy, nn in samples:
        if math.hypot(sl, sy) <= SLIP_THRESHOLD or nn <= 0:
            continue
        n += 1
        want = math.atan2(-sy, sl)
        got = math.atan2(fy, fl)
        errs.append(abs((got - want + math.pi) % (2 * math.pi) - math.pi))
        ratios.append(math.hypot(fl, fy) / (mu * nn))
    return {"sliding_steps": n,
            "dir_err_deg_p50": math.degrees(pct(errs, 0.5)), "dir_err_deg_p95": math.degrees(pct(errs, 0.95)),
            "dir_err_deg_max": math.degrees(max(errs)) if errs else float("nan"),
            "F_over_muN_p5": pct(ratios, 0.05), "F_over_muN_p50": pct(ratios, 0.5),
            "F_over_muN_p95": pct(ratios, 0.95)}


def trajectory_metrics(t, x, y, w, wheels, mu, ctl=None, twmr=None):
    """wheels: [right, left] lists of (s_long, s_lat, f_long, f_lat, N) per step. ctl: the
    reference, for the tracking error; twmr: (x, y) lists of twmr's run, for the distance."""
    out = {}
    for tt in (0.5, 1.0, 2.0, 4.0, 8.0):
        k = min(range(len(t)), key=lambda i: abs(t[i] - tt))
        out[f"lateral_v_{tt:g}s"] = w[k]
        if twmr is not None:
            out[f"dist_to_twmr_{tt:g}s"] = math.hypot(x[k] - twmr[0][k], y[k] - twmr[1][k])
    if ctl is not None:
        err = [math.hypot(x[k] - ctl.ref(t[k])[0], y[k] - ctl.ref(t[k])[1]) for k in range(len(t))]
        out["rmse_position"] = math.sqrt(mean([e * e for e in err]))
        out["max_position_error"] = max(err)
        out["final_position_error"] = err[-1]
    for name, smp in zip(("right", "left"), wheels):
        out[f"slip_time_{name}"] = DT * sum(1 for s in smp if math.hypot(s[0], s[1]) > SLIP_THRESHOLD)
        out[f"mean_lat_slip_{name}"] = mean([s[1] for s in smp])
        out[f"mean_long_slip_{name}"] = mean([s[0] for s in smp])
        out[f"friction_{name}"] = friction_stats(smp, mu)
    return out


def peer_circle_run(cfg, rb, scene, n, closed_loop, torques=None):
    """From twmr's start (after the same settle): closed loop with the controller port, or
    twmr's applied torques replayed open loop."""
    mu = scene["ground"]["mu"]
    ini = scene["initial"]
    sim = build(cfg, rb, mu=mu, pose=(ini["x"], ini["y"], ini["theta"]))
    sim.settle(SETTLE)
    sim.set_motion(ini["v"], ini["omega"])
    ctl = controller.Controller(rb, scene)
    t, x, y, w, wl = [], [], [], [], [[], []]
    for k in range(n + 1):
        st = sim.read()
        t.append(k * DT)
        x.append(st.x)
        y.append(st.y)
        w.append(st.w)
        for i in range(2):
            h = st.wheels[i]
            wl[i].append((h.slip_long, h.slip_lat, h.f_long, h.f_lat, h.normal))
        if k < n:
            if closed_loop:
                tr, tl, _ = ctl.update(k * DT, st.x, st.y, st.theta, st.u, st.r,
                                       st.wheels[0].spin, st.wheels[1].spin, DT)
            else:
                tr, tl = torques[0][k], torques[1][k]
            sim.step(tr, tl)
    close(sim)
    return t, x, y, w, wl, ctl


def case_combined(rb, twmr, out, configs):
    summ, c = twmr_side.run(twmr, twmr_side.scene("combined_slip.toml"), out, "combined_slip",
                            ["record.rate=1000.0"])
    sc = summ["scene"]
    mu = sc["ground"]["mu"]
    n = len(c["t"]) - 1
    torques = (c["torque_applied_right"], c["torque_applied_left"])
    wheels = [list(zip(c[f"slip_long_{s}"], c[f"slip_lat_{s}"], c[f"friction_long_{s}"],
                       c[f"friction_lat_{s}"], c[f"normal_force_{s}"])) for s in ("right", "left")]
    # twmr's CSV says NaN where a figure does not apply (a wheel off the ground)
    wheels = [[tuple(0.0 if v != v else v for v in row) for row in wl] for wl in wheels]
    port_error = controller.check_against_csv(rb, sc, c, DT)
    res = {"mu": mu, "initial": sc["initial"], "duration": sc["duration"], "steps": n,
           "controller_port_max_torque_error": port_error, "twmr_summary_metrics": summ["metrics"],
           "closed": {}, "open": {}}
    ctl = controller.Controller(rb, sc)
    twmr_xy = (c["x"], c["y"])
    res["closed"]["twmr"] = trajectory_metrics(c["t"], c["x"], c["y"], c["lateral_v"], wheels, mu, ctl)
    print(f"# combined twmr (port reproduces its torques to {port_error:.2e} N m): {res['closed']['twmr']}", flush=True)
    for cfg in configs:
        t, x, y, w, wl, ctl = peer_circle_run(cfg, rb, sc, n, closed_loop=True)
        res["closed"][cfg[0]] = trajectory_metrics(t, x, y, w, wl, mu, ctl, twmr_xy)
        print(f"# combined closed loop {cfg[0]}: {res['closed'][cfg[0]]}", flush=True)
        t, x, y, w, wl, ctl = peer_circle_run(cfg, rb, sc, n, closed_loop=False, torques=torques)
        res["open"][cfg[0]] = trajectory_metrics(t, x, y, w, wl, mu, ctl, twmr_xy)
        print(f"# combined open loop {cfg[0]}: {res['open'][cfg[0]]}", flush=True)
    return res


# ============================================================================ report
def rel(x, ref):
    if x is None or ref in (None, 0) or x != x:
        return "–"
    return f"{100 * (x - ref) / ref:+.1f} %"


def f(x, fmt="{:.3f}"):
    return "–" if x is None or x != x else fmt.format(x)


def report(meta, traction, incline, combined, labels, with_twmr=True):
    L = []
    order = (["twmr"] if with_twmr else []) + labels
    L.append("### a. Straight-line traction threshold (equal constant torques from rest, level ground)\n")
    L.append("τ* = R (m + 2I_w/R²) a*/2, a* = μ m g s₀ / (m + μ (m h + 2 I_w/R)/L). Each engine: the "
             "constant torque (bisection, bracket 0.2 % of τ*) above which a wheel slips within 1 s, by "
             "two criteria: *first slip* = |slip| > 1 cm/s at any step (the project's criterion), "
             f"*sustained* = |slip| > {SUSTAINED * 100:g} cm/s at the end of the 1 s. N = the engine's own "
             "wheel load just below the sustained threshold [closed form N(a*)], τ_N = R (m_eff/m) μ N. "
             "Ramp (peers): τ = (τ*/2 per s)·t, the torque at the first slip less the spin-up lag "
             "√(2·1 cm/s·rate·I_w/R).\n")
    L.append("| μ | engine | τ* (N·m) | first slip: τ (N·m) | vs τ* | t of first slip just above (s) | "
             "sustained: τ (N·m) | vs τ* | N per wheel (N) [N(a*)] | sustained vs τ_N | creep: max slip just below first slip (mm/s) | lateral squeeze ±F_lat per wheel (N) | ramp τ − lag (N·m) | vs τ* |")
    L.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for row in traction:
        for lab in order:
            e = row["engines"].get(lab)
            if e is None:
                continue
            fi, su, ra = e.get("first") or {}, e.get("sustained") or {}, e.get("ramp") or {}
            tc = row["tau_closed"]
            L.append(f"| {row['mu']} | {lab} | {tc:.4f} | {f(fi.get('tau'), '{:.4f}')} | {rel(fi.get('tau'), tc)} | "
                     f"{f(fi.get('first_slip_t_above'), '{:.3f}')} | {f(su.get('tau'), '{:.4f}')} | {rel(su.get('tau'), tc)} | "
                     f"{f(su.get('N'), '{:.2f}')} [{row['N_closed']:.2f}] | {rel(su.get('tau'), su.get('tau_from_N'))} | "
                     f"{f(1e3 * fi['max_slip_below'] if 'max_slip_below' in fi else None, '{:.1f}')} | "
                     f"{f(su.get('lat_force'), '{:.2f}')} | "
                     f"{f(ra.get('tau_corrected'), '{:.4f}')} | {rel(ra.get('tau_corrected'), tc)} |")
    L.append("")
    L.append(f"### b. Block on a {INCLINE_DEG:g}° incline (wheels braked, every contact at μ; tan α = "
             f"{math.tan(math.radians(INCLINE_DEG)):.4f})\n")
    L.append("a = g (sin α − μ cos α) if μ < tan α, else held (a = 0). Measured: least-squares slope of "
             f"the downhill velocity over t = {INCLINE_FIT[0]:g}–{INCLINE_FIT[1]:g} s; mean downhill speed over "
             "the same window (the creep, where held).\n")
    L.append("| μ | engine | a closed form (m/s²) | a measured (m/s²) | vs closed form | mean downhill speed (mm/s) | slid in 3 s (mm) |")
    L.append("|---|---|---|---|---|---|---|")
    for row in incline:
        for lab in order:
            e = row["engines"].get(lab)
            if not e:
                continue
            cf = row["a_closed"]
            err = rel(e["a"], cf) if cf > 0 else f"{e['a']:+.1e} m/s²"
            L.append(f"| {row['mu']} | {lab} | {cf:.4f}{' (held)' if cf == 0 else ''} | {e['a']:.4f} | {err} | "
                     f"{1e3 * e['mean_speed_fit_window']:.2f} | {1e3 * e['slid_m']:.1f} |")
    L.append("")
    c = combined
    L.append(f"### c. Combined slip (scenes/combined_slip.toml: 2 m circle at 1.5 m/s on μ = {c['mu']}, "
             f"{c['duration']:g} s)\n")
    L.append("Closed loop: twmr's controller (backstepping + `paper` law, ported; fed twmr's recorded states "
             f"the port gives twmr's applied torques to {c['controller_port_max_torque_error']:.0e} N·m) on every "
             "engine. Closed form while a wheel slides (|slip| > 1 cm/s): friction opposite the slip "
             "velocity (direction error 0°), |F| = μN (ratio 1). RMS = tracking error of Q over every step; "
             "distance = |Q − Q_twmr| at the same time.\n")
    L.append("| engine | RMS / final error (m) | dist. to twmr 1 / 2 / 4 / 8 s (m) | lateral velocity of Q 2 / 4 / 8 s (m/s) | "
             "slip time R / L (s) | direction error p50 / p95 (°) R; L | F/(μN) p5 / p50 / p95 R; L |")
    L.append("|---|---|---|---|---|---|---|")
    for lab in order:
        e = c["closed"].get(lab)
        if not e:
            continue
        fr, fl = e["friction_right"], e["friction_left"]
        d = " / ".join(f(e.get(f"dist_to_twmr_{t}s"), "{:.3f}") for t in ("1", "2", "4", "8")) \
            if lab != "twmr" else "(reference)"
        L.append(f"| {lab} | {e['rmse_position']:.3f} / {e['final_position_error']:.3f} | {d} | "
                 f"{e['lateral_v_2s']:.3f} / {e['lateral_v_4s']:.3f} / {e['lateral_v_8s']:.3f} | "
                 f"{e['slip_time_right']:.2f} / {e['slip_time_left']:.2f} | "
                 f"{f(fr['dir_err_deg_p50'], '{:.2f}')} / {f(fr['dir_err_deg_p95'], '{:.2f}')}; "
                 f"{f(fl['dir_err_deg_p50'], '{:.2f}')} / {f(fl['dir_err_deg_p95'], '{:.2f}')} | "
                 f"{f(fr['F_over_muN_p5'])} / {f(fr['F_over_muN_p50'])} / {f(fr['F_over_muN_p95'])}; "
                 f"{f(fl['F_over_muN_p5'])} / {f(fl['F_over_muN_p50'])} / {f(fl['F_over_muN_p95'])} |")
    L.append("")
    L.append("Open loop: twmr's applied torques replayed step by step in the peers from the same start; "
             "distance |Q − Q_twmr|.\n")
    L.append("| engine | 0.5 s | 1 s | 2 s | 4 s | 8 s |")
    L.append("|---|---|---|---|---|---|")
    for lab in labels:
        e = c["open"].get(lab)
        if e:
            L.append(f"| {lab} | " + " | ".join(f"{e[f'dist_to_twmr_{t}s']:.3f} m" for t in ("0.5", "1", "2", "4", "8")) + " |")
    L.append("")
    descs = [d for d in meta["engines"] if d.split(" = ")[0] in labels]
    L.append("Engines: " + "; ".join(descs) + (f"; twmr: {meta['twmr']}." if with_twmr else "."))
    return "\n".join(L) + "\n"


def write_report(out, meta, traction, incline, combined, labels):
    md = report(meta, traction, incline, combined, labels[:2])
    if len(labels) > 2:
        md += ("\n## Sensitivity: the peers with other settings (same cases)\n\n"
               + report(meta, traction, incline, combined, labels[2:], with_twmr=False).replace("### ", "#### "))
    with open(os.path.join(out, "results.md"), "w") as fh:
        fh.write(md)
    print(md)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--twmr", required=True, help="path of the twmr binary")
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--main-only", action="store_true", help="skip the sensitivity variants")
    ap.add_argument("--report-only", action="store_true",
                    help="rewrite results.md from the results.json in --out, running nothing")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    if args.report_only:
        with open(os.path.join(args.out, "results.json")) as fh:
            r = json.load(fh)
        write_report(args.out, r["meta"], r["traction"], r["incline"], r["combined"],
                     [d.split(" = ")[0] for d in r["meta"]["engines"]])
        return
    rb = robot.load()
    configs = CONFIGS[:2] if args.main_only else CONFIGS
    labels = [c[0] for c in configs]
    t0 = time.time()
    descs = []
    for cfg in configs:
        sim = build(cfg, rb, mu=0.5)
        descs.append(f"{cfg[0]} = {sim.describe()}")
        close(sim)
    tw_sum, _ = twmr_side.run(args.twmr, twmr_side.scene("combined_slip.toml"), args.out, "probe",
                              ["duration=0.01"])
    ph = tw_sum["scene"]["physics"]
    meta = {"engines": descs,
            "twmr": (f"Rapier, dt {ph['dt'] * 1e3:g} ms, {ph['substeps']} substeps, Coulomb friction cone per "
                     f"contact, coulomb_sliding {ph['coulomb_sliding']}, tyre "
                     f"{tw_sum['scene']['tyre']['model']}, wheels {tw_sum['scene']['robot']['wheel_shape']}; "
                     f"overrides {twmr_side.TWMR_SET}"),
            "robot": {"mass": rb.mass, "effective_mass": rb.effective_mass, "com_x_z": rb.com,
                      "wheel_radius": rb.wheel_radius, "half_track": rb.half_track,
                      "wheel_spin_inertia": rb.wheel_spin_inertia, "caster_lever": rb.caster_lever,
                      "static_loads": rb.static_loads(), "twmr_static_loads": tw_sum["robot"]["static_normal_loads"]}}
    traction = case_traction(rb, args.twmr, args.out, configs)
    incline = case_incline(rb, args.twmr, args.out, configs)
    combined = case_combined(rb, args.twmr, args.out, configs)
    meta["seconds"] = time.time() - t0
    with open(os.path.join(args.out, "results.json"), "w") as fh:
        json.dump({"meta": meta, "traction": traction, "incline": incline, "combined": combined}, fh, indent=1)
    write_report(args.out, meta, traction, incline, combined, labels)
    print(f"# {meta['seconds']:.0f} s; wrote {args.out}/results.md and results.json")


if __name__ == "__main__":
    main()

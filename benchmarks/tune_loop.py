"""Closed-loop tuning bench: controller + nonlinear plant in a pure-Python loop.

Runs the paper's random test (0.1-10 Hz, RMS 0.881 mm on X, Y, Z at once) at h = 0.5 ms and
prints pose-error and acceleration-error RMS per axis for each controller. Gains can be
overridden with ``--set name=value`` (fields of SlidingModeGains); plant parameters with
``--plant name=value``.

    python benchmarks/tune_loop.py --seconds 10 smc asmc ismc aismc
    python benchmarks/tune_loop.py --seconds 3 --fast --set c1=600 aismc

``--fast`` uses the plant's small-angle geometry (for quick scans; report full runs).
``--delay D`` puts D steps between the measurement and the valves (a command computed from
the measurement at t_k acts from t_{k+D} on); ``--compensate`` tells the controller
(``loop_delay_steps = D``), ``--no-identify`` switches its online identification off.
``--budget`` reruns the given controllers with each plant nonlinearity switched off in turn.
``--sensitivity`` runs SMC and ISMC and tests the linear explanation of their acceleration
errors: ISMC's predicted from SMC's spectrum times the in-layer sensitivity ratio
|p D(p) / (p D(p) + C3)|, D = p^2 + C1 p + C2 (docs/control.md); prints the error's band
RMS and the share of its energy within +-5 ms of the reference's velocity reversals.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time

import numpy as np

from ehst.control.predictor import DelaySettings
from ehst.control.pressure_stabilizer import PressureStabilizer
from ehst.control.reference import make_reference
from ehst.control.sliding_mode import CONTROLLERS, SlidingModeGains
from ehst.control.three_state import ThreeState
from ehst.physics.kinematics import PAPER_DECOMPOSITION, synthesis_matrix
from ehst.physics.parameters import PlantParameters
from ehst.physics.plant import PlantModel

H = 5e-4  # s

#: error budget: each nonlinearity switched off in turn (plant overrides)
BUDGET = [
    ("full plant", {}),
    ("no friction", {"coulomb_friction": 0.0, "stribeck_friction": 0.0}),
    ("no dead zone", {"dead_zone": 0.0}),
    ("no leakage", {"leakage_coefficient": 0.0}),
    ("no X-Ry/Y-Rx coupling", {"payload_cg_z": 0.0}),
    ("valve 10x faster", {"valve_frequency": 1200.0}),
    ("no friction, no dead zone", {"coulomb_friction": 0.0, "stribeck_friction": 0.0,
                                   "dead_zone": 0.0}),
]

#: the vertical budget (--budget-z): plant overrides and loop switches (hold, stabilizer)
BUDGET_Z = [
    ("full plant", {}, {}),
    ("no friction", {"coulomb_friction": 0.0, "stribeck_friction": 0.0}, {}),
    ("no dead zone", {"dead_zone": 0.0}, {}),
    ("no leakage", {"leakage_coefficient": 0.0}, {}),
    ("holding current at the valves", {}, {"hold": True}),
    ("no weight (gravity 0)", {"gravity": 0.0}, {}),
    ("no pressure stabilizer", {}, {"stabilizer": False}),
    ("no friction, no dead zone", {"coulomb_friction": 0.0, "stribeck_friction": 0.0,
                                   "dead_zone": 0.0}, {}),
]

#: El Centro 1940 (PEER RSN 6) as scenarios/elcentro.toml plays it
_ELCENTRO = "tests/data/elcentro-1940/RSN6_IMPVALL.I_I-"
ELCENTRO = {"signal": "record", "record_x": _ELCENTRO + "ELC180-hor1.AT2",
            "record_y": _ELCENTRO + "ELC270-hor2.AT2", "record_z": _ELCENTRO + "ELC-UP.AT2",
            "fade": 0.5}


def run_loop(name: str, gains: SlidingModeGains, params: PlantParameters, seconds: float,
             fast: bool, stabilizer: bool, seed: int = 0, record: bool = False,
             hold: bool = True, reference: dict | None = None,
             internal: bool = False, delay: int = 0, compensate: bool = False,
             identify: bool = True) -> dict:
    """One closed-loop run; returns error RMS/peaks (mm, m/s^2) per axis X, Y, Z.

    ``hold``: add the plant's holding current at the valves (and tell the controller);
    without it the controller alone must hold the table from its equilibrium state.
    ``reference``: make_reference keywords (default: the random test of ``seconds``).
    ``internal``: deliver the controller's ``internal_current`` at the valves too (what the
    FMU loop does where controller.u_internal is connected to mapping.u_internal).
    ``delay``: steps from the measurement to the valves (the reference is read with the
    measurement); ``compensate``: the controller is told it; ``identify``: online
    identification of the delay on.
    """
    plant = PlantModel(params, exact_geometry=not fast)
    x = plant.initial_state()
    hold = plant.holding_current() if hold else np.zeros(8)
    settings = DelaySettings(loop_delay_steps=delay if compensate else 0, identify=identify)
    if name == "three_state":
        ctl = ThreeState(params, delay=settings)
    else:
        ctl = CONTROLLERS[name](params, gains, bias_current=hold, delay=settings)
    in_flight = [np.zeros(6)] * delay  # commands computed, not yet at the valves
    stab = PressureStabilizer(params) if stabilizer else None
    ref = make_reference(**(reference if reference is not None else
                            {"signal": "random", "duration": seconds, "fade": 0.5, "seed": seed}))
    jt = synthesis_matrix(params.rotation_scale)
    n = int(round(seconds / H))
    err = np.zeros((n, 6))
    acc_err = np.zeros((n, 6))
    acc_ref = np.zeros((n, 6))
    k_hat = np.zeros((n, 6))
    s_val = np.zeros((n, 6))
    u_max = 0.0
    delay_used = np.zeros(n)
    for k in range(n):
        t = k * H
        out = plant.outputs(x)
        pose, vel, acc = jt @ out.x_act, jt @ out.v_act, jt @ out.a_act
        r_pose, r_vel, r_acc, r_jerk = ref.at(t)
        err[k] = r_pose - pose
        acc_err[k] = r_acc - acc
        acc_ref[k] = r_acc
        u = ctl.update(H, r_pose, r_vel, r_acc, r_jerk, pose, vel, acc)
        delay_used[k] = ctl.delay.delay_in_use
        if delay:
            in_flight.append(u)
            u = in_flight.pop(0)
        current = hold + PAPER_DECOMPOSITION @ u
        if internal and name != "three_state":
            current = current + ctl.internal_current
        if stab is not None:
            current = current + stab.offsets(out.f_act)
        u_max = max(u_max, float(np.abs(current).max()))
        if name != "three_state":
            k_hat[k] = ctl.k_hat
            s_val[k] = ctl.s
        x = plant.step(x, current, H)
        if not np.all(np.isfinite(x)) or np.abs(err[k, :3]).max() > 0.005:
            raise RuntimeError(f"{name}: the state diverged at t = {t:.4f} s (pose error "
                               "beyond 5 mm or not finite)")
    result = {
        "controller": name,
        "pose_rms_mm": (np.sqrt(np.mean(err[:, :3] ** 2, axis=0)) * 1e3).tolist(),
        "pose_max_mm": (np.abs(err[:, :3]).max(axis=0) * 1e3).tolist(),
        "acc_rms": np.sqrt(np.mean(acc_err[:, :3] ** 2, axis=0)).tolist(),
        "acc_max": np.abs(acc_err[:, :3]).max(axis=0).tolist(),
        "acc_rel_pct": (100 * np.sqrt(np.mean(acc_err[:, :3] ** 2, axis=0)
                               / np.mean(acc_ref[:, :3] ** 2, axis=0))).tolist(),
        "rot_rms_urad": (np.sqrt(np.mean(err[:, 3:] ** 2, axis=0)) * 1e6).tolist(),
        "k_hat_final": k_hat[-1, :3].tolist(),
        "k_hat_mean": k_hat[:, :3].mean(axis=0).tolist(),
        "s_rms": np.sqrt(np.mean(s_val[:, :3] ** 2, axis=0)).tolist(),
        "current_max_mA": u_max * 1e3,
        "delay_final": int(delay_used[-1]),
        "delay_first_change_s": (float(np.argmax(delay_used != delay_used[0]) * H)
                                 if np.any(delay_used != delay_used[0]) else None),
    }
    if record:
        result["_err"], result["_acc_err"], result["_k"] = err, acc_err, k_hat
        result["_acc_ref"] = acc_ref
    return result


def _parse_pairs(pairs: list[str], cls) -> dict:
    names = {f.name: f.type for f in dataclasses.fields(cls)}
    out = {}
    for pair in pairs:
        key, _, value = pair.partition("=")
        if key not in names:
            raise SystemExit(f"unknown field '{key}' of {cls.__name__}")
        if names[key] in ("str", str):
            out[key] = value
            continue
        out[key] = value.lower() in ("1", "true", "yes") if value.lower() in (
            "0", "1", "true", "false", "yes", "no") else float(value)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("controllers", nargs="*", default=["smc", "asmc", "ismc", "aismc"])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--fast", action="store_true")
    parser.add_argument("--stabilizer", action="store_true")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-hold", action="store_true",
                        help="do not add the plant's holding current at the valves")
    parser.add_argument("--internal", action="store_true",
                        help="deliver the dead-zone inverse's internal-pattern currents too")
    parser.add_argument("--delay", type=int, default=0, help="loop delay, steps")
    parser.add_argument("--compensate", action="store_true",
                        help="tell the controller the loop delay (loop_delay_steps)")
    parser.add_argument("--no-identify", action="store_true",
                        help="switch the online delay identification off")
    parser.add_argument("--set", action="append", default=[], metavar="GAIN=VALUE")
    parser.add_argument("--plant", action="append", default=[], metavar="PARAM=VALUE")
    parser.add_argument("--json", action="store_true", help="print one JSON line per run")
    parser.add_argument("--budget", action="store_true",
                        help="error budget: rerun with each nonlinearity switched off")
    parser.add_argument("--elcentro", type=float, default=None, metavar="SCALE",
                        help="play El Centro 1940 X-Y-Z at SCALE for --seconds instead of "
                             "the random test (as scenarios/elcentro.toml)")
    parser.add_argument("--budget-z", action="store_true",
                        help="vertical error budget: each nonlinearity and loop part off in "
                             "turn (FMU-loop configuration unless --hold / no --stabilizer)")
    parser.add_argument("--sensitivity", action="store_true",
                        help="SMC vs ISMC acceleration error: spectrum and linear prediction")
    args = parser.parse_args(argv)
    gains = SlidingModeGains(**_parse_pairs(args.set, SlidingModeGains))
    params = PlantParameters().with_values(**_parse_pairs(args.plant, PlantParameters))
    reference = (None if args.elcentro is None else
                 ELCENTRO | {"scale": args.elcentro, "duration": args.seconds})
    if args.budget_z:
        return _budget_z(args, gains, params, reference)
    if args.budget:
        return _budget(args, gains, params)
    if args.sensitivity:
        return _sensitivity(args, gains, params)
    if not args.json:
        print(f"{'controller':12s} {'pose err RMS mm X Y Z':>27s} {'acc err RMS m/s2 X Y Z':>27s}"
              f" {'k_hat X':>8s} {'s RMS X':>8s} {'I max mA':>8s} {'wall s':>6s}")
    for name in args.controllers:
        start = time.perf_counter()
        r = run_loop(name, gains, params, args.seconds, args.fast, args.stabilizer, args.seed,
                     hold=not args.no_hold, reference=reference, internal=args.internal,
                     delay=args.delay, compensate=args.compensate,
                     identify=not args.no_identify)
        wall = time.perf_counter() - start
        if args.json:
            print(json.dumps(r | {"wall_s": wall}))
        else:
            pose = " ".join(f"{v:8.4f}" for v in r["pose_rms_mm"])
            acc = " ".join(f"{v:8.4f}" for v in r["acc_rms"])
            rel = " ".join(f"{v:5.1f}" for v in r["acc_rel_pct"])
            print(f"{name:12s} {pose:>27s} {acc:>27s} {r['k_hat_mean'][0]:8.2f} "
                  f"{r['s_rms'][0]:8.3f} {r['current_max_mA']:8.3f} {wall:6.1f}  "
                  f"acc err/acc RMS % {rel}")
        sys.stdout.flush()
    return 0


def _budget(args, gains: SlidingModeGains, params: PlantParameters) -> int:
    print(f"{'plant':28s} {'controller':10s} {'pose err RMS mm X Y Z':>27s} "
          f"{'acc err RMS m/s2 X Y Z':>27s}")
    for label, changes in BUDGET:
        for name in args.controllers:
            r = run_loop(name, gains, params.with_values(**changes), args.seconds, args.fast,
                         args.stabilizer, args.seed)
            pose = " ".join(f"{v:8.4f}" for v in r["pose_rms_mm"])
            acc = " ".join(f"{v:8.4f}" for v in r["acc_rms"])
            print(f"{label:28s} {name:10s} {pose:>27s} {acc:>27s}")
            sys.stdout.flush()
    return 0


def _budget_z(args, gains: SlidingModeGains, params: PlantParameters,
              reference: dict | None) -> int:
    """Each BUDGET_Z line for each controller: acc error RMS (m/s^2) and its share of the
    acceleration RMS per axis, pose error RMS; loop switches default to the FMU loop's
    (no holding current unless --hold is absent... i.e. as --no-hold, stabilizer as given)."""
    print(f"{'plant / loop':32s} {'ctl':6s} {'pose err RMS um X Y Z':>24s} "
          f"{'acc err RMS m/s2 X Y Z':>27s} {'acc err/acc RMS % X Y Z':>24s}")
    for label, changes, loop in BUDGET_Z:
        for name in args.controllers:
            r = run_loop(name, gains, params.with_values(**changes), args.seconds, args.fast,
                         loop.get("stabilizer", args.stabilizer), args.seed,
                         hold=loop.get("hold", not args.no_hold), reference=reference,
                         internal=args.internal)
            pose = " ".join(f"{v * 1e3:7.3f}" for v in r["pose_rms_mm"])
            acc = " ".join(f"{v:8.4f}" for v in r["acc_rms"])
            rel = " ".join(f"{v:7.2f}" for v in r["acc_rel_pct"])
            print(f"{label:32s} {name:6s} {pose:>24s} {acc:>27s} {rel:>24s}")
            sys.stdout.flush()
    return 0


def _sensitivity(args, gains: SlidingModeGains, params: PlantParameters) -> int:
    runs = {name: run_loop(name, gains, params, args.seconds, args.fast, args.stabilizer,
                           args.seed, record=True, hold=not args.no_hold)
            for name in ("smc", "ismc")}
    skip = int(round(0.5 / H))  # leave out the fade-in
    ref = make_reference(signal="random", duration=args.seconds, fade=0.5, seed=args.seed)
    t = np.arange(skip, int(round(args.seconds / H))) * H
    ref_vel = np.array([ref.at(tt)[1][:3] for tt in t])
    smc, ismc = runs["smc"]["_acc_err"][skip:, :3], runs["ismc"]["_acc_err"][skip:, :3]
    f = np.fft.rfftfreq(smc.shape[0], H)
    power = np.abs(np.fft.rfft(smc, axis=0)) ** 2
    p = 2j * np.pi * f
    d = p * (p * p + gains.c1 * p + gains.c2)
    ratio = np.abs(d / (d + gains.c3))
    rms = np.sqrt(np.mean(smc**2, axis=0))
    predicted = rms * np.sqrt((power * ratio[:, None] ** 2).sum(0) / power.sum(0))
    crossover = np.sqrt(gains.c3 / (2.0 * gains.c1)) / (2.0 * np.pi)
    print(f"ISMC/SMC error ratio > 1 above {crossover:.2f} Hz, peak {ratio.max():.3f} at "
          f"{f[ratio.argmax()]:.1f} Hz")
    for axis in range(3):
        near = np.zeros(t.size, bool)
        v = ref_vel[:, axis]
        for i in np.nonzero(np.sign(v[1:]) != np.sign(v[:-1]))[0]:
            near[max(0, i - 10):i + 10] = True
        share = (smc[near, axis] ** 2).sum() / (smc[:, axis] ** 2).sum()
        bands = [np.sqrt(power[(f >= lo) & (f < hi), axis].sum() / power[:, axis].sum())
                 * rms[axis] for lo, hi in ((0, 10), (10, 30), (30, 100), (100, 1e9))]
        print(f"{'XYZ'[axis]}: SMC acc err RMS {rms[axis]:.5f} m/s2 (0-10/10-30/30-100/>100 Hz: "
              + "/".join(f"{b:.4f}" for b in bands) + f"), {share:.0%} of it within 5 ms of "
              f"{near.mean():.0%} of the time; ISMC predicted {predicted[axis]:.5f}, measured "
              f"{np.sqrt(np.mean(ismc[:, axis] ** 2)):.5f}, below {crossover:.1f} Hz: "
              f"{power[f < crossover, axis].sum() / power[:, axis].sum():.2%} of the energy")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Hardware mode over loopback: command-to-status latency and the rates actually achieved.

Starts ``laundry hardware-sim`` (a scenario's simulated station behind the LCM interface, at
real-time rate) in a subprocess on a loopback-only UDP multicast URL, then, from this process:

* latency: publishes ``--commands`` arm commands (each a new joint target, 1 mrad apart, one
  every 50 ms) on ``arm_COMMAND`` and times, on the wall clock, until an ``arm_STATUS``
  reports that command as ``joint_position_commanded`` — the robot side's poll, one status
  period and two trips through LCM;
* rates: the ``arm_STATUS`` messages per second received meanwhile (the driver's 200 Hz,
  if the simulation keeps real time), the simulated time that passed per wall second in that
  window (from the messages' ``utime``), the fraction of status messages lost on the way,
  and the hardware-sim's own real-time factor over its whole run.

* control rate (``--control``): the ironing task diagram (its hybrid force controller steps
  at 100 Hz of diagram time) run for ``--control-duration`` simulated seconds twice: in
  simulation (station, cloth and cameras in this process) and in hardware mode at
  ``--realtime-rate`` against ``laundry hardware-sim`` of the same scenario; the controller
  steps per wall-clock second each achieved, the task diagram's real-time factor, and the
  hardware-sim's own real-time factor (how fast the stand-in robot really moved).

Prints a table and writes ``benchmarks/results/hardware.json``.

    .venv/bin/python benchmarks/hardware.py [--scenario bin_picking] [--commands 100]
    .venv/bin/python benchmarks/hardware.py --control [--realtime-rate 1] [--status-timeout 0.25]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import random
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from drake import lcmt_iiwa_command, lcmt_iiwa_status
from pydrake.lcm import DrakeLcm, DrakeLcmParams

from stations.hardware import hardware_lcm_url
from stations.scenario import scenario_file

REPO = Path(__file__).resolve().parent.parent
RESULTS = REPO / "benchmarks" / "results" / "hardware.json"
ROBOT_LOG = REPO / "out" / "benchmarks" / "hardware_sim.log"  # the stand-in's stderr


def _command(q: np.ndarray) -> bytes:
    msg = lcmt_iiwa_command()
    msg.num_joints, msg.joint_position = len(q), [float(x) for x in q]
    msg.num_torques, msg.joint_torque = 0, []
    return msg.encode()


def _loopback_url() -> str:
    return f"udpm://239.255.76.67:{random.randint(7700, 7999)}?ttl=0"


def control_rate(duration_s: float, realtime_rate: float, status_timeout_s: float) -> dict:
    """The ironing diagram's control rate in simulation and in hardware mode (docstring)."""
    from diagrams.hardware_mode import HardwareMode
    from diagrams.ironing import IroningTaskParams, run_ironing
    from stations.hardware import HardwareParams
    from stations.scenario import load_scenario

    url = _loopback_url()
    buses = f"lcm_buses: {{default: {{lcm_url: '{url}'}}}}"
    text = f"{{{buses}, simulation_duration: {duration_s}}}"
    scenario = load_scenario(filename=scenario_file("ironing"), scenario_name="wrinkled",
                             scenario_text=text)
    params = IroningTaskParams()
    ROBOT_LOG.parent.mkdir(parents=True, exist_ok=True)
    nominal_hz = 1.0 / params.controller.period_s
    rows = {}
    simulated = run_ironing(scenario, params, None)
    rows["simulation"] = {"control_rate_hz": simulated["control_rate_hz"],
                          "real_time_factor": simulated["real_time_factor"]}
    robot = subprocess.Popen(
        [sys.executable, "-m", "diagrams.cli", "hardware-sim", "--scenario-file",
         str(scenario_file("ironing")), "--scenario-name", "wrinkled", "--scenario-text",
         f"{{{buses}}}", "--realtime-rate", str(realtime_rate)],
        cwd=REPO, env={**os.environ, "PYTHONPATH": str(REPO)},
        stdout=subprocess.PIPE, stderr=ROBOT_LOG.open("w"), text=True)
    try:
        hardware = run_ironing(scenario, params, None, hardware=HardwareMode(
            startup_timeout_s=120.0, realtime_rate=realtime_rate,
            params=HardwareParams(status_timeout_s=status_timeout_s)))
    finally:
        robot.send_signal(2)  # SIGINT: the hardware-sim prints its timing and exits
        out, _ = robot.communicate(timeout=60)
    robot_timing = json.loads(out.strip().splitlines()[-1]) if out.strip() else {}
    rows["hardware"] = {"control_rate_hz": hardware["control_rate_hz"],
                        "real_time_factor": hardware["real_time_factor"],
                        "target_real_time_factor": realtime_rate,
                        "hardware_sim_real_time_factor": robot_timing.get("real_time_factor")}
    row = {"task": "ironing", "scenario": "wrinkled", "sim_time_s": duration_s,
           "status_timeout_s": status_timeout_s,
           "nominal_control_rate_hz_of_diagram_time": nominal_hz, **rows}
    print(f"{'ironing':12s} {'control Hz (wall)':>18s} {'task RTF':>9s} {'robot RTF':>10s}")
    for name, r in rows.items():
        robot_rtf = r.get("hardware_sim_real_time_factor")
        print(f"{name:12s} {r['control_rate_hz']:18.1f} {r['real_time_factor']:9.3f} "
              f"{robot_rtf if robot_rtf is not None else '':>10}")
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="bin_picking", help="task whose `default` runs")
    parser.add_argument("--commands", type=int, default=100)
    parser.add_argument("--control", action="store_true",
                        help="measure the ironing diagram's control rate instead (see above)")
    parser.add_argument("--control-duration", type=float, default=10.0)
    parser.add_argument("--realtime-rate", type=float, default=1.0)
    parser.add_argument("--status-timeout", type=float, default=0.25,
                        help="the task side's status timeout, s (the interface's default)")
    args = parser.parse_args()
    if args.control:
        _save(f"control_rate_{args.realtime_rate:g}", control_rate(
            args.control_duration, args.realtime_rate, args.status_timeout))
        return
    url = _loopback_url()
    url = hardware_lcm_url(DrakeLcmParams(lcm_url=url))  # as the station opens it
    overrides = f"{{lcm_buses: {{default: {{lcm_url: '{url}'}}}}}}"
    duration_s = 8.0 + 0.05 * args.commands
    robot = subprocess.Popen(
        [sys.executable, "-m", "diagrams.cli", "hardware-sim", "--scenario-file",
         str(scenario_file(args.scenario)), "--scenario-text", overrides,
         "--duration", str(duration_s)],
        cwd=REPO, env={**os.environ, "PYTHONPATH": str(REPO)},
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
    )
    lcm = DrakeLcm(url)
    statuses: list[tuple[float, lcmt_iiwa_status]] = []
    lcm.Subscribe("arm_STATUS", lambda data: statuses.append(
        (time.perf_counter(), lcmt_iiwa_status.decode(data))))
    deadline = time.monotonic() + 60.0
    while not statuses:
        if time.monotonic() > deadline or robot.poll() is not None:
            robot.kill()
            raise SystemExit("hardware-sim sent no arm_STATUS within 60 s")
        lcm.HandleSubscriptions(50)
    q0 = np.asarray(statuses[-1][1].joint_position_measured)
    latencies_ms = []
    first_counted = len(statuses)
    start = time.perf_counter()
    for k in range(1, args.commands + 1):
        q = q0 + 1e-3 * (k % 2) * np.ones_like(q0) + 1e-6 * k
        sent = time.perf_counter()
        lcm.Publish("arm_COMMAND", _command(q))
        seen = None
        while seen is None and time.perf_counter() - sent < 1.0:
            lcm.HandleSubscriptions(1)
            seen = next((t for t, m in statuses[-20:]
                         if np.allclose(m.joint_position_commanded, q, atol=1e-9)), None)
        if seen is not None:
            latencies_ms.append(1e3 * (seen - sent))
        while time.perf_counter() - sent < 0.05:
            lcm.HandleSubscriptions(1)
    wall_s = time.perf_counter() - start
    status_rate_hz = (len(statuses) - first_counted) / wall_s
    utimes = np.array([m.utime for _, m in statuses[first_counted:]])
    sim_span_s = (utimes[-1] - utimes[0]) * 1e-6
    # Status messages sent in the window (one per 5 ms of simulated time) that never arrived.
    lost_frac = 1.0 - (len(utimes) - 1) / max(1.0, sim_span_s / 0.005)
    out, _ = robot.communicate(timeout=120)
    timing = json.loads(out.strip().splitlines()[-1])
    lat = np.asarray(latencies_ms)
    row = {
        "scenario": args.scenario, "url": url,
        "commands": args.commands,
        "answered": len(latencies_ms),
        "latency_ms": {"median": round(float(np.median(lat)), 2),
                       "p95": round(float(np.percentile(lat, 95)), 2),
                       "max": round(float(lat.max()), 2)},
        "arm_status_rate_hz": round(status_rate_hz, 1),
        "sim_time_per_wall_time_in_window": round(sim_span_s / wall_s, 3),
        "arm_status_lost_frac": round(lost_frac, 4),
        "hardware_sim_real_time_factor": timing["real_time_factor"],
    }
    print(f"{'scenario':12s} {'answered':>9s} {'median ms':>10s} {'p95 ms':>7s} {'max ms':>7s} "
          f"{'status Hz':>10s} {'lost':>6s} {'window RTF':>11s} {'sim RTF':>8s}")
    print(f"{args.scenario:12s} {row['answered']:>4d}/{args.commands:<4d} "
          f"{row['latency_ms']['median']:10.2f} {row['latency_ms']['p95']:7.2f} "
          f"{row['latency_ms']['max']:7.2f} {status_rate_hz:10.1f} {lost_frac:6.3f} "
          f"{row['sim_time_per_wall_time_in_window']:11.3f} "
          f"{row['hardware_sim_real_time_factor']:8.3f}")
    _save("loopback", row)


def _save(key: str, row: dict) -> None:
    """Writes ``row`` under ``key`` of the results file, keeping the other part's figures."""
    results = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
    results.update({
        "benchmark": "hardware",
        "machine": {"processor": platform.processor() or platform.machine(),
                    "python": platform.python_version(), "cpus": os.cpu_count()},
        key: row,
    })
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()

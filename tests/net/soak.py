#!/usr/bin/python3
"""Soak: `quadtrack sim` and `quadtrack serve --status` as two processes over
ipc:// for SIM_SECONDS of simulated time on a walk that does not end sooner
(the paper's world, 11 m to the goal), while each process's resident set size
(VmRSS of /proc/PID/status) is sampled; memory must not grow with the length
of a run (docs/commands/serve.md, "Queues"). The baseline is each process's
RSS once the robot's clock passed BASELINE_SECONDS; afterwards neither may go
more than --bound-mb above it. A status client (as docs/examples/status_client.py)
reads the robot time and sends stop at SIM_SECONDS; serve must end by stop.

Paced (--speed X) the sim runs on its own clock and the server keeps up or
drops frames; the robot side's link figures (frames unanswered, commands
late and lost, frame-to-command delay, command period jitter) are printed
with the server's. --expect-dropped fails a run in which the server dropped
no frame (a run meant to outpace it).

Usage: soak.py QUADTRACK PROTOC REPO_ROOT [--sim-seconds S] [--baseline-seconds S]
               [--bound-mb MB] [--speed X] [--frame-rate HZ] [--trace-every S]
               [--limit-s S] [--expect-dropped]
CI runs a short one (tests/CMakeLists.txt); the 10-minute run and its figures
are in docs/commands/serve.md ("Soak").
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

WIRE_VERSION = 1


def rss_mb(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("binary")
    ap.add_argument("protoc")
    ap.add_argument("root")
    ap.add_argument("--sim-seconds", type=float, default=600.0)
    ap.add_argument("--baseline-seconds", type=float, default=60.0)
    ap.add_argument("--bound-mb", type=float, default=20.0)
    ap.add_argument("--speed", type=float, default=0.0, help="paced at X times real time (0: --lockstep)")
    ap.add_argument("--frame-rate", default="5", help="camera frames per robot second")
    ap.add_argument("--trace-every", type=float, default=60.0, help="print both RSS every this much robot time [s]")
    ap.add_argument("--limit-s", type=float, default=1800.0, help="wall-clock limit of the whole run")
    ap.add_argument("--expect-dropped", action="store_true",
                    help="fail unless serve dropped frames (the camera outpaced it, so its queue was full)")
    args = ap.parse_args()

    config = os.path.join(args.root, "examples", "config")
    with tempfile.TemporaryDirectory(prefix="quadtrack-soak-") as tmp:
        subprocess.run([args.protoc, f"--python_out={tmp}", f"-I{args.root}/src/net",
                        f"{args.root}/src/net/wire.proto"], check=True)
        sys.path.insert(0, tmp)
        import zmq  # Debian's python3-zmq
        import wire_pb2

        robot, status_endpoint = f"ipc://{tmp}/robot", f"ipc://{tmp}/status"
        common = ["--camera", f"{config}/ceiling_camera.yaml", "--robot", f"{config}/robot_physics.yaml", "--json"]
        pacing = ["--speed", str(args.speed)] if args.speed > 0 else ["--lockstep"]
        # --duration beyond the soak: the stop below ends it, not the sim's clock.
        sim = subprocess.Popen([args.binary, "sim", "--scenario", f"{config}/paper_scenario.yaml",
                                "--bind", robot, "--frame-rate", args.frame_rate, "--noise", "2", "--seed", "1",
                                "--duration", str(args.sim_seconds + 60)] + pacing + common,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        serve = subprocess.Popen([args.binary, "serve", "--connect", robot, "--status", status_endpoint] + common,
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        procs = {"sim": sim, "serve": serve}
        socket = zmq.Context.instance().socket(zmq.DEALER)
        socket.setsockopt(zmq.LINGER, 0)
        socket.connect(status_endpoint)
        poller = zmq.Poller()
        poller.register(socket, zmq.POLLIN)

        t0 = time.monotonic()
        last_hello = last_sample = 0.0
        robot_s = 0.0
        baseline, peak, last = {}, {}, {}
        samples = 0
        next_trace_s = 0.0
        stopped_by, sent_stop = None, False
        while time.monotonic() - t0 < args.limit_s and stopped_by is None:
            now = time.monotonic()
            if now - last_hello > 0.5:
                socket.send_multipart([b"hello", b""])
                last_hello = now
            if now - last_sample > 0.25:
                last_sample = now
                for name, p in procs.items():
                    m = rss_mb(p.pid)
                    if m is None:
                        continue
                    last[name] = m
                    if robot_s >= args.baseline_seconds:
                        baseline.setdefault(name, m)
                        peak[name] = max(peak.get(name, m), m)
                if robot_s >= args.baseline_seconds:
                    samples += 1
                if robot_s >= next_trace_s and len(last) == len(procs):
                    print(f"robot time {robot_s:6.1f} s, wall {now - t0:6.1f} s: "
                          + ", ".join(f"{n} {m:.1f} MB" for n, m in last.items()), flush=True)
                    next_trace_s += args.trace_every
            if any(p.poll() is not None for p in procs.values()):
                break
            if not poller.poll(100):
                continue
            kind, body = (socket.recv_multipart() + [b"", b""])[:2]
            if kind != b"status":
                continue
            st = wire_pb2.Status()
            st.ParseFromString(body)
            if st.version != WIRE_VERSION:
                continue
            robot_s = max(robot_s, st.stamp_s)
            if st.state == wire_pb2.Status.STOPPED:
                stopped_by = st.stopped_by
            elif robot_s >= args.sim_seconds and not sent_stop:
                stop = wire_pb2.Stop(version=WIRE_VERSION, session=1, sequence=1, reason="stop")
                socket.send_multipart([b"stop", stop.SerializeToString()])
                sent_stop = True
        wall = time.monotonic() - t0
        outputs = {}
        for name, p in procs.items():
            try:
                outputs[name] = p.communicate(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                outputs[name] = p.communicate()
        problems = []
        for name, p in procs.items():
            if p.returncode != 0:
                problems.append(f"{name} exited {p.returncode}: {outputs[name][1].strip()[-400:]}")
        if stopped_by != "stop":
            problems.append(f"the walk ended by {stopped_by!r} at robot time {robot_s:.1f} s, not by the soak's stop")
        if robot_s < args.sim_seconds:
            problems.append(f"robot time reached {robot_s:.1f} s of {args.sim_seconds:.0f} s in {wall:.0f} s")
        for name in procs:
            if name not in baseline:
                problems.append(f"{name}: no RSS sample after {args.baseline_seconds:.0f} s of robot time")
                continue
            growth = peak[name] - baseline[name]
            print(f"{name}: RSS {baseline[name]:.1f} MB at {args.baseline_seconds:.0f} s of robot time, "
                  f"peak {peak[name]:.1f} MB after it (+{growth:.1f} MB), last {last[name]:.1f} MB")
            if growth > args.bound_mb:
                problems.append(f"{name}: RSS grew {growth:.1f} MB after the baseline (bound {args.bound_mb:.0f} MB)")
        def stats(s):
            return "none" if s is None else f"p50 {s['p50']:.2f} ms, p99 {s['p99']:.2f} ms, max {s['max']:.2f} ms"
        try:
            serve_json = json.loads(outputs["serve"][0])
            sim_json = json.loads(outputs["sim"][0])
            print(f"robot time {robot_s:.1f} s in {wall:.1f} s wall ({robot_s / wall:.2f}x real time), "
                  f"{samples} RSS samples; serve: {serve_json['frames']} frames, "
                  f"{serve_json['frames_dropped']} dropped, {serve_json['commands']} commands, "
                  f"{serve_json['replans']} replans, latency p50 {serve_json['latency_ms']['p50']:.2f} ms "
                  f"p99 {serve_json['latency_ms']['p99']:.2f} ms max {serve_json['latency_ms']['max']:.2f} ms; "
                  f"sim: fell {sim_json['fell']}, {sim_json['frames']} frames, "
                  f"{sim_json['frames_unanswered']} unanswered, {sim_json['commands_received']} commands, "
                  f"{sim_json['commands_late']} late, {sim_json['commands_lost']} lost, "
                  f"{sim_json['watchdog_stops']} watchdog stops, "
                  f"real time factor {sim_json['real_time_factor']:.3f}; "
                  f"frame taken -> its commands in: {stats(sim_json['frame_to_command_ms'])}; "
                  f"command period jitter: {stats(sim_json['command_jitter_ms'])}")
            if args.expect_dropped and serve_json["frames_dropped"] == 0:
                problems.append("serve dropped no frame: the camera did not outpace it, so no queue was full")
        except (ValueError, KeyError) as e:
            problems.append(f"no summary JSON: {e}")
        for p in problems:
            print(p)
        return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/python3
"""The docs' Python status client (docs/examples/status_client.py) against a
real walk: sim and serve --status as processes, the client prints the pose,
asks for the world to be found again (redetect) and sends stop; serve must
find it once more, end with stopped_by "stop" and exit 0, and replay of its log
must give its commands byte for byte (the redetect is in the log).

Usage: python_client_test.py QUADTRACK_BINARY PROTOC REPO_ROOT
"""

import json
import os
import subprocess
import sys
import tempfile

LIMIT_S = 300


def main():
    binary, protoc, root = sys.argv[1:4]
    config = os.path.join(root, "examples", "config")
    with tempfile.TemporaryDirectory(prefix="quadtrack-client-") as tmp:
        subprocess.run([protoc, f"--python_out={tmp}", f"-I{root}/src/net", f"{root}/src/net/wire.proto"], check=True)
        robot, status = f"ipc://{tmp}/robot", f"ipc://{tmp}/status"
        common = ["--camera", f"{config}/ceiling_camera.yaml", "--robot", f"{config}/robot_physics.yaml", "--json"]
        sim = subprocess.Popen([binary, "sim", "--scenario", f"{config}/short_walk.yaml", "--bind", robot,
                                "--lockstep", "--frame-rate", "15"] + common, stdout=subprocess.PIPE, text=True)
        log = os.path.join(tmp, "log")
        serve = subprocess.Popen([binary, "serve", "--connect", robot, "--status", status, "--log", log] + common,
                                 stdout=subprocess.PIPE, text=True)
        env = dict(os.environ, PYTHONPATH=tmp)
        client = subprocess.run([sys.executable, f"{root}/docs/examples/status_client.py", status, "--redetect-after", "5",
                                 "--stop-after", "20",
                                 "--timeout", "60"], env=env, capture_output=True, text=True, timeout=LIMIT_S)
        serve_out, _ = serve.communicate(timeout=LIMIT_S)
        sim_out, _ = sim.communicate(timeout=LIMIT_S)
        problems = []
        if client.returncode != 0:
            problems.append(f"client exited {client.returncode}: {client.stderr}")
        lines = client.stdout.splitlines()
        if not any(l.startswith("status ") and "pose (" in l for l in lines):
            problems.append(f"client printed no pose: {client.stdout}")
        if "sent stop" not in lines or "stopped by stop" not in lines:
            problems.append(f"client did not stop the walk: {client.stdout}")
        summary = json.loads(serve_out)
        if serve.returncode != 0 or summary["stopped_by"] != "stop":
            problems.append(f"serve exited {serve.returncode}, stopped_by {summary['stopped_by']}")
        if json.loads(sim_out)["stop_reason"] != "stop":
            problems.append(f"sim: {sim_out}")
        if "sent redetect" not in lines or summary["redetections"] != 1:
            problems.append(f"the world was not found again: redetections {summary['redetections']}")
        with open(os.path.join(log, "events.csv")) as f:
            events = [l.strip().split(",", 1)[1] for l in f.readlines()[1:]]
        if events.count("redetect") != 1 or events.count("world_redetected") != 1:
            problems.append(f"events.csv: {events}")
        replayed = os.path.join(tmp, "replayed.csv")
        replay = subprocess.run([binary, "replay", log, "--commands", replayed] + common, capture_output=True,
                                text=True, timeout=LIMIT_S)
        with open(os.path.join(log, "commands.csv")) as a, open(replayed) as b:
            if replay.returncode != 0 or a.read() != b.read():
                problems.append(f"replay differs from the log's commands: {replay.stderr}")
        for p in problems:
            print(p)
        if not problems:
            print("python client: saw the pose, the world found again, stopped the walk;", lines[-1])
        return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())

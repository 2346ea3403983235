#!/usr/bin/python3
"""A status client of `quadtrack serve --status ENDPOINT` (docs/commands/serve.md).

Connects, says hello, prints the robot's pose from each status message, after
--redetect-after messages asks the server to find the goal and obstacles
again, and after --stop-after messages sends stop; exits when the server reports the walk
stopped (or after --timeout seconds without a message). Needs Debian's
python3-zmq and python3-protobuf, and wire_pb2.py generated from
src/net/wire.proto:

    protoc --python_out=DIR -Isrc/net src/net/wire.proto
    PYTHONPATH=DIR /usr/bin/python3 docs/examples/status_client.py ipc:///tmp/quadtrack-status
"""

import argparse
import os
import sys
import time

import zmq

import wire_pb2

WIRE_VERSION = 1


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("endpoint")
    parser.add_argument("--stop-after", type=int, default=0,
                        help="send stop after this many status messages (0: never)")
    parser.add_argument("--redetect-after", type=int, default=0,
                        help="ask the server to find the world again after this many status messages (0: never)")
    parser.add_argument("--timeout", type=float, default=30.0, help="seconds without a message before giving up")
    args = parser.parse_args()

    socket = zmq.Context.instance().socket(zmq.DEALER)
    socket.setsockopt(zmq.LINGER, 0)
    socket.connect(args.endpoint)
    session = int.from_bytes(os.urandom(8), "little") | 1
    sequence = 0
    received = 0
    last_hello = 0.0
    last_message = time.monotonic()
    poller = zmq.Poller()
    poller.register(socket, zmq.POLLIN)
    while time.monotonic() - last_message < args.timeout:
        if time.monotonic() - last_hello > 0.5:  # a server that (re)started learns about us
            socket.send_multipart([b"hello", b""])
            last_hello = time.monotonic()
        if not poller.poll(100):
            continue
        parts = socket.recv_multipart()
        last_message = time.monotonic()
        if len(parts) != 2 or parts[0] != b"status":
            continue
        status = wire_pb2.Status()
        status.ParseFromString(parts[1])
        if status.version != WIRE_VERSION:
            continue
        received += 1
        state = wire_pb2.Status.State.Name(status.state)
        print(f"status {status.sequence}: {state} pose ({status.x_m:.3f}, {status.y_m:.3f}) m "
              f"heading {status.heading_rad:.3f} rad, {status.distance_to_goal_m:.3f} m to the goal", flush=True)
        if status.state == wire_pb2.Status.STOPPED:
            print(f"stopped by {status.stopped_by}")
            return 0
        if args.redetect_after and received == args.redetect_after:
            sequence += 1
            redetect = wire_pb2.Redetect(version=WIRE_VERSION, session=session, sequence=sequence)
            socket.send_multipart([b"redetect", redetect.SerializeToString()])
            print("sent redetect", flush=True)
        if args.stop_after and received == args.stop_after:
            sequence += 1
            stop = wire_pb2.Stop(version=WIRE_VERSION, session=session, sequence=sequence, reason="stop")
            socket.send_multipart([b"stop", stop.SerializeToString()])
            print("sent stop", flush=True)
    print(f"no status message for {args.timeout} s", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())

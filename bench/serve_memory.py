#!/usr/bin/env python3
"""Memory of an `aippms serve` holding many sessions: the server's resident set (VmRSS) after creating N
planner sessions and playing K steps in each against `aippms world`, next to the same with no session.

    bench/serve_memory.py --aippms build/bin/aippms [--sessions 50] [--steps 20] [--set key=value ...]

Default: the main job (rover 10 x 10, gp belief, MCTS-DPW at the paper's settings). Prints one line per
count of sessions and the increase per session. Standard library only.
"""
import argparse
import json
import socket
import subprocess
import time


def start(aippms, command):
    process = subprocess.Popen([aippms, command, "--listen", "127.0.0.1:0"], stdout=subprocess.PIPE,
                               stderr=subprocess.DEVNULL, text=True)
    host, port = json.loads(process.stdout.readline())["listening"].rsplit(":", 1)
    connection = socket.create_connection((host, int(port)))
    reader = connection.makefile("r")

    def request(**fields):
        connection.sendall((json.dumps(fields) + "\n").encode())
        response = json.loads(reader.readline())
        if not response["ok"]:
            raise SystemExit(f"{command} {fields['op']}: {response['error']['message']}")
        return response
    return process, request


def resident_kb(pid):
    with open(f"/proc/{pid}/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--aippms", default="aippms")
    parser.add_argument("--sessions", type=int, default=50)
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--set", action="append", default=[])
    args = parser.parse_args()
    server, planner = start(args.aippms, "serve")
    world_process, world = start(args.aippms, "world")
    try:
        empty = resident_kb(server.pid)
        print(f"0 sessions: {empty / 1024:.1f} MB")
        for n in range(1, args.sessions + 1):
            p = planner(op="create", settings=args.set, seed=1, trial=n)["session"]
            w = world(op="create", settings=args.set, seed=1, trial=n)
            world_id = w["session"]
            for _ in range(args.steps):
                if w["done"]:
                    break
                action = planner(op="act", session=p)["action"]["index"]
                w = world(op="step", session=world_id, action=action)
                planner(op="observe", session=p, action=action, observation=w["observation"])
            if n in (1, 10, args.sessions):
                time.sleep(0.2)
                rss = resident_kb(server.pid)
                print(f"{n} sessions, {args.steps} steps each: {rss / 1024:.1f} MB "
                      f"({(rss - empty) / n:.0f} kB per session)")
    finally:
        for process in (server, world_process):
            process.terminate()
            process.wait(timeout=10)


if __name__ == "__main__":
    main()

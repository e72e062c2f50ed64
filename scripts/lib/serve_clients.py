#!/usr/bin/env python3
"""Several clients at once against one `aippms serve --listen` (for the sanitizer runs): each connection
creates tiger sessions and plays them, one client disconnects mid-request, and the server must answer
everyone and stop on SIGTERM. Exit status 0 if it did.

    scripts/lib/serve_clients.py AIPPMS [CLIENTS] [STEPS]
"""
import json
import signal
import socket
import subprocess
import sys
import threading


def main():
    aippms = sys.argv[1]
    clients = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    steps = int(sys.argv[3]) if len(sys.argv) > 3 else 10
    server = subprocess.Popen([aippms, "serve", "--listen", "127.0.0.1:0"], stdout=subprocess.PIPE, text=True)
    host, port = json.loads(server.stdout.readline())["listening"].rsplit(":", 1)
    failures = []

    def client(number):
        try:
            connection = socket.create_connection((host, int(port)))
            reader = connection.makefile("r")

            def request(**fields):
                connection.sendall((json.dumps(fields) + "\n").encode())
                response = json.loads(reader.readline())
                return response

            session = request(op="create", problem="tiger", seed=number)["session"]
            for i in range(steps):
                decision = request(op="act", session=session)
                if not decision["ok"]:
                    break
                observed = request(op="observe", session=session, action=decision["action"]["index"],
                                   observation="left" if i % 2 else "right")
                if not observed["ok"] or observed["done"]:
                    break
                bad = request(op="observe", session=session, action="fly", observation="left")
                if bad["ok"] or bad["error"]["code"] != "bad_action":
                    failures.append(f"client {number}: {bad}")
            if number == 0:
                connection.sendall(b'{"op":"act","sess')  # and gone
            connection.close()
        except Exception as error:  # noqa: BLE001 - any failure is the finding
            failures.append(f"client {number}: {error!r}")

    threads = [threading.Thread(target=client, args=(n,)) for n in range(clients)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    server.send_signal(signal.SIGTERM)
    status = server.wait(timeout=30)
    if status != 128 + signal.SIGTERM and status != -signal.SIGTERM:
        failures.append(f"the server exited with {status} on SIGTERM")
    for failure in failures:
        print(f"serve_clients: {failure}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

"""The simulated arm in its own process, on a TCP port: it outlives the host, as a real arm does.

``python -m brushbot.robot.sim.server --record moves.json [--query 'reset_on_open=0&…']`` prints
``listening 127.0.0.1:<port>``; the host connects with ``--port simnet://127.0.0.1:<port>``.
One client at a time; each connection is a port opening (a resetting board reboots, see
``reset_on_open``), the sheet and the pots survive. After each client leaves, the painted
movements, events and pot colours are written to ``--record`` (what a test of a killed host
checks), and ``moves <n>`` lines on stdout tell how far the job got.
A client line ``!fill <pot> <#hex>`` is the human filling a pot; it never reaches the firmware.
"""

from __future__ import annotations

import argparse
import json
import select
import socket
import sys

import serial

from brushbot.core.atomic import write_text
from brushbot.robot.sim import protocol_sim

NAME = "server"
REPORT_EVERY = 25


def record(path: str, connections: int) -> None:
    world = protocol_sim.entry(NAME)["world"]
    moves = [{"start": m.start.tolist(), "end": m.end.tolist(), "complete": m.complete,
              "color": m.color} for m in world.moves]
    doc = {"connections": connections, "moves": moves, "events": world.events,
           "pot_colors": world.pot_colors}
    write_text(path, json.dumps(doc) + "\n")


def serve_client(conn: socket.socket, query: str) -> None:
    ser = serial.serial_for_url(f"sim://{NAME}?{query}", timeout=0)
    buf, reported = b"", 0
    try:
        while True:
            readable, _, _ = select.select([conn], [], [], 0.002)
            if readable:
                data = conn.recv(4096)
                if not data:
                    return
                buf += data
                while b"\n" in buf:
                    line, buf = buf.split(b"\n", 1)
                    if line.startswith(b"!fill "):
                        _, pot, hex_color = line.decode().split()
                        ser.fill_pot(int(pot), hex_color)
                    elif line.startswith(b"!brush "):
                        ser.change_brush(float(line.decode().split()[1]))
                    else:
                        ser.write(line + b"\n")
            out = ser.read(ser.in_waiting or 1)
            if out:
                conn.sendall(out)
            n = protocol_sim.entry(NAME)["moves"]
            if n >= reported + REPORT_EVERY:
                reported = n
                print(f"moves {n}", flush=True)
    except (ConnectionError, OSError):
        return
    finally:
        ser.close()


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--record", required=True, help="JSON file the painted movements go to")
    ap.add_argument("--query", default="", help="sim:// options (png=…, reset_on_open=0, faults…)")
    args = ap.parse_args(argv)
    protocol_sim.install()
    srv = socket.create_server(("127.0.0.1", 0))
    print(f"listening 127.0.0.1:{srv.getsockname()[1]}", flush=True)
    connections = 0
    while True:
        conn, _ = srv.accept()
        connections += 1
        with conn:
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            serve_client(conn, args.query)
        record(args.record, connections)
        print(f"closed {connections}", flush=True)


if __name__ == "__main__":
    sys.exit(main())

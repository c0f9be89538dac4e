"""Drivers for the robot backend's tests: the reference one run as a subprocess, and bad ones
that each break one rule of rrg-robot/1 (run in a thread, or as a subprocess for the one that
kills itself). ``python robot_drivers.py KIND --object PATH`` serves KIND on a free TCP port
and prints the ready JSON line, as ``rrg driver serve --json`` does."""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from rrg_cli.backends.robot.address import Address, listen
from rrg_cli.backends.robot.protocol import encode
from rrg_cli.backends.robot.server import answer, serve
from rrg_cli.backends.robot.sim_driver import SimulatorDriver

ROOT = Path(__file__).resolve().parents[3]


class WrongVersion(SimulatorDriver):
    def hello(self):
        return {**super().hello(), "protocol": "rrg-robot/2"}


class OtherConfig(SimulatorDriver):
    def hello(self):
        return {**super().hello(), "config_hash": "0" * 64}


class MissingField(SimulatorDriver):
    """Its execute reply lacks the observation's 'reached_end'."""

    def execute(self, req):
        out = super().execute(req)
        del out["observation"]["reached_end"]
        return out


class LateHello(SimulatorDriver):
    def hello(self):
        time.sleep(3.0)
        return super().hello()


class LateExecute(SimulatorDriver):
    def execute(self, req):
        time.sleep(3.0)
        return super().execute(req)


class Forgetful(SimulatorDriver):
    """A new trial id for every connection: as if it had restarted."""

    def hello(self):
        out = super().hello()
        if self.trial is not None:
            self.trial += "x"
        return {**out, "trial": self.trial}


class Killer(SimulatorDriver):
    """SIGKILLs itself on receiving its second execute request: death mid-WRT."""

    executes = 0

    def execute(self, req):
        self.executes += 1
        if self.executes == 2:
            os.kill(os.getpid(), signal.SIGKILL)
        return super().execute(req)


KINDS = {"good": SimulatorDriver, "wrong-version": WrongVersion, "other-config": OtherConfig,
         "missing-field": MissingField, "late-hello": LateHello, "late-execute": LateExecute,
         "forgetful": Forgetful, "killer": Killer}


def one_sentence(err: str) -> str:
    """The one ``error:`` line of stderr, checked as the project's rule wants it: one sentence,
    the fix after '; ', no traceback. -> the sentence."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    body = lines[0][len("error: "):]
    assert body.endswith(".") and ". " not in body and "; " in body, body
    return body


def in_thread(handler) -> str:
    """Serve ``handler`` on a free TCP port from a daemon thread. -> its address."""
    sock, real = listen(Address(host="127.0.0.1", port=0))
    threading.Thread(target=serve, args=(sock, handler), daemon=True).start()
    return str(real)


def _raw_server(handler, on_execute, hung_up: threading.Event | None = None) -> str:
    """Serve ``handler`` from a thread, but let ``on_execute(conn, line) -> bool`` answer execute
    requests itself (False: the connection is closed after it, and ``hung_up`` set). -> the address."""
    sock, real = listen(Address(host="127.0.0.1", port=0))

    def run():
        while True:
            conn, _ = sock.accept()
            greeted, buffer, open_ = False, b"", True
            with conn:
                while open_ and (chunk := conn.recv(1 << 20)):
                    buffer += chunk
                    while open_ and b"\n" in buffer:
                        line, _, buffer = buffer.partition(b"\n")
                        if b'"execute"' in line:
                            open_ = on_execute(conn, line, greeted)
                            continue
                        out, greeted = answer(handler, line, greeted)
                        conn.sendall(encode(out))
            if hung_up is not None and not open_:
                hung_up.set()

    threading.Thread(target=run, daemon=True).start()
    return str(real)


def garbage_after_hello(handler) -> str:
    """A driver that answers hello and reset properly, then replies to execute with a line that
    is not JSON. -> its address."""
    def garbage(conn, line, greeted):
        conn.sendall(b"{'observation': oops\n")
        return True

    return _raw_server(handler, garbage)


def hangs_up_after_execute(handler) -> tuple[str, threading.Event]:
    """A driver whose connection drops after each execute reply (a flaky network). -> its
    address, and an event set once it has hung up."""
    def reply_and_hang_up(conn, line, greeted):
        out, _ = answer(handler, line, greeted)
        conn.sendall(encode(out))
        return False

    hung_up = threading.Event()
    return _raw_server(handler, reply_and_hang_up, hung_up), hung_up


def start_subprocess(args: list[str], env: dict | None = None) -> tuple[subprocess.Popen, str]:
    """A driver process started with ``args`` (after the interpreter); its address from the
    ready JSON line it prints on stdout."""
    env = dict(os.environ if env is None else env)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    proc = subprocess.Popen([sys.executable, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, cwd=str(ROOT))
    line = proc.stdout.readline()
    if not line:
        proc.kill()
        raise RuntimeError(f"the driver did not start: {proc.stderr.read()[-2000:]}")
    return proc, json.loads(line)["listening"]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("kind", choices=sorted([*KINDS, "not-json"]))
    ap.add_argument("--object", required=True)
    ap.add_argument("--sim", default="geometric")
    args = ap.parse_args()
    from rrg_cli.core.object_config import load_object

    if args.kind == "not-json":
        print(json.dumps({"listening": garbage_after_hello(SimulatorDriver(args.sim, load_object(args.object)))}),
              flush=True)
        threading.Event().wait()  # the server runs in its thread until the process is stopped
    handler = KINDS[args.kind](args.sim, load_object(args.object))
    sock, real = listen(Address(host="127.0.0.1", port=0))
    print(json.dumps({"listening": str(real)}), flush=True)
    serve(sock, handler)


if __name__ == "__main__":
    main()

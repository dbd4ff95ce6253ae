#!/usr/bin/env python3
"""Reference measurement device for the metrobot measurement service, protocol v1.

See docs/PROTOCOL.md. Standard library only; runs with any python3 >= 3.7.

    python3 reference_device.py --port 0 --name fake-sensor --settle 0.2

With --port 0 the operating system picks a free port; the first line on stdout
is then `LISTENING <port>` (always printed, whatever --port). One client is
served at a time; a client may send many requests on one connection and may
reconnect at will.

Each measurement writes one small JSON data file into the request's data_dir,
named wp_<waypoint:05d>_a<attempt>_t<try>.json (the request and a fake
reading), atomically (temporary name, fsync, rename, directory fsync), and
reports its SHA-256. When launched by metrobot (METROBOT_LAUNCHED=1 in the
environment) it exits as soon as its stdin reaches EOF, i.e. when metrobot is
gone even if it was killed.

Fault injection (for the tests; counts are over measure requests received by
this process, across connections):
    --delay S            answer every measure request S seconds late
    --delay-count N      ... but only the first N requests (default: all)
    --die-after N        exit abruptly (no reply) on receiving request N+1
    --garbage-after N    from request N+1 on, reply with garbage (--garbage-kind)
    --garbage-kind K     text (a non-JSON line) | wrong-id | missing-status
    --fail-every K       every K-th request answers status "failed"
    --lie-hash           report a wrong sha256 for the data file
    --protocol-version V announce version V in the hello (mismatch tests)
    --log FILE           append every received message (one JSON per line)
"""
import argparse
import hashlib
import json
import math
import os
import socket
import sys
import threading
import time

PROTOCOL = "metrobot-measure"
VERSION = 1
MAX_LINE = 1 << 20  # 1 MiB, as in the protocol


def parse_args(argv):
    p = argparse.ArgumentParser(description="metrobot reference measurement device (protocol v1)")
    p.add_argument("--host", default="127.0.0.1", help="loopback address to bind (127.0.0.1 or ::1)")
    p.add_argument("--port", type=int, default=0, help="TCP port, 0 = pick a free one")
    p.add_argument("--name", default="reference-device")
    p.add_argument("--settle", type=float, default=0.0, help="settle time announced in the hello, s")
    p.add_argument("--delay", type=float, default=0.0)
    p.add_argument("--delay-count", type=int, default=-1)
    p.add_argument("--die-after", type=int, default=-1)
    p.add_argument("--garbage-after", type=int, default=-1)
    p.add_argument("--garbage-kind", choices=["text", "wrong-id", "missing-status"], default="text")
    p.add_argument("--fail-every", type=int, default=0)
    p.add_argument("--lie-hash", action="store_true")
    p.add_argument("--protocol-version", type=int, default=VERSION)
    p.add_argument("--log", default="")
    return p.parse_args(argv)


def write_atomic(path, data):
    directory = os.path.dirname(path)
    tmp = os.path.join(directory, ".%s.tmp.%d" % (os.path.basename(path), os.getpid()))
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    try:
        view = memoryview(data)
        while view:
            n = os.write(fd, view)
            view = view[n:]
        os.fsync(fd)
    finally:
        os.close(fd)
    os.replace(tmp, path)
    dfd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(dfd)
    finally:
        os.close(dfd)


class Device:
    def __init__(self, args):
        self.args = args
        self.count = 0  # measure requests received
        self.log = open(args.log, "a", encoding="utf-8") if args.log else None

    def record(self, msg):
        if self.log:
            self.log.write(json.dumps(msg, sort_keys=True) + "\n")
            self.log.flush()
            os.fsync(self.log.fileno())

    def hello(self, msg):
        """Always answers with this device's own hello; closes if the client speaks another version."""
        reply = {"type": "hello", "protocol": PROTOCOL, "version": self.args.protocol_version,
                 "device": self.args.name, "settle_time_s": self.args.settle}
        mismatch = msg.get("protocol") != PROTOCOL or msg.get("version") != self.args.protocol_version
        return reply, mismatch

    def measure(self, msg):
        a = self.args
        self.count += 1
        n = self.count
        if 0 <= a.die_after < n:
            os._exit(3)  # abrupt: no reply, no cleanup
        if a.delay > 0 and (a.delay_count < 0 or n <= a.delay_count):
            time.sleep(a.delay)
        rid = msg.get("id")
        if 0 <= a.garbage_after < n:
            if a.garbage_kind == "text":
                return "this is not JSON {{{"
            if a.garbage_kind == "wrong-id":
                return {"type": "result", "id": (rid if isinstance(rid, int) else 0) + 1000, "status": "ok",
                        "files": [], "metadata": {}}
            return {"type": "result", "id": rid, "files": [], "metadata": {}}
        if a.fail_every > 0 and n % a.fail_every == 0:
            return {"type": "result", "id": rid, "status": "failed", "files": [], "metadata": {},
                    "message": "injected failure on request %d" % n}
        try:
            wp = int(msg["waypoint"])
            attempt = int(msg.get("attempt", 1))
            tr = int(msg.get("try", 1))
            data_dir = msg["data_dir"]
            T = msg["pose"]["T_base_tool"]
            if not os.path.isabs(data_dir):
                raise ValueError("data_dir must be absolute")
            os.makedirs(data_dir, exist_ok=True)
            # Fake reading: the tool position in mm plus a deterministic wiggle.
            p = [T[0][3], T[1][3], T[2][3]]
            reading = {"position_mm": [1000.0 * v for v in p],
                       "signal": math.sin(wp + 0.1 * sum(msg.get("joints", [])))}
            rel = "wp_%05d_a%d_t%d.json" % (wp, attempt, tr)
            content = json.dumps({"device": a.name, "request": msg, "reading": reading},
                                 sort_keys=True, indent=1).encode("utf-8") + b"\n"
            write_atomic(os.path.join(data_dir, rel), content)
        except (KeyError, TypeError, ValueError, IndexError, OSError) as e:
            return {"type": "result", "id": rid, "status": "failed", "files": [], "metadata": {},
                    "message": "bad request or write error: %s" % e}
        digest = hashlib.sha256(content).hexdigest()
        if a.lie_hash:
            digest = hashlib.sha256(content + b"lie").hexdigest()
        return {"type": "result", "id": rid, "status": "ok", "files": [{"path": rel, "sha256": digest}],
                "metadata": {"device": a.name, "pid": os.getpid(), "request_number": n, "reading": reading}, "message": ""}

    def serve(self, conn):
        buf = b""
        while True:
            chunk = conn.recv(65536)
            if not chunk:
                return
            buf += chunk
            while b"\n" in buf:
                line, buf = buf.split(b"\n", 1)
                if not line.strip():
                    continue
                try:
                    msg = json.loads(line.decode("utf-8"))
                    if not isinstance(msg, dict):
                        raise ValueError("not an object")
                except (ValueError, UnicodeDecodeError) as e:
                    send(conn, {"type": "error", "message": "malformed message: %s" % e})
                    continue
                self.record(msg)
                kind = msg.get("type")
                close = False
                if kind == "hello":
                    reply, close = self.hello(msg)
                elif kind == "measure":
                    reply = self.measure(msg)
                elif kind == "bye":
                    return
                else:
                    reply = {"type": "error", "message": "unknown message type %r" % kind}
                send(conn, reply)
                if close:
                    return
            if len(buf) > MAX_LINE:
                send(conn, {"type": "error", "message": "line longer than 1 MiB"})
                return


def send(conn, reply):
    data = reply if isinstance(reply, str) else json.dumps(reply, separators=(",", ":"))
    try:
        conn.sendall(data.encode("utf-8") + b"\n")
    except OSError:
        pass  # the client went away (e.g. it timed out); it will reconnect


def main(argv):
    args = parse_args(argv)
    if args.host not in ("127.0.0.1", "::1", "localhost"):
        sys.stderr.write("reference_device: refusing to listen on non-loopback host %r\n" % args.host)
        return 2
    family = socket.AF_INET6 if ":" in args.host else socket.AF_INET
    srv = socket.socket(family, socket.SOCK_STREAM)
    srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    srv.bind((args.host, args.port))
    srv.listen(4)
    sys.stdout.write("LISTENING %d\n" % srv.getsockname()[1])
    sys.stdout.flush()
    dev = Device(args)
    if os.environ.get("METROBOT_LAUNCHED") == "1":
        # Launched by metrobot: stdin is a pipe it holds; EOF means metrobot is gone.
        def watch_stdin():
            try:
                while sys.stdin.buffer.read(4096):
                    pass
            except OSError:
                pass
            os._exit(0)
        threading.Thread(target=watch_stdin, daemon=True).start()
    while True:
        conn, _ = srv.accept()
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        try:
            dev.serve(conn)
        except OSError:
            pass
        finally:
            conn.close()


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except KeyboardInterrupt:
        sys.exit(0)

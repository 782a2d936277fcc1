"""The bounded soak behind scripts/chaos.sh (loopback only, under 3 minutes).

Two `dcr serve` nodes share one PostgreSQL schema through a TCP proxy this script controls.
While a submitter posts jobs (each with its own Idempotency-Key, retried with the same key
until it is accepted), the script holds idle connections, trickles headers on others, probes
/healthz on both nodes, `kill -9`s one node and restarts it, then partitions the database
(the proxy holds every byte) and refuses it (the proxy closes every connection). At the end
every accepted job must have succeeded exactly once.

    python3 scripts/chaos.py DCR_BIN PG_URL SCHEMA_URL
"""

import http.client
import json
import os
import select
import socket
import subprocess
import sys
import tempfile
import threading
import time
import uuid

BIN, PG_URL, SCHEMA_URL = sys.argv[1], sys.argv[2], sys.argv[3]
SOAK_S = float(os.environ.get("CHAOS_SOAK_S", "90"))
JOB = json.dumps({"preset": "paper", "analysis": False, "sample_rate_hz": 2000})
stop = threading.Event()
lock = threading.Lock()


# ---------------------------------------------------------------------------------------
# The proxy: pass, blackhole (hold every byte) or refuse (close every connection).

class Proxy:
    def __init__(self, upstream):
        self.upstream = upstream
        self.mode = "pass"
        self.sock = socket.socket()
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(256)
        self.port = self.sock.getsockname()[1]
        threading.Thread(target=self.accept, daemon=True).start()

    def accept(self):
        while True:
            client, _ = self.sock.accept()
            if self.mode == "refuse":
                client.close()
                continue
            threading.Thread(target=self.serve, args=(client,), daemon=True).start()

    def serve(self, client):
        while self.mode == "blackhole":
            time.sleep(0.05)
        if self.mode == "refuse":
            client.close()
            return
        try:
            server = socket.create_connection(self.upstream, timeout=5)
        except OSError:
            client.close()
            return
        pair = {client: server, server: client}
        try:
            while True:
                if self.mode == "refuse":
                    break
                ready, _, _ = select.select(list(pair), [], [], 0.1)
                if self.mode != "pass":
                    continue  # hold the bytes: the kernel buffers them until we read
                done = False
                for s in ready:
                    data = s.recv(65536)
                    if not data:
                        done = True
                        break
                    pair[s].sendall(data)
                if done:
                    break
        except OSError:
            pass
        client.close()
        server.close()


# ---------------------------------------------------------------------------------------
# Nodes

def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


class Node:
    def __init__(self, name, database, logdir):
        self.name, self.database, self.logdir = name, database, logdir
        self.port = free_port()
        self.proc = None

    def start(self):
        log = open(os.path.join(self.logdir, f"{self.name}.log"), "a")
        env = {k: v for k, v in os.environ.items() if not k.startswith("DCR_")}
        self.proc = subprocess.Popen(
            [BIN, "serve", "--bind", f"127.0.0.1:{self.port}", "--database", self.database,
             "--node", self.name, "--workers", "2", "--lease-s", "2",
             "--db-acquire-timeout-s", "2", "--max-connections", "200",
             "--header-read-timeout-s", "3"],
            stdout=log, stderr=log, env=env)
        deadline = time.time() + 30
        while time.time() < deadline:
            if request(self.port, "GET", "/healthz", timeout=1)[0] == 200:
                return
            time.sleep(0.1)
        raise SystemExit(f"node {self.name} did not start; see {self.logdir}")

    def kill9(self):
        self.proc.kill()
        self.proc.wait()


def request(port, method, path, body=None, headers=None, timeout=10):
    try:
        c = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout)
        c.request(method, path, body=body, headers=headers or {})
        r = c.getresponse()
        data = r.read()
        c.close()
        return r.status, data
    except (OSError, http.client.HTTPException):
        return None, b""


# ---------------------------------------------------------------------------------------
# Load, idle and slow connections, probes

accepted = {}  # idempotency key -> job id
worst_healthz = [0.0, ""]
counts = {"posts": 0, "503": 0, "other": 0}


def submitter(nodes):
    i = 0
    while not stop.is_set():
        key = f"chaos-{uuid.uuid4()}"
        deadline = time.time() + 60
        while not stop.is_set() and time.time() < deadline:
            node = nodes[i % len(nodes)]
            i += 1
            status, data = request(node.port, "POST", "/v1/jobs", JOB,
                                   {"content-type": "application/json", "idempotency-key": key})
            with lock:
                counts["posts"] += 1
            if status == 202:
                with lock:
                    accepted[key] = json.loads(data)["id"]
                break
            with lock:
                counts["503" if status == 503 else "other"] += 1
            time.sleep(0.2)
        time.sleep(0.05)


def idle_holder(nodes):
    while not stop.is_set():
        socks = []
        for node in nodes:
            for _ in range(150):
                try:
                    socks.append(socket.create_connection(("127.0.0.1", node.port), timeout=1))
                except OSError:
                    pass
        time.sleep(4)
        for s in socks:
            s.close()


def trickler(nodes):
    while not stop.is_set():
        socks = []
        for node in nodes:
            for _ in range(10):
                try:
                    s = socket.create_connection(("127.0.0.1", node.port), timeout=1)
                    s.sendall(b"GET /healthz HTTP/1.1\r\nhost: x\r\nx-slow: ")
                    socks.append(s)
                except OSError:
                    pass
        for _ in range(10):
            for s in socks:
                try:
                    s.sendall(b"a")
                except OSError:
                    pass
            time.sleep(1)
        for s in socks:
            s.close()


def prober(nodes):
    while not stop.is_set():
        for node in nodes:
            if node.proc is None or node.proc.poll() is not None:
                continue
            t = time.time()
            status, _ = request(node.port, "GET", "/healthz", timeout=30)
            took = time.time() - t
            with lock:
                if status == 200 and took > worst_healthz[0]:
                    worst_healthz[0], worst_healthz[1] = took, node.name
        time.sleep(0.2)


def main():
    upstream = PG_URL.split("@", 1)[1].split("/", 1)[0]
    host, port = upstream.rsplit(":", 1)
    proxy = Proxy((host, int(port)))
    database = SCHEMA_URL.replace(upstream, f"127.0.0.1:{proxy.port}", 1)
    logdir = tempfile.mkdtemp(prefix="dcr-chaos-")
    nodes = [Node("c1", database, logdir), Node("c2", database, logdir)]
    for n in nodes:
        n.start()
    started = time.time()
    threads = [threading.Thread(target=f, args=(nodes,), daemon=True)
               for f in (submitter, submitter, idle_holder, trickler, prober)]
    for t in threads:
        t.start()

    def at(s):
        while time.time() - started < s:
            time.sleep(0.1)

    at(SOAK_S * 0.25)
    print(f"[{time.time() - started:5.1f} s] kill -9 {nodes[0].name}", flush=True)
    nodes[0].kill9()
    time.sleep(3)
    nodes[0].start()
    print(f"[{time.time() - started:5.1f} s] {nodes[0].name} restarted", flush=True)
    at(SOAK_S * 0.5)
    print(f"[{time.time() - started:5.1f} s] database partitioned for 8 s", flush=True)
    proxy.mode = "blackhole"
    time.sleep(8)
    print(f"[{time.time() - started:5.1f} s] database refusing for 5 s", flush=True)
    proxy.mode = "refuse"
    time.sleep(5)
    proxy.mode = "pass"
    print(f"[{time.time() - started:5.1f} s] database back", flush=True)
    at(SOAK_S)
    stop.set()
    time.sleep(1)

    # Every accepted job must finish: wait (bounded) for the queue to drain.
    ids = dict(accepted)
    deadline = time.time() + 60
    finished = {}
    while time.time() < deadline:
        finished = {}
        for key, jid in ids.items():
            status, data = request(nodes[1].port, "GET", f"/v1/jobs/{jid}", timeout=10)
            if status == 200:
                finished[jid] = json.loads(data)["status"]
        if sum(1 for s in finished.values() if s in ("succeeded", "failed", "cancelled")) == len(ids):
            break
        time.sleep(1)
    succeeded = sum(1 for s in finished.values() if s == "succeeded")
    lost = len(ids) - len(finished)
    unfinished = sum(1 for s in finished.values() if s not in ("succeeded", "failed", "cancelled"))
    failed = sum(1 for s in finished.values() if s == "failed")
    # Duplicates: a key that made more than one job, or a job no client was told about.
    out = subprocess.run(
        ["psql", SCHEMA_URL, "-tAc", "SELECT COUNT(*) - COUNT(DISTINCT idempotency_key) FROM jobs"],
        capture_output=True, text=True)
    duplicated = int(out.stdout.strip() or "0") if out.returncode == 0 else -1
    for n in nodes:
        if n.proc and n.proc.poll() is None:
            n.proc.terminate()
    for n in nodes:
        if n.proc:
            n.proc.wait(timeout=30)
    print(f"soak {time.time() - started:.0f} s: posts {counts['posts']} "
          f"(503 {counts['503']}, other errors {counts['other']})")
    print(f"jobs accepted {len(ids)}, succeeded {succeeded}, failed {failed}, "
          f"unfinished {unfinished}, lost {lost}, duplicated {duplicated}")
    print(f"worst /healthz latency {worst_healthz[0]:.3f} s ({worst_healthz[1]}); logs in {logdir}")
    ok = lost == 0 and duplicated == 0 and unfinished == 0 and succeeded == len(ids)
    sys.exit(0 if ok else 1)


main()

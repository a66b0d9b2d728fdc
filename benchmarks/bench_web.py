"""Load on a served study: many participants at once, on loopback (bounded, stops by itself).

Starts ``cspace-assist study serve`` in a process of its own on 127.0.0.1, then runs one
scripted participant alone (the baseline) and ``--participants`` at once. Each agrees, begins
and does one C-space trial of ``--seconds``: it sends an input at 20 Hz (an arrow key pressed
and let go in turn, each stamped with its time), reads every frame, and checks the trace the
frames carry: each frame's new samples must follow the last (none lost, none reordered).
Printed: inputs, frames, input-to-frame latency (p50, p95, max; a stamped input to the frame
that echoes it), the frames' spacing while the trial ticks (p95; a tick every 50 ms, and a
frame after each input), samples lost or reordered, and the server's memory (RSS) before,
after and per participant; the ratios of the crowd's latency and spacing to the baseline's.

    python benchmarks/bench_web.py                      # 20 participants, 60 s
    python benchmarks/bench_web.py --participants 5 --seconds 10

Needs the web extra and websockets (``pip install '.[test]'``).
"""

from __future__ import annotations

import argparse
import asyncio
import http.client
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import websockets

from cspace_assist.apps.web_server import free_port


def rss_mib(pid: int) -> float:
    """Return a process's resident memory, MiB (Linux)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def enrol(port: int, participant: str) -> str:
    """Open the study's page as ``participant``, agree and begin; return the session cookie."""
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    connection.request("GET", f"/?participant={participant}")
    response = connection.getresponse()
    response.read()
    cookie = response.getheader("set-cookie").split(";")[0]
    for path in ("/agree", "/begin"):
        connection.request("POST", path, headers={"Cookie": cookie})
        answer = connection.getresponse()
        answer.read()
        if answer.status != 200:
            raise RuntimeError(f"{path}: {answer.status}")
    connection.close()
    return cookie


async def participant(port: int, name: str, seconds: float) -> dict:
    """Run one scripted participant's trial; return what it measured."""
    cookie = await asyncio.to_thread(enrol, port, name)
    latencies, spacing, lost, frames, sent = [], [], 0, 0, 0
    samples = None  # the trace's samples received so far
    async with websockets.connect(f"ws://127.0.0.1:{port}/ws",
                                  additional_headers={"Cookie": cookie},
                                  max_size=2**24) as ws:
        done = asyncio.Event()

        async def read() -> None:
            nonlocal lost, frames, samples
            last = None
            async for raw in ws:
                frame = json.loads(raw)
                now = time.perf_counter()
                if frame.get("type") == "done":
                    done.set()
                    return
                frames += 1
                if "stamp" in frame:
                    latencies.append(now * 1000 - frame["stamp"])
                if frame.get("ticking") and not frame.get("over") and last is not None:
                    spacing.append(now - last)
                last = now
                start = frame["trace_from"]
                if samples is not None and start not in (0, samples):
                    lost += 1
                samples = start + len(frame["trace"])
                if frame.get("over"):
                    await ws.send(json.dumps({"type": "key", "key": "space"}))

        reader = asyncio.create_task(read())
        end = time.perf_counter() + seconds + 1.0
        k = 0
        while time.perf_counter() < end and not done.is_set():
            kind = "key" if k % 2 == 0 else "keyup"
            await ws.send(json.dumps({"type": kind, "key": ("right", "up")[k // 2 % 2],
                                      "stamp": time.perf_counter() * 1000}))
            sent += 1
            k += 1
            await asyncio.sleep(0.05)
        await asyncio.wait_for(done.wait(), timeout=seconds + 30)
        reader.cancel()
    return {"latencies": latencies, "spacing": spacing, "lost": lost, "frames": frames,
            "sent": sent}


def percentile(values: list[float], q: float) -> float:
    """Return the q-th percentile (0..100) of the values, nearest rank."""
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, max(0, round(q / 100 * len(ordered)) - 1))]


async def crowd(port: int, names: list[str], seconds: float) -> list[dict]:
    return await asyncio.gather(*(participant(port, n, seconds) for n in names))


def report(label: str, results: list[dict]) -> tuple[float, float]:
    latencies = [x for r in results for x in r["latencies"]]
    spacing = [x for r in results for x in r["spacing"]]
    p95, tick = percentile(latencies, 95), percentile(spacing, 95) * 1000
    print(f"{label}: {len(results)} participants, {sum(r['sent'] for r in results)} inputs, "
          f"{sum(r['frames'] for r in results)} frames; latency p50 "
          f"{statistics.median(latencies):.1f} ms, p95 {p95:.1f} ms, max "
          f"{max(latencies):.1f} ms; frame spacing while ticking p95 {tick:.1f} ms; "
          f"samples lost or reordered {sum(r['lost'] for r in results)}")
    return p95, tick


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--participants", type=int, default=20)
    parser.add_argument("--seconds", type=float, default=60.0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        protocol = Path(folder) / "study.json"
        protocol.write_text(json.dumps({
            "format": "cspace-assist/study@1", "name": "load", "tasks": ["open"],
            "conditions": ["cspace"], "time_limit_s": args.seconds}))
        port = free_port()
        server = subprocess.Popen([sys.executable, "-m", "cspace_assist", "study", "serve",
                                   str(protocol), "--out", f"{folder}/out", "--port",
                                   str(port)], stdout=subprocess.PIPE, text=True)
        try:
            server.stdout.readline()  # it says where it serves once it has started
            time.sleep(0.5)
            before = rss_mib(server.pid)
            alone = report("alone", asyncio.run(crowd(port, ["B0"], args.seconds)))
            names = [f"L{k}" for k in range(args.participants)]
            many = report("at once", asyncio.run(crowd(port, names, args.seconds)))
            after = rss_mib(server.pid)
            print(f"server memory: {before:.0f} MiB before, {after:.0f} MiB after, "
                  f"{(after - before) / (args.participants + 1):.1f} MiB a participant")
            print(f"ratios at once / alone: latency p95 {many[0] / alone[0]:.2f}, frame "
                  f"spacing p95 {many[1] / alone[1]:.2f}")
            files = sorted(Path(folder, "out").glob("*/0*.json"))
            print(f"trial files written: {len(files)} of {args.participants + 1}")
        finally:
            server.terminate()
            server.wait(timeout=30)


if __name__ == "__main__":
    main()

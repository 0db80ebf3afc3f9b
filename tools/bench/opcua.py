"""OPC UA figures: reads per second from one client, and what a subscribed client costs
the capsule cycle.

``reads``: one asyncua client reads single values (one request each) and whole batches
from our server serving :class:`~tools.hmi_demo.demo_plc.DemoPlc`, and the same from asyncua's
bare server holding as many plain variables, in the same run.

``disturbance``: the capsule project on the real clock with its simulated machine,
once without OPC UA, once with the server and one client subscribed to
``monitored_items`` items (every PLC variable, repeated) at ``publish_ms``, in another
process as a SCADA client would be; the value age at the client (source timestamp to
arrival) is taken from the notifications.
Both runs count only after ``warmup_s``.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from hmi.opcua.server import OpcUaServer
from hmi.opcua.settings import OpcUaSettings
from tools.bench.hmi import WATCHDOG_WARN
from tools.bench.window import KEYS, measure_window, simulated_plc
from tools.hmi_demo.demo_plc import DemoPlc

CAPSULE = Path(__file__).resolve().parents[2] / "io_config" / "capsule_tracking.yaml"


async def _read_rates(url: str, nodeids: list[Any], seconds: float) -> dict[str, float]:
    """Single reads per second and values per second in batches, from one client."""
    from asyncua import Client

    async with Client(url, timeout=10.0) as client:
        nodes = [client.get_node(n) for n in nodeids]
        count, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            await nodes[count % len(nodes)].read_value()
            count += 1
        single = count / (time.perf_counter() - t0)
        batches, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            await client.read_values(nodes)
            batches += 1
        wall = time.perf_counter() - t0
    return {"single_reads_per_s": round(single, 1),
            "batch_size": len(nodes),
            "batch_values_per_s": round(batches * len(nodes) / wall, 1)}


async def _bare_server_rates(n_vars: int, seconds: float) -> dict[str, float]:
    from asyncua import Server

    server = Server()
    await server.init()
    server.set_endpoint("opc.tcp://127.0.0.1:0/")
    idx = await server.register_namespace("urn:bench:bare")
    folder = await server.nodes.objects.add_folder(idx, "bench")
    nodeids = [(await folder.add_variable(idx, f"v{i}", float(i))).nodeid for i in range(n_vars)]
    async with server:
        port = server.bserver.port
        return await _read_rates(f"opc.tcp://127.0.0.1:{port}/", nodeids, seconds)


def bench_reads(seconds: float = 3.0) -> dict[str, Any]:
    """Reads per second from one client: our server (DemoPlc) beside asyncua's bare one."""
    from asyncua import ua

    view = DemoPlc()
    with OpcUaServer(view, OpcUaSettings("bench", port=0)) as server:
        idx = server.namespace_index
        names = sorted(view.variable_info())
        ours = asyncio.run(_read_rates(server.url, [ua.NodeId(n, idx) for n in names],
                                       seconds))
    bare = asyncio.run(_bare_server_rates(len(names), seconds))
    return {"seconds_each": seconds, "variables": len(names), "plc_server": ours,
            "bare_asyncua_server": bare,
            "note": "client and server in one process on the same host, loopback"}


@contextlib.contextmanager
def _subscriber(url: str, names: list[str], items: int, publish_ms: float
                ) -> Iterator[subprocess.Popen[str]]:
    """The subscribing client in its own process (see :mod:`tools.bench.opcua_client`)."""
    root = Path(__file__).resolve().parents[2]
    proc = subprocess.Popen(
        [sys.executable, "-m", "tools.bench.opcua_client", url,
         "urn:capsule-plc:capsule-tracking", str(items), str(publish_ms), *names],
        cwd=root, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline().strip()
        if line != "ready":
            raise RuntimeError(f"the OPC UA client did not subscribe (said {line!r})")
        yield proc
    finally:
        if proc.poll() is None:
            with contextlib.suppress(OSError):
                assert proc.stdin is not None
                proc.stdin.write("stop\n")
                proc.stdin.flush()
            try:
                proc.wait(30.0)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def _client_result(proc: subprocess.Popen[str]) -> dict[str, Any]:
    assert proc.stdin is not None and proc.stdout is not None
    proc.stdin.write("stop\n")
    proc.stdin.flush()
    result: dict[str, Any] = json.loads(proc.stdout.readline())
    return result


def _run_once(duration_s: float, warmup_s: float, with_opcua: bool, items: int,
              publish_ms: float) -> dict[str, Any]:
    out: dict[str, Any] = {}
    with contextlib.ExitStack() as stack:
        project, plc = stack.enter_context(simulated_plc(str(CAPSULE), [WATCHDOG_WARN],
                                                         "intestine"))
        client: subprocess.Popen[str] | None = None
        if with_opcua:
            from hmi.comm.host import CommProcessHost
            from hmi.comm.server_spec import ServerSpec

            snapshot_s = float(project.section("plc").get("snapshot_interval_ms", 50.0)) / 1e3
            settings = OpcUaSettings.from_settings({"port": 0}, "capsule-tracking",
                                                  snapshot_interval_s=snapshot_s)
            # As `plc run --opcua` serves it: in a communication process of its own.
            host = CommProcessHost(plc, [ServerSpec(
                "opcua", "hmi.opcua.server:make_opcua_server", {"settings": settings})],
                name="opcua")
            url = host.start()["opcua"]["url"]
            stack.callback(host.stop)
            client = stack.enter_context(
                _subscriber(url, sorted(plc.variable_info()), items, publish_ms))
            out["snapshot_interval_ms"] = snapshot_s * 1e3
        plc.open()

        def count_from_now() -> None:
            if client is not None:
                assert client.stdin is not None
                client.stdin.write("count\n")
                client.stdin.flush()

        window = measure_window(plc, warmup_s, duration_s, count_from_now)
        out.update({k: window[k] for k in ("cycles", "exec_ms", "lateness_ms", "overruns",
                                           "plc_state")})
        out["fault_codes"] = sorted({f"{f.source} {f.code}" for f in plc.faults})
        if client is not None:
            out["monitored_items"] = items
            out["publish_ms"] = publish_ms
            out.update(_client_result(client))
    return out


def bench_opcua_disturbance(duration_s: float = 5.0, warmup_s: float = 2.0,
                            items: int = 1000, publish_ms: float = 100.0) -> dict[str, Any]:
    """Capsule cycle exec/lateness without and with a subscribed OPC UA client.

    Returns
    -------
    dict
        ``without_opcua`` and ``with_opcua`` runs (cycles, exec_ms and lateness_ms
        {p50, p99, max}, overruns, plc_state; the latter also notifications and
        value_age_ms {p50, p99, max}), ``difference`` (with minus without, ms).
    """
    without = _run_once(duration_s, warmup_s, False, items, publish_ms)
    with_ua = _run_once(duration_s, warmup_s, True, items, publish_ms)
    return {
        "duration_s": duration_s, "warmup_s": warmup_s,
        "without_opcua": without, "with_opcua": with_ua,
        "difference": {g: {k: round(with_ua[g][k] - without[g][k], 3) for k in KEYS}
                       for g in ("exec_ms", "lateness_ms")},
        "note": "the server runs in its own communication process, as plc run --opcua "
                "starts it; the client is another process on the same host",
    }

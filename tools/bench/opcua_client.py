"""The subscribing client of ``plc bench``'s OPC UA group, as its own process.

A SCADA client never shares the PLC's interpreter, so the benchmark runs it apart:
``python -m tools.bench.opcua_client URL NAMESPACE ITEMS PUBLISH_MS NAME...``
subscribes to ITEMS monitored items (the NAMEs, repeated), prints ``ready``, counts
the notifications and their value age (source timestamp to arrival) between a
``count`` and a ``stop`` line on standard input, then prints one JSON line of results.
"""

from __future__ import annotations

import asyncio
import json
import sys
from datetime import UTC, datetime
from typing import Any

from runtime.stats import RunningStats


async def follow(url: str, namespace: str, items: int, publish_ms: float,
                 names: list[str]) -> dict[str, Any]:
    """Subscribe, report ``ready``, count between ``count`` and ``stop``; the results."""
    from asyncua import Client, ua

    age = RunningStats()
    counting = [False, 0]

    class Handler:
        def datachange_notification(self, node: Any, val: Any, data: Any) -> None:
            stamp = data.monitored_item.Value.SourceTimestamp
            if counting[0] and stamp is not None:
                counting[1] = int(counting[1]) + 1
                age.add((datetime.now(UTC) - stamp).total_seconds() * 1e3)

    loop = asyncio.get_running_loop()
    async with Client(url, timeout=30.0) as client:
        idx = await client.get_namespace_index(namespace)
        nodes = [client.get_node(ua.NodeId(names[i % len(names)], idx)) for i in range(items)]
        sub = await client.create_subscription(publish_ms, Handler())
        await sub.subscribe_data_change(nodes, sampling_interval=publish_ms)
        print("ready", flush=True)
        while True:
            line = (await loop.run_in_executor(None, sys.stdin.readline)).strip()
            if line == "count":
                counting[0] = True
            elif line in ("stop", ""):
                break
        await sub.delete()
    stats = age.as_dict()
    return {"notifications": counting[1],
            "value_age_ms": {k: round(float(stats[k]), 3) for k in ("p50", "p99", "max")}
            if age.count else None}


def main(argv: list[str]) -> int:
    """Entry point; returns the exit code."""
    url, namespace, items, publish_ms, *names = argv
    result = asyncio.run(follow(url, namespace, int(items), float(publish_ms), names))
    print(json.dumps(result), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))

"""``python -m tools.hmi_demo``: the HMI page against the synthetic demo PLC (no runtime needed)."""

from __future__ import annotations

import argparse
import threading

from hmi.web.server import HmiServer
from tools.hmi_demo.demo_plc import DEMO_LAYOUT, DemoPlc


def main(argv: list[str] | None = None) -> int:
    """Serve the demo until Ctrl-C; the demo PLC advances on a 10 ms wall-clock tick."""
    parser = argparse.ArgumentParser(prog="python -m tools.hmi_demo", description=__doc__)
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=8080)
    parser.add_argument("--token", default=None, help="bearer token (else $PLC_HMI_TOKEN)")
    args = parser.parse_args(argv)
    plc = DemoPlc()
    server = HmiServer(plc, DEMO_LAYOUT, host=args.host, port=args.port, token=args.token)
    server.start()
    print(f"HMI on {server.url}#token={server.token}", flush=True)
    stop = threading.Event()
    try:
        # A demo, not a PLC: wall-clock pacing is what a person watching wants here.
        while not stop.wait(0.01):
            plc.advance()
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

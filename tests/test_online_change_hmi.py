"""Online change through the HMI: ``POST /api/online-change`` from the communication
process to the PLC (authenticated, its answers and statuses), and the page's Check and
Apply buttons. The PLC cycles on the virtual clock on a thread of its own; waits are
bounded waits for a state, never timings."""

from __future__ import annotations

import json
import threading
import urllib.error
import urllib.request
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from online_change_rig import OnlineRig, drop_rig, make_rig
from waiting import wait_for

from hmi.comm.host import CommProcessHost, ServerSpec
from tools.compliance.chromium import CHROMIUM, launch_chromium

TOKEN = "online-change-hmi-token"
WAIT_S = 30.0

pytestmark = pytest.mark.foreign_threads("asyncio_")


@dataclass
class HmiRig:
    online: OnlineRig
    server: CommProcessHost

    @property
    def url(self) -> str:
        return str(self.server.info["hmi"]["url"])

    def post(self, body: dict[str, Any], token: str | None = TOKEN) -> tuple[int, Any]:
        req = urllib.request.Request(self.url + "api/online-change",
                                     data=json.dumps(body).encode(), method="POST")
        req.add_header("Content-Type", "application/json")
        if token is not None:
            req.add_header("Authorization", f"Bearer {token}")
        try:
            with urllib.request.urlopen(req, timeout=60) as resp:
                return resp.status, json.loads(resp.read().decode())
        except urllib.error.HTTPError as err:
            with err:
                return err.code, json.loads(err.read().decode())


@pytest.fixture
def hmi(tmp_path: Path) -> Iterator[HmiRig]:
    online = make_rig(tmp_path)
    plc = online.plc
    plc.open()
    thread = threading.Thread(target=plc.run, name="plc-cycle", daemon=True)
    thread.start()
    server = CommProcessHost(plc, [ServerSpec("hmi", "hmi.web.server:HmiServer", {
        "layout": {}, "port": 0, "token": TOKEN, "stream_hz": 20.0})], name="hmi")
    try:
        server.start()
        wait_for("the first snapshot", lambda: plc.snapshot()[1] > 0, WAIT_S)
        yield HmiRig(online, server)
    finally:
        server.stop()
        plc.request_stop()
        thread.join(30.0)
        drop_rig(online)


def test_api_online_change(hmi: HmiRig) -> None:
    status, body = hmi.post({"dry_run": True}, token=None)
    assert status == 401
    hmi.online.write(step=2)
    status, body = hmi.post({"dry_run": True, "user": "alice"})
    assert status == 200 and body["outcome"] == "dry_run"
    assert body["change"]["blocks"]["code_changed"] == ["counter"]
    status, body = hmi.post({"user": "alice"})
    assert status == 200 and body["outcome"] == "applied", body
    assert body["by"] == "hmi 127.0.0.1 (alice)"
    hmi.online.write(step=2, interval_ms=20)
    status, body = hmi.post({})
    assert status == 409 and body["outcome"] == "refused"
    assert "needs a restart" in body["error"]
    status, body = hmi.post({"config": "/etc/passwd"})
    assert status == 400 and "in its folder" in body["error"]
    status, body = hmi.post({"dry_run": "yes"})
    assert status == 400
    (hmi.online.folder / "counter.st").write_text("FUNCTION_BLOCK FB_Counter\nx := ;\n")
    status, body = hmi.post({})
    assert status == 400 and body["outcome"] == "invalid"
    assert hmi.online.plc.status()["online_change"]["count"] == 1


@pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="needs Debian's chromium")
def test_browser_checks_and_applies_a_change(hmi: HmiRig) -> None:
    from playwright.sync_api import expect, sync_playwright

    hmi.online.write(step=4)
    with sync_playwright() as pw:
        browser = launch_chromium(pw)
        try:
            page = browser.new_page(viewport={"width": 1500, "height": 1000})
            errors: list[str] = []
            page.on("pageerror", lambda err: errors.append(str(err)))
            page.set_default_timeout(int(WAIT_S * 1e3))
            page.goto(hmi.url + f"#token={TOKEN}")
            expect(page.locator("#conn")).to_have_text("live")
            page.click("#online-change-check")
            expect(page.locator("#message")).to_contain_text("dry run: nothing changed")
            expect(page.locator("#online-change-result")).to_contain_text(
                "blocks code changed: counter")
            page.click("#online-change-apply")
            expect(page.locator("#message")).to_contain_text("online change applied")
            expect(page.locator("#online-change-last")).to_contain_text("1 applied")
            hmi.online.write(step=4, interval_ms=20)
            page.click("#online-change-apply")
            expect(page.locator("#message")).to_contain_text("needs a restart")
            assert not errors, errors
        finally:
            browser.close()


def test_opcua_online_change_method(tmp_path: Path) -> None:
    import asyncio

    from asyncua import Client, ua

    from hmi.opcua.server import OpcUaServer
    from hmi.opcua.settings import OpcUaSettings
    from hmi.opcua.users import add_user

    (tmp_path / "project").mkdir()
    online = make_rig(tmp_path / "project")
    plc = online.plc
    plc.open()
    thread = threading.Thread(target=plc.run, name="plc-cycle", daemon=True)
    thread.start()
    users = tmp_path / "users.yaml"
    add_user(users, "engineer", "pw-for-tests")
    settings = OpcUaSettings.from_settings({"port": 0, "users_file": str(users)}, "oc",
                                          snapshot_interval_s=0.05)
    server = OpcUaServer(plc, settings)
    try:
        wait_for("the first snapshot", lambda: plc.snapshot()[1] > 0, WAIT_S)
        server.start()
        online.write(step=3)

        async def go() -> None:
            client = Client(server.url, timeout=WAIT_S)
            async with client:  # anonymous: refused
                idx = await client.get_namespace_index("urn:capsule-plc:oc")
                obj = await client.nodes.objects.get_child([f"{idx}:oc"])
                with pytest.raises(ua.UaStatusCodeError):
                    await obj.call_method(f"{idx}:OnlineChange", "", True)
            client = Client(server.url, timeout=WAIT_S)
            client.set_user("engineer")
            client.set_password("pw-for-tests")
            async with client:
                obj = await client.nodes.objects.get_child([f"{idx}:oc"])
                outcome, record = await obj.call_method(f"{idx}:OnlineChange", "", False)
                assert outcome == "applied", record
                assert json.loads(record)["by"] == "opcua engineer"

        asyncio.run(go())
        assert plc.status()["online_change"]["count"] == 1
    finally:
        server.stop()
        plc.request_stop()
        thread.join(30.0)
        drop_rig(online)

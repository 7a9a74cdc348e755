#!/usr/bin/env python3
"""The rerun web viewer, served locally, showing a recording in headless Chromium
(Debian's ``chromium``; WebGL through its software rasterizer, SwiftShader): waits a
fixed real time for the viewer to load and draw, then writes a screenshot.

Usage: scripts/rerun_web_screenshot.py REC.rrd OUT.png [--wait 40] [--rerun rerun]

``rerun`` is the pinned rerun-sdk's viewer (``--rerun`` or ``$RERUN``); its analytics are
switched off first, and everything stays on 127.0.0.1. Chromium is driven over the
DevTools protocol with the standard library only (a minimal WebSocket client), since
``--screenshot`` alone fires before the viewer's WebAssembly has drawn anything.
"""

from __future__ import annotations

import argparse
import base64
import json
import os
import socket
import struct
import subprocess
import sys
import time
import urllib.request
from pathlib import Path


class DevTools:
    """One WebSocket connection to a Chromium page target."""

    def __init__(self, ws_url: str) -> None:
        host_port, path = ws_url.removeprefix("ws://").split("/", 1)
        host, port = host_port.split(":")
        self.sock = socket.create_connection((host, int(port)), timeout=120)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall(
            (f"GET /{path} HTTP/1.1\r\nHost: {host_port}\r\nUpgrade: websocket\r\n"
             f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n").encode()
        )
        response = b""
        while b"\r\n\r\n" not in response:
            response += self.sock.recv(4096)
        if b" 101 " not in response.split(b"\r\n", 1)[0]:
            raise RuntimeError(f"DevTools refused the WebSocket: {response[:200]!r}")
        self.buffer = response.split(b"\r\n\r\n", 1)[1]
        self.next_id = 0

    def _recv_exact(self, n: int) -> bytes:
        while len(self.buffer) < n:
            chunk = self.sock.recv(1 << 20)
            if not chunk:
                raise RuntimeError("DevTools closed the connection")
            self.buffer += chunk
        out, self.buffer = self.buffer[:n], self.buffer[n:]
        return out

    def _recv_message(self) -> dict:
        data = b""
        while True:
            b0, b1 = self._recv_exact(2)
            n = b1 & 0x7F
            if n == 126:
                (n,) = struct.unpack(">H", self._recv_exact(2))
            elif n == 127:
                (n,) = struct.unpack(">Q", self._recv_exact(8))
            data += self._recv_exact(n)
            if b0 & 0x80:
                return json.loads(data)

    def call(self, method: str, **params) -> dict:
        self.next_id += 1
        payload = json.dumps({"id": self.next_id, "method": method, "params": params}).encode()
        mask = os.urandom(4)
        n = len(payload)
        header = bytes([0x81]) + (
            bytes([0x80 | n]) if n < 126 else bytes([0x80 | 126]) + struct.pack(">H", n)
        )
        masked = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
        self.sock.sendall(header + mask + masked)
        while True:
            msg = self._recv_message()
            if msg.get("id") == self.next_id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})


def wait_http(url: str, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while True:
        try:
            with urllib.request.urlopen(url, timeout=2):
                return
        except OSError:
            if time.monotonic() > deadline:
                raise RuntimeError(f"{url} did not answer within {seconds} s") from None
            time.sleep(0.2)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rrd", type=Path)
    ap.add_argument("png", type=Path)
    ap.add_argument("--wait", type=float, default=40.0, help="seconds to let the viewer draw")
    ap.add_argument("--rerun", default=os.environ.get("RERUN", "rerun"))
    ap.add_argument("--size", default="1400,800")
    args = ap.parse_args()
    web, grpc, devtools = 9090, 9876, 9222
    subprocess.run([args.rerun, "analytics", "disable"], check=True, capture_output=True)
    server = subprocess.Popen(
        [args.rerun, str(args.rrd), "--serve-web", "--bind", "127.0.0.1",
         "--web-viewer-port", str(web), "--port", str(grpc)],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )
    browser = None
    try:
        wait_http(f"http://127.0.0.1:{web}/", 30)
        browser = subprocess.Popen(
            ["chromium", "--headless=new", "--no-sandbox", "--use-angle=swiftshader",
             "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist", f"--window-size={args.size}",
             f"--remote-debugging-port={devtools}", "--remote-allow-origins=*", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )
        wait_http(f"http://127.0.0.1:{devtools}/json/version", 30)
        with urllib.request.urlopen(f"http://127.0.0.1:{devtools}/json/list") as r:
            page = next(t for t in json.load(r) if t["type"] == "page")
        tools = DevTools(page["webSocketDebuggerUrl"])
        url = (f"http://127.0.0.1:{web}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc}%2Fproxy"
               "&renderer=webgl")
        tools.call("Page.navigate", url=url)
        time.sleep(args.wait)
        shot = tools.call("Page.captureScreenshot", format="png")
        args.png.write_bytes(base64.b64decode(shot["data"]))
        print(f"wrote {args.png}")
    finally:
        for proc in (browser, server):
            if proc is not None:
                proc.terminate()
                proc.wait(timeout=10)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The app on the standard library's HTTP server, one thread per connection (the app
renders one request at a time). Loopback only unless a host is given."""

from __future__ import annotations

import ipaddress
import sys
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

from refrender.web.app import App


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def make_server(app: App, host: str = "127.0.0.1", port: int = 0, log=None) -> ThreadingHTTPServer:
    """A server for `app` bound to (host, port) (port 0: any free port; see server_address)."""

    class Handler(BaseHTTPRequestHandler):
        server_version = "refrender"
        protocol_version = "HTTP/1.1"

        def _answer(self):
            status, kind, body = app.handle(self.command, self.path)
            self.send_response(status)
            self.send_header("Content-Type", kind)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            if self.command != "HEAD":
                self.wfile.write(body)

        do_GET = do_POST = do_PUT = do_DELETE = do_PATCH = do_HEAD = _answer

        def log_message(self, fmt, *args):
            if log is not None:
                log.write(f"{self.address_string()} {fmt % args}\n")

    server = ThreadingHTTPServer((host, port), Handler)
    server.daemon_threads = True
    return server


def serve(app: App, host: str, port: int) -> None:
    server = make_server(app, host, port, log=sys.stderr)
    shown = f"[{host}]" if ":" in host else host
    print(f"refrender serve: http://{shown}:{server.server_address[1]}/ (Ctrl-C to stop)", flush=True)
    try:
        server.serve_forever()
    finally:
        server.server_close()

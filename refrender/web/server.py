"""The app on the standard library's HTTP server, one thread per connection (the app renders
one request at a time), hardened as a local development server should be (docs/explain.md,
"Security and limits"). Loopback only unless a host is given.

- Host (RFC 9110 §7.2): a request must name this server, the bound literal host (or the
  address a bound name resolved to) and `localhost` when bound to loopback, with the port;
  another name is a DNS-rebinding page reading the server: 421. No Host, or two: 400. Bound
  to a wildcard (0.0.0.0, ::), any IP literal and localhost with the port, no other name.
- POST: Origin, when sent, must be this request's own origin (http://HOST), and
  Sec-Fetch-Site same-origin or none, else 403. Only the app's POST routes take POST.
- Framing (RFC 9112 §6): a body is read completely, by Content-Length, before the request is
  answered, so that it can never be read as a second request; a Transfer-Encoding is refused
  (501), a POST route's body needs a Content-Length (411) of at most its cap (413); another
  request's body is read and dropped up to DISCARD_MAX bytes (413 above). Every refusal of
  framing closes the connection.
- Time: a request's line and headers must arrive within HEADER_TIMEOUT_S of its first byte
  (else 408, closed), its body within the same time after them; a connection with no request
  under way for IDLE_TIMEOUT_S (a new one, or a kept-alive one between requests) is closed
  silently; a response that cannot be sent within SEND_TIMEOUT_S is dropped.
- Connections: at most MAX_CONNECTIONS at once. One more evicts the connection that has
  waited longest for a request (idle or mid-headers), so idle sockets cannot lock a client
  out; when every one is busy, the newcomer is answered 503 (Retry-After: 1) and closed.
- Errors are one line of JSON ({"error": ...}), the standard library's own ones (400 malformed
  request line, 414, 431, 505, 501) included; a client that drops mid-request or mid-response is
  one log line, never a traceback.
"""

from __future__ import annotations

import ipaddress
import json
import re
import socket
import sys
import threading
import time
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from urllib.parse import urlsplit

from refrender.errors import one_line, shown
from refrender.web.app import App

HEADER_TIMEOUT_S = 10.0
IDLE_TIMEOUT_S = 10.0
SEND_TIMEOUT_S = 30.0
MAX_CONNECTIONS = 32
DISCARD_MAX = 64 * 1024   # bytes of a body read and dropped for a request that takes none
IDLE, HEADER, BODY, BUSY = "idle", "header", "body", "busy"   # a connection's states
PORT = re.compile(r"[0-9]{1,5}")


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _ip(text: str):
    try:
        return ipaddress.ip_address(text)
    except ValueError:
        return None


def host_key(value: str) -> tuple[str, int] | None:
    """A Host header's (name, port), the name lowercase and an IP literal in its canonical form
    (an IPv6 one without its brackets); no port is port 80 (RFC 9110 §4.2.1). None if malformed."""
    value = value.strip().lower()
    if value.startswith("["):
        end = value.find("]")
        name, rest = value[1:end], value[end + 1:]
        if end < 0 or not isinstance(_ip(name), ipaddress.IPv6Address):
            return None
    else:
        name, colon, port = value.partition(":")
        rest = colon + port
        if not name or not all(c.isascii() and (c.isalnum() or c in "-.") for c in name):
            return None
    if rest and not (rest.startswith(":") and PORT.fullmatch(rest[1:])):
        return None
    ip = _ip(name)
    return (str(ip) if ip else name), (int(rest[1:]) if rest else 80)


def literal(host: str) -> str:
    """A host as a URL writes it: an IPv6 address in brackets."""
    return f"[{host}]" if ":" in host else host


class HostCheck:
    """The Host values that name a server bound to `bound` (as given) at `address` (as bound)."""

    def __init__(self, bound: str, address: str, port: int):
        self.port = port
        self.names = {key[0] for key in map(host_key, (literal(bound), literal(address))) if key}
        self.any_ip = bool(_ip(address) and _ip(address).is_unspecified)   # 0.0.0.0, ::: loopback too
        if is_loopback(bound) or is_loopback(address) or self.any_ip:
            self.names.add("localhost")
        self.shown = f"{literal(address)}:{port}" if not self.any_ip else f"this machine's address, port {port}"

    def accepts(self, value: str) -> bool:
        key = host_key(value)
        if key is None or key[1] != self.port:
            return False
        return key[0] in self.names or (self.any_ip and _ip(key[0]) is not None)


class Conn:
    """One connection's state (IDLE, HEADER, BODY, BUSY), since when, its deadline, and why the
    server closed it (`expired`: None while open)."""

    __slots__ = ("sock", "peer", "state", "since", "deadline", "expired")

    def __init__(self, sock, peer, deadline: float):
        self.sock, self.peer = sock, peer
        self.state, self.since, self.deadline, self.expired = IDLE, time.monotonic(), deadline, None


class Server(ThreadingHTTPServer):
    """ThreadingHTTPServer with the module's limits: a table of connections, the deadlines
    enforced every poll (service_actions), the cap enforced at accept (process_request)."""

    daemon_threads = True
    request_queue_size = 64

    def __init__(self, address, handler, family, header_timeout, idle_timeout, max_connections, log):
        self.address_family = family
        self.header_timeout, self.idle_timeout = float(header_timeout), float(idle_timeout)
        self.max_connections, self.log = int(max_connections), log
        self.conns: dict[socket.socket, Conn] = {}
        self.conns_lock = threading.Lock()
        self.log_lock = threading.Lock()
        super().__init__(address, handler)

    def note(self, line: str) -> None:
        """One log line (escaped, so a request cannot forge lines)."""
        if self.log is not None:
            with self.log_lock:
                self.log.write(one_line(line) + "\n")
                self.log.flush()

    def set_state(self, conn: Conn, state: str, timeout: float | None = None) -> bool:
        """Move `conn` to `state` (with a deadline `timeout` seconds on); False if the server
        has closed it meanwhile."""
        with self.conns_lock:
            if conn.expired is None:
                now = time.monotonic()
                conn.state, conn.since = state, now
                conn.deadline = now + timeout if timeout is not None else float("inf")
            return conn.expired is None

    def expire(self, conn: Conn, why: str) -> None:
        """Close `conn` under its handler (call with conns_lock held): reading ends at once; a
        connection mid-headers may still be told 408, any other is shut both ways."""
        conn.expired = why
        try:
            conn.sock.shutdown(socket.SHUT_RD if conn.state == HEADER and why == "header timeout"
                               else socket.SHUT_RDWR)
        except OSError:
            pass

    def service_actions(self) -> None:
        now = time.monotonic()
        with self.conns_lock:
            for conn in self.conns.values():
                if conn.expired is None and conn.state != BUSY and now >= conn.deadline:
                    self.expire(conn, {IDLE: "idle timeout", HEADER: "header timeout", BODY: "body timeout"}[conn.state])

    def process_request(self, request, client_address) -> None:
        with self.conns_lock:
            live = [c for c in self.conns.values() if c.expired is None]
            full = len(live) >= self.max_connections
            waiting = [c for c in live if c.state in (IDLE, HEADER)] if full else []
            if waiting:
                victim = min(waiting, key=lambda c: c.since)
                self.expire(victim, "evicted")
                self.note(f"{victim.peer[0]} closed: waited {time.monotonic() - victim.since:.1f} s for a request "
                          f"while {self.max_connections} connections were open")
            if not full or waiting:
                self.conns[request] = Conn(request, client_address, time.monotonic() + self.header_timeout)
        if full and not waiting:
            return self._refuse(request, client_address, len(live))
        super().process_request(request, client_address)

    def _refuse(self, request, client_address, n: int) -> None:
        """503 and close, from the accepting thread: never blocks (the answer fits the socket's buffer)."""
        body = _error_body(f"{n} connections are busy (the server's limit); try again")
        head = (f"HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/json\r\nContent-Length: {len(body)}"
                "\r\nRetry-After: 1\r\nConnection: close\r\n\r\n").encode("ascii")
        try:
            request.setblocking(False)
            try:
                request.recv(65536)   # what the request sent so far: unread, closing would reset
            except OSError:
                pass
            request.send(head + body)
        except OSError:
            pass
        self.shutdown_request(request)
        self.note(f"{client_address[0]} answered 503: {n} connections busy")

    def shutdown_request(self, request) -> None:
        with self.conns_lock:
            self.conns.pop(request, None)
        super().shutdown_request(request)

    def handle_error(self, request, client_address) -> None:
        exc = sys.exc_info()[1]
        self.note(f"{client_address[0]} connection failed: {type(exc).__name__}: {exc}")

    def server_close(self) -> None:
        super().server_close()
        with self.conns_lock:
            for conn in self.conns.values():
                self.expire(conn, "server closed")

    def open_connections(self) -> int:
        with self.conns_lock:
            return sum(c.expired is None for c in self.conns.values())


def _error_body(message: str) -> bytes:
    return json.dumps({"error": one_line(message)}).encode("utf-8")


def make_server(app: App, host: str = "127.0.0.1", port: int = 0, log=None, *,
                header_timeout: float = HEADER_TIMEOUT_S, idle_timeout: float = IDLE_TIMEOUT_S,
                max_connections: int = MAX_CONNECTIONS) -> Server:
    """A server for `app` bound to (host, port) (port 0: any free port; see server_address),
    writing one line per request and per incident to `log` (a text stream) if given."""

    class Handler(BaseHTTPRequestHandler):
        server_version = "refrender"
        sys_version = ""
        protocol_version = "HTTP/1.1"
        timeout = SEND_TIMEOUT_S   # the socket's: no read or send waits longer (deadlines are shorter)

        def setup(self):
            super().setup()
            with server.conns_lock:
                self.conn = server.conns.get(self.request) or Conn(self.request, self.client_address, 0.0)

        def handle(self):
            try:
                super().handle()
            except (ConnectionError, TimeoutError) as exc:   # BrokenPipe, ConnectionReset, ... and timeouts
                self.close_connection = True
                if self.conn.expired is None and self.conn.state != IDLE:
                    when = "mid-response" if self.conn.state == BUSY else "mid-request"
                    server.note(f"{self.client_address[0]} dropped {when}: {type(exc).__name__}: {exc}")

        def handle_one_request(self):
            """BaseHTTPRequestHandler's, with the connection's states, deadlines and framing."""
            self.close_connection = True
            self.command = self.request_version = None
            self.requestline = ""
            if not self.rfile.peek(1) or not server.set_state(self.conn, HEADER, server.header_timeout):
                return self._closed()
            self.raw_requestline = self.rfile.readline(65537)
            if self.conn.expired:
                return self._closed()
            if len(self.raw_requestline) > 65536:
                self.requestline, self.request_version, self.command = "", "", ""
                return self.send_error(HTTPStatus.REQUEST_URI_TOO_LONG, "request line longer than 65536 bytes")
            if not self.parse_request():
                return
            if self.conn.expired:
                return self._closed()
            if self.request_version == "HTTP/0.9":
                self.request_version = "HTTP/1.0"
                return self.send_error(HTTPStatus.BAD_REQUEST, "HTTP/0.9 requests are not served")
            body = self._read_body()
            if body is None or not server.set_state(self.conn, BUSY):
                return self._closed()
            self._send(*self._answer(body))
            if not self.close_connection:
                server.set_state(self.conn, IDLE, server.idle_timeout)

        def _closed(self):
            """The client closed, or the server did (Server.expire): 408 for headers cut by the deadline."""
            self.close_connection = True
            if self.conn.expired == "header timeout":
                self.send_error(HTTPStatus.REQUEST_TIMEOUT, f"request headers not complete within "
                                f"{server.header_timeout:g} s")
            elif self.conn.expired == "body timeout":
                server.note(f"{self.client_address[0]} closed: request body not complete within "
                            f"{server.header_timeout:g} s")

        def handle_expect_100(self):
            return True   # 100 Continue is sent by _read_body, once the body is known to be wanted

        def _read_body(self) -> bytes | None:
            """The whole body (b"" without one), or None once a refusal is answered or the body is cut."""
            route = app.post_route(urlsplit(self.path).path) if self.command == "POST" else None
            lengths = self.headers.get_all("Content-Length") or []
            if self.headers.get_all("Transfer-Encoding"):
                return self._refuse(HTTPStatus.NOT_IMPLEMENTED, "Transfer-Encoding: not supported; send the body "
                                    "with a Content-Length")
            if not lengths:
                if route is not None:
                    return self._refuse(HTTPStatus.LENGTH_REQUIRED, "a POST needs a Content-Length")
                return b""
            if len(lengths) > 1 or not re.fullmatch(r"[0-9]{1,15}", lengths[0].strip()):
                return self._refuse(HTTPStatus.BAD_REQUEST, f"Content-Length {shown(', '.join(lengths), 40)}: "
                                    "expected one length in ASCII digits")
            n, cap = int(lengths[0]), (DISCARD_MAX if route is None else route.max_body)
            if n > cap:
                return self._refuse(HTTPStatus.REQUEST_ENTITY_TOO_LARGE, f"a body of {n} bytes: at most {cap} are taken here")
            if not server.set_state(self.conn, BODY, server.header_timeout):
                return None
            if n and self.headers.get("Expect", "").lower() == "100-continue" and self.request_version != "HTTP/1.0":
                self.send_response_only(HTTPStatus.CONTINUE)
                self.end_headers()
            body = self.rfile.read(n)
            if len(body) < n:
                self.close_connection = True
                if not self.conn.expired:
                    server.note(f"{self.client_address[0]} dropped mid-request: {len(body)} of {n} body bytes")
                return None
            return body

        def _refuse(self, status, message) -> None:
            self._send(status, "application/json", _error_body(message), close=True)
            return None

        def _answer(self, body: bytes) -> tuple:
            """(status, content type, body, close, headers) for a request read completely."""
            hosts = self.headers.get_all("Host") or []
            if len(hosts) != 1:
                return 400, "application/json", _error_body(f"{len(hosts)} Host headers: expected one "
                                                              "(HTTP/1.1 requires it)"), False, ()
            target = urlsplit(self.path)
            if target.scheme.lower() == "http" and target.netloc:   # absolute form: its authority is the host
                hosts, self.path = [target.netloc], self.path[len("http://" + target.netloc):] or "/"
            if not checker.accepts(hosts[0]):
                return 421, "application/json", _error_body(f"Host {shown(hosts[0], 60)}: this server is "
                                                              f"{checker.shown}"), False, ()
            if not self.path.startswith("/") and self.path != "*":
                return 400, "application/json", _error_body(f"request target {shown(self.path, 60)}: expected a "
                                                              "path starting with /"), False, ()
            if self.command == "POST":
                refusal = same_origin(self.headers, hosts[0])
                if refusal:
                    return 403, "application/json", _error_body(refusal), False, ()
            status, kind, payload = app.handle(self.command, self.path, body)
            headers = (("Allow", app.allow(urlsplit(self.path).path)),) if status == 405 else ()
            return status, kind, payload, False, headers

        def _send(self, status, kind, body: bytes, close=False, headers=()):
            self.send_response(status)
            self.send_header("Content-Type", kind)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.send_header("X-Content-Type-Options", "nosniff")
            self.send_header("Cross-Origin-Resource-Policy", "same-origin")
            self.send_header("Content-Security-Policy", "frame-ancestors 'none'")
            for name, value in headers:
                self.send_header(name, value)
            if close:
                self.send_header("Connection", "close")
            self.end_headers()
            if self.command != "HEAD":
                self.wfile.write(body)

        def send_error(self, code, message=None, explain=None):
            """Every error of the standard library's parser as one line of JSON, the connection closed
            (with a status line even where the parser took the request for HTTP/0.9)."""
            if self.request_version in (None, "HTTP/0.9"):
                self.request_version = "HTTP/1.0"
            phrase = self.responses.get(code, ("error",))[0]
            self._send(code, "application/json", _error_body(f"{phrase}: {message}" if message else phrase), close=True)

        def log_message(self, fmt, *args):
            server.note(f"{self.address_string()} {fmt % args}")

    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    server = Server((host, port), Handler, family, header_timeout, idle_timeout, max_connections, log)
    checker = HostCheck(host, server.server_address[0], server.server_address[1])
    return server


def same_origin(headers, host: str) -> str | None:
    """Why a state-changing request is refused (403), or None: an Origin other than http://HOST
    (its own Host, already accepted), or a Sec-Fetch-Site that says another site sent it. A
    request without either header did not come from a web page of another site."""
    origins = headers.get_all("Origin") or []
    if len(origins) > 1 or (origins and origins[0].strip().lower() != "http://" + host.strip().lower()):
        return f"Origin {shown(', '.join(origins), 60)}: only this server's own pages may POST"
    site = headers.get("Sec-Fetch-Site")
    if site is not None and site.strip().lower() not in ("same-origin", "none"):
        return f"Sec-Fetch-Site {shown(site, 30)}: only this server's own pages may POST"
    return None


def serve(app: App, host: str, port: int) -> None:
    server = make_server(app, host, port, log=sys.stderr)
    print(f"refrender serve: http://{literal(host)}:{server.server_address[1]}/ (Ctrl-C to stop)", flush=True)
    try:
        server.serve_forever()
    finally:
        server.server_close()

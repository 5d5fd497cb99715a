"""refrender serve against a hostile client, over a real socket (docs/explain.md, "Security and
limits"): foreign or missing Host, a body that holds a request, idle and slow connections, a
client that drops mid-response, methods other than GET and HEAD, numbers that Python's int()
takes but ASCII does not, and the cache's memory budget. Every socket has a timeout and every
loop a bound; nothing is timed. Expected answers are RFC 9110 / RFC 9112's (the status codes
and framing rules), not the server's own output."""

import json
import math
import os
import socket
import struct
import subprocess
import sys
import threading
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TIMEOUT = 120.0   # seconds any socket waits (a render under load included): a hang fails, never stalls
JSON = "application/json"
BIG = 16 << 20   # bytes: more than the kernel buffers of both ends of a loopback socket hold (4 MiB each at most)


class Lines:
    """A log stream for the server that keeps its lines."""

    def __init__(self):
        self.lines = []

    def write(self, text):
        self.lines.extend(line for line in text.splitlines() if line)

    def flush(self):
        pass


@pytest.fixture(scope="module")
def app(small_scene):
    from refrender.web.app import App

    a = App(small_scene.cfg, scene=small_scene)
    a.add_post_route("/api/echo", 16, lambda query, body: (200, JSON, json.dumps({"n": len(body)}).encode()))
    a.add_post_route("/api/big", 0, lambda query, body: (200, "application/octet-stream", bytes(BIG)))
    return a


def start(app, **limits):
    from refrender.web.server import make_server

    log = Lines()
    httpd = make_server(app, "127.0.0.1", 0, log=log, **limits)
    threading.Thread(target=httpd.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True).start()
    return httpd, log


@pytest.fixture(scope="module")
def served(app):
    httpd, log = start(app)
    yield httpd, log
    httpd.shutdown()
    httpd.server_close()


@pytest.fixture(scope="module")
def quick(app):
    """A server with half-second header and idle timeouts."""
    httpd, log = start(app, header_timeout=0.5, idle_timeout=0.5)
    yield httpd, log
    httpd.shutdown()
    httpd.server_close()


def port_of(httpd):
    return httpd.server_address[1]


def connect(port):
    return socket.create_connection(("127.0.0.1", port), timeout=TIMEOUT)


def read_response(f, head=False):
    """(status, headers with lowercase names, body) of the next response on `f`, None at EOF."""
    line = f.readline(65537)
    if not line:
        return None
    status = int(line.split()[1])
    headers = {}
    for _ in range(200):
        line = f.readline(65537).decode("latin-1").rstrip("\r\n")
        if not line:
            break
        name, _, value = line.partition(":")
        headers[name.strip().lower()] = value.strip()
    n = 0 if head or status in (100, 204, 304) else int(headers.get("content-length", 0))
    return status, headers, f.read(n)


def exchange(port, data: bytes, head=False, limit=5):
    """Send `data` on one connection and read every response until the server closes it."""
    with connect(port) as s:
        s.sendall(data)
        f = s.makefile("rb")
        out = []
        for _ in range(limit):
            r = read_response(f, head)
            if r is None:
                return out
            out.append(r)
        return out


def request(port, method="GET", target="/api/info", host=None, headers=(), body=b"", close=True):
    host = f"127.0.0.1:{port}" if host is None else host
    lines = [f"{method} {target} HTTP/1.1"] + ([f"Host: {host}"] if host is not False else []) + list(headers)
    if close:
        lines.append("Connection: close")
    return ("\r\n".join(lines) + "\r\n\r\n").encode("latin-1") + body


def logged(log, words, since=0):
    """The log lines from `since` on that hold `words`, once there is one (a bounded wait: the
    server writes its line after closing the socket the test reads)."""
    for _ in range(400):
        found = [line for line in log.lines[since:] if words in line]
        if found:
            return found
        threading.Event().wait(0.05)
    return []


def one_json_error(response, status):
    code, headers, body = response
    assert code == status and headers["content-type"] == JSON, response
    assert body.count(b"\n") == 0
    return json.loads(body)["error"]


ROUTES = ["/", "/app.js", "/style.css", "/api/info", "/api/image?size=8", "/api/history?x=1&y=1&size=8",
          "/api/events", "/api/texels?view=gbuffer/depth&face=0&size=8", "/no/such/page"]


@pytest.mark.parametrize("route", ROUTES)
def test_a_foreign_host_is_misdirected_on_every_route(served, route):
    port = port_of(served[0])
    for host in ("evil.example", f"evil.example:{port}", f"127.0.0.1.evil.example:{port}", "127.0.0.1",
                 f"127.0.0.1:{port + 1 if port < 65535 else 1}", f"[::1]:{port}", f"127.0.0.1:{port}@evil.example"):
        responses = exchange(port, request(port, target=route, host=host))
        assert len(responses) == 1
        assert "this server is 127.0.0.1:" in one_json_error(responses[0], 421)
    # the absolute form names the host in the target (RFC 9112 §3.2.2), which overrides Host
    responses = exchange(port, request(port, target=f"http://evil.example:{port}{route}"))
    one_json_error(responses[0], 421)


def test_the_names_of_the_server_are_answered(served):
    port = port_of(served[0])
    for host in (f"127.0.0.1:{port}", f"localhost:{port}", f"LocalHost:{port}"):
        (code, headers, body), = exchange(port, request(port, host=host))
        assert code == 200 and "max_size" in json.loads(body)
    (code, _, _), = exchange(port, request(port, target=f"http://localhost:{port}/api/info"))
    assert code == 200


@pytest.mark.parametrize("bound, address, good, bad", [
    ("127.0.0.1", "127.0.0.1", ["127.0.0.1:8000", "localhost:8000", "LOCALHOST:8000"],
     ["127.0.0.2:8000", "127.0.0.1", "localhost:80", "[::1]:8000", "localhost.:8000", "127.0.0.1:8000:8000"]),
    ("localhost", "127.0.0.1", ["localhost:8000", "127.0.0.1:8000"], ["evil.example:8000"]),
    ("::1", "::1", ["[::1]:8000", "[0:0:0:0:0:0:0:1]:8000", "localhost:8000"], ["::1:8000", "[::1]", "127.0.0.1:8000"]),
    ("192.0.2.7", "192.0.2.7", ["192.0.2.7:8000"], ["localhost:8000", "127.0.0.1:8000", "mybox.lan:8000"]),
    ("0.0.0.0", "0.0.0.0", ["192.0.2.7:8000", "127.0.0.1:8000", "localhost:8000", "[2001:db8::1]:8000"],
     ["mybox.lan:8000", "192.0.2.7:8001", "evil.example:8000"]),
])
def test_the_host_names_a_server_is_reached_by(bound, address, good, bad):
    """RFC 9110 §7.2: Host is uri-host [":" port], the port 80 when left out; an IPv6 literal
    in brackets (RFC 3986 §3.2.2), compared as an address; names case-insensitively."""
    from refrender.web.server import HostCheck

    check = HostCheck(bound, address, 8000)
    assert all(check.accepts(h) for h in good) and not any(check.accepts(h) for h in bad)


def test_a_request_without_one_host_is_400(served):
    port = port_of(served[0])
    for data in (request(port, host=False),
                 request(port, headers=[f"Host: 127.0.0.1:{port}"])):   # a second Host (RFC 9112 §3.2)
        responses = exchange(port, data)
        assert len(responses) == 1 and "Host" in one_json_error(responses[0], 400)


def test_a_body_is_never_read_as_a_second_request(served):
    port = port_of(served[0])
    hidden = request(port, target="/api/info", close=False)
    smuggler = request(port, method="POST", target="/api/info", close=False,
                       headers=[f"Content-Length: {len(hidden)}"], body=hidden)
    responses = exchange(port, smuggler + request(port, target="/api/info"))
    assert [r[0] for r in responses] == [405, 200]   # the POST's answer, then the real GET's; none for the body
    assert responses[0][1]["allow"] == "GET, HEAD"
    # framing the server will not read closes the connection after one answer
    for headers, status in (([f"Content-Length: {64 * 1024 + 1}"], 413),
                            (["Transfer-Encoding: chunked"], 501),
                            ([f"Content-Length: {len(hidden)}", "Transfer-Encoding: chunked"], 501),
                            ([f"Content-Length: {len(hidden)}", f"Content-Length: {len(hidden)}"], 400),
                            ([f"Content-Length: +{len(hidden)}"], 400)):
        data = request(port, method="POST", close=False, headers=headers, body=hidden)
        responses = exchange(port, data + request(port))
        assert len(responses) == 1
        one_json_error(responses[0], status)


def test_the_post_hook_checks_origin_length_and_cap(served):
    port = port_of(served[0])
    origin = f"Origin: http://127.0.0.1:{port}"

    def post(headers, body=b"hello"):
        length = [f"Content-Length: {len(body)}"] if body is not None else []
        return exchange(port, request(port, "POST", "/api/echo", headers=headers + length, body=body or b""))

    (code, _, body), = post([origin])
    assert code == 200 and json.loads(body) == {"n": 5}
    assert post([])[0][0] == 200                                        # no Origin: not sent by a web page
    assert post([origin, "Sec-Fetch-Site: same-origin"])[0][0] == 200
    for headers in ([f"Origin: http://evil.example:{port}"], ["Origin: null"], [f"Origin: http://localhost:{port}"],
                    [origin, "Sec-Fetch-Site: cross-site"]):
        assert "may POST" in one_json_error(post(headers)[0], 403)
    one_json_error(post([origin], body=None)[0], 411)
    one_json_error(post([origin], body=b"x" * 17)[0], 413)
    assert post([origin], body=b"x" * 16)[0][0] == 200
    responses = exchange(port, request(port, "GET", "/api/echo"))
    assert one_json_error(responses[0], 405) and responses[0][1]["allow"] == "POST"


@pytest.mark.parametrize("method", ["OPTIONS", "PUT", "DELETE", "PATCH", "TRACE", "CONNECT", "BREW"])
def test_other_methods_are_405_json(served, method):
    port = port_of(served[0])
    for target in ("/", "/api/info"):
        responses = exchange(port, request(port, method, target))
        assert len(responses) == 1 and responses[0][1]["allow"] == "GET, HEAD"
        assert method in one_json_error(responses[0], 405)
    (code, headers, body), = exchange(port, request(port, "HEAD", "/api/info"), head=True)
    assert code == 200 and int(headers["content-length"]) > 0 and body == b""


@pytest.mark.parametrize("data, status", [
    (b"GARBAGE\r\n\r\n", 400),
    (b"GET / HTTP/1.1 extra\r\n\r\n", 400),
    (b"GET / HTTP/2.0\r\nHost: x\r\n\r\n", 505),
    (b"GET /" + b"a" * 70000 + b" HTTP/1.1\r\n\r\n", 414),
    (b"GET / HTTP/1.1\r\n" + b"X-A: b\r\n" * 120 + b"\r\n", 431),
    (b"GET / HTTP/1.1\r\nX-A: " + b"b" * 70000 + b"\r\n\r\n", 431),
])
def test_malformed_requests_get_one_line_of_json(served, data, status):
    responses = exchange(port_of(served[0]), data)
    assert len(responses) == 1
    one_json_error(responses[0], status)


@pytest.mark.parametrize("query, words", [
    ("size=%EF%BC%93%EF%BC%92", "expected an integer"),   # full-width 32
    ("size=%D9%A3%D9%A2", "expected an integer"),         # Arabic-Indic 32
    ("size=3_2", "expected an integer"), ("size=%2B32", "expected an integer"), ("size=+32", "expected an integer"),
    ("size=32%20", "expected an integer"), ("size=", "expected an integer"), ("size=0x20", "expected an integer"),
    ("yaw=nan", "expected a number"), ("yaw=inf", "expected a number"), ("yaw=-Infinity", "expected a number"),
    ("yaw=1_0", "expected a number"), ("yaw=%EF%BC%91", "expected a number"), ("pitch=1e999", "expected degrees"),
])
def test_numbers_are_ascii(served, query, words):
    port = port_of(served[0])
    responses = exchange(port, request(port, target="/api/image?" + query))
    assert words in one_json_error(responses[0], 400)


def test_idle_connections_cannot_lock_a_client_out(served):
    from refrender.web.server import MAX_CONNECTIONS

    httpd, log = served
    port = port_of(httpd)
    idle = [connect(port) for _ in range(60)]
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/info", timeout=TIMEOUT) as r:
            assert r.status == 200
        assert httpd.open_connections() <= MAX_CONNECTIONS
        assert sum("closed: waited" in line for line in log.lines) >= 60 + 1 - MAX_CONNECTIONS
    finally:
        for s in idle:
            s.close()


def test_idle_and_slow_connections_are_closed(quick):
    httpd, log = quick
    port = port_of(httpd)
    with connect(port) as s:                  # kept alive after a response, then idle
        s.sendall(request(port, close=False))
        f = s.makefile("rb")
        assert read_response(f)[0] == 200
        assert f.read() == b""                # the server closes it (the idle timeout)
    with connect(port) as s:                  # connected, never sends
        assert s.recv(1) == b""
    with connect(port) as s:                  # headers never finished
        s.sendall(f"GET /api/info HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nX-Slow: ".encode())
        f = s.makefile("rb")
        assert "not complete within 0.5 s" in one_json_error(read_response(f), 408)
        assert f.read() == b""
    with connect(port) as s:                  # body never finished
        s.sendall(request(port, "POST", "/api/echo", headers=["Content-Length: 10"], body=b"abc"))
        assert s.makefile("rb").read() == b""
    assert logged(log, "request body not complete")


def test_a_client_that_drops_mid_response_is_one_log_line(served, capfd):
    httpd, log = served
    port = port_of(httpd)
    before = len(log.lines)
    s = socket.socket()
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    s.settimeout(TIMEOUT)
    s.connect(("127.0.0.1", port))
    s.sendall(request(port, "POST", "/api/big", headers=["Content-Length: 0"]))
    assert s.recv(12).startswith(b"HTTP/1.1 200")
    s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    s.close()                                 # a reset, with most of the image unsent
    (code, _, _), = exchange(port, request(port))   # the server goes on serving
    assert code == 200
    dropped = logged(log, "dropped", before)
    assert len(dropped) == 1 and "dropped mid-response" in dropped[0], log.lines[before:]
    assert "Traceback" not in capfd.readouterr().err


def test_more_connections_than_the_cap_get_503_when_all_are_busy(app):
    import time

    httpd, log = start(app, max_connections=1)
    port = port_of(httpd)
    try:
        release = threading.Event()
        app.add_post_route("/api/wait", 0, lambda query, body: (release.wait(TIMEOUT), (200, JSON, b"{}"))[1])
        with connect(port) as busy:
            busy.sendall(request(port, "POST", "/api/wait", headers=["Content-Length: 0"]))
            for _ in range(200):              # until the POST is being handled
                if app.lock.locked():
                    break
                time.sleep(0.05)
            responses = exchange(port, request(port))
            release.set()
            assert len(responses) == 1 and responses[0][1]["retry-after"] == "1"
            assert "busy" in one_json_error(responses[0], 503)
            assert read_response(busy.makefile("rb"))[0] == 200
    finally:
        app.post_routes.pop("/api/wait", None)
        httpd.shutdown()
        httpd.server_close()


def test_byte_lru_drops_the_least_recently_used():
    from refrender.web.app import ByteLRU

    cache = ByteLRU(10, len)
    cache["a"], cache["b"] = "xxxx", "yyyy"
    assert cache["a"] == "xxxx"               # a read is a use: b is now the oldest
    cache["c"] = "zzzz"
    assert list(cache) == ["a", "c"] and cache.bytes == 8
    cache["d"] = "w" * 12                     # larger than the budget: kept alone
    assert list(cache) == ["d"] and cache.bytes == 12
    cache.make_room(1)
    assert len(cache) == 0 and cache.bytes == 0


@pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="RSS read from /proc/self/statm (Linux)")
def test_a_size_sweep_stays_within_the_cache_budget(tmp_path):
    """tools/bench_serve.py --rss in a fresh process (another test's allocations would move
    its RSS): 24 sizes twice, whose G-buffers add up to ten times the budget."""
    budget_mib = 16
    per_pixel = 6 * (4 + 4 + 16 + 4)          # a cube texel: RGBA8 albedo and normal, RGBA32F position, DEPTH24
    sizes = list(range(40, 317, 12))
    assert sum(per_pixel * n * n for n in sizes) > 9 * (budget_mib << 20)   # what a cache without a bound would hold
    (tmp_path / "small.cfg").write_text("winSize=48\n")
    run = subprocess.run([sys.executable, str(ROOT / "tools" / "bench_serve.py"), "--rss", "--config",
                          str(tmp_path / "small.cfg"), "--sizes", ",".join(map(str, sizes)), "--repeat", "2",
                          "--cache-mib", str(budget_mib)], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    out = json.loads(run.stdout)
    assert out["max_size"] == math.isqrt((budget_mib << 20) // per_pixel) == 316
    assert [s[:2] for s in out["steps"]] == [[n, 200] for n in sizes * 2]
    assert out["cache_mib_peak"] <= budget_mib
    assert out["rss_mib_peak"] - out["rss_mib_warm"] < 2 * budget_mib, out


def test_sizes_beyond_the_budget_are_refused(small_scene):
    from refrender.scene.render import Scene
    from refrender.web.app import App

    app = App(small_scene.cfg, scene=Scene(small_scene.cfg, assets=small_scene.assets), cache_bytes=1 << 20)
    assert app.max_size == math.isqrt((1 << 20) // (6 * 28)) == 79
    code, _, body = app.handle("GET", "/api/image?size=80")
    assert code == 400 and "expected 1 to 79 pixels" in json.loads(body)["error"]
    assert json.loads(app.handle("GET", "/api/info")[2])["max_size"] == 79

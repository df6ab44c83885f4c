"""Serve a view's page on 127.0.0.1 only, until interrupted (Ctrl-C or SIGTERM).

The page is self-contained (:mod:`marsecli.view.page`), so a plain HTTP server that answers
every GET with it is enough; it listens on the loopback interface alone (MeshCat's own server
listens for browsers on every interface).
"""

from collections.abc import Callable
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

__all__ = ["HOST", "serve_page"]

HOST = "127.0.0.1"
#: How often the server looks for a stop request, s (bounds the wait after Ctrl-C).
_POLL = 0.2


def serve_page(page: str, port: int, ready: Callable[[str], None]) -> None:
    """Answer every GET on ``HOST:port`` (0: a free port) with ``page``; ``ready`` receives the
    address once the server listens. Returns, with the socket closed, when interrupted."""
    body = page.encode("utf-8")

    class Handler(BaseHTTPRequestHandler):
        def do_GET(self) -> None:
            self.send_response(200)
            self.send_header("Content-Type", "text/html; charset=utf-8")
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, format: str, *args: object) -> None:
            """Quiet: the command prints its own lines."""

    with ThreadingHTTPServer((HOST, port), Handler) as server:
        server.daemon_threads = True
        ready(f"http://{HOST}:{server.server_address[1]}/")
        try:
            server.serve_forever(poll_interval=_POLL)
        except KeyboardInterrupt:
            return

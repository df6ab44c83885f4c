"""Serve a view's page on 127.0.0.1 only, until interrupted (Ctrl-C or SIGTERM).

The page is self-contained (:mod:`marsecli.view.page`), so a plain HTTP server that answers
every GET with it is enough (MeshCat's own server, which listens for browsers on every
interface, is never started); it listens on the loopback interface alone, and answers only a
request that names it as ``127.0.0.1:PORT`` or ``localhost:PORT`` in its one ``Host`` header,
for a path of its own (not a proxy's absolute URL): a page of another site whose name was made
to resolve to 127.0.0.1 (DNS rebinding) sends its own name there, and gets 403.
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
    body = page.encode("utf-8", "backslashreplace")
    hosts: set[str] = set()

    class Handler(BaseHTTPRequestHandler):
        def do_GET(self) -> None:
            named = self.headers.get_all("Host") or []
            if len(named) != 1 or named[0].lower() not in hosts or not self.path.startswith("/"):
                self.send_error(403, "not a request for this machine's page")
                return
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
        bound = server.server_address[1]
        hosts.update({f"{HOST}:{bound}", f"localhost:{bound}"})
        ready(f"http://{HOST}:{bound}/")
        try:
            server.serve_forever(poll_interval=_POLL)
        except KeyboardInterrupt:
            return

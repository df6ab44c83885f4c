"""One self-contained HTML page of MeshCat commands (pure: text in, text out).

The page is MeshCat's static export (``meshcat.servers.zmqserver``'s ``get_scene``): its viewer
script inlined, then every command msgpack-packed and base64-encoded in the page. Unlike the
export, each command is decoded synchronously, in order (the export feeds them through
``fetch`` of ``data:`` URLs, whose promises need not settle in order). Nothing is loaded from
anywhere: the page opens from a file, without a server or a network.

A fragment ``#t=SECONDS`` opens the page paused at that time of the animation (a still for a
picture or a test); without it the animation plays in a loop.
"""

import base64
import html
from functools import cache

import umsgpack

from marsecli.io.package import package_text

__all__ = ["page_html", "viewer_script"]

_SCRIPT_TAG = "<script>{}</script>"
_START = """
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
function marse_command(text) {
  var raw = atob(text), bytes = new Uint8Array(raw.length);
  for (var i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
  viewer.handle_command_bytearray(bytes);
}
"""
_STILL = """
var still = /[#&]t=([0-9.]+)/.exec(location.hash);
if (still) {
  viewer.animator.pause();
  viewer.animator.seek(parseFloat(still[1]));
}
"""
_STYLE = """body{margin:0;font-family:system-ui,sans-serif}
#meshcat-pane{width:100vw;height:100vh;overflow:hidden}
#marse-legend{position:absolute;left:8px;bottom:8px;padding:4px 8px;font-size:12px;
background:rgba(255,255,255,0.8);border-radius:4px;max-width:60vw}"""


@cache
def viewer_script() -> str:
    """MeshCat's viewer (``viewer/dist/main.min.js`` of the installed package)."""
    return package_text("meshcat", "viewer/dist/main.min.js")


def _packed(command: dict) -> str:
    return base64.b64encode(umsgpack.packb(command)).decode("ascii")


def page_html(commands: list[dict], title: str, legend: str) -> str:
    """The page: ``title`` as its title, ``legend`` (plain text) over the view's corner."""
    calls = "\n".join(f'marse_command("{_packed(c)}");' for c in commands)
    script = viewer_script().replace("</script", "<\\/script")
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>"
        f'<div id="meshcat-pane"></div><div id="marse-legend">{html.escape(legend)}</div>'
        + _SCRIPT_TAG.format(script)
        + _SCRIPT_TAG.format(_START + calls + _STILL)
        + "</body></html>\n"
    )

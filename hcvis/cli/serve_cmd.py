"""``hcvis serve [SCENE | CAGE [MESH]]``: the scene in a web browser (trame).

Listens on 127.0.0.1 unless ``--host`` names another address. Every start makes a
random token; the page's address carries it (``?secret=...``) and the page's
connection is refused without it. The address is printed once the server listens.
Needs the ``web`` extra: ``pip install 'hcvis[web]'``.
"""

from __future__ import annotations

import argparse
import ipaddress
import os
import secrets
import sys

from ..errors import HcvisInputError
from ..field import FAMILIES
from ._common import add_common_options, say

#: The address ``hcvis serve`` listens on unless asked for another.
DEFAULT_HOST = "127.0.0.1"


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "serve",
        help="show a scene in a web browser: compute, select, drag handles, export",
        description=(
            "Serve the window's scene as a web page (trame, rendered on this machine): "
            "the selected coordinate with isolines, the cage and its handles, the mesh. "
            "Drag a handle and the mesh follows; Compute at a level; export the posed "
            "mesh. Listens on 127.0.0.1 by default (reach it from elsewhere through an "
            "SSH tunnel: ssh -L 8080:127.0.0.1:8080 HOST); the printed address carries "
            "this start's token. Example: hcvis serve data/figure.json"
        ),
    )
    parser.add_argument(
        "source", metavar="SCENE_OR_CAGE", nargs="?",
        help="a scene file (.json), a cage (any cage format), a field (.vti, .vtkhdf) or "
        "a built-in example name (default: figure)",
    )
    parser.add_argument("mesh", metavar="MESH", nargs="?", help="a mesh to deform")
    parser.add_argument("--level", type=int, metavar="S",
                        help="grid level for Compute (default: the scene's, or 7)")
    parser.add_argument("--family", choices=FAMILIES, help="coordinate family")
    parser.add_argument("--no-compute", action="store_true",
                        help="start without computing the field (the page's Compute does)")
    parser.add_argument("--port", type=int, default=8080, metavar="PORT",
                        help="TCP port (default 8080; 0 picks a free one)")
    parser.add_argument(
        "--host", default=DEFAULT_HOST, metavar="ADDRESS",
        help="the address to listen on (default 127.0.0.1, this machine only); another, "
        "such as 0.0.0.0, lets other machines connect with the printed token",
    )
    add_common_options(parser)
    parser.set_defaults(func=run)


def check_port(port: int) -> int:
    if not 0 <= port <= 65535:
        raise HcvisInputError(f"--port must be 0 to 65535, got {port}")
    return port


def check_host(host: str) -> str:
    """``host`` if it is an IP address or a host name (no scheme, no port)."""
    text = host.strip()
    if not text or any(c in text for c in "/ ") or text.count(":") == 1:
        raise HcvisInputError(
            f"--host must be an address such as 127.0.0.1 or 0.0.0.0 (no port), got {host!r}"
        )
    return text


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def page_url(host: str, port: int, token: str) -> str:
    """The address a browser opens: loopback as 127.0.0.1, a wildcard address as this
    machine's name."""
    if host in ("0.0.0.0", "::", ""):
        import socket

        host = socket.gethostname()
    shown = f"[{host}]" if ":" in host else host
    return f"http://{shown}:{port}/?secret={token}"


def run(args: argparse.Namespace) -> int:
    from .render_cmd import load_model, use_offscreen_rendering_without_display

    from .. import io
    from ..web import require_trame

    port = check_port(args.port)
    host = check_host(args.host)
    require_trame()
    model = load_model(args.source if args.source is not None else "figure")
    if args.mesh is not None:
        model.set_mesh(io.read_mesh(args.mesh), path=args.mesh)
        model.clear_history()  # what the page opens with is not a step to undo
    if args.level is not None:
        model.level = args.level
    if args.family is not None:
        model.family = args.family
    if not args.no_compute and model.cage is not None:
        field = model.field
        if (field is None or model.field_stale or field.level != model.level
                or field.family != model.family):
            from ._common import progress_printer

            model.compute(progress=progress_printer(args))
    use_offscreen_rendering_without_display()

    from ..web.app import WebApp

    token = secrets.token_urlsafe(24)
    app = WebApp(model)
    server = app.server

    @server.controller.add("on_server_ready")
    def announce(**_kwargs):
        url = page_url(host, server.port, token)
        where = "this machine only" if is_loopback(host) else f"any machine that reaches {host}"
        # the address with the token, on stdout even with --quiet: it is the one way in
        print(f"hcvis serve: open {url}  ({where}; Ctrl+C stops)", flush=True)

    try:
        app.start(host=host, port=port, token=token)
    finally:
        app.close()
    say(args, "hcvis serve: stopped")
    return 0

"""The operator's interface in a web browser, served by an ASGI app (Starlette on uvicorn).

`local_app` serves one console to one page: the page (``web_page/``) draws the frames the
server sends (`cspace_assist.apps.web_wire`) and sends the person's inputs; the console in
the server decides and certifies every motion. `serve_local` runs it on 127.0.0.1 for
``cspace-assist draw SCENE --web``.

Who may connect: the page's address carries a random token (``?token=``), which the page's
websocket presents; a websocket without it, or from a page of another origin (a browser
sends its page's Origin), is refused, so that no other web page the person has open can
steer the arm. One page at a time: a second is refused while the first is connected.

Bounds: an input is at most `web_wire.MAX_INPUT_BYTES` (the server closes the socket on a
larger frame, uvicorn's ``ws_max_size``); at most `MAX_INPUTS_PER_S` inputs a second of the
console's clock; a page that sends what `web_wire.parse_input` refuses is closed with the
reason.
"""

from __future__ import annotations

import asyncio
import contextlib
import hmac
import logging
import secrets
import socket
from collections.abc import Awaitable, Callable
from importlib import resources
from pathlib import Path
from typing import Any

from ..operators.console import Console
from .web_wire import MAX_INPUT_BYTES, Frames, WireError, apply_input, parse_input

__all__ = ["INBOX_SIZE", "MAX_INPUTS_PER_S", "PAGE_HEADERS", "REFUSED", "SEND_TIMEOUT_S", "Inbox",
           "Ticker", "converse", "file_routes", "free_port", "listening_socket", "local_app", "log",
           "key_rate_ticks", "new_token", "origin_ok", "page_file", "serve_local", "show_log"]

#: The most inputs a page may send in a second of its console's clock (a person's keys and
#: drags send a few dozen).
MAX_INPUTS_PER_S = 200
#: The websocket close code of a refused page (the reason says why).
REFUSED = 4403
#: Seconds a frame may wait to be sent: a page that reads none for so long is cut off.
SEND_TIMEOUT_S = 10.0
#: Where the servers say whom they refused and why (one line each; the commands show it).
log = logging.getLogger("cspace_assist.web")


def new_token() -> str:
    """Return a fresh random token for a page's address (URL-safe, 128 bits)."""
    return secrets.token_urlsafe(16)


#: The headers of every page file: nothing kept in a cache, and nothing but the server's own
#: files (and the C-space pictures it sends) may run, style or draw in the page.
PAGE_HEADERS = {"Cache-Control": "no-store",
                "Content-Security-Policy": "default-src 'self'; img-src 'self' data:"}
_MEDIA_TYPES = {".html": "text/html", ".js": "text/javascript", ".css": "text/css"}


def file_routes(*names: str) -> list:
    """Return a route ``/NAME`` for each of the page's files (`page_file`)."""
    from starlette.routing import Route

    def route(name: str) -> Any:
        async def serve(request: Any) -> Any:
            return page_file(name)

        return Route(f"/{name}", serve)

    return [route(name) for name in names]


def page_file(name: str) -> Any:
    """Return one of the page's files (``web_page/``, as shipped) as a response.

    ``name`` is one of the servers' own routes' files, never a name a browser chose.
    """
    from starlette.responses import Response

    body = resources.files("cspace_assist.apps").joinpath("web_page", name).read_bytes()
    return Response(body, media_type=_MEDIA_TYPES[Path(name).suffix], headers=PAGE_HEADERS)


def origin_ok(headers: Any) -> bool:
    """Return whether a websocket's Origin (if the client sent one) is the page's own host."""
    origin = headers.get("origin")
    if origin is None:  # not a browser: the token alone
        return True
    host = headers.get("host", "")
    return origin in (f"http://{host}", f"https://{host}")


def local_app(console: Console, token: str) -> Any:
    """Return the ASGI app that serves ``console`` to one page presenting ``token``.

    Routes: ``/?token=...`` the page, ``/page.js`` its script, ``/ws?token=...`` the
    websocket that carries frames out and inputs in. The app stops taking inputs once the
    console is closed (``q``), and says so to the page.
    """
    from starlette.applications import Starlette
    from starlette.responses import Response
    from starlette.routing import Route, WebSocketRoute
    from starlette.websockets import WebSocket, WebSocketDisconnect

    connected = {"page": False}

    def authorised(presented: str | None) -> bool:
        return presented is not None and hmac.compare_digest(presented.encode(), token.encode())

    async def page(request: Any) -> Response:
        if not authorised(request.query_params.get("token")):
            return Response("this page needs the address cspace-assist printed (its token)\n",
                            status_code=403, media_type="text/plain")
        return page_file("index.html")

    async def channel(ws: WebSocket) -> None:
        if not authorised(ws.query_params.get("token")) or not origin_ok(ws.headers):
            log.warning("refused %s: not this page's token or origin", _peer(ws))
            await ws.close(code=REFUSED, reason="not this page's token or origin")
            return
        if connected["page"]:
            await ws.close(code=REFUSED, reason="another page is open on this console")
            return
        connected["page"] = True
        inbox = None
        try:
            await ws.accept()
            inbox = Inbox(ws)
            if await converse(ws, console, inbox):
                await ws.send_json({"type": "closed", "message": "Done: you may close this "
                                                               "page."})
                await ws.close()
        except WebSocketDisconnect:
            pass
        finally:
            if inbox is not None:
                inbox.close()
            connected["page"] = False

    return Starlette(routes=[Route("/", page), *file_routes("page.js", "page.css"),
                             WebSocketRoute("/ws", channel)])


class _Silent(Exception):
    """A page that reads no frames (a frame waited `SEND_TIMEOUT_S` to be sent)."""


#: The most inputs waiting for the console (the page waits for room beyond it).
INBOX_SIZE = 256
_TICK = {"type": "tick"}


class Inbox:
    """What a page's websocket brings, in order: its messages, and the console's ticks.

    One task reads the websocket for as long as it is open and puts each message in a queue
    (nothing cancels a read half-done, so no message is lost between two consoles of a
    study); `converse` takes them out, and its ticker puts a tick in between at the key rate.
    """

    def __init__(self, ws: Any):
        self.queue: asyncio.Queue = asyncio.Queue(INBOX_SIZE)
        self._reader = asyncio.create_task(self._read(ws))

    async def _read(self, ws: Any) -> None:
        while True:
            message = await ws.receive()
            await self.queue.put(message)
            if message["type"] == "websocket.disconnect":
                return

    def tick(self) -> None:
        """Put a tick in, unless the queue is full (a tick missed is made up by the next)."""
        if not self.queue.full():
            self.queue.put_nowait(_TICK)

    def close(self) -> None:
        """Stop reading (the connection is done with)."""
        self._reader.cancel()


#: What puts the console's ticks into a page's inbox while they converse: ``ticker(console,
#: inbox)``, a coroutine run until the conversation ends (`key_rate_ticks`).
Ticker = Callable[[Console, Inbox], Awaitable[None]]


async def key_rate_ticks(console: Console, inbox: Inbox) -> None:
    """Put a tick into ``inbox`` at the console's key rate, for as long as it runs.

    The ticker of every served console; a served run on a simulation's clock gives its own,
    which ticks when that clock moves.
    """
    while True:
        await asyncio.sleep(1.0 / console.key_rate)
        inbox.tick()


async def converse(ws: Any, console: Console, inbox: Inbox, *, start: bool = False,
                   ticker: Ticker = key_rate_ticks) -> bool:
    """Send frames and take inputs until the page goes or the console closes.

    A frame follows each input and each tick the console needs (`View.ticking`; the ticks
    come from ``ticker``, at the key rate whatever the inputs); while nothing ticks and no
    input comes, nothing is sent. With ``start`` the console's clocks start when its first
    frame has gone (the task is shown). Returns True when the console closed, False when the
    page went or was cut off (an input the page may not send: the socket is closed with the
    reason).
    """
    frames, token, ticking = Frames(), 0, False
    window_start, inputs = console.clock(), 0

    async def send_frame(stamp: float | None = None) -> None:
        nonlocal token, ticking
        view = console.view(since=token)
        token, ticking = view.token, view.ticking  # only inputs and ticks change the latter
        frame = frames.frame(view)
        if stamp is not None:
            frame["stamp"] = stamp
        try:
            await asyncio.wait_for(ws.send_json(frame), SEND_TIMEOUT_S)
        except asyncio.TimeoutError:
            raise _Silent from None

    while not inbox.queue.empty():  # what came between two consoles was for neither
        if inbox.queue.get_nowait().get("type") == "websocket.disconnect":
            return False
    ticks = None
    try:
        await send_frame()
        if start:
            console.start()
        ticks = asyncio.create_task(ticker(console, inbox))
        while not console.closed:
            message = await inbox.queue.get()
            if message is _TICK:
                if ticking:  # as the last frame's view said: a frame follows each input
                    console.tick()
                    await send_frame()
                continue
            if message["type"] == "websocket.disconnect":
                return False
            now = console.clock()
            if now - window_start >= 1.0:
                window_start, inputs = now, 0
            inputs += 1
            refusal, stamp = None, None
            if inputs > MAX_INPUTS_PER_S:
                refusal = f"more than {MAX_INPUTS_PER_S} inputs a second"
            elif message.get("text") is None:
                refusal = "input: a text frame of JSON, not binary"
            else:
                try:
                    checked = parse_input(message["text"])
                    apply_input(console, checked)
                    stamp = checked.get("stamp")
                except WireError as exc:
                    refusal = str(exc)
            if refusal is not None:
                log.warning("cut off %s: %s", _peer(ws), refusal)
                await ws.close(code=REFUSED, reason=refusal[:120])
                return False
            await send_frame(stamp)
        await send_frame()  # the console closed: its last frame says so
    except _Silent:
        log.warning("cut off %s: it read no frame for %g s", _peer(ws), SEND_TIMEOUT_S)
        with contextlib.suppress(Exception):
            await asyncio.wait_for(ws.close(code=REFUSED, reason="the page reads no frames"),
                                   1.0)
        return False
    finally:
        if ticks is not None:
            ticks.cancel()
    return True


def show_log() -> None:
    """Print the servers' refusals on stderr, one line each with its time (the commands)."""
    if not log.handlers:
        handler = logging.StreamHandler()
        handler.setFormatter(logging.Formatter("%(asctime)s %(message)s", "%H:%M:%S"))
        log.addHandler(handler)
        log.setLevel(logging.INFO)


def _peer(ws: Any) -> str:
    """Return who is at the other end of a connection, as the log names them."""
    client = getattr(ws, "client", None)
    return f"{client.host}:{client.port}" if client else "a page"


def listening_socket(host: str, port: int) -> socket.socket:
    """Return a TCP socket bound to ``host``:``port`` and listening (for uvicorn to serve on).

    Raises
    ------
    OSError
        If the address cannot be had (in use, not this machine's, no permission).
    """
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind((host, port))
        sock.listen(128)
    except OSError:
        sock.close()
        raise
    return sock


def free_port(host: str = "127.0.0.1") -> int:
    """Return a TCP port free on ``host`` now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind((host, 0))
        return int(probe.getsockname()[1])


def serve_local(console: Console, *, port: int = 0, open_browser: bool = True,
                announce: Any = print) -> None:
    """Serve ``console`` to one page on 127.0.0.1 until it closes (``q``) or Ctrl-C.

    ``port`` 0 takes a free one; the page's address (with its token) is given to
    ``announce`` and opened in the default browser with ``open_browser``.
    """
    import uvicorn

    show_log()
    token = new_token()
    sock = listening_socket("127.0.0.1", port)
    port = sock.getsockname()[1]
    url = f"http://127.0.0.1:{port}/?token={token}"
    config = uvicorn.Config(local_app(console, token), ws_max_size=MAX_INPUT_BYTES,
                            log_level="warning", lifespan="off")
    server = uvicorn.Server(config)

    async def run() -> None:
        task = asyncio.create_task(server.serve(sockets=[sock]))
        while not server.started and not task.done():
            await asyncio.sleep(0.05)
        if server.started:
            announce(f"the operator's page: {url}")
            if open_browser:
                import webbrowser

                webbrowser.open(url)
        while not task.done():
            if console.closed:
                server.should_exit = True
            await asyncio.sleep(0.1)

    asyncio.run(run())


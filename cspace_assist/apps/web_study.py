"""A study served to browsers: ``cspace-assist study serve PROTOCOL --out FOLDER``.

Each participant's trials run as `study run` runs them (`cspace_assist.apps.study.run_study`:
the same protocol, order, practice, locks, instructions, time limits and trial files), on a
console in the server per trial; the page draws its frames and sends inputs
(`cspace_assist.apps.web_server.converse`). FOLDER holds the trial files, which
``study report`` reads unchanged, and ``serve.sqlite``, the server's own record (`StudyStore`).

A participant arrives at ``/?participant=ID`` (or another of the protocol's
``id_parameters``), or without one and is given a fresh id; the id is checked as ``study
run`` checks it (it names a folder). The browser then holds a random session token in an
HTTP-only, same-site cookie, and acts for that participant only: another participant's id in
the address is refused, and so is an id that another browser took part as. The participant
agrees to the protocol's consent, reads its instructions, and the trials begin; a reload or a
dropped connection comes back to the trial in progress, which goes on (its clock running, as
it ran) or, under the protocol's ``"on_reload": "restart"``, is recorded as it stood
(``<trial>-attempt-K.json`` beside it, which ``study report`` leaves out) and given afresh;
the trial's file counts both (metrics ``reconnects``, ``restarts``). A second tab is refused
while the first is open. At the end the page shows the protocol's completion code.
"""

from __future__ import annotations

import asyncio
import hashlib
import secrets
import sqlite3
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..core.errors import CspaceAssistError
from ..core.study_io import Protocol, StudyError, Trial, check_participant
from ..core.text import printable
from ..operators.console import Console
from ..operators.session import OperatorSession
from .study import PARTICIPANT_FILE, recorded_position, run_study, trial_fields, trial_lock
from .web_server import (
    REFUSED,
    Inbox,
    Ticker,
    converse,
    file_routes,
    key_rate_ticks,
    listening_socket,
    log,
    origin_ok,
    page_file,
    show_log,
)

__all__ = ["MAX_PARTICIPANTS_SERVED", "SESSION_COOKIE", "STAGES", "StudyStore", "serve_study",
           "served_study_app"]

#: The cookie that carries a browser's session token.
SESSION_COOKIE = "cspace_session"
#: A participant's stages, in order.
STAGES = ("consent", "instructions", "trials", "done")
#: The most participants one server enrols (each holds a thread while they take part).
MAX_PARTICIPANTS_SERVED = 1000
#: The store's file in FOLDER.
STORE_FILE = "serve.sqlite"


def _digest(token: str) -> str:
    return hashlib.sha256(token.encode("ascii")).hexdigest()


class StudyStore:
    """The server's record in FOLDER: participants, their session tokens and stages, files.

    An SQLite database in WAL mode, one transaction per change; tokens are kept as their
    SHA-256 only. The trial files themselves are written by the study runner, atomically;
    their digests are kept here when a participant's trials end.
    """

    def __init__(self, path: Path):
        self._lock = threading.Lock()
        self._db = sqlite3.connect(path, check_same_thread=False, isolation_level=None)
        with self._lock:
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("CREATE TABLE IF NOT EXISTS participants (id TEXT PRIMARY KEY, "
                             "token TEXT UNIQUE NOT NULL, stage TEXT NOT NULL, "
                             "enrolled REAL NOT NULL)")
            self._db.execute("CREATE TABLE IF NOT EXISTS files (participant TEXT NOT NULL, "
                             "file TEXT NOT NULL, sha256 TEXT NOT NULL, "
                             "PRIMARY KEY (participant, file))")

    def _one(self, sql: str, *args: object) -> tuple | None:
        with self._lock:
            return self._db.execute(sql, args).fetchone()

    def participant_of(self, token: str | None) -> str | None:
        """Return the participant whose browser holds ``token``, or None."""
        if not token or len(token) > 100:
            return None
        row = self._one("SELECT id FROM participants WHERE token = ?", _digest(token))
        return None if row is None else row[0]

    def count(self) -> int:
        """Return the number of participants enrolled."""
        return int(self._one("SELECT COUNT(*) FROM participants")[0])

    def enrol(self, participant: str, token: str) -> bool:
        """Bind ``participant`` to the browser holding ``token``; False if another holds it."""
        with self._lock:
            try:
                self._db.execute("INSERT INTO participants VALUES (?, ?, ?, ?)",
                                 (participant, _digest(token), STAGES[0], time.time()))
            except sqlite3.IntegrityError:
                return False
        return True

    def stage(self, participant: str) -> str:
        """Return the participant's stage (of `STAGES`)."""
        row = self._one("SELECT stage FROM participants WHERE id = ?", participant)
        return STAGES[0] if row is None else row[0]

    def advance(self, participant: str, stage: str) -> None:
        """Move the participant on to ``stage``, never back."""
        if STAGES.index(stage) > STAGES.index(self.stage(participant)):
            with self._lock:
                self._db.execute("UPDATE participants SET stage = ? WHERE id = ?",
                                 (stage, participant))

    def keep_digests(self, participant: str, files: list[Path]) -> None:
        """Keep the SHA-256 of each trial file written for the participant."""
        rows = [(participant, f.name, hashlib.sha256(f.read_bytes()).hexdigest())
                for f in files]
        with self._lock:
            self._db.execute("BEGIN")
            self._db.executemany("INSERT OR REPLACE INTO files VALUES (?, ?, ?)", rows)
            self._db.execute("COMMIT")


class _Run:
    """One participant's trials, run by the study runner in a thread of their own.

    Each trial's console is made here and handed to the page's connection, which drives it;
    the runner waits until it closes, then writes its file and makes the next.
    """

    def __init__(self, protocol: Protocol, folder: Path, participant: str, store: StudyStore,
                 trial_clock: Callable[[], Callable[[], float]]):
        self.protocol, self.folder, self.participant = protocol, folder, participant
        self.store, self.trial_clock = store, trial_clock
        self.console: Console | None = None
        #: The trial in progress, how often its page came back, and how often it restarted.
        self.trial: Trial | None = None
        self.reconnects = self.restarts = 0
        self.done = False
        self.problem: str | None = None
        self.connected = False
        #: The console whose clocks were started (when its first frame went to a page).
        self.started: Console | None = None
        self._closed = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True,
                                        name=f"participant {participant}")

    def begin(self) -> None:
        if not self._thread.is_alive() and not self.done:
            self._thread.start()

    def _run(self) -> None:
        try:
            written = run_study(self.protocol, self.folder, self.participant,
                                run_trial=self._trial, notes=self._notes)
            self.store.keep_digests(self.participant, written)
            self.store.advance(self.participant, "done")
        except (CspaceAssistError, OSError) as exc:
            self.problem = str(exc).splitlines()[0]
            log.warning("%s's trials stopped: %s", self.participant, self.problem)
        except Exception:  # a fault of ours: no completion code for trials not all recorded
            self.problem = "the server failed; the trials recorded so far are kept"
            log.exception("%s's trials stopped", self.participant)
        finally:
            self.done = True

    def _trial(self, trial: Trial, seed: int) -> Console:
        self.trial, self.reconnects, self.restarts = trial, 0, 0
        self._closed.clear()
        self.console = self._console(trial)
        # The page's connection drives the console and says when it is done with it (after
        # its last frame): the file is written only then, the console no longer in use.
        while not self._closed.wait(timeout=0.5):
            pass
        return self.console  # the last given: a restart gives another

    def _console(self, trial: Trial) -> Console:
        lock, clock = trial_lock(self.protocol, trial), self.trial_clock()
        return Console(OperatorSession(self.protocol.tasks[trial.task], mode=lock.modes[0],
                                       clock=clock), trial=lock, clock=clock)

    def _notes(self, trial: Trial) -> dict[str, object]:
        return {"served": True, "reconnects": self.reconnects, "restarts": self.restarts}

    def came_back(self) -> None:
        """Take the page's return to the trial in progress (a reload, a dropped connection).

        Counted; under ``"on_reload": "restart"`` the attempt so far is recorded as
        ``<trial>-attempt-K.json`` in the participant's folder and the trial given afresh.
        """
        self.reconnects += 1
        if self.protocol.on_reload != "restart" or self.console is None or self.trial is None:
            return
        self.restarts += 1
        person = self.folder / self.participant
        position = recorded_position(self.protocol, person / PARTICIPANT_FILE, self.participant)
        attempt = person / f"{Path(self.trial.file).stem}-attempt-{self.restarts}.json"
        self.console.export_trial(attempt, extra={
            **self._notes(self.trial), "attempt": self.restarts,
            **trial_fields(self.protocol, self.participant, position, self.trial, False)})
        log.warning("%s came back to trial %d: its attempt kept as %s, the trial given afresh",
                    self.participant, self.trial.number, attempt.name)
        self.console = self._console(self.trial)

    def closed(self) -> None:
        """Tell the runner that the console it handed out closed (its page said so)."""
        self._closed.set()


def check_web_tasks(protocol: Protocol) -> None:
    """Refuse a protocol with 3-D tasks, one line each: the page draws planar arms only.

    Raises
    ------
    StudyError
        Naming each 3-D task (`study run` runs them).
    """
    from ..core.scene3d import Scene3D

    problems = [(f"tasks[{k}]", f"{printable(name)!r} is a 3-D task; a served study's page "
                                "draws planar arms: run it with study run")
                for k, (name, task) in enumerate(zip(protocol.task_names, protocol.tasks,
                                                     strict=True))
                if isinstance(task, Scene3D)]
    if problems:
        raise StudyError(protocol.source, problems)


def served_study_app(protocol: Protocol, folder: Path, *,
                     trial_clock: Callable[[], Callable[[], float]] = lambda: time.monotonic,
                     ticker: Ticker = key_rate_ticks) -> Any:
    """Return the ASGI app that serves ``protocol``'s trials, writing into ``folder``.

    Routes: ``/`` the page (it enrols the participant), ``/study.js`` and ``/page.js`` its
    scripts, ``/state`` the participant's stage and texts, ``POST /agree`` and ``POST
    /begin``, and ``/ws`` the websocket of the trials. ``trial_clock()`` gives each trial's
    console its clock (seconds) and ``ticker`` its ticks (`web_server.converse`): the real
    ones for people; a simulation's, a fresh clock per trial as `study run`'s simulated
    participants have, for scripted pages that replay them.

    Raises
    ------
    StudyError
        For a protocol with 3-D tasks (`check_web_tasks`).
    """
    from starlette.applications import Starlette
    from starlette.requests import Request
    from starlette.responses import JSONResponse, Response
    from starlette.routing import Route, WebSocketRoute
    from starlette.websockets import WebSocket, WebSocketDisconnect

    check_web_tasks(protocol)
    folder.mkdir(parents=True, exist_ok=True)
    store = StudyStore(folder / STORE_FILE)
    runs: dict[str, _Run] = {}
    runs_lock = threading.Lock()

    def run_of(participant: str) -> _Run:
        with runs_lock:
            if participant not in runs:
                runs[participant] = _Run(protocol, folder, participant, store, trial_clock)
            return runs[participant]

    def refused(text: str, status: int = 403) -> Response:
        log.warning("refused a request: %s", text)
        return Response(text + "\n", status_code=status, media_type="text/plain")

    async def page(request: Request) -> Response:
        token = request.cookies.get(SESSION_COOKIE)
        own = store.participant_of(token)
        named = [request.query_params[p] for p in protocol.id_parameters
                 if p in request.query_params]
        if len(set(named)) > 1:
            return refused("the address names two participants", 400)
        if named:
            try:
                check_participant(named[0])
            except StudyError:
                return refused("the address's participant id is not one of 1 to 64 letters, "
                               "digits, _ or -", 400)
        if own is not None and named and named[0] != own:
            return refused(f"this browser takes part as {own}; it cannot take part as another")
        response = page_file("study.html")
        if own is None:
            if store.count() >= MAX_PARTICIPANTS_SERVED:
                return refused("this study takes no more participants", 503)
            participant = named[0] if named else f"P{secrets.token_hex(6)}"
            token = secrets.token_urlsafe(32)
            if not store.enrol(participant, token):
                return refused(f"participant {participant} takes part in another browser")
            response.set_cookie(SESSION_COOKIE, token, httponly=True, samesite="strict",
                                secure=request.url.scheme == "https")
        return response

    def participant_or_none(request: Request | WebSocket) -> str | None:
        if not origin_ok(request.headers):
            return None
        return store.participant_of(request.cookies.get(SESSION_COOKIE))

    async def state(request: Request) -> Response:
        participant = participant_or_none(request)
        if participant is None:
            return refused("open the study's address first")
        run = run_of(participant)
        return JSONResponse({"participant": participant, "stage": store.stage(participant),
                             "consent": protocol.consent, "instructions": protocol.instructions,
                             "completion_code": protocol.completion_code if run.done
                             and run.problem is None else "", "problem": run.problem or ""})

    async def agree(request: Request) -> Response:
        participant = participant_or_none(request)
        if participant is None:
            return refused("open the study's address first")
        store.advance(participant, "instructions")
        return JSONResponse({"stage": store.stage(participant)})

    async def begin(request: Request) -> Response:
        participant = participant_or_none(request)
        if participant is None or store.stage(participant) == "consent":
            return refused("agree to take part first")
        store.advance(participant, "trials")
        run_of(participant).begin()
        return JSONResponse({"stage": store.stage(participant)})

    async def channel(ws: WebSocket) -> None:
        participant = participant_or_none(ws)
        if participant is None or store.stage(participant) not in ("trials", "done"):
            log.warning("refused a websocket: not a participant's page in the trials")
            await ws.close(code=REFUSED, reason="not a participant's page in the trials")
            return
        run = run_of(participant)
        if run.connected:
            log.warning("refused %s's second tab", participant)
            await ws.close(code=REFUSED, reason="the study is open in another tab")
            return
        run.connected = True
        run.begin()  # a server started again: the participant's trials go on
        inbox = None
        try:
            await ws.accept()
            inbox = Inbox(ws)
            while True:
                while not run.done and (run.console is None or run.console.closed):
                    await asyncio.sleep(0.05)  # the next trial's console, or the end
                if run.done:
                    await ws.send_json({"type": "done", "problem": run.problem or "",
                                        "completion_code": "" if run.problem else
                                        protocol.completion_code})
                    await ws.close()
                    return
                if run.console is run.started:  # the page came back to the trial in progress
                    run.came_back()
                console = run.console
                fresh, run.started = console is not run.started, console
                if not await converse(ws, console, inbox, start=fresh, ticker=ticker):
                    return
                run.closed()
        except WebSocketDisconnect:
            pass
        finally:
            if inbox is not None:
                inbox.close()
            run.connected = False

    return Starlette(routes=[Route("/", page), Route("/state", state),
                             Route("/agree", agree, methods=["POST"]),
                             Route("/begin", begin, methods=["POST"]),
                             *file_routes("study.js", "page.js", "page.css"),
                             WebSocketRoute("/ws", channel)])


def serve_study(protocol: Protocol, folder: Path, *, host: str = "127.0.0.1", port: int = 8765,
                announce: Any = print) -> None:
    """Serve ``protocol``'s trials on ``host``:``port`` until Ctrl-C (see the module).

    Every task is checked completable under every condition before the server starts
    (`cspace_assist.apps.study.completion_problems`).

    Raises
    ------
    StudyError
        One line per task and condition that cannot be completed.
    """
    import uvicorn

    from .study import completion_problems
    from .web_wire import MAX_INPUT_BYTES

    check_web_tasks(protocol)
    problems = completion_problems(protocol)
    if problems:
        raise StudyError(protocol.source, problems)
    show_log()
    sock = listening_socket(host, port)
    config = uvicorn.Config(served_study_app(protocol, folder), ws_max_size=MAX_INPUT_BYTES,
                            log_level="warning", lifespan="off")
    server = uvicorn.Server(config)
    shown = f"[{host}]" if ":" in host else host

    async def run() -> None:
        task = asyncio.create_task(server.serve(sockets=[sock]))
        while not server.started and not task.done():
            await asyncio.sleep(0.05)
        if server.started:  # said once it listens
            announce(f"serving {protocol.name!r} at http://{shown}:{port}/?participant=ID "
                     f"into {folder}/ (Ctrl-C stops)")
        await task

    asyncio.run(run())

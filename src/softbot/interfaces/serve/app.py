"""The explorer's web application (Starlette): static pages and a JSON API over the robot-level analyses.

``POST /api/{block,chain,grasp}`` and ``POST /api/frame/{modes,response}`` answer at once (in the server's thread
pool, so one tab's answer never waits on another's); ``POST /api/jobs/walk`` starts a job whose ``GET
/api/jobs/ID`` tells its progress and answer (``POST /api/jobs/speed-map``: speed over frequency x amplitude;
``POST /api/jobs/design-chain`` and ``/api/jobs/design-gripper``: ``softbot design chain`` and ``softbot design
gripper``: jobs too), and ``DELETE /api/jobs/ID`` cancels it. Bad input is answered with HTTP 422 and the CLI's
one line (``softbot chain: error: --ids: ...``) and its field. ``GET
/api/results`` names the sweep and design results (``*.nc``, ``*.zarr``) in the served folders, which ``POST
/api/sweep/open?result=NAME`` reads. Everything the pages load comes from this server: Plotly is the ``plotly``
package's own ``plotly.min.js``. A page's file (``static/NAME.html``) holds only its own body: it is served inside
``static/shell.html``, the one head (style sheet, scripts) and nav bar of every page.
"""

from __future__ import annotations

import importlib.resources
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import FileResponse, HTMLResponse, JSONResponse, RedirectResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

from softbot.errors import InputError
from softbot.interfaces.serve import answers
from softbot.interfaces.serve.jobs import Jobs

STATIC = Path(__file__).with_name("static")
PAGES = ("chain", "frame", "walk", "grasp", "sweep", "design", "design-gripper")
BODY_HERE = "<!-- the page's own body: app.py puts static/NAME.html here -->"  # in static/shell.html

# the quick answers, by the CLI command whose --json they return
QUICK = {"block": answers.block, "chain": answers.chain, "grasp": answers.grasp}
FRAME = {"modes": answers.modes, "response": answers.response}


def plotly_js() -> Path:
    """The ``plotly`` package's bundled ``plotly.min.js`` (installed from PyPI with softbot; no CDN)."""
    return Path(str(importlib.resources.files("plotly") / "package_data" / "plotly.min.js"))


def page_html(name: str) -> str:
    """A page as the browser gets it: its own body in the shell (both read anew: an edited page shows on reload)."""
    shell = (STATIC / "shell.html").read_text(encoding="utf-8")
    return shell.replace(BODY_HERE, (STATIC / f"{name}.html").read_text(encoding="utf-8").rstrip())


def error_of(command: str, exc: InputError) -> dict[str, Any]:
    return {"error": f"softbot {command}: error: {exc}", "field": exc.field, "message": exc.message}


def robot_files(paths: list[Path]) -> dict[str, Path]:
    """The robot files the pages may name, by file stem: only these are read (a page never names a path)."""
    out: dict[str, Path] = {}
    for p in paths:
        if p.is_dir():
            for f in sorted(p.glob("*.toml")):
                out.setdefault(f.stem, f)
        elif p.suffix == ".toml":
            out.setdefault(p.stem, p)
    return out


def _robot_kinds(robots: dict[str, Path]) -> list[dict[str, Any]]:
    import tomllib

    from softbot.robotfile.document import kind_name

    listed = []
    for name, path in robots.items():
        try:
            doc = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError):
            continue
        listed.append({"name": name, "kind": doc.get("kind"), "title": doc.get("name", name),
                       "walks": kind_name(doc) == "walker", "drive": "drive" in doc})
    return listed


async def _fields(request: Request) -> dict[str, Any]:
    """The request's body: a JSON object of fields, or the one line saying it must be one."""
    try:
        body = await request.json()
    except ValueError:
        body = None
    if not isinstance(body, dict):
        raise InputError("request", "the body must be a JSON object of fields")
    return body


def _answer(command: str, compute: Any, *args: Any) -> Response:
    try:
        return JSONResponse(compute(*args))
    except InputError as exc:
        return JSONResponse(error_of(command, exc), status_code=422)


def _no_such(what: str, name: str) -> Response:
    return JSONResponse({"error": f"no such {what} {name!r}", "field": None}, status_code=404)


class _Handlers:
    """The API's handlers over what one application serves: its robot files and results (by name, never a
    path) and its jobs."""

    def __init__(self, robots: list[Path]) -> None:
        from softbot.interfaces.serve.sweeps import result_files

        self.files = robot_files(robots)
        self.results = result_files(robots)
        self.jobs = Jobs()

    async def quick(self, request: Request) -> Response:
        command = request.path_params["command"]
        if command not in QUICK:
            return _no_such("answer", command)
        try:
            fields = await _fields(request)
        except InputError as exc:
            return JSONResponse(error_of(command, exc), status_code=400)
        from starlette.concurrency import run_in_threadpool

        return await run_in_threadpool(_answer, command, QUICK[command], fields)

    def _robot(self, fields: dict[str, Any]) -> Path:
        name = str(fields.get("robot") or "")
        if name not in self.files:
            raise InputError("robot", f"{name!r} is not one of the served robot files "
                                      f"({', '.join(self.files) or 'none'})")
        return self.files[name]

    async def frame(self, request: Request) -> Response:
        command = request.path_params["command"]
        if command not in FRAME:
            return _no_such("answer", command)
        try:
            fields = await _fields(request)
            path = self._robot(fields)
        except InputError as exc:
            return JSONResponse(error_of(command, exc), status_code=400 if exc.field == "request" else 422)
        from starlette.concurrency import run_in_threadpool

        return await run_in_threadpool(_answer, command, FRAME[command], path, fields)

    async def _start_walk_job(self, request: Request, compute: Callable[..., Any]) -> Response:
        """A walking job (a gait, a speed curve or a speed map) of the robot file the fields name."""
        try:
            fields = await _fields(request)
            path = self._robot(fields)
        except InputError as exc:
            return JSONResponse(error_of("walk", exc), status_code=422)
        job = self.jobs.start("walk", lambda tell, cancelled: compute(path, fields, tell, cancelled), error_of)
        return JSONResponse(job.public(), status_code=202)

    async def start_walk(self, request: Request) -> Response:
        return await self._start_walk_job(request, answers.walk)

    async def start_map(self, request: Request) -> Response:
        return await self._start_walk_job(request, answers.speed_map)

    async def _start_design_job(self, request: Request, kind: str) -> Response:
        """A design job (``softbot design chain`` or ``gripper``: the command's errors say ``softbot design``),
        searched in a worker process that a cancel kills (worker.py)."""
        from softbot.interfaces.serve.worker import Search

        try:
            fields = await _fields(request)
        except InputError as exc:
            return JSONResponse(error_of("design", exc), status_code=400)
        search = Search(kind, fields)
        job = self.jobs.start("design", search.run, error_of, stop=search.stop)
        return JSONResponse(job.public(), status_code=202)

    async def start_design(self, request: Request) -> Response:
        return await self._start_design_job(request, "design_chain")

    async def start_gripper_design(self, request: Request) -> Response:
        return await self._start_design_job(request, "design_gripper")

    async def job_state(self, request: Request) -> Response:
        job = self.jobs.get(request.path_params["job"])
        if job is None:
            return JSONResponse({"error": "no such job", "field": None}, status_code=404)
        if request.method == "DELETE":
            self.jobs.cancel(job)
        return JSONResponse(job.public())

    async def open_sweep(self, request: Request) -> Response:
        from starlette.concurrency import run_in_threadpool

        from softbot.interfaces.serve.sweeps import read_sweep

        stored = request.query_params.get("result")
        if stored is not None:  # a result the server was started on, by its name (never a path)
            from softbot.interfaces.serve.sweeps import read_result

            if stored not in self.results:
                exc = InputError("result", f"{stored!r} is not one of the served results "
                                           f"({', '.join(self.results) or 'none'})")
                return JSONResponse(error_of("sweep", exc), status_code=422)
            return await run_in_threadpool(_answer, "sweep", read_result, self.results[stored])
        data = await request.body()
        name = request.query_params.get("name") or "file"
        return await run_in_threadpool(_answer, "sweep", read_sweep, data, name)

    async def result_list(self, request: Request) -> Response:
        return JSONResponse({"results": list(self.results)})

    async def robot_list(self, request: Request) -> Response:
        return JSONResponse({"robots": _robot_kinds(self.files)})


async def _page(request: Request) -> Response:
    name = request.path_params.get("page", "chain")
    if name not in PAGES:
        return JSONResponse({"error": f"no such page {name!r}"}, status_code=404)
    return HTMLResponse(page_html(name))


async def _plotly(request: Request) -> Response:
    return FileResponse(plotly_js(), media_type="text/javascript")


def create_app(robots: list[Path] | None = None, warm: bool = True) -> Starlette:
    """The application; ``robots``: robot files or folders of them for the frame and walking pages;
    ``warm``: compile the default chain's answer in the background at start-up."""
    h = _Handlers(robots or [])
    routes = [
        Route("/", lambda request: RedirectResponse("/chain")),
        Route("/api/robots", h.robot_list),
        Route("/api/frame/{command}", h.frame, methods=["POST"]),
        Route("/api/jobs/walk", h.start_walk, methods=["POST"]),
        Route("/api/jobs/speed-map", h.start_map, methods=["POST"]),
        Route("/api/jobs/design-chain", h.start_design, methods=["POST"]),
        Route("/api/jobs/design-gripper", h.start_gripper_design, methods=["POST"]),
        Route("/api/jobs/{job}", h.job_state, methods=["GET", "DELETE"]),
        Route("/api/sweep/open", h.open_sweep, methods=["POST"]),
        Route("/api/results", h.result_list),
        Route("/api/{command}", h.quick, methods=["POST"]),
        Route("/vendor/plotly.min.js", _plotly),
        Route("/favicon.ico", lambda request: Response(status_code=204)),
        Mount("/static", StaticFiles(directory=STATIC)),
        Route("/{page}", _page),
    ]
    app = Starlette(routes=routes)
    if warm:
        threading.Thread(target=_warm, name="softbot-warm", daemon=True).start()
    return app


WARM_CHAIN = {"ids": "63,35,4", "phi": "0,90,0deg", "voltage": "2kV", "load": "0g"}


def _warm() -> None:
    """Compile the default chain (three blocks) and one block before the first person asks."""
    try:
        answers.chain(WARM_CHAIN)
        answers.block({"D": "0.31mm", "L": "10mm", "lambda1": "2", "voltage": "2kV"})
    except Exception:  # a warm-up is a courtesy: the first answer then compiles instead
        pass

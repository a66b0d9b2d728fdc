"""The ``cspace-assist`` command line: parse, call the library, print.

Exit codes (DESIGN.md): 0 done, 1 no path found or a check failed, 2 bad usage or bad input.
Bad input is reported as one line per problem naming the file and the field, never a
traceback.
"""

from __future__ import annotations

import io
import math
import os
import sys
import time
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Literal, NoReturn

import numpy as np
import typer
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from .. import __version__
from ..core.arm import Arm, tip_from_config
from ..core.checks import MAX_SEED
from ..core.cspace_map import MAX_MAP_JOINTS, MAX_RESOLUTION, compute_cspace
from ..core.errors import CspaceAssistError, InputError, SceneError, UnknownFieldWarning
from ..core.fileio import (
    atomic_write_bytes,
    name_problem,
    parent_problem,
    replace_folder,
    writable_folder_problem,
)
from ..core.random_scene import MAX_RANDOM_OBSTACLES, RANDOM_ARMS, SHAPES, random_scene
from ..core.scene import Pose, Scene
from ..core.scene3d import is_scene3d
from ..core.scene_io import (
    DEFAULT_PROXIMITY_RANGE,
    builtin_scene_names,
    information_for,
    load_scene,
    parse_information,
    scene_to_json,
    write_scene,
)
from ..core.text import counted, printable
from ..core.torus import arc_lengths
from ..operators import keymap
from .bench import MAX_INFORMATION_MODELS
from .bench_suite import MAX_SUITE_FILES
from .study_report import REPORT_FILES

if TYPE_CHECKING:
    from ..core.path_io3d import Path3DRecord

__all__ = ["app"]

app = typer.Typer(
    name="cspace-assist",
    help="Assisted teleoperation of planar arms through their configuration space.",
    no_args_is_help=True,
    pretty_exceptions_show_locals=False,
    add_completion=False,
    # Help texts as Markdown: paragraphs reflow to the terminal, and brackets such as
    # [cluster] stay text (rich markup would eat them).
    rich_markup_mode="markdown",
)
scene_app = typer.Typer(help="List, show, check and make scenes.", no_args_is_help=True,
                        rich_markup_mode="markdown")
app.add_typer(scene_app, name="scene")
suite_app = typer.Typer(help="Make suites of tasks for the bench.", no_args_is_help=True,
                        rich_markup_mode="markdown")
app.add_typer(suite_app, name="suite")
study_app = typer.Typer(help="Run the paper's experiment with participants.",
                        no_args_is_help=True, rich_markup_mode="markdown")
app.add_typer(study_app, name="study")

# markup=False: names from files are printed as typed, never read as rich markup.
console = Console(highlight=False, soft_wrap=True, markup=False)

ResolutionOption = Annotated[int | None, typer.Option(
    "--resolution", "-n", min=4, max=MAX_RESOLUTION,
    help="C-space map cells per axis (default 512 for two links, 128 for three, 32 for four; "
         "at most 16384, 256 and 64).")]

SceneArg = Annotated[str, typer.Argument(help="A built-in scene name or a scene JSON file.",
                                         metavar="SCENE")]
MotionCheckOption = Annotated[Literal["certified", "sampled"], typer.Option(
    help="How OMPL checks motions while it plans: certified, or sampled as OMPL does (the path "
         "is certified afterwards either way).")]


def _fail(message: str) -> NoReturn:
    """Print ``error: message`` on standard error, as one line, and exit with code 2."""
    typer.echo(f"error: {printable(message)}", err=True)
    raise typer.Exit(2)


def _warm_up() -> None:
    """Load the compiled kernels first, saying why the first run after an install waits."""
    from planners import warm_up

    with console.status("loading the compiled kernels (the first run after an install "
                        "compiles them: about 16 s)"):
        warm_up()


@contextmanager
def user_errors() -> Iterator[None]:
    """Turn input errors into one line each on standard error and exit code 2."""
    try:
        yield
    except SceneError as exc:
        for line in exc.lines():
            typer.echo(f"error: {printable(line)}", err=True)
        raise typer.Exit(2) from None
    except CspaceAssistError as exc:
        _fail(str(exc))
    except OSError as exc:  # the file system refused: a read-only or odd folder
        where = f"{exc.filename}: " if exc.filename else ""
        _fail(f"{where}{exc.strerror or exc}")
    except MemoryError:  # beyond the estimate checked before (a limit the guard missed)
        from ..core.cspace_map import out_of_memory

        _fail(out_of_memory())


def _version(value: bool) -> None:
    if value:
        typer.echo(f"cspace-assist {__version__}")
        raise typer.Exit()


@app.callback()
def main(
    version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                          help="Print the version and exit.")] = False,
) -> None:
    """Assisted teleoperation of planar arms through their configuration space."""
    # Degenerate geometry makes shapely warn about NaNs it handles; users need not see them.
    warnings.filterwarnings("ignore", category=RuntimeWarning, module="shapely")
    # A field a file should not have (a typo) is one warning line each time it is read.
    warnings.simplefilter("always", UnknownFieldWarning)
    warnings.showwarning = _show_warning


#: How Python shows a warning, for the warnings that are not a file's unknown field.
_PYTHON_SHOWWARNING = warnings.showwarning


def _show_warning(message: Warning | str, category: type[Warning], *args: object,
                  **kwargs: object) -> None:
    """Print a file's unknown field as one ``warning:`` line; other warnings as Python does."""
    if issubclass(category, UnknownFieldWarning):
        typer.echo(f"warning: {printable(str(message))}", err=True)
    else:
        _PYTHON_SHOWWARNING(message, category, *args, **kwargs)


def _pose_text(scene: Scene, pose: Pose) -> str:
    x, y = tip_from_config(scene.arm, pose.config)
    given = ""
    if pose.xy:
        phi = f" phi={pose.phi:g}" if pose.phi is not None else ""
        given = f", given as xy=({pose.xy[0]:g}, {pose.xy[1]:g}){phi} elbow {pose.elbow}"
    angles = ", ".join(f"{t:.4f}" for t in pose.theta)
    return f"θ=({angles}) rad, tip at ({x:.3f}, {y:.3f}){given}"


@scene_app.command("list")
def scene_list() -> None:
    """List the built-in scenes."""
    table = Table("name", "links", "obstacles", "map", "virtual obstacles", "free components",
                  "path exists", title="Built-in scenes (each map at the resolution every "
                                       "command uses by default)")
    for name in builtin_scene_names():
        scene = load_scene(name)
        cmap = compute_cspace(scene.at(0.0))  # moving obstacles: where they are at time 0
        size = " x ".join([str(cmap.resolution)] * cmap.dof)
        table.add_row(name + (" (moving; at t = 0)" if scene.moving else ""), str(cmap.dof),
                      str(len(cmap.scene.obstacles)), size, str(cmap.virtual_obstacle_count),
                      str(cmap.free_component_count), "yes" if cmap.path_exists else "no")
    _wide().print(table)
    from ..core.scene3d import builtin_scene3d_names, read_scene3d

    spatial = Table("name", "arm", "steered joints", "obstacles",
                    title="Built-in 3-D scenes (scene@3: validate, cspace and plan take them)")
    for name in builtin_scene3d_names():
        scene3d = read_scene3d(name)
        spatial.add_row(name, scene3d.robot.name, ", ".join(scene3d.steered),
                        str(len(scene3d.obstacles)))
    _wide().print(spatial)


@scene_app.command("show")
def scene_show(
    scene: SceneArg,
    as_json: Annotated[bool, typer.Option("--json", help="Print the scene file instead.")] = False,
) -> None:
    """Describe a scene: its arm, obstacles, start and target."""
    with user_errors():
        loaded = load_scene(scene)
    if as_json:
        typer.echo(scene_to_json(loaded), nl=False)
        return
    arm = loaded.arm
    console.print(loaded.name, style="bold")
    links = "  ".join(f"l{k + 1}={length:g}" for k, length in enumerate(arm.links))
    console.print(f"  arm       {links}  link_radius={arm.link_radius:g}")
    area = sum(g.area for g in loaded.obstacles)
    console.print(f"  obstacles {len(loaded.obstacles)}, total area {area:.3f}")
    console.print(f"  start     {_pose_text(loaded, loaded.start)}")
    console.print(f"  target    {_pose_text(loaded, loaded.target)}")
    for line in _motion_lines(loaded):
        console.print(f"  moving    {line}")


def _motion_lines(scene: Scene) -> list[str]:
    """Return one line per moving obstacle: its repeat, keyframes and top speeds."""
    lines = []
    for m in scene.motions:
        translation, rotation = m.top_speeds
        lines.append(f"O{m.obstacle + 1}: {m.repeat}, {counted(len(m.keyframes), 'keyframe')} "
                     f"over {m.period:g} s, top speed {translation:.3g} units/s and "
                     f"{rotation:.3g} rad/s (its points at most {m.top_speed:.3g} units/s)")
    return lines


@scene_app.command("validate")
def scene_validate(
    file: Annotated[str, typer.Argument(help="The scene to check: a built-in name or a file, "
                                             "as every command takes it.", metavar="SCENE")],
) -> None:
    """Check a scene; print each problem on its own line (exit 2) or "valid" (exit 0).

    A built-in name is the built-in scene, as for show, plan and cspace (a file of that name
    in this folder is read as ./NAME). A 3-D arm's scene (scene@3: a URDF arm among 3-D
    obstacles) is checked whole, its URDF and meshes too.
    """
    if is_scene3d(file):
        _validate_scene3d(file)
        return
    with user_errors():
        loaded = load_scene(file)
    moving = f", {len(loaded.motions)} moving" if loaded.motions else ""
    console.print(f"{file}: valid scene {printable(loaded.name)!r} with "
                  f"{counted(len(loaded.obstacles), 'obstacle')}{moving}")
    for line in _motion_lines(loaded):
        console.print(f"  {line}")


def _validate_scene3d(file: str) -> None:
    """Check a 3-D scene and say what it holds (see `scene validate`)."""
    from ..core.scene3d import read_scene3d

    with user_errors():
        scene = read_scene3d(file)
    target = ("a tool point" if scene.target is None else "angles")
    console.print(f"{file}: valid 3-D scene {printable(scene.name)!r}: "
                  f"{printable(scene.robot.name)!r} with {scene.dof} steered joints "
                  f"({', '.join(map(printable, scene.steered))}), "
                  f"{counted(len(scene.obstacles), 'obstacle')}, the target as {target}")


@scene_app.command("random")
def scene_random(
    out: Annotated[Path, typer.Option("--out", "-o", help="Where to write the scene JSON.")],
    seed: Annotated[int, typer.Option(min=0, max=2**63 - 1,
                                      help="Seed of the random generator.")] = 0,
    obstacles: Annotated[int, typer.Option(min=0, max=MAX_RANDOM_OBSTACLES,
                                           help="Number of polygons.")] = 8,
    shape: Annotated[str, typer.Option(help=f"Obstacle shape: {', '.join(SHAPES)}.")] = "mixed",
    size_min: Annotated[float, typer.Option(help="Smallest obstacle diameter.")] = 0.15,
    size_max: Annotated[float, typer.Option(help="Largest obstacle diameter.")] = 0.45,
    link_radius: Annotated[float, typer.Option(min=0.0, help="Half the links' thickness.")] = 0.0,
    links: Annotated[int, typer.Option(min=2, max=MAX_MAP_JOINTS, help=(
        "Links of the arm: 2 (1.0, 0.8), 3 (1.0, 0.7, 0.5) or 4 (1.0, 0.7, 0.5, 0.3)."))] = 2,
    connected: Annotated[bool, typer.Option(
        help="Guarantee that the target is reachable from the start.")] = True,
) -> None:
    """Make a seeded random scene with a free start and target.

    Its name is random-SEED followed by the settings that differ from the defaults.
    """
    _check_out(out, "--out")
    with user_errors():
        arm = Arm(links=RANDOM_ARMS[links], link_radius=link_radius)
        scene = random_scene(seed, obstacles, size=(size_min, size_max), shape=shape,
                             arm=arm, connected=connected)
        _write(out, lambda: write_scene(scene, out))
    console.print(f"wrote {out}: {scene.name}, {counted(len(scene.obstacles), 'obstacle')}")


@suite_app.command("random")
def suite_random(
    out: Annotated[Path, typer.Option("--out", "-o", help="A new or empty folder.")],
    tasks: Annotated[int, typer.Option(min=1, max=MAX_SUITE_FILES,
                                       help="Number of tasks (scene files).")] = 20,
    seed: Annotated[int, typer.Option(min=0, max=2**63 - 1 - MAX_SUITE_FILES,
                                      help="Seed of the first task; task k has seed + k.")] = 0,
    obstacles: Annotated[int, typer.Option(min=0, max=MAX_RANDOM_OBSTACLES,
                                           help="Number of polygons of each scene.")] = 8,
) -> None:
    """Write a suite of seeded random tasks (random-SEED.json each) for `bench --suite`.

    Every task's target is reachable from its start. The same options give the same suite.
    """
    problem = name_problem(out) or (parent_problem(out) if not out.exists() else (
        None if out.is_dir() and not any(out.iterdir()) else "exists and is not an empty folder"))
    if problem:
        _fail(f"--out {out}: {problem}")

    def write_suite(staging: Path) -> list[Path]:
        files = []
        with Progress(console=console, transient=True) as progress:
            bar = progress.add_task(f"{tasks} random tasks", total=tasks)
            for k in range(tasks):
                files.append(staging / f"random-{seed + k}.json")
                write_scene(random_scene(seed + k, obstacles), files[-1])
                progress.advance(bar)
        return files

    with user_errors():
        replace_folder(out, write_suite)  # the suite appears whole, or not at all
    console.print(f"wrote {counted(tasks, 'task')} to {out}/ (seeds {seed} to "
                  f"{seed + tasks - 1}, {counted(obstacles, 'obstacle')} each); run them with "
                  f"`cspace-assist bench --suite {out}`")


def _check_study_folder(out: Path) -> None:
    """End with one line if ``out`` cannot be a study's folder (made if missing)."""
    problem = name_problem(out) or (parent_problem(out) if not out.exists() else (
        None if out.is_dir() else "exists and is not a folder"))
    if problem:
        _fail(f"--out {out}: {problem}")


@study_app.command("run")
def study_run(
    protocol: Annotated[Path, typer.Argument(
        help="A study protocol (cspace-assist/study@1).", metavar="PROTOCOL")],
    participant: Annotated[str, typer.Option(help="The participant's id: letters, digits, _ "
                                                  "or -.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="The study's folder; the "
                                                          "participant's trials go in OUT/ID.")],
    simulated: Annotated[bool, typer.Option(
        help="Simulated operators as the participant (labelled simulated), headless: a dry "
             "run of the protocol.")] = False,
    redo_damaged: Annotated[bool, typer.Option(
        help="Run again the trials whose file is damaged (unreadable, or not that trial's); "
             "without it such a file stops the run, saying which.")] = False,
) -> None:
    """Give a participant the protocol's trials, each recorded as it ends; resumable.

    Each trial opens the operator's figure locked to the condition's mode, with the
    instruction and the time left; it ends when the target is reached or the time is up.

    A second run for the same participant resumes at the first unfinished trial; one for a
    participant who has finished adds nothing. The conditions' order follows the protocol
    (fixed, or a latin square over the participants' order of arrival in OUT).
    """
    from ..core.study_io import check_participant, read_protocol, trial_plan
    from .study import enrol, run_study, window_trial

    with user_errors():
        checked = read_protocol(protocol)
        check_participant(participant)
    if not simulated and _headless():
        _fail("no display for the trials' figure; run the protocol headless with --simulated "
              "(a dry run with simulated participants)")
    _check_study_folder(out)
    _warm_up()
    with user_errors():
        plan = trial_plan(checked, enrol(checked, out, participant))
        before = {t.file for t in plan if (out / participant / t.file).exists()}
        with Progress(console=console, transient=True) as progress:
            bar = progress.add_task(f"{participant}: {len(plan)} trials",
                                    total=len(plan), completed=len(before))
            trial_runner = None if simulated else (
                lambda trial, seed: window_trial(checked, trial, seed))
            written = run_study(checked, out, participant, simulated=simulated,
                                run_trial=trial_runner, redo_damaged=redo_damaged,
                                progress=lambda trial: progress.advance(bar))
    redone = sum(f.name in before for f in written)
    left = sum(not (out / participant / t.file).exists() for t in plan)
    console.print(f"{participant}: {counted(len(written), 'trial')} recorded"
                  f"{f' ({redone} damaged, run again)' if redone else ''}, {left} left, "
                  f"{len(before) - redone} done before, in {out / participant}/")




@study_app.command("serve")
def study_serve(
    protocol: Annotated[Path, typer.Argument(
        help="A study protocol (cspace-assist/study@1).", metavar="PROTOCOL")],
    out: Annotated[Path, typer.Option("--out", "-o", help="The study's folder: the trials "
                                                          "as study run writes them, and "
                                                          "serve.sqlite.")],
    host: Annotated[str, typer.Option(help="The address to listen on (127.0.0.1: this "
                                           "machine only; put a reverse proxy with TLS in "
                                           "front for the internet).")] = "127.0.0.1",
    port: Annotated[int, typer.Option(min=1, max=65535, help="The port.")] = 8765,
) -> None:
    """Serve the protocol's trials to participants' browsers (needs the web extra).

    Send participants the address with their id, /?participant=ID (or another of the
    protocol's id_parameters); without one they get a fresh id. Each gives consent, reads the
    instructions and does the trials in the browser; the server certifies every motion and
    writes each trial as study run does, so study report reads OUT unchanged.
    """
    from ..core.study_io import read_protocol

    try:
        from .web_study import serve_study
    except ImportError as exc:
        _fail(f"study serve needs the web extra ({exc.name} is missing): "
              "pip install 'cspace-assist[web]'")
    with user_errors():
        checked = read_protocol(protocol)
    _check_study_folder(out)
    _warm_up()
    with user_errors():
        try:
            serve_study(checked, out, host=host, port=port,
                        announce=lambda line: typer.echo(printable(line)))
        except OSError as exc:
            _fail(f"--host {host} --port {port}: cannot serve there ({exc.strerror or exc})")


@study_app.command("report")
def study_report_command(
    folder: Annotated[Path, typer.Argument(help="The study's folder (study run --out).",
                                          metavar="FOLDER")],
    protocol: Annotated[Path, typer.Option(
        help="The protocol the study ran: every trial is checked and scored against its "
             "tasks.", metavar="PROTOCOL")],
    out: Annotated[Path | None, typer.Option(
        help=f"Also write {', '.join(REPORT_FILES)} as this folder (a new one, or an "
             "earlier report's).")] = None,
) -> None:
    """Print the paper's Table 1 per condition, the trials, the paired tests, the learning curve.

    Over the scored trials (not practice). Paired: participant and task matched, both trials
    successful; Wilcoxon signed-rank test (two-sided) and the rank-biserial correlation.

    Every figure is recomputed from the recorded samples against the protocol's tasks; a
    trial file that is not a trial of the protocol, embeds another scene, copies another or
    fails the certified check is a warning line and left out.
    """
    from ..core.study_io import read_protocol
    from .study_report import read_trials, report_folder_problem, study_report

    with user_errors():
        checked = read_protocol(protocol)
    problem = name_problem(folder) or (None if folder.is_dir() else "not a folder")
    if problem:
        _fail(f"{folder}: {problem}")
    if out is not None and report_folder_problem(out):
        _fail(f"--out {out}: {report_folder_problem(out)}")
    with user_errors():
        rows, problems = read_trials(folder, checked)
    for line in problems:
        typer.echo(f"warning: {printable(line)} (left out)", err=True)
    if not any(not r["practice"] for r in rows):
        _fail(f"{folder}: no scored trial recorded (run `cspace-assist study run` first)")
    from .tables import study_tables

    report = study_report(rows)
    wide = _wide()
    for table in study_tables(report):
        wide.print(table)
    if out is not None:
        from .study_report import write_report

        try:
            written = write_report(out, report)
        except OSError as exc:
            _fail(f"{out}: cannot write: {exc.strerror or exc}")
        console.print(f"wrote {counted(len(written), 'file')} to {out}/")


def _check_out(out: Path, option: str, scene: str | None = None) -> None:
    """Exit 2 before any work if ``out`` cannot be written, or is the input scene file."""
    problem = writable_folder_problem(out)
    if problem:
        _fail(f"{option} {out}: {problem}")
    if (scene is not None and not name_problem(scene) and Path(scene).exists()
            and Path(scene).resolve() == out.resolve()):
        _fail(f"{option} {out}: is the input scene; write the output elsewhere")


def _write(out: Path, write: object) -> None:
    """Call ``write()``; an OSError becomes one line and exit 2."""
    try:
        write()
    except OSError as exc:
        _fail(f"{out}: cannot write: {exc.strerror or exc}")


def _npy_bytes(occupied: np.ndarray) -> bytes:
    """Return an occupancy map as the bytes of a .npy file."""
    buf = io.BytesIO()
    np.save(buf, occupied)
    return buf.getvalue()


@app.command("cspace")
def cspace(
    scene: SceneArg,
    out: Annotated[Path, typer.Option("--out", "-o",
                                      help="FILE.png for the picture, FILE.npy for the map.")],
    resolution: ResolutionOption = None,
    at: Annotated[float, typer.Option("--at", min=0.0, max=1e6,
                                      help="For a scene with moving obstacles: the time "
                                           "(s) at which they are drawn and mapped.")] = 0.0,
) -> None:
    """Compute a scene's C-space: draw W-space beside C-space, or save the occupancy map.

    The .npy file holds the N x N (for three links N x N x N) bool array "occupied": its
    first index is the theta1 cell, its second the theta2 cell (and its third the theta3
    cell), with cell centres at (k + 1/2) 2pi / N. For three links the picture shows the
    (theta1, theta2) slices at the start's and the target's theta3. Moving obstacles are
    where they are at --at seconds (draw shows them move). For a 3-D arm's scene (scene@3):
    the map of its two or three steered joints (64 cells a joint for two, 24 for three), a
    limited joint's axis over its limits.
    """
    suffix = out.suffix.lower()
    if suffix not in (".png", ".npy"):
        _fail(f"{out}: --out must end in .png or .npy")
    _check_out(out, "--out", scene)
    if is_scene3d(scene):
        _cspace3d(scene, out, resolution)
        return
    with user_errors():
        loaded = load_scene(scene)
        if loaded.moving:
            console.print(f"{loaded.name}: the obstacles as they are at {at:g} s (they move: "
                          f"{', '.join(f'O{m.obstacle + 1}' for m in loaded.motions)})")
        cmap = compute_cspace(loaded.at(at), resolution)
    console.print(f"{cmap.scene.name}: {counted(len(cmap.scene.obstacles), 'W-space obstacle')}, "
                  f"{counted(cmap.virtual_obstacle_count, 'virtual obstacle')}, "
                  f"{counted(cmap.free_component_count, 'free component')}, "
                  f"path exists: {'yes' if cmap.path_exists else 'no'} "
                  f"({' x '.join([str(cmap.resolution)] * cmap.dof)} map)")
    if suffix == ".npy":
        data = _npy_bytes(cmap.occupied)
    else:
        from .plotting import cspace_png

        data = cspace_png(cmap)
    _write(out, lambda: atomic_write_bytes(out, data))
    console.print(f"wrote {out}")


#: The default cells per steered joint of a 3-D scene's map: two joints, three.
RESOLUTION_3D = {2: 64, 3: 24}


def _cspace3d(file: str, out: Path, resolution: int | None) -> None:
    """Map a 3-D scene's steered joints (`cspace` for scene@3): a picture or the array."""
    from ..core.cspace_map3d import compute_cspace3d
    from ..core.scene3d import read_scene3d

    with user_errors():
        scene = read_scene3d(file)
        n = RESOLUTION_3D.get(scene.dof, 16) if resolution is None else resolution
        occupied = compute_cspace3d(scene, n)
    console.print(f"{printable(scene.name)}: {' x '.join([str(n)] * scene.dof)} map of "
                  f"{', '.join(map(printable, scene.steered))}, "
                  f"{100 * occupied.mean():.1f}% of the cells blocked")
    if out.suffix.lower() == ".npy":
        data = _npy_bytes(occupied)
    else:
        from .plotting import cspace3d_png

        if scene.dof != 2:
            _fail(f"{out}: a picture is drawn of two steered joints; save FILE.npy for three")
        data = cspace3d_png(scene, occupied)
    _write(out, lambda: atomic_write_bytes(out, data))
    console.print(f"wrote {out}")


def _wide() -> Console:
    """Return the console for wide tables: the terminal, or 160 columns when not a terminal."""
    if sys.stdout.isatty():
        return console
    return Console(highlight=False, width=160, markup=False)


def _flag(option: str) -> str:
    """Return the command line's spelling of an option: ``time_limit`` -> ``--time-limit``."""
    return "--" + option.replace("_", "-")


def _print_planners() -> None:
    from planners import EXCLUDED_PLANNERS, PLANNERS

    table = Table("planner", "family", "arms", "options (default)", "what it is",
                  title="Planners (--planner NAME)", highlight=False)
    for name, record in PLANNERS.items():
        options = ", ".join(
            f"{_flag(o.name)} ({'auto' if o.default is None else o.default})"
            if o.name != "seed" or record.seeded else "--seed (no effect: deterministic)"
            for o in record.options.values())
        table.add_row(name, record.family, record.arms(), options or "-", record.description)
    _wide().print(table)
    console.print("Left out: " + "; ".join(f"{k} ({v})" for k, v in EXCLUDED_PLANNERS.items()))


def _within(low: float, high: float) -> Callable[[float], float]:
    """Return an option callback that takes a finite number from ``low`` to ``high``."""
    def check(value: float) -> float:
        if not (math.isfinite(value) and low <= value <= high):
            raise typer.BadParameter(f"must be a finite number from {low:g} to {high:g}, got "
                                     f"{value!r}")
        return value
    return check


@app.command("plan")
def plan_command(
    scene: SceneArg,
    planner: Annotated[str, typer.Option("--planner", "-p",
                                         help="A planner name, or 'list' to list them.")],
    out: Annotated[Path | None, typer.Option(
        "--out", "-o", help="Where to write the path: FILE.json or FILE.csv.")] = None,
    seed: Annotated[int | None, typer.Option(
        min=0, max=MAX_SEED, help="Seed of the sampling planners (default 0); every planner "
                                  "takes it, and a deterministic one's result does not depend "
                                  "on it.")] = None,
    time_limit: Annotated[float | None, typer.Option(
        min=0.001, max=3600.0, help="Seconds for the planner, everything it does included "
                                    "(default 1; the optimum's 60).")] = None,
    simplify: Annotated[bool | None, typer.Option(
        "--simplify/--no-simplify", help="Simplify OMPL paths (default: simplify).")] = None,
    motion_check: Annotated[Literal["certified", "sampled"] | None, typer.Option(
        help="How OMPL checks motions while it plans: certified (the default), or sampled as "
             "OMPL does (the path is certified afterwards either way).")] = None,
    resolution: Annotated[int | None, typer.Option(
        min=16, max=MAX_RESOLUTION, help="Map resolution of the optimum and Bug1's step 2pi/N "
                                         "(default 512 for two links, 128 for three).")] = None,
    speed: Annotated[float | None, typer.Option(
        min=1e-6, max=1000.0, help="Among moving obstacles: the arm's top joint speed, rad/s "
                                   "in the paper's metric (default 0.4, a held key's).")] = None,
    horizon: Annotated[float | None, typer.Option(
        min=0.001, max=3600.0, help="Among moving obstacles: seconds of the world searched "
                                    "(default 60).")] = None,
    plot: Annotated[Path | None, typer.Option(
        help="Also draw the path over W-space and C-space into FILE.png.")] = None,
    max_velocity: Annotated[float, typer.Option(
        callback=_within(1e-6, 1e3),
        help="For FILE.traj.json: each joint's speed limit, rad/s (1e-6 to 1000).")] = 1.0,
    max_acceleration: Annotated[float, typer.Option(
        callback=_within(1e-6, 1e4), help="For FILE.traj.json: each joint's acceleration "
                                          "limit, rad/s^2 (1e-6 to 10000).")] = 2.0,
) -> None:
    """Run one planner on a scene's task, print a summary and export the path.

    FILE.traj.json is a ROS JointTrajectory-shaped JSON: the path timed under the joint
    limits (trapezoidal stretches, at rest at its ends and corners).

    Each planner takes only its own options (`--planner list` shows them); giving another is
    an error. Exit 0 when solved with a certified path, 1 when there is no path or the path
    fails the certified check (then nothing is written), 2 for bad input.
    """
    from planners import PLANNERS, plan

    if planner == "list":
        _print_planners()
        return
    if planner not in PLANNERS:
        _fail(f"--planner: unknown planner {planner!r}; `cspace-assist plan SCENE --planner "
              "list` lists them")
    if out is None:
        _fail("--out is required (FILE.json, FILE.csv or FILE.traj.json)")
    if out.suffix.lower() not in (".json", ".csv"):
        _fail(f"{out}: --out must end in .json, .csv or .traj.json")
    if plot is not None and plot.suffix.lower() != ".png":
        _fail(f"{plot}: --plot must end in .png")
    _check_out(out, "--out", scene)
    if plot is not None:
        _check_out(plot, "--plot", scene)
    record = PLANNERS[planner]
    values = {"seed": seed, "time_limit": time_limit, "simplify": simplify,
              "motion_check": motion_check, "resolution": resolution, "speed": speed,
              "horizon": horizon}
    given = {name: value for name, value in values.items() if value is not None}
    for name in given:
        if name not in record.options:
            takes = ", ".join(map(_flag, record.options)) or "none"
            _fail(f"{_flag(name)}: {planner} takes no such option (its options: {takes})")

    if is_scene3d(scene):
        _plan3d(scene, planner, out, given, plot, (max_velocity, max_acceleration))
        return

    from ..core.path_io import write_path
    from ..core.torus import path_length

    with user_errors():
        loaded = load_scene(scene)
    if plot is not None and loaded.moving:
        _fail(f"{plot}: --plot draws a still world; among moving obstacles watch the plan with "
              "`cspace-assist replay FILE`")
    if plot is not None and loaded.arm.dof > MAX_MAP_JOINTS:
        _fail(f"{plot}: --plot draws the path over the C-space map, of up to {MAX_MAP_JOINTS} "
              f"joints; this arm has {loaded.arm.dof} (replay FILE shows the arm moving)")
    if out.name.lower().endswith(".traj.json") and loaded.moving:
        _fail(f"{out}: a trajectory retimes the path, and among moving obstacles the plan's "
              "times are what is certified: export FILE.json or FILE.csv")
    _warm_up()
    with user_errors():
        result = plan(loaded, planner, **given)
    if not result.succeeded:
        console.print(result.summary().replace(", NOT valid", ""))
        console.print(f"{result.why_not(loaded, resolution)}; nothing written")
        raise typer.Exit(1)
    console.print(result.summary())
    if result.times is not None:
        bound = result.details.get("arrival_lower_bound")  # the optimum in time's alone
        console.print(f"arrives at {result.details['arrival_time']:.2f} s" + (
            f" (no path arrives before {bound:.2f} s at {result.details['speed']:g} rad/s)"
            if bound is not None else "") +
            f", least clearance {result.details['min_clearance']:.3f}")
    # Planner paths carry no clock: time them at a nominal 1 rad/s in the paper's metric;
    # among moving obstacles the clock is the plan's.
    t = arc_lengths(result.path) if result.times is None else result.times
    if out.name.lower().endswith(".traj.json"):
        from ..core.trajectory import write_trajectory

        timed = []
        with user_errors():
            _write(out, lambda: timed.append(write_trajectory(
                out, loaded, result.path, max_velocity, max_acceleration)))
        console.print(f"wrote {out} (a joint trajectory under {max_velocity:g} rad/s and "
                      f"{max_acceleration:g} rad/s^2: {timed[0].t[-1]:.1f} s, the path as "
                      f"planned {timed[0].as_planned_s:.1f} s)")
    else:
        with user_errors():
            _write(out, lambda: write_path(out, loaded, result.path, t, source=planner,
                                           extra_metrics=result.metrics))
        console.print(f"wrote {out} ({counted(len(result.path), 'sample')}, "
                      f"{path_length(result.path):.3f} rad)")
    if plot is not None:
        from .plotting import cspace_png

        picture = cspace_png(compute_cspace(loaded, resolution), {planner: result.path})
        _write(plot, lambda: atomic_write_bytes(plot, picture))
        console.print(f"wrote {plot}")


#: The suite of the built-in 3-D scenes (`cspace_assist.apps.bench3d`).
SUITE_3D = "3d"


def _bench3d(planners: tuple[str, ...], runs: int, time_limit: float, simulated: bool,
             out: Path) -> None:
    """Run the bench of the 3-D scenes (`bench --suite 3d`), print its table, write it."""
    from planners.plan3d import PLANNERS_3D

    from ..core.scene3d import builtin_scene3d_names
    from .bench3d import bench3d_table, run_bench3d, write_bench3d

    others = [n for n in planners if n not in PLANNERS_3D]
    if others:
        _fail(f"--planners: {', '.join(others)} do not plan 3-D scenes; these do: "
              f"{', '.join(PLANNERS_3D)}")
    scenes = builtin_scene3d_names()
    began = time.perf_counter()
    with Progress(console=console, transient=True) as progress:
        bar = progress.add_task(f"{len(scenes)} 3-D scenes", total=len(scenes))
        with user_errors():
            records = run_bench3d(planners, runs, time_limit, simulated,
                                  progress=lambda name: progress.advance(bar))
    _wide().print(bench3d_table(records))
    with user_errors():
        written = write_bench3d(out, records)
    console.print(f"{len(records)} runs in {time.perf_counter() - began:.1f} s; wrote "
                  f"{len(written)} files to {out}/ (results.csv, results.json)")


def _plan3d(file: str, planner: str, out: Path, given: dict[str, object],
            plot: Path | None, limits: tuple[float, float]) -> None:
    """Plan a 3-D scene's task (`plan` for scene@3) and export the path; see `plan3d`.

    ``limits``: a trajectory's joint speed and acceleration limits (rad/s, rad/s^2).
    """
    from planners.plan3d import PLANNERS_3D, plan3d

    from ..core.path_io3d import write_path3d, write_trajectory3d
    from ..core.scene3d import read_scene3d

    if planner not in PLANNERS_3D:
        _fail(f"--planner: {planner} does not plan 3-D scenes; these do: "
              f"{', '.join(PLANNERS_3D)}")
    with user_errors():
        scene = read_scene3d(file)
    if plot is not None and scene.dof != 2:
        _fail(f"{plot}: --plot draws the path over the map of two steered joints; this scene "
              f"steers {scene.dof}")
    with user_errors():
        result = plan3d(scene, planner, **{k: v for k, v in given.items()
                                           if k in ("seed", "time_limit", "simplify",
                                                    "resolution")})
    if plot is not None and result.succeeded:
        from ..core.cspace_map3d import compute_cspace3d
        from .plotting import cspace3d_png

        with user_errors():
            picture = cspace3d_png(scene, compute_cspace3d(scene, 128), {planner: result.path})
        _write(plot, lambda: atomic_write_bytes(plot, picture))
    if not result.succeeded:
        console.print(result.summary().replace(", NOT valid", ""))
        why = result.details.get("why") or {"no_path": "no path on the map",
                                             "timeout": "no path found in time"}.get(
            result.status, "the path failed the certified check")
        console.print(f"{why}; nothing written")
        raise typer.Exit(1)
    console.print(result.summary())
    if out.name.lower().endswith(".traj.json"):
        timed = []
        with user_errors():
            _write(out, lambda: timed.append(write_trajectory3d(out, scene, result.path,
                                                                *limits)))
        console.print(f"wrote {out} (a joint trajectory of every joint of "
                      f"{printable(scene.robot.name)!r} under {limits[0]:g} rad/s and "
                      f"{limits[1]:g} rad/s^2: {timed[0].t[-1]:.1f} s)")
        return
    with user_errors():
        _write(out, lambda: write_path3d(out, scene, result.path, arc_lengths(result.path),
                                         source=planner, extra_metrics=result.metrics))
    console.print(f"wrote {out} ({counted(len(result.path), 'sample')}, "
                  f"{result.path_length:.3f} rad over {', '.join(map(printable, scene.steered))})")
    if plot is not None:
        console.print(f"wrote {plot}")


def _headless() -> bool:
    """Return whether no window can be opened (no display, or a non-interactive backend)."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                 or os.environ.get("WAYLAND_DISPLAY")):
        return True
    import matplotlib

    return matplotlib.get_backend().lower() in ("agg", "pdf", "svg", "ps", "cairo", "template")


#: The pointer's controls of the operator's figure, for the help of draw (the keys come from
#: the key registry, `cspace_assist.operators.keymap`).
DRAW_POINTER = """Mouse: drag in the C-space pane to move the C-point; in W-space the left button
near a joint turns that joint, the middle button (or the left in tip mode) drags the endpoint;
shift-click in W-space sets the target there. Click the target box, type x, y (three links or
more: x, y or x, y, φ) and press enter to set a target (escape or enter gives the keyboard
back). Three links or more: the C-space pane is the slice through the arm's other joints; the
scroll wheel over it turns the joint after the slice's pair, and shift held while dragging the
tip turns its orientation φ."""

DRAW_MORE = """With --record, r and n first save the recording so far beside FILE.json as
FILE-1.json, ...

Among moving obstacles the world waits, paused, until space starts it.

With --sensor tactile or --sensor proximity --range R (or a scene whose information model is
not complete), you see only what the arm has sensed: fog over the C-space you do not know,
known blocked dark, known free white, and in W-space only the sensed parts of the obstacles
(--show-world draws the rest faintly). The computer still refuses every colliding motion."""


def key_help(where: str) -> str:
    """Return the keys of context ``where`` (of `keymap.CONTEXTS`) as a Markdown list."""
    return "\n".join(f"- {line}" for line in keymap.help_lines(where))


@app.command("draw", help=f"Open the operator's figure: steer the arm in C-space or W-space."
                          f"\n\n{DRAW_POINTER}\n\nKeys:\n\n{key_help('live')}\n\n{DRAW_MORE}")
def draw(
    scene: Annotated[str, typer.Argument(help="A built-in scene name or a scene JSON file.",
                                         metavar="SCENE")] = "paper-fig3",
    record: Annotated[Path | None, typer.Option(
        help="Save the recording to FILE.json as you go, on reaching the target and on close "
             "(a CSV beside it on close).")] = None,
    step: Annotated[float, typer.Option(min=1e-4, max=0.5, help="Largest joint motion per "
                                                                "update, radians.")] = 0.02,
    assist: Annotated[bool, typer.Option(help="Slide along obstacles instead of stopping.")]
    = False,
    resolution: ResolutionOption = None,
    sensor: Annotated[str | None, typer.Option(
        help="What the arm senses and you see: complete, tactile, or proximity (with --range); "
             "the scene's information model by default.")] = None,
    sensing_range: Annotated[float | None, typer.Option(
        "--range", help=f"Range of the proximity sensors, scene units (default "
                        f"{DEFAULT_PROXIMITY_RANGE:g}).")] = None,
    show_world: Annotated[bool, typer.Option(
        help="With incomplete information, also draw the obstacles not sensed, faintly.")]
    = False,
    web: Annotated[bool, typer.Option(
        help="Open the operator's page in the default browser instead of a window (served on "
             "127.0.0.1 only; needs the web extra, as the README says).")]
    = False,
    port: Annotated[int, typer.Option(min=0, max=65535, help="With --web: the port (0: a "
                                                             "free one).")] = 0,
    browser: Annotated[bool, typer.Option(help="With --web: open the page in the default "
                                               "browser (else only print its address).")]
    = True,
) -> None:
    """Open the operator's figure (the help text: DRAW_POINTER, the key registry, DRAW_MORE)."""
    if record is not None:
        if record.suffix.lower() != ".json":
            _fail(f"{record}: --record must end in .json")
        _check_out(record, "--record", scene)
    if is_scene3d(scene):
        others = {"--assist": assist, "--sensor": sensor, "--range": sensing_range,
                  "--show-world": show_world, "--web": web}
        given = [name for name, value in others.items() if value not in (None, False)]
        if given:
            _fail(f"{given[0]}: a 3-D scene's figure takes --record, --step and --resolution")
        _draw3d(scene, record, step, resolution)
        return
    with user_errors():
        loaded = load_scene(scene)
        loaded = loaded.replace(information=information_for(loaded.information, sensor,
                                                            sensing_range))
    if web:
        _draw_on_the_web(loaded, record, step, assist, resolution, port, browser)
        return
    if _headless():
        at = " --at SECONDS" if loaded.moving else ""
        picture = (f"`cspace-assist cspace {scene}{at} --out FILE.png`"
                   if loaded.arm.dof <= MAX_MAP_JOINTS else
                   f"`cspace-assist plan {scene} --planner rrtconnect --out FILE.json`")
        _fail(f"no display for the interactive figure; instead: {picture}")
    import matplotlib.pyplot as plt

    from ..operators.console import Console
    from ..operators.recording import RecordingPolicy
    from ..operators.session import OperatorSession
    from .figure import OperatorFigure

    _warm_up()
    session = OperatorSession(loaded, step=step, tip_step=step, assist=assist,
                              resolution=resolution)
    console = Console(session, recording=RecordingPolicy(record, autosave=record is not None))
    OperatorFigure(console, show_world=show_world)
    try:
        plt.show()
    finally:  # the window closed, or the process is stopped: the recording policy writes
        console.interface_closed()


def _draw3d(file: str, record: Path | None, step: float, resolution: int | None) -> None:
    """Open the 3-D scene's figure (`draw` for scene@3); on close, export to ``record``."""
    from ..core.scene3d import read_scene3d

    with user_errors():
        scene = read_scene3d(file)
    if _headless():
        _fail(f"no display for the interactive figure; instead: `cspace-assist cspace {file} "
              "--out FILE.png`")
    import matplotlib.pyplot as plt

    from ..operators.console3d import Console3D
    from ..operators.recording import RecordingPolicy
    from ..operators.session3d import Session3D
    from .figure3d import OperatorFigure3D

    with user_errors():
        console3d = Console3D(Session3D(scene, step=step), resolution,
                              RecordingPolicy(record, autosave=record is not None))
    OperatorFigure3D(console3d)
    try:
        plt.show()
    finally:  # the window closed, or the process is stopped: the console writes
        with user_errors():
            for file in console3d.interface_closed():
                console.print(f"wrote {file}")


def _draw_on_the_web(scene: Scene, record: Path | None, step: float, assist: bool,
                     resolution: int | None, port: int, browser: bool) -> None:
    """Serve the operator's page for ``draw --web`` until it is closed (q) or Ctrl-C."""
    try:
        from .web_server import serve_local
    except ImportError as exc:
        _fail(f"--web needs the web extra ({exc.name} is missing): "
              "pip install 'cspace-assist[web]'")
    from ..operators.console import Console
    from ..operators.recording import RecordingPolicy
    from ..operators.session import OperatorSession

    _warm_up()
    session = OperatorSession(scene, step=step, tip_step=step, assist=assist,
                              resolution=resolution)
    console = Console(session, recording=RecordingPolicy(record, autosave=record is not None))
    try:
        serve_local(console, port=port, open_browser=browser,
                    announce=lambda line: typer.echo(line))
    except OSError as exc:
        _fail(f"--port {port}: cannot serve there ({exc.strerror or exc})")
    finally:
        console.interface_closed()


@app.command("replay", help="Play a recorded (or planned) path back in the operator's figure. "
                          "Segments that fail the certified check are marked with red crosses "
                          f"in C-space and counted in the status line.\n\nKeys:\n\n"
                          f"{key_help('replay')}")
def replay(
    file: Annotated[Path, typer.Argument(help="A path JSON file, e.g. from draw --record.",
                                        metavar="FILE")],
    speed: Annotated[float, typer.Option(min=0.01, max=1000.0,
                                         help="Playback speed; 1 is real time.")] = 1.0,
    skip_idle: Annotated[bool, typer.Option(
        help="Play pauses longer than a second as one second (the file keeps the real "
             "times, and the status line shows them).")] = True,
    resolution: ResolutionOption = None,
    scene: Annotated[str | None, typer.Option(
        help="A 3-D recording's scene (scene@3, or a built-in name) when its URDF is not "
             "beside the recording (a study's trial: the protocol's task); the recording "
             "must embed it.", metavar="SCENE")] = None,
) -> None:
    """Play a recorded (or planned) path back in the operator's figure (see the help)."""
    from ..core.path_io3d import Path3DRecord, read_recording

    with user_errors():
        record = read_recording(file)
    if isinstance(record, Path3DRecord):
        _replay3d(file, record, scene, speed, skip_idle, resolution)
        return
    if scene is not None:
        _fail(f"--scene {scene}: a planar recording embeds its scene whole; --scene is for "
              "3-D recordings")
    if _headless():
        _fail("no display to replay in; draw the recording on its task instead with "
              f"`cspace-assist bench --operator {file} --planners optimal --no-simulated "
              "--out DIR` (DIR/pictures)")
    import matplotlib.pyplot as plt

    from ..operators.replay import ReplayConsole
    from ..operators.session import OperatorSession
    from .figure import OperatorFigure

    console = ReplayConsole(OperatorSession(record.scene, resolution=resolution), record,
                            skip_idle=skip_idle)
    console.play(speed)
    OperatorFigure(console)
    plt.show()


def _replay3d(file: Path, record: Path3DRecord, scene: str | None, speed: float, skip_idle: bool,
              resolution: int | None) -> None:
    """Play a 3-D recording (``record``, read from ``file``) back in the 3-D figure."""
    from ..core.path_io3d import scene_of_path3d

    with user_errors():
        played = scene_of_path3d(record, file, scene)
    if _headless():
        _fail(f"{file}: no display to replay in (a 3-D replay opens the 3-D figure; run it "
              "where there is a display, or under Xvfb)")
    import matplotlib.pyplot as plt

    from ..operators.replay3d import ReplayConsole3D
    from .figure3d import OperatorFigure3D

    console = ReplayConsole3D(played, record, skip_idle=skip_idle, resolution=resolution)
    console.play(speed)
    OperatorFigure3D(console)
    plt.show()


@app.command("bench")
def bench(
    suite: Annotated[str, typer.Option(help="A built-in suite (default), a folder of scene "
                                            "files, or 3d: the built-in 3-D scenes.")]
    = "default",
    operator: Annotated[list[Path] | None, typer.Option(
        help="An operator recording (path JSON); repeat for more.")] = None,
    planners: Annotated[str, typer.Option(help="Planners, comma-separated (see `plan --planner "
                                               "list`); Bug1 and the optimum always run.")]
    = "rrt,rrtconnect,prm",
    runs: Annotated[int, typer.Option(min=1, max=1000,
                                      help="Runs of each OMPL planner (seeds 0..K-1).")] = 5,
    time_limit: Annotated[float, typer.Option(min=0.01, max=3600.0,
                                              help="Seconds per planner run.")] = 0.5,
    motion_check: MotionCheckOption = "certified",
    workers: Annotated[int, typer.Option(min=1, max=64,
                                         help="Tasks run in parallel processes.")] = 1,
    scheduler: Annotated[str | None, typer.Option(
        help="Run the tasks on a Dask distributed cluster: its scheduler's address, e.g. "
             "tcp://host:8786 (needs the cluster extra; see above); "
             "--workers is then the cluster's.")] = None,
    simulated: Annotated[bool, typer.Option(help="Run the simulated operators too.")] = True,
    information: Annotated[str, typer.Option(
        help="Information models, comma-separated: complete, tactile, proximity:R (R in scene "
             "units). Under each run the sensor-based planners (Bug1; Bug2 and replan too when "
             "a model is not complete) and the C-space simulated operator.")] = "complete",
    out: Annotated[Path, typer.Option(help="Folder for the results.")] = Path("bench-results"),
) -> None:
    """Compare operators with Bug1, OMPL's planners and the optimum, task by task.

    Writes results.csv, results.json, OMPL benchmark logs with their SQLite database (open it
    in Planner Arena) and pictures into --out, replacing an earlier run's folder as a whole
    (a folder holding other files is refused). A scene file of the suite that cannot be read
    is reported on one line and left out; the rest runs. A recording that cannot be read stops
    the bench before it computes anything. --scheduler needs the cluster extra: pip install
    'cspace-assist[cluster]'.
    """
    from planners import PLANNERS

    from .bench import Settings, out_folder_problem, run_bench, write_outputs
    from .bench_suite import load_suite, match_recordings

    names = tuple(dict.fromkeys(n.strip() for n in planners.split(",") if n.strip()))
    unknown = [n for n in names if n not in PLANNERS]
    if unknown:
        _fail(f"--planners: unknown {', '.join(unknown)} (planners: {', '.join(PLANNERS)})")
    problem = out_folder_problem(out)
    if problem:
        _fail(f"--out {out}: {problem}")
    if suite == SUITE_3D:
        if operator or information != "complete" or scheduler is not None or workers != 1:
            _fail("--suite 3d: runs the built-in 3-D scenes in this process; it takes "
                  "--planners, --runs, --time-limit, --simulated and --out")
        _bench3d(names, runs, time_limit, simulated, out)
        return
    with user_errors():
        given = [m for m in information.split(",") if m.strip()]
        if len(given) > MAX_INFORMATION_MODELS:
            raise InputError(f"--information: at most {MAX_INFORMATION_MODELS} models, got "
                             f"{len(given)} (each runs every sensor-based planner on every task)")
        models = tuple(dict.fromkeys(parse_information(m).label for m in given))
        if not models:
            raise InputError("--information: name at least one model (complete, tactile, "
                             "proximity:R)")
        tasks, problems = load_suite(suite)
        tasks, left_out = match_recordings(tasks, operator or [])
    for line in [*problems, *left_out]:
        typer.echo(f"warning: {printable(line)} (left out)", err=True)
    if not operator:
        console.print("No operator recording given: make one with `cspace-assist draw SCENE "
                      "--record FILE.json` and pass it with --operator FILE.json.")
    settings = Settings(planners=names, runs=runs, time_limit=time_limit,
                        motion_check=motion_check, simulated=simulated, information=models)
    if scheduler is None:  # the cluster's workers load their own
        _warm_up()
    began = time.perf_counter()
    with Progress(console=console, transient=True) as progress:
        bar = progress.add_task(f"{len(tasks)} tasks", total=len(tasks))
        with user_errors():
            records, paths = run_bench(tasks, settings, workers=workers, scheduler=scheduler,
                                       progress=lambda name: progress.advance(bar))
    total = time.perf_counter() - began
    from .tables import bench_tables

    wide = _wide()
    for table in bench_tables(records, settings, tasks):
        wide.print(table)
    left_out: list[str] = []
    try:
        written = write_outputs(out, tasks, records, paths, settings, total, left_out)
    except OSError as exc:
        _fail(f"{out}: cannot write: {exc.strerror or exc}")
    for line in left_out:
        typer.echo(f"warning: {printable(line)}", err=True)
    console.print(f"{len(records)} runs in {total:.1f} s; wrote {len(written)} files to {out}/ "
                  "(results.csv, results.json, benchmark.db, ompl/*.log, pictures/*.png)")


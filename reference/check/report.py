"""The static HTML report of a check: an index with the matrix of models by engines,
and one page per model (card, lint, disagreements with causes and evidence, every
comparison, error by joint, errors over the states, the worst state as a stick
figure, and torque contributions along a quintic trajectory). Templates are jinja2
(reference/check/templates), figures matplotlib PNGs; the pages open offline."""

from __future__ import annotations

import argparse
import multiprocessing
import os
import re
import shlex

import numpy as np

import nedyn
from nedyn.kinematics import root_pose
from nedyn.quantities import QUANTITIES

from nedyn.cli import file_options

from .. import registry
from . import files, output
from .compare import IDENTITY_ENGINE, SELF_CHECKS
from .verdict import GATE_FAILS, STATUSES, UNEXPLAINED, UNSUPPORTED

# the worst first; 'unsupported' (nothing answered) after 'agree'
STATUS_ORDER = tuple(s for s in reversed(STATUSES) if s != UNSUPPORTED) + (UNSUPPORTED,)


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name)


def _pages(results) -> dict:
    """label -> the file name of its page, distinct even where two labels slug alike."""
    out, taken = {}, set()
    for r in results:
        stem, k = f"model-{_slug(r.model)}", 1
        while (stem if k == 1 else f"{stem}-{k}") in taken:
            k += 1
        stem = stem if k == 1 else f"{stem}-{k}"
        taken.add(stem)
        out[r.model] = f"{stem}.html"
    return out


def _matrix_cell(records: list) -> dict:
    answered = [r for r in records if r.status != "unsupported"]
    if not records:
        return {"status": "unsupported", "text": "", "title": "not run"}
    if not answered:
        return {"status": "unsupported", "text": "-", "title": records[0].cause or ""}
    worst = min(answered, key=lambda r: STATUS_ORDER.index(r.status))
    ratio = max(r.max_rel_err / r.budget for r in answered)
    return {"status": worst.status, "text": f"{ratio:.0e}",
            "title": f"{worst.status}; worst error / budget = {ratio:.2g}"}


def _budget_fraction(record) -> float:
    """The record's error as a fraction of its budget; inf for an error that is not finite."""
    fraction = record.max_rel_err / record.budget
    return fraction if np.isfinite(fraction) else np.inf


def _in_table_order(quantities) -> list:
    """The quantities as ``nedyn.quantities`` lists them, then nedyn's identities as
    ``SELF_CHECKS`` does, then any other (a JSON from another version) by name."""
    order = [*QUANTITIES, *SELF_CHECKS]
    return sorted(quantities, key=lambda q: (order.index(q) if q in order else len(order), q))


def _witness_cell(engines) -> dict:
    """A cell of the witness table: how many engines answer, which, and whether that is enough."""
    if engines is None:
        return {"status": "unsupported", "text": "undefined", "title": "undefined at every sampled state (the record says why)"}
    return {"status": "agree" if len(engines) >= 2 else "nedyn-fails", "text": str(len(engines)),
            "title": ", ".join(sorted(engines)) or "no engine answers"}


def _at_sampled_states(record) -> bool:
    """Whether the record's errors are over the sampled states (not nedyn's identities, not
    an engine that answers at states of its own)."""
    if record.engine == IDENTITY_ENGINE:
        return False
    try:
        return not registry.engine_class(record.engine).own_states
    except ValueError:              # read back from a JSON file, the engine no longer registered
        return True


_DRAWING: tuple = ()        # (results, folder, stems) for the forked drawing processes


def _all_figures(results, folder: str, stems: dict, jobs: int) -> dict:
    """label -> the figures of each model (``_figures``), drawn by jobs forked processes
    (matplotlib draws in one thread: processes are what make it parallel)."""
    global _DRAWING
    drawable = [k for k, r in enumerate(results) if r.case is not None and "error" not in r.card]
    _DRAWING = (results, folder, stems)
    try:
        if jobs > 1 and len(drawable) > 1:
            with multiprocessing.get_context("fork").Pool(min(jobs, len(drawable)), initializer=_drawer) as pool:
                drawn = pool.map(_draw, drawable, chunksize=1)
                pool.close()            # done: let the workers exit, rather than the context's terminate()
                pool.join()
        else:
            drawn = [_draw(k) for k in drawable]
    finally:
        _DRAWING = ()
    out = {r.model: [] for r in results}
    out.update({results[k].model: figures for k, figures in zip(drawable, drawn)})
    return out


def _drawer() -> None:
    """A drawing process's signals: SIGTERM ends it quietly (it inherits the check's handler,
    which turns SIGTERM into an interrupt for the main process), and Ctrl-C is the main
    process's to handle."""
    import signal

    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _draw(k: int) -> list:
    results, folder, stems = _DRAWING
    return _figures(results[k], folder, stems[results[k].model])


def _figures(result, folder: str, stem: str) -> list:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter

    robot, states = result.case.robot, result.case.states
    answered = [r for r in result.records if r.error_by_joint and _at_sampled_states(r)]
    out = []

    def save(fig, suffix, caption, bottom: float = 0.55, top: float = 0.3):
        """Save with fixed margins (inches): tight_layout's extra draw cost as much as
        the drawing itself, for nothing these simple plots need."""
        name = f"{stem}-{suffix}.png"
        width, height = fig.get_size_inches()
        if not any(getattr(ax, "name", "") == "3d" for ax in fig.axes):
            fig.subplots_adjust(left=0.75 / width, right=1 - 0.15 / width, bottom=bottom / height,
                                top=1 - top / height, wspace=0.35)
        fig.savefig(os.path.join(folder, name), dpi=80)
        plt.close(fig)
        out.append((name, caption))

    names = robot.dof_names            # a floating base's six coordinates first
    if answered:
        names_height = 0.15 + 0.06 * max(len(name) for name in names)   # rotated, 6 points
        fig, ax = plt.subplots(figsize=(max(6, 0.28 * robot.nv + 3), 2.6 + names_height))
        by_engine = {}
        for r in answered:
            e = by_engine.setdefault(f"{r.engine} {r.mode}", np.zeros(robot.nv))
            by_engine[f"{r.engine} {r.mode}"] = np.maximum(e, r.error_by_joint)
        for label, errors in sorted(by_engine.items()):
            ax.semilogy(range(robot.nv), np.maximum(errors, 1e-18), "o-", ms=3, label=label)
        ax.minorticks_off()                 # a log axis's minor ticks cost a third of the drawing, for nothing
        # "1e-16" as plain text: mathtext's 10^-16 is parsed label by label
        ax.yaxis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:.0e}"))
        ax.set_xticks(range(robot.nv), names, rotation=90, fontsize=6)
        ax.set_ylabel("worst scaled error")
        ax.legend(fontsize=6, ncol=2)
        save(fig, "by-joint", "Error by joint (worst over the quantities and states)", bottom=names_height)

        fig, ax = plt.subplots(figsize=(6, 3.2))
        for label in sorted(by_engine):
            values = np.concatenate([r.error_by_state for r in answered if f"{r.engine} {r.mode}" == label])
            ax.hist(np.log10(np.maximum(values, 1e-18)), bins=30, histtype="step", label=label)
        ax.set_xlabel("log10 scaled error")
        ax.set_ylabel("comparisons x states")
        ax.legend(fontsize=6)
        save(fig, "distribution", "Distribution of the errors over the sampled states", bottom=0.5)

        worst = max(answered, key=lambda r: r.max_rel_err / r.budget)
        k = states.labels.index(worst.worst_state)
        T = nedyn.body_poses(robot, states.q[k])
        T_root = root_pose(robot, states.q[k])
        fig = plt.figure(figsize=(4.5, 4.5))
        ax = fig.add_subplot(projection="3d")
        points = np.vstack([T_root[:3, 3], T[:, :3, 3]])
        links = np.full((3 * robot.n, 3), np.nan)         # parent -> child segments, nan between them:
        links[0::3], links[1::3] = points[np.asarray(robot.parent, dtype=int) + 1], points[1:]   # one line
        ax.plot(*links.T, "k-", lw=1.5)
        ax.scatter(*points.T, s=8, c="tab:red")
        if robot.floating:                  # the free root's pose: its frame's axes, x red, y green, z blue
            size = 0.25 * max(float(np.ptp(points, axis=0).max()), 0.1)
            for axis, colour in zip(T_root[:3, :3].T, ("tab:red", "tab:green", "tab:blue")):
                ax.plot(*zip(T_root[:3, 3], T_root[:3, 3] + size * axis), "-", color=colour, lw=2)
        ax.set_title(f"{worst.worst_state}\n(worst: {worst.engine} {worst.mode} {worst.quantity})", fontsize=8)
        save(fig, "worst-state", "The worst state, as a stick figure of the joint origins"
             + (" and the floating base's axes" if robot.floating else ""))

    if robot.floating:      # the joints' torques are the fixed-base case's figure; the base would add its wrench only
        return out
    q0 = np.zeros(robot.n)
    # the first named pose away from zero (a motion to qz = 0 would show nothing), else a sampled state
    target = next((name for name, q in robot.poses.items() if np.any(q != q0)), None)
    first_random = next(k for k, label in enumerate(states.labels) if label.startswith("inside limits"))
    q1 = np.array(robot.poses[target]) if target else states.q[first_random]
    t = np.linspace(0, 1.0, 101)
    q, qd, qdd = nedyn.trajectory.quintic(q0, q1, 1.0, t)
    parts = nedyn.contributions(robot, q, qd, qdd)
    shown = np.argsort(-np.abs(parts.total).max(axis=0))[: min(4, robot.n)]
    fig, axes = plt.subplots(1, len(shown), figsize=(3.6 * len(shown), 3.0), squeeze=False)
    for ax, j in zip(axes[0], sorted(shown)):
        for label, values, style in (("total", parts.total, "k-"), ("inertial", parts.inertial, "--"),
                                     ("Coriolis/centrifugal", parts.coriolis, "-."),
                                     ("gravitational", parts.gravity, ":")):
            ax.plot(t, values[:, j], style, label=label)
        ax.set_title(names[j], fontsize=8)
        ax.set_xlabel("time (s)")
        ax.tick_params(labelsize=7)
    axes[0][0].legend(fontsize=6)
    save(fig, "contributions", "Torque contributions along a 1 s quintic from zero to "
         + (f"pose {target}" if target else "a sampled state")
         + " (the joints with the largest torques)")
    return out


def results_from_json(text: str, where: str) -> tuple:
    """(results, command) of a check read back from its JSON file: the records as written,
    each model read again from its recorded spec and sampled with the recorded samples and
    seed (the figures need the robot and the states). A model that no longer loads keeps
    its records and gets its page without figures."""
    from .cases import build_case
    from .run import ModelResult

    doc = output.from_json(text, where)
    command = doc["command"]
    args = _recorded_arguments(command)
    if args is None:
        raise ValueError(f"{where}: cannot read the samples from the recorded command {command}: it is not a "
                         "'nedyn check' command line")
    # format 4 records the samples the run used (a configuration may have set them)
    samples = (doc.get("settings") or {}).get("samples") or args.samples or 8
    from nedyn.catalogue import catalogue

    order = list(args.models or catalogue())       # the run's order: as given, or the catalogue's
    by_model = {}
    for r in doc["records"]:
        by_model.setdefault(r.model, []).append(r)
    results = []
    for label, model in doc["models"].items():
        try:
            case = build_case(model["card"]["spec"], samples, doc["seed"], **file_options(args))
        except (nedyn.ModelError, KeyError):
            case = None
        results.append(ModelResult(label, by_model.get(label, []), model["lint"], model["card"], case))
    results.sort(key=lambda r: _run_position(r.card.get("spec"), order))
    return results, command


def _run_position(spec, order: list) -> tuple:
    """Where a model stood in the run: its place among the models given (or the catalogue),
    a floating case right after its fixed one."""
    from .cases import split_spec

    if spec in order:
        return order.index(spec), 0
    name, base = split_spec(spec or "")
    return (order.index(name) if name in order else len(order)), int(base == "floating")


def write_report(results, folder: str, command: list, extra: dict | None = None, jobs: int = 1,
                 comparison=None) -> str:
    """Write the report of the results (``run.ModelResult``, each with its case) into folder,
    replacing it whole (``files.replaced_folder``: readers see the old report or the new
    one, never a mix, and no stale page of another run stays); extra maps file names to
    texts written into it too (the check's JSON, when it goes inside the report). The
    figures are drawn by jobs processes. Returns the path of its index."""
    with files.replaced_folder(folder) as fresh:
        _write_pages(results, fresh, command, folder, jobs, comparison)
        for name, text in (extra or {}).items():
            _write(fresh, name, text)
    return os.path.join(folder, "index.html")


def _write_pages(results, folder: str, command: list, final: str, jobs: int, comparison=None) -> None:
    """Every page and figure of the report into folder (to be renamed final)."""
    import jinja2
    import markupsafe

    env = jinja2.Environment(loader=jinja2.PackageLoader("reference.check", "templates"),
                             autoescape=True,        # file text (link names, causes) is never markup
                             undefined=jinja2.StrictUndefined)
    # a long name may break after its underscores, so that a column of short numbers stays narrow
    env.filters["breakable"] = lambda name: markupsafe.Markup("_<wbr>").join(name.split("_"))
    versions = output.versions()
    records = output.records_of(results)
    columns = sorted({(r.engine, r.mode) for r in records if r.engine != IDENTITY_ENGINE},
                     key=lambda c: (c[0], c[1] != "native"))
    page = _pages(results)
    matrix = {res.model: {c: _matrix_cell([r for r in res.records if (r.engine, r.mode) == c]) for c in columns}
              for res in results}
    quantity_columns = _in_table_order({r.quantity for r in records})
    by_quantity = {res.model: {q: _matrix_cell([r for r in res.records if r.quantity == q]) for q in quantity_columns}
                   for res in results}
    findings = sorted((r for r in records if r.status not in ("agree", UNSUPPORTED)),
                      key=lambda r: (r.cause != UNEXPLAINED, r.status not in GATE_FAILS, -_budget_fraction(r), r.key))
    counts = {s: sum(r.status == s for r in records) for s in STATUSES}
    witness_cells = {res.model: {q: _witness_cell(engines) for q, engines in output.witnesses(res).items()}
                     for res in results if res.records}
    _write(folder, "index.html", env.get_template("index.html.j2").render(
        results=results, total=len(records), counts=counts, lint=sum(len(r.lint) for r in results),
        command=shlex.join(command), findings=findings, columns=columns, matrix=matrix, page=page,
        quantity_columns=quantity_columns, by_quantity=by_quantity, versions=versions,
        witness_cells=witness_cells, witness_columns=[q for q in quantity_columns if q in QUANTITIES],
        comparison=comparison))
    quantities = quantity_columns
    figures = _all_figures(results, folder, {m: name[len("model-"):-len(".html")] for m, name in page.items()}, jobs)
    for result in results:
        if "error" in result.card:
            continue
        table = {}
        for r in result.records:
            table.setdefault((r.engine, r.mode), {})[r.quantity] = r
        html = env.get_template("model.html.j2").render(
            result=result, card=result.card, versions=versions, quantities=quantities, table=table,
            findings=[r for r in findings if r.model == result.model],
            reproduce=_reproduce(result, command, final),
            figures=figures[result.model],
            figures_note=None if result.case is not None else
            f"no figures: {result.card['spec']} no longer loads as it did when the check ran")
        _write(folder, page[result.model], html)


def _reproduce(result, command: list, folder: str) -> str:
    """The command that checks this one model again as the whole run did (its engines,
    mode, samples and seed), into a report folder of its own beside this one."""
    if result.case is None:
        return shlex.join(command)
    args = _recorded_arguments(command)
    argv = ["nedyn", "check", result.card["spec"]]
    if args is not None and args.engines:
        argv += ["--engines", args.engines]
    if args is not None and args.mode not in (None, "both"):
        argv += ["--mode", args.mode]
    for option, values in (("--xacro-arg", getattr(args, "xacro_arg", None)),
                           ("--package-path", getattr(args, "package_path", None))):
        for value in values or ():
            argv += [option, value]
    argv += ["--samples", str(result.case.samples), "--seed", str(result.case.seed),
             "--report", f"{os.path.normpath(folder)}-{_slug(result.model)}"]
    return shlex.join(argv)


def _recorded_arguments(command: list):
    """The parsed options of a recorded ``nedyn check`` command line, or None."""
    from .cli import add_check_arguments

    parser = argparse.ArgumentParser(prog="nedyn check", add_help=False, exit_on_error=False)
    add_check_arguments(parser)
    try:
        return parser.parse_args(command[2:]) if command[1:2] == ["check"] else None
    except (argparse.ArgumentError, SystemExit):
        return None


def _write(folder: str, name: str, text: str) -> None:
    files.write_atomically(os.path.join(folder, name), text)

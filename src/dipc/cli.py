"""The ``dipc`` command: a thin layer that parses, calls the library and prints.

Subcommands: ``reproduce``, ``simulate``, ``plot``, ``animate``, ``info``, ``excite``,
``identify``, ``study``, ``benchmark`` (``dipc COMMAND --help`` shows each one's options and an
example). Bad input of any kind ends with one line
``dipc: error: …`` on stderr and exit status 2; an unexpected failure with exit status 1 and a
short message (``DIPC_DEBUG=1`` prints the traceback). Nothing is ever overwritten without
``--force``, and every output file is checked before any work starts. Long work shows a
progress line on stderr when it is a terminal (never with ``--quiet``).
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import time
import traceback
import warnings
from pathlib import Path

import click
import numpy as np

from . import _outdir
from ._click import refuse_empty_values
from ._progress import Progress, wanted
from ._render import cache_dir, rendered_modules
from ._util.values import toml_loads
from ._version import __version__
from .analysis import metrics
from .boxes import load as load_box
from .controllers.albahkali.control import closed_loop_poles, max_safe_k3, min_safe_control_rate
from .core.registry import plant as registered_plant
from .errors import ConfigError, DipcError, DipcWarning
from .model import STATE_NAMES
from .plants.chain import SHIPPED, shipped
from .plants.dipc.params import PARAM_UNITS
from .scenario import default_scenario, from_dict, load_scenario, parse_number, parse_state
from .sim.plant_scenario import default_controller, load_params_file
from .sim.plant_scenario import from_dict as plant_from_dict
from .sim.plant_scenario import parse_state as parse_plant_state
from .studies.runner import OUTCOMES, outcomes
from .trajectory import Trajectory

# ---------------------------------------------------------------------------- error handling


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


class DipcGroup(click.Group):
    """A click group whose errors are one line on stderr: status 2 for bad input, 1 for bugs."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("default", DipcWarning)
                warnings.showwarning = _show_warning
                rv = super().main(args=args, prog_name=prog_name or "dipc",
                                  complete_var=complete_var, standalone_mode=False, **extra)
            code = rv if isinstance(rv, int) else 0
        except click.exceptions.UsageError as exc:
            msg = exc.format_message()
            if "unexpected extra argument" in msg:
                msg += _EXTRA_HINT.get(getattr(exc.ctx, "info_name", None), "")
            where = exc.ctx.command_path if exc.ctx is not None else "dipc"
            code = _fail(f"{msg} (see '{where} --help')", 2)
        except DipcError as exc:
            code = _fail(str(exc), 2)
        except click.ClickException as exc:
            code = _fail(exc.format_message(), 2)
        except (FileNotFoundError, PermissionError, IsADirectoryError, NotADirectoryError,
                FileExistsError) as exc:
            name = f": {exc.filename}" if exc.filename else ""
            code = _fail(f"{exc.strerror or type(exc).__name__}{name}", 2)
        except (KeyboardInterrupt, click.exceptions.Abort) as exc:   # (an Abort from EOFError:
            code = (_internal_error(exc.__cause__) if isinstance(exc.__cause__, EOFError)
                    else _fail("interrupted", 130, prefix="dipc: "))   # a file ended, no Ctrl-C)
        except Exception as exc:  # noqa: BLE001 - the last line of defence: no traceback
            code = _internal_error(exc)
        if standalone_mode:
            sys.exit(code)
        return code


_STATE_HINT = (" (give the start state as one comma-separated value, e.g. "
               "--initial-state=0,0,1.45,0,-2*pi/3,0)")
_FILE_HINT = " (one run at a time; give the output file with -o FILE)"
_EXTRA_HINT = {"simulate": _STATE_HINT, "info": _STATE_HINT, "plot": _FILE_HINT,
               "animate": _FILE_HINT}


def _internal_error(exc: BaseException) -> int:
    if os.environ.get("DIPC_DEBUG"):
        traceback.print_exception(type(exc), exc, exc.__traceback__)
    return _fail(f"{type(exc).__name__}: {exc} — this is a bug in dipc {__version__}; "
                 f"run again with DIPC_DEBUG=1 for the traceback and report it", 1,
                 prefix="dipc: internal error: ")


def _fail(message: str, code: int, prefix: str = "dipc: error: ") -> int:
    """Print ``message`` as one line on stderr; returns the exit status ``code``."""
    click.echo(prefix + _one_line(message), err=True)
    return code


_showwarning = warnings.showwarning


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """A DipcWarning (input allowed but probably a mistake) as one line on stderr."""
    if issubclass(category, DipcWarning):
        click.echo("dipc: warning: " + _one_line(str(message)), err=True)
    else:
        _showwarning(message, category, filename, lineno, file, line)


def _say(quiet: bool, text: str = "") -> None:
    if not quiet:
        click.echo(text)


def _fmt(v, unit: str = "") -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "never"
    if isinstance(v, float):
        return f"{v:.4g}{(' ' + unit) if unit else ''}"
    return str(v)


# ---------------------------------------------------------------------------- the group

@click.group(cls=DipcGroup, invoke_without_command=True,
             context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100},
             epilog="""\b
Examples:
  dipc reproduce --out reproduce-out              # Sec. VI of the paper: metrics, Fig. 5, report
  dipc simulate --initial-state=0,0,-pi/2,0,0,0 --duration 8 --out run1
  dipc plot run1 -o run1/overview.png
  dipc animate run1 -o run1/swing.gif --speed 0.5
  dipc info --k3 500 --control-rate 500

Docs: docs/usage.md. Errors: one line on stderr, exit status 2 for bad input.""")
@click.version_option(__version__, "--version", "-V", prog_name="dipc",
                      message="%(prog)s %(version)s")
@click.pass_context
def cli(ctx: click.Context) -> None:
    """Impulse–momentum swing-up of a double inverted pendulum on a cart (Albahkali).

    State (x, ẋ, θ1, θ̇1, θ2, θ̇2) in m, m/s, rad, rad/s: θ1 from the horizontal
    (upright π/2), θ2 relative to link 1 (upright 0). Inputs u1 [N] on the cart, u2 [N·m]
    at joint 1.
    """
    if ctx.invoked_subcommand is None:
        click.echo(ctx.get_help())


def main(argv=None) -> None:
    """Console entry point (``dipc = dipc.cli:main``)."""
    cli.main(args=argv, prog_name="dipc")


# ---------------------------------------------------------------------------- shared options

#: command-line option → scenario key it sets
OVERRIDES = (
    ("k1", "controller.k1", "Case I gain k1 (paper: 1)."),
    ("k2", "controller.k2", "Cart gain k2 [1/s] (paper: 1)."),
    ("k3", "controller.k3", "Brake gain k3 [1/s] (paper: 1000; needs --control-rate ≥ k3)."),
    ("alpha", "controller.alpha", "Half-width α of the pumping interval about π/2 [rad] "
                                  "(paper: 0.2)."),
    ("control_rate", "sim.control_rate", "Controller sampling rate [Hz] (default 1000)."),
    ("u1_max", "sim.u1_max", "Cart force limit [N]: the plant saturates u1 and the controller "
                             "plans with it (default inf: none; the paper's peak 22.3)."),
    ("u2_max", "sim.u2_max", "Joint-1 torque limit [N·m], like --u1-max (default inf; the "
                             "paper's peak 6.35)."),
    ("rail", "sim.rail", "Rail half-length [m]: the run stops when |x| exceeds it (default inf)."),
    ("delay", "sim.delay", "Measurement delay [control samples] (default 0)."),
    ("seed", "seed", "Seed of the sensor noise (default 0)."),
    ("duration", "duration", "Simulated time [s] (default 8)."),
)


def _scenario_options(f):
    """--scenario, --initial-state, the overrides of OVERRIDES, --noise-std and --set."""
    opts = [
        click.option("--scenario", "scenario_file", metavar="FILE",
                     help="Scenario TOML to start from (default: the paper's run); the options "
                          "below override it. See examples/*.toml."),
        click.option("--initial-state", metavar="x,xd,th1,th1d,th2,th2d",
                     help="Start state, 6 comma-separated numbers (another plant: its own "
                          "state order); pi allowed (-pi/2). A negative first number works as "
                          "--initial-state=-0.1,0,... or --initial-state -0.1,0,..."),
        click.option("--plant", "plant_kind", metavar="NAME",
                     help="The plant, by registry name (dipc, double_pendulum, pendubot, acrobot, "
                          "triple; default dipc)."),
        click.option("--controller", "controller_kind", metavar="NAME",
                     help="The controller, by registry name (albahkali: the paper's, the "
                          "default on the DIPC; lqr: the default on other plants; constant)."),
        click.option("--params", "params_arg", metavar="NAME|FILE",
                     help="The model's parameters: a preset of the plant (paper; dfki_c1 for "
                          "the pendubot) or a TOML file with the plant's parameter names as keys, "
                          "or DFKI's model_parameters.yml for the two-link arm."),
        click.option("--box", "box_arg", metavar="NAME|FILE",
                     help="A box of limits applied before the options below (ideal, paper, "
                          "restricted, realistic, or a box TOML file; see docs/comparison.md; dfki: "
                          "the pendubot under the DFKI leaderboard's rules, docs/generalization.md)."),
        click.option("--profile", "profile_arg", metavar="NAME|FILE",
                     help="A profile of the plant and its rig, applied as --box is: "
                          "realistic (docs/hardware.md) or a box TOML file."),
    ]
    for name, _, text in OVERRIDES:
        typ = int if name in ("delay", "seed") else float
        metavar = {"control_rate": "HZ", "u1_max": "N", "u2_max": "N·m", "rail": "M",
                   "delay": "N", "seed": "N", "duration": "SECONDS"}.get(name, "X")
        opts.append(click.option("--" + name.replace("_", "-"), name, type=typ, default=None,
                                 metavar=metavar, help=text))
    opts.append(click.option("--noise-std", metavar="STD|6 STDS",
                             help="Sensor noise standard deviation: one number for all six "
                                  "states or six comma-separated (SI units)."))
    opts.append(click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
                             help="Set any scenario key, e.g. --set controller.catch_level=2 "
                                  "--set sim.th1_limits=[0,3.2] (repeatable)."))
    for o in reversed(opts):
        f = o(f)
    return f


def _option_pair(plant_kind, controller_kind) -> tuple[str, str]:
    """The (plant, controller) --plant / --controller name; absent: dipc, the plant's default."""
    plant = plant_kind or "dipc"
    return plant, controller_kind or default_controller(plant)


def _base_scenario(scenario_file, plant_kind, controller_kind):
    """The scenario the options change: the file, the paper's run, or the defaults of the
    plant and controller chosen by --plant / --controller."""
    if scenario_file:
        base = load_scenario(scenario_file)
        have = ("dipc", "albahkali") if hasattr(base, "config") else (base.plant, base.controller)
        for opt, want, got in (("--plant", plant_kind, have[0]), ("--controller", controller_kind, have[1])):
            if want is not None and want != got:
                raise DipcError(f"{opt} = {want!r}: must be the scenario file's ({got!r}) or "
                                f"absent (choose it in the file's [plant] / [controller] kind)")
        return base
    plant, ctrl = _option_pair(plant_kind, controller_kind)
    if plant == "dipc" and ctrl == "albahkali":
        return default_scenario()
    with _from_options(option="--controller", notes={"plant.kind": "from --plant"}):
        return from_dict({"plant": {"kind": plant}, "controller": {"kind": ctrl}})


def _params_table(arg: str, sc) -> dict:
    """--params NAME|FILE as the [params] table it stands for."""
    plant = sc.plant_object if hasattr(sc, "plant_object") else registered_plant("dipc")
    if Path(arg).is_dir() and not arg.endswith((".toml", ".yml", ".yaml")):
        names = plant.preset_names
        if arg not in names:
            raise DipcError(f"--params = {arg!r}: must be a preset name ({', '.join(names)}) or "
                            "a TOML file or DFKI's model_parameters.yml (this is a folder)")
    if arg.endswith((".toml", ".yml", ".yaml")) or Path(arg).is_file():
        if not Path(arg).is_file():
            raise DipcError(f"--params = {arg!r}: must be a preset name or an existing TOML "
                            f"file (or DFKI's model_parameters.yml)")
        return load_params_file(arg, plant)
    return {"preset": arg}


def _build_scenario(scenario_file, initial_state, noise_std, sets, values: dict):
    """The scenario of a command: :func:`_base_scenario`'s, then the command-line overrides."""
    plant_kind, controller_kind, params_arg, box_arg, profile_arg = (
        values.pop(k, None) for k in ("plant_kind", "controller_kind", "params_arg", "box_arg",
                                      "profile_arg"))
    box_opt = "--box"
    if profile_arg is not None:
        if box_arg is not None:
            raise DipcError(f"--profile {profile_arg} and --box {box_arg}: give one (a profile is a box)")
        box_arg, box_opt = profile_arg, "--profile"
    box = None
    if box_arg is not None and scenario_file is None:
        box = load_box(box_arg, box_opt)   # a box may name its plant and controller
        plant_kind = plant_kind or box.plant
        controller_kind = controller_kind or (box.controller if (plant_kind or "dipc") == (box.plant or "dipc") else None)
    base = _base_scenario(scenario_file, plant_kind, controller_kind)
    over, given = {}, {}   # the scenario keys to change; the option that set each
    if box_arg is not None:  # first: every option below may change a key of the box again
        for key, value in (box or load_box(box_arg, box_opt)).overrides_for(base).items():
            over[key], given[key] = value, f"{box_opt} {box_arg}"
    if params_arg is not None:
        over["params"], given["params"] = _params_table(params_arg, base), "--params"
    for item in sets:   # --set KEY=VALUE: the value read as TOML, else as text
        if "=" not in item:
            raise DipcError(f"--set {item!r}: must be KEY=VALUE, e.g. controller.k3=500")
        key, raw = (s.strip() for s in item.split("=", 1))
        try:
            over[key] = toml_loads(f"v = {raw}", "--set")["v"]
        except ConfigError:
            over[key] = raw
        given[key] = f"--set {key}"
    for name, key, _ in OVERRIDES:
        if values.get(name) is not None:
            over[key], given[key] = values[name], "--" + name.replace("_", "-")
    if initial_state is not None:   # the state of the scenario's plant
        pl = getattr(base, "plant_object", None)
        with _from_options(option="--initial-state"):
            over["initial_state"] = (parse_state(initial_state) if pl is None
                                     else parse_plant_state(initial_state, pl))
        given["initial_state"] = "--initial-state"
    if noise_std is not None:
        v = [parse_number(p, "sim.noise_std") for p in noise_std.split(",")]
        over["sim.noise_std"], given["sim.noise_std"] = v if len(v) > 1 else v[0], "--noise-std"
    if not over:
        return base
    parts = [f"{given[k]}={_show_value(v)}" for k, v in over.items()
             if k != "params" and not given[k].startswith(box_opt + " ")]
    note = "with " + " ".join([f"{box_opt}={box_arg}"] * (box_arg is not None) + parts
                              + [f"--params={params_arg}"] * (params_arg is not None))
    over["description"] = f"{base.description}; {note}" if base.description else note
    notes = {key + end: f"from {opt}" for key, opt in given.items() for end in " ."}
    notes.setdefault("sim.control_rate ", "give --control-rate HZ, or a smaller --k3")
    with _from_options(notes=notes):
        return base.with_overrides(over)


def _show_value(v) -> str:
    if isinstance(v, (list, tuple)):
        return ",".join(_show_value(x) for x in v)
    if isinstance(v, float):
        return f"{v:.10g}"
    return str(v)


def _saved_run(path: str, output, suffix: str, check, force: bool):
    """(TRAJ's file, the output file, the run) of plot and animate: the output is TRAJ with
    ``suffix`` unless given, ``check`` refuses a wrong one, and an existing one needs --force."""
    p = _outdir.as_path(path, "TRAJ")
    if p.is_dir():
        if not (p / "trajectory.npz").is_file():
            raise DipcError(f"TRAJ = {str(p)!r}: must be a trajectory .npz or a run folder holding "
                            f"trajectory.npz (this folder has none; 'dipc simulate --out DIR' "
                            f"writes one)")
        p = p / "trajectory.npz"
    elif p.suffix.lower() != ".npz" and p.is_file():
        with open(p, "rb") as fh:
            if fh.read(4) != b"PK\x03\x04":   # not a zip (an NPZ by another name would be)
                raise DipcError(f"TRAJ = {str(p)!r}: must be a trajectory .npz or a run folder "
                                f"(this is a {p.suffix or 'extensionless'} file; give its folder "
                                f"or the trajectory.npz next to it)")
    output = output if output is not None else p.with_suffix(suffix)
    check(output)
    _check_outputs(files=[("--output", output)], force=force)
    return p, output, Trajectory.load(p)


def _check_outputs(folders=(), files=(), force: bool = False) -> None:
    """Before any work: every output folder and file can be written, no output file exists
    (unless --force), and no other process is writing into those folders."""
    for opt, folder in folders:
        _outdir.check_folder(folder, opt)
        _outdir.ensure_not_locked(folder, opt)
    there = [] if force else [str(p) for _, p in files if Path(p).exists()]
    if there:
        more = f" (and {len(there) - 1} more)" if len(there) > 1 else ""
        raise DipcError(f"{there[0]}{more} already exists: nothing was written; pass --force to "
                        f"overwrite or choose another output")
    for opt, path in files:
        _outdir.check_file(path, overwrite=True, field=opt)


# ---------------------------------------------------------------------------- simulate

@cli.command(short_help="Run the swing-up from any start state; write the run.",
             epilog="""\b
Examples:
  dipc simulate --initial-state 0,0,1.45,0,-2.0943951,0 --duration 8 --out run1
  dipc simulate --initial-state=-0.1,0,pi/2,0,0.3,0 --u1-max 22.3 --u2-max 6.35 --out run2
  dipc simulate --scenario examples/hanging.toml --k3 500 --control-rate 500 --out run3
  dipc simulate --scenario examples/noisy.toml --print-scenario > my.toml
Writes DIR/trajectory.npz, DIR/trajectory.csv, DIR/metrics.json, DIR/scenario.toml (and
--figure); without --out it only prints the summary.""")
@_scenario_options
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), metavar="DIR",
              help="Output directory (created if missing).")
@click.option("--figure", type=click.Path(dir_okay=False, path_type=Path), metavar="FILE",
              help="Also draw the overview figure (Fig. 5 + phase portrait) to FILE "
                   "(.png, .svg or .pdf; a path as given, not inside --out).")
@click.option("--print-scenario", is_flag=True,
              help="Print the complete scenario as TOML (it loads back with --scenario) "
                   "and exit without simulating.")
@click.option("--force", is_flag=True, help="Overwrite existing output files.")
@click.option("--quiet", "-q", is_flag=True, help="Print nothing on success; no progress.")
def simulate(scenario_file, initial_state, noise_std, sets, out, figure, print_scenario, force,
             quiet, **values):
    """Run the full swing-up (approach, pump, coast, balance) from a start state.

    Starts from the paper's run (PAPER parameters and gains, start state (34), 8 s) or a
    --scenario file; every option given overrides it.
    """
    if figure is not None and not print_scenario:   # before the scenario builds its controller
        _refuse_figure_of_options(figure, scenario_file, values)
    box_arg = values.get("box_arg")   # (_build_scenario takes it out of values)
    rules = load_box(box_arg, "--box").rules if box_arg is not None else None
    sc = _build_scenario(scenario_file, initial_state, noise_std, sets, values)
    if print_scenario:
        click.echo(sc.to_toml(), nl=False)
        return
    files = [("--out", out / n) for n in RUN_FILES] if out is not None else []
    if figure is not None:
        from .plot import check_figure_path

        check_figure_path(figure)
        files.append(("--figure", figure))
    _check_outputs([("--out", out)] if out is not None else [], files, force)

    # one writer at a time: a second one is refused, not mixed in
    with _outdir.folder_lock(out, field="--out") if out is not None else contextlib.nullcontext():
        _simulate_and_write(sc, out, figure, force, quiet, rules)


def _verdict(success, t_caught, stop_reason) -> str:
    """The run's outcome (the studies' outcome column, studies.runner.outcomes) in words:
    balanced (settled in the success tolerances), caught but not settled (the catch controller
    holds it to the end, outside the tolerances: a limit cycle, a longer settling), or not."""
    words = {OUTCOMES[0]: "balanced at the end",
             OUTCOMES[1]: "caught, not settled (held to the end outside the success tolerances)"}
    return words.get(outcomes([success], [t_caught], [stop_reason])[0],
                     f"NOT balanced (stop: {stop_reason})")


#: the files ``dipc simulate --out DIR`` writes
RUN_FILES = ("trajectory.npz", "trajectory.csv", "metrics.json", "scenario.toml")


def _refuse_figure(figure, plant: str, controller: str) -> None:
    raise DipcError(f"--figure = {str(figure)!r}: must be absent for the {plant} under "
                    f"{controller!r} (the overview figure draws the paper's pair; plot "
                    f"the trajectory's states instead)")


def _refuse_figure_of_options(figure, scenario_file, values: dict) -> None:
    """The --figure refusal where the options alone name a valid pair other than the paper's
    (no scenario file, box or profile): before any controller is built or matplotlib loaded."""
    if scenario_file is not None or values.get("box_arg") or values.get("profile_arg"):
        return
    from .core.registry import check_pair, plants

    plant, ctrl = _option_pair(values.get("plant_kind"), values.get("controller_kind"))
    if plant not in plants() or (plant, ctrl) == ("dipc", "albahkali"):
        return
    try:
        check_pair(plant, ctrl)
    except DipcError:
        return          # the scenario's build names what is wrong
    _refuse_figure(figure, plant, ctrl)


def _simulate_and_write(sc, out, figure, force, quiet, rules=None) -> None:
    """Run ``sc``, print its summary and write the files of RUN_FILES (and ``figure``): the
    paper's pair (a Scenario) or another plant or controller (a PlantScenario)."""
    paper = not hasattr(sc, "plant_object")
    if figure is not None and not paper:
        _refuse_figure(figure, sc.plant, sc.controller)
    with Progress("simulating", wanted(quiet)):
        traj = sc.run()
    start = f"start ({', '.join(f'{v:.4g}' for v in sc.initial_state)})"
    if paper:
        m = metrics.summary(traj)
        _say(quiet, f"dipc simulate: {len(traj)} samples, {m['duration']:g} s, {start}")
        if sc.plant:
            _say(quiet, "  " + _plant_note(sc))
        verdict = _verdict(m["success"], m["t_balance"], m["stop_reason"])
        _say(quiet, f"  {verdict}; pumping ended {_fmt(m['t_pump_end'], 's')}, LQR from "
                    f"{_fmt(m['t_balance'], 's')}; {m['maneuvers']} maneuvers, "
                    f"{m['drains']} drains")
        _say(quiet, f"  peaks |u1| {_fmt(m['max_abs_u1'], 'N')}, |u2| "
                    f"{_fmt(m['max_abs_u2'], 'N·m')}, |x| {_fmt(m['max_abs_x'], 'm')} "
                    f"({_fmt(m['max_abs_x_before_balance'], 'm')} before balance)")
    else:
        m = {"plant": sc.plant, "controller": sc.controller, "duration": float(traj.t[-1]),
             **traj.scenario["metrics"]}
        pl = sc.plant_object
        _say(quiet, f"dipc simulate: {sc.plant} under {sc.controller}, {len(traj)} samples, "
                    f"{m['duration']:g} s, {start}")
        verdict = _verdict(m["success"], m["t_catch"], m["stop_reason"])
        _say(quiet, f"  {verdict}; caught from {_fmt(m['t_catch'], 's')}")
        _say(quiet, "  peaks " + ", ".join(f"|{u}| {_fmt(m[f'max_abs_{u}'], unit)}" for u, unit
                                            in zip(pl.inputs.names, pl.inputs.units, strict=True)))
    if rules == "dfki" and not paper:   # the box's rules: their success test, criteria and score
        from . import dfki

        d = m["dfki"] = dfki.evaluate(traj, sc.plant_params)
        _say(quiet, f"  dfki: {'success' if d['success'] else 'NO success'}, swing-up "
                    f"{_fmt(d['swingup_time'], 's')}, score {d['score']:.4f} (energy "
                    f"{d['energy']:.3g} J, input cost {d['input_cost']:.3g}, smoothness "
                    f"{d['smoothness']:.3g}, velocity cost {d['velocity_cost']:.3g})")
    written = [] if out is None else [  # the record (NPZ, CSV), the metrics and the scenario
        traj.save(out / "trajectory.npz", overwrite=force),
        traj.to_csv(out / "trajectory.csv", overwrite=force),
        metrics.write_json(m, out / "metrics.json", overwrite=force),
        sc.save(out / "scenario.toml", overwrite=force)]
    if figure is not None:
        from .plot import overview

        with Progress("drawing", wanted(quiet)):
            overview(traj, figure, overwrite=force)
        written.append(figure)
    _say(quiet, "wrote " + ", ".join(str(p) for p in written) if written
         else "(no --out DIR given: nothing written)")


# ---------------------------------------------------------------------------- reproduce

@cli.command(short_help="Reproduce Sec. VI: metrics.json, Fig. 5, report.md.",
             epilog="""\b
Example:
  dipc reproduce --out reproduce-out
  # then open reproduce-out/report.md""")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), metavar="DIR",
              required=True, help="Output directory (created if missing).")
@click.option("--force", is_flag=True, help="Overwrite existing output files.")
@click.option("--quiet", "-q", is_flag=True, help="Print nothing on success; no progress.")
def reproduce(out, force, quiet):
    """Reproduce Sec. VI of the paper: DIR/metrics.json, the Fig. 5 figure and DIR/report.md."""
    from .paper import report

    _check_outputs([("--out", out)])
    m = report.reproduce(out, force=force, progress=wanted(quiet))   # the paper's run's metrics
    _say(quiet, f"wrote the reproduction to {out}/ (see {out / 'report.md'})")
    _say(quiet, f"  success: {m['success']}")


# ---------------------------------------------------------------------------- plot

@cli.command(short_help="Draw a saved run (Fig. 5, phase portrait, E2).",
             epilog="""\b
Examples:
  dipc plot run1 -o run1/overview.png          # a run directory or its trajectory.npz
  dipc plot run1/trajectory.npz -o fig5.pdf --kind fig5""")
@click.argument("trajectory", metavar="TRAJ")
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), metavar="FILE",
              help="Figure file: .png, .svg or .pdf (default: TRAJ with .png).")
@click.option("--kind", type=click.Choice(["overview", "fig5", "phase", "energy"]),
              default="overview", show_default=True,
              help="overview = Fig. 5 panels + link-2 phase portrait + metrics.")
@click.option("--force", is_flag=True, help="Overwrite an existing figure.")
@click.option("--quiet", "-q", is_flag=True, help="Print nothing on success.")
def plot(trajectory, output, kind, force, quiet):
    """Draw a saved run: the paper's Fig. 5 panels, link 2's phase portrait, E2 vs E2T.

    The supervisor's modes are shaded and labelled.
    """
    from . import plot as P

    _, output, traj = _saved_run(trajectory, output, ".png", P.check_figure_path, force)
    draw = {"overview": P.overview, "fig5": P.fig5, "phase": P.phase_portrait,
            "energy": P.energy}[kind]
    if traj.plant != "dipc":   # another plant: its states and inputs against time
        if kind != "overview":
            raise DipcError(f"--kind = {kind!r}: must be 'overview' for a run of the "
                            f"{traj.plant} (fig5, phase and energy are the DIPC's figures)")
        draw = P.plant_series
    with Progress("drawing", wanted(quiet)):
        draw(traj, output, overwrite=force)
    _say(quiet, f"wrote {output}")


# ---------------------------------------------------------------------------- animate

@cli.command(short_help="Animate a saved run to GIF, MP4 or HTML.",
             epilog="""\b
Examples:
  dipc animate run1 -o swing.gif                    # GIF needs nothing extra
  dipc animate run1 -o swing.html --end 3           # plays offline in a browser
  dipc animate run1/trajectory.npz -o swing.mp4 --speed 0.25 --fps 30   # needs ffmpeg""")
@click.argument("trajectory", metavar="TRAJ")
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), metavar="FILE",
              help="Animation file: .gif, .mp4 or .html (default: TRAJ with .gif).")
@click.option("--fps", type=float, default=25, show_default=True, help="Frames per second.")
@click.option("--speed", type=float, default=1.0, show_default=True,
              help="Playback speed: 1 = real time, 0.25 = four times slower.")
@click.option("--start", type=float, default=None, metavar="SECONDS",
              help="First time shown (default: the start of the run).")
@click.option("--end", type=float, default=None, metavar="SECONDS",
              help="Last time shown (default: the end of the run).")
@click.option("--dpi", type=click.IntRange(20, 400), default=None,
              help="Resolution (the frame is 8 × 5.4 inches; default 80 for GIF and HTML, 100 "
                   "for MP4).")
@click.option("--force", is_flag=True, help="Overwrite an existing file.")
@click.option("--quiet", "-q", is_flag=True, help="Print nothing on success; no progress.")
def animate(trajectory, output, fps, speed, start, end, dpi, force, quiet):
    """Animate a saved run: the DIPC's cart, links, u1/u2 arrows, E2 bar, mode and time; any
    other plant's links, inputs, mode and time."""
    from . import animate as A

    src, output, traj = _saved_run(trajectory, output, ".gif",   # the format; for MP4, ffmpeg
                                   lambda p: A.check_output(p, overwrite=True), force)
    if traj.plant not in SHIPPED:
        raise DipcError(f"TRAJ = {str(src)!r}: a run of {traj.plant!r}, which has no chain "
                        f"description to draw; one of " + ", ".join(SHIPPED))
    n = len(A.frame_indices(traj, fps, speed, start, end))
    # on a terminal a status line; in a log (stderr not a terminal) a plain line now and then
    with Progress("rendering frames", not quiet, lines=not wanted(quiet)) as prog:
        A.save(traj, output, fps=fps, speed=speed, start=start, end=end, dpi=dpi,
               overwrite=force, progress=prog)
    _say(quiet, f"wrote {output} ({n} frame{'s' if n != 1 else ''} at {fps:g} fps, "
                f"speed ×{speed:g})")


# ---------------------------------------------------------------------------- info

@cli.command(short_help="Parameters, E2T, LQR gain and poles, safe rates.",
             epilog="""\b
Examples:
  dipc info
  dipc info --scenario examples/actuator_limited.toml
  dipc info --k3 500 --control-rate 500
  dipc info --loops""")
@_scenario_options
@click.option("--loops", is_flag=True,
              help="List the generated modules in the loop cache (DIPC_LOOP_CACHE), the last "
                   "used first: the template each was rendered from and its bindings.")
def info(scenario_file, initial_state, noise_std, sets, loops=False, **values):
    """Parameters, E2T, the LQR gain and closed-loop poles, safe control rates, catch level."""
    if loops:
        return _loops_info()
    sc = _build_scenario(scenario_file, initial_state, noise_std, sets, values)
    if hasattr(sc, "plant_object"):
        return _plant_info(sc)
    p, c, s = sc.params, sc.config, sc.sim
    ctrl = sc.controller()
    echo = click.echo
    echo(f"dipc {__version__}" + (f" — {sc.description}" if sc.description else ""))
    echo("parameters:")
    for k, v in p.as_dict().items():
        echo(f"  {k:<3} = {v:<12.6g} {PARAM_UNITS[k]}")
    if sc.plant:
        echo("  " + _plant_note(sc))
    echo(f"E2T = m2·g·(l1 + d2) = {p.E2T:.6g} J")
    echo(f"gains: k1 = {c.k1:g}, k2 = {c.k2:g} 1/s, k3 = {c.k3:g} 1/s, alpha = {c.alpha:g} rad "
         f"(θ1 pumps in [{math.pi / 2 - c.alpha:.4f}, {math.pi / 2 + c.alpha:.4f}] rad)")
    need = min_safe_control_rate(c.k3, c.k2, s.delay)
    echo(f"control rate: {s.control_rate:g} Hz; safe for k3 = {c.k3:g} from {need:g} Hz "
         f"(the largest safe k3 at {s.control_rate:g} Hz is {max_safe_k3(s.control_rate, s.delay):g} 1/s)")
    rate = s.control_rate if c.lqr_design == "discrete" else None   # (None: continuous)
    design = f"discrete (ZOH) design at {rate:g} Hz" if rate is not None else "continuous design"
    echo(f"LQR, {design}: u = −K·(s − (0, 0, π/2, 0, 0, 0))")
    _gain_table(ctrl.K, STATE_NAMES, ("u1 [N]", "u2 [N·m]"))
    poles = closed_loop_poles(p, ctrl.K, rate)
    if rate is None:
        echo("  closed-loop poles (continuous, stable if Re < 0): "
             + ", ".join(_complex(z) for z in sorted(poles, key=lambda z: z.real)))
        ok = bool(np.all(poles.real < 0))
    else:
        order = sorted(poles, key=lambda z: -abs(z))
        echo("  closed-loop poles (discrete z, stable if |z| < 1): "
             + ", ".join(_complex(z) for z in order))
        echo(f"  max |z| = {max(abs(z) for z in poles):.6f}; as continuous s = f·ln z: "
             + ", ".join(_complex(s.control_rate * np.log(z)) for z in order))
        ok = bool(np.all(np.abs(poles) < 1))
    echo(f"  linearized loop {'stable' if ok else 'UNSTABLE'}")
    echo(f"catch: LQR engages when V(e) = eᵀ·P·e ≤ {c.catch_level:g}; lost when V(e) > "
         f"{c.lost_level:g}; E2 ≈ E2T within ±{c.energy_tol:g}·E2T = ±{c.energy_tol * p.E2T:.4g} J")
    echo(f"simulation: {s.substeps} RK4 substeps per sample; u1_max {s.u1_max:g} N, u2_max "
         f"{s.u2_max:g} N·m, rail {s.rail:g} m, th1_limits [{s.th1_limits[0]:g}, "
         f"{s.th1_limits[1]:g}] rad, delay {s.delay} samples, noise_std "
         f"{', '.join(f'{v:g}' for v in s.noise_std)}")
    echo(_start_line(sc))


def _loops_info() -> None:
    """``dipc info --loops``: the loop cache and every generated module in it, newest first."""
    mods = rendered_modules()
    click.echo(f"loop cache: {cache_dir()} ({len(mods)} generated module"
               f"{'' if len(mods) == 1 else 's'}; set DIPC_LOOP_CACHE to move it)")
    for d in mods:
        used = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(d["used"]))
        click.echo(f"{d['name']}  (last used {used})\n  template: {d['template']}")
        for line in ([f"    {x}" for x in d["bindings"]]
                     + [f"  replaced {x}" for x in d["replaced"]]):
            click.echo(line)


def _plant_info(sc) -> None:
    """``dipc info`` of another plant or controller: parameters, settings, gain, simulator."""
    echo = click.echo
    pl = sc.plant_object
    echo(f"dipc {__version__}: {pl.name} ({pl.description}) under {sc.controller!r}"
         + (f" — {sc.description}" if sc.description else ""))
    echo(f"parameters (preset {sc.preset!r}):")
    for k, v in sc.model_params.as_dict().items():
        echo(f"  {k:<3} = {v:.6g}")
    for k, v in sc.plant_changes:
        echo(f"  simulated plant differs: {k} = {v:g} (model {getattr(sc.model_params, k):g})")
    echo("controller settings: " + (", ".join(f"{k} = {_show_value(v)}" for k, v in sc.settings)
                                    or "none"))
    k = getattr(sc.make_controller(), "K", None)
    if k is not None:
        _gain_table(np.atleast_2d(k), pl.state.names, pl.inputs.names)
    echo("simulation: " + ", ".join(f"{k} {_show_value(v)}" for k, v in sc.to_dict()["sim"].items()))
    echo(_start_line(sc))


def _gain_table(K, state_names, input_names) -> None:
    """A gain matrix: one column per state entry, one row per input."""
    click.echo("  K columns:     " + "".join(f"{n:>11}" for n in state_names))
    for name, row in zip(input_names, K, strict=True):
        click.echo(f"  {name:<14} " + "".join(f"{v:>11.4g}" for v in row))


def _start_line(sc) -> str:
    return (f"start: ({', '.join(f'{v:.6g}' for v in sc.initial_state)}), duration "
            f"{sc.duration:g} s, seed {sc.seed}")


def _plant_note(sc) -> str:
    changes = ", ".join(f"{k} = {v:g} {PARAM_UNITS[k]} (model {getattr(sc.params, k):g})"
                        for k, v in sc.plant)
    return f"simulated plant differs from the controller's model: {changes}"


def _complex(z) -> str:
    z = complex(z)
    if abs(z.imag) < 1e-12 * max(1.0, abs(z.real)):
        return f"{z.real:.5g}"
    return f"{z.real:.5g}{'+' if z.imag >= 0 else '-'}{abs(z.imag):.4g}j"


# ---------------------------------------------------------------------------- excite, identify

def _params_of(arg: str, option: str):
    """--params / --prior NAME|FILE as a dipc.Params (a preset, or a file of keys)."""
    with _from_options(option=option):
        return default_scenario().with_overrides({"params": _params_table(arg, None)}).params


@contextlib.contextmanager
def _from_options(*names, option: str | None = None, notes: dict | None = None):
    """Name the option of a refused value: ``cutoff = 600.0: must be …`` gets ``(from --cutoff)``;
    a text that starts with a key of ``notes`` gets ``(its value)``, the first key that matches;
    with ``option``, every other refused value gets ``(from OPTION)``."""
    notes = {**{f"{n} = ": f"from --{n.replace('_', '-')}" for n in names}, **(notes or {})}
    try:
        yield
    except DipcError as exc:
        msg = str(exc)
        note = next((v for k, v in notes.items() if msg.startswith(k)),
                    None if option is None else f"from {option}")
        if note is None:
            raise
        raise DipcError(f"{msg} ({note})") from None


@cli.command(short_help="Simulate an exciting input; write its encoder log (CSV).",
             epilog="""\b
Examples:
  dipc excite --out log.csv                        # the paper's plant, 30 s
  dipc excite --params my_rig.toml --duration 60 --seed 3 --out log.csv
  dipc identify log.csv --out params.toml          # then fit the log
Docs: docs/hardware.md.""")
@click.option("--params", "params_arg", metavar="NAME|FILE", default="paper", show_default=True,
              help="The simulated plant: a preset or a parameter TOML file.")
@click.option("--duration", type=float, default=30.0, show_default=True, metavar="SECONDS",
              help="Length of the log.")
@click.option("--seed", type=int, default=0, show_default=True, metavar="N",
              help="Seed of the multisines' phases.")
@click.option("--u1-peak", type=float, default=6.0, show_default=True, metavar="N",
              help="Peak of the cart force's multisine (the cart PD adds to it).")
@click.option("--u2-peak", type=float, default=0.8, show_default=True, metavar="N·m",
              help="Peak of the joint-1 torque's multisine.")
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), metavar="LOG.csv",
              required=True, help="The log to write (t,x,th1,th2,u1,u2).")
@click.option("--force", is_flag=True, help="Overwrite an existing --out.")
@click.option("--quiet", "-q", is_flag=True, help="Print nothing on success.")
def excite(params_arg, duration, seed, u1_peak, u2_peak, out, force, quiet):
    """Simulate an exciting input on a plant and write the encoder log of the run.

    Multisines (0.2–3 Hz) on the cart force and the joint-1 torque, a PD that keeps the cart
    near 0, from hanging at rest; positions quantized like encoders (4096 counts per
    revolution, 1e-5 m on the cart). The log is what 'dipc identify' reads.
    """
    from . import identify as ident

    plant = _params_of(params_arg, "--params")
    _check_outputs(files=[("--out", out)], force=force)
    with Progress("simulating", wanted(quiet)), _from_options("duration", "seed", "u1_peak",
                                                              "u2_peak"):
        log = ident.excite(plant, duration=duration, seed=seed, u1_peak=u1_peak, u2_peak=u2_peak)
    log.to_csv(out, overwrite=force)
    _say(quiet, f"dipc excite: {duration:g} s at 1000 Hz on --params {params_arg}, seed {seed}; "
                f"peaks |u1| {np.abs(log.u1).max():.3g} N, |u2| {np.abs(log.u2).max():.3g} N·m")
    _say(quiet, f"  cart within ±{np.abs(log.x).max():.3g} m; link 1 over "
                f"{np.ptp(log.th1):.3g} rad, link 2 over {np.ptp(log.th2):.3g} rad")
    _say(quiet, f"wrote {out} ({len(log)} samples)")


@cli.command(short_help="Fit a plant's base parameters to logs; write a params file.",
             epilog="""\b
Examples:
  dipc identify log.csv --out params.toml
  dipc identify log.csv --prior my_rig.toml --cutoff 30 --out params.toml
  dipc identify a.csv.gz b.csv.gz --plant double_pendulum --torque measured --out model.yml
  dipc simulate --params params.toml --out run1    # the identified plant
Docs: docs/hardware.md, docs/real-data.md.""")
@click.argument("log_files", metavar="LOG [LOG ...]", nargs=-1, required=True)
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), metavar="FILE",
              required=True, help="The parameter file to write (loads with --params FILE); a "
                                  ".yml name writes DFKI's model_parameters.yml.")
@click.option("--plant", "plant_name", metavar="NAME", default="dipc", show_default=True,
              help="The plant the logs are of (any shipped chain).")
@click.option("--prior", "prior_arg", metavar="NAME|FILE", default=None,
              help="Measured masses and lengths (kept): a preset, a parameter TOML file or "
                   "DFKI's model_parameters.yml [default: paper for the DIPC, else default].")
@click.option("--cutoff", type=float, default=None, metavar="HZ",
              help="Low-pass filter of the positions before differentiating [default: 40 for "
                   "the DIPC, else 20].")
@click.option("--fit-cutoff", type=float, default=None, metavar="HZ",
              help="Band of the fit (the filter on both sides of the equations) [default: 10 "
                   "for the DIPC, else chosen by cross-validation on the logs].")
@click.option("--torque", type=click.Choice(["commanded", "measured"]), default="commanded",
              show_default=True, help="A DFKI log's torque (tau_con or tau_meas).")
@click.option("--joint-friction", is_flag=True,
              help="DIPC: also fit viscous and Coulomb friction at both joints (reported only).")
@click.option("--force", is_flag=True, help="Overwrite an existing --out.")
@click.option("--quiet", "-q", is_flag=True, help="Print nothing on success.")
def identify(log_files, out, plant_name, prior_arg, cutoff, fit_cutoff, torque, joint_friction,
             force, quiet):
    """Fit a plant's base parameters (the combinations the data can determine), rotor
    inertia and friction to logs.

    Prints each estimate with its standard error and the prior's value. The DIPC reads one
    encoder log (t,x,th1,th2,u1,u2) and refuses a log too poor to identify. Any other chain
    reads dipc's logs or DFKI's trajectory.csv (gzip allowed), chooses the fit band by
    cross-validation, and reports each log's torque predicted by a fit without it. Writes a
    parameter file with every parameter: lengths, g and masses from --prior, the rest solved
    from the base parameters.
    """
    from . import identify as ident

    _check_outputs(files=[("--out", out)], force=force)
    if plant_name != "dipc":
        return _identify_chain(log_files, out, plant_name, prior_arg or "default", cutoff,
                               fit_cutoff, torque, force, quiet)
    if len(log_files) != 1:
        raise DipcError(f"LOG: {len(log_files)} logs given: the DIPC's identification reads "
                        f"one (t,x,th1,th2,u1,u2)")
    log_file = log_files[0]
    prior_arg = prior_arg or "paper"
    prior = _params_of(prior_arg, "--prior")
    log = ident.read_log(_outdir.as_path(log_file, "LOG"))
    given = {k: v for k, v in (("cutoff", cutoff), ("fit_cutoff", fit_cutoff)) if v is not None}
    with Progress("fitting", wanted(quiet)), _from_options("cutoff", "fit_cutoff"):
        result = ident.identify(log, prior=prior, joint_friction=joint_friction, **given)
    p = result.params()
    _say(quiet, f"dipc identify: {log_file} ({len(log)} samples), prior {prior_arg}")
    _say(quiet, result.table())
    _say(quiet, "  split (m1, m2, l1, l2, g from the prior): " + ", ".join(
        f"{k} = {getattr(p, k):.5g}" for k in ("m0", "d1", "d2", "I1", "I2", "b0")))
    result.write(out, overwrite=force)
    _say(quiet, f"wrote {out} (use it with --params {out})")


def _identify_chain(log_files, out, plant_name, prior_arg, cutoff, fit_cutoff, torque, force,
                    quiet):
    """dipc identify --plant NAME for a generated chain."""
    from . import identify as ident
    from .dfki_files import is_model_file
    from .logs import read_log

    sc = plant_from_dict({"plant": {"kind": plant_name}, "controller": {"kind": "constant"}})
    pl = sc.plant_object
    if is_model_file(out) and shipped(pl.name).params_file != "double_pendulum":
        raise DipcError(f"--out = {str(out)!r}: must be a .toml name for the {pl.name} (DFKI's "
                        f"model_parameters.yml is the two-link arm's)")
    prior = sc.with_overrides({"params": _params_table(prior_arg, sc)}).model_params
    logs = [read_log(_outdir.as_path(f, "LOG"), pl, torque) for f in log_files]
    with Progress("fitting", wanted(quiet)), _from_options("cutoff", "fit_cutoff", "eval_band"):
        result = ident.identify_chain(logs, pl, prior,
                                      cutoff=ident.CHAIN_CUTOFF if cutoff is None else cutoff,
                                      fit_cutoff=fit_cutoff)
    _say(quiet, f"dipc identify: {len(logs)} log(s) of {pl.name} "
                f"({sum(len(lg) for lg in logs)} samples), prior {prior_arg}")
    _say(quiet, result.table())
    result.write(out, overwrite=force)
    _say(quiet, f"wrote {out} (use it with --params {out})")


@cli.command(short_help="Measure a log's rig (encoders, velocities, loop, torque delay); write a profile.",
             epilog="""\b
Examples:
  dipc profile log.csv.gz --plant pendubot --out my_rig.toml
  dipc simulate --plant pendubot --profile my_rig.toml --out run1
Docs: docs/real-data.md.""")
@click.argument("log_file", metavar="LOG")
@click.option("--plant", "plant_name", metavar="NAME", required=True,
              help="The plant the log is of, by registry name (a DFKI log: double_pendulum, "
                   "pendubot or acrobot).")
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), metavar="FILE.toml",
              required=True, help="The profile to write (loads with --profile FILE).")
@click.option("--force", is_flag=True, help="Overwrite an existing --out.")
@click.option("--quiet", "-q", is_flag=True, help="Print nothing on success.")
def profile(log_file, plant_name, out, force, quiet):
    """Measure LOG's rig (dipc's log CSV, a run's trajectory.npz or DFKI's trajectory.csv,
    gzip allowed): the encoder step of each position (from their spacing), whether the logged
    velocities are the backward difference of the positions, their noise, the loop's period
    and late periods, and (a DFKI log) the integer-sample lag and gain of the measured torque
    behind the command (least squares over lags 0-10). Writes them as a box TOML with a [rig]
    table (encoder_counts, compute_delay, estimator) and the loop's rate."""
    from . import logs

    if out.suffix != ".toml":
        raise DipcError(f"--out = {str(out)!r}: must be a .toml file name (a profile)")
    _check_outputs(files=[("--out", out)], force=force)
    try:
        pl = registered_plant(plant_name)
    except DipcError as exc:
        raise DipcError(f"--plant = {plant_name!r}: {str(exc).split(': ', 1)[-1]}") from None
    log = logs.read_log(_outdir.as_path(log_file, "LOG"), pl)
    text = logs.profile_toml(logs.rig_profile(log), pl, str(log_file),
                             f"dipc profile {log_file} --plant {plant_name} --out {out}")
    _outdir.write_text(out, text, overwrite=force, field="--out")
    _say(quiet, "\n".join(ln[2:] for ln in text.splitlines()[2:6]))
    _say(quiet, f"wrote {out} (use it with --profile {out})")


@cli.command(short_help="Play a log's inputs into a plant; its prediction error over time.",
             epilog="""\b
Examples:
  dipc replay log.csv.gz --plant double_pendulum --params dfki_c1_model_1_0 --out rep
  dipc replay run1/trajectory.npz --plant pendubot --out rep --from 1 --horizon 2
Docs: docs/real-data.md.""")
@click.argument("log_file", metavar="LOG")
@click.option("--plant", "plant_name", metavar="NAME", required=True,
              help="The plant, by registry name (double_pendulum for a DFKI log).")
@click.option("--params", "params_arg", metavar="NAME|FILE", default="default", show_default=True,
              help="A preset of the plant, a parameter TOML file or DFKI's model_parameters.yml.")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), metavar="DIR",
              required=True, help="Folder for replay.csv, replay.json and replay.png.")
@click.option("--from", "start", type=float, default=None, metavar="T",
              help="Start at the logged state at time T [s] (default the log's first).")
@click.option("--horizon", type=float, default=None, metavar="H",
              help="Replay H seconds (default to the log's end).")
@click.option("--tol", type=float, default=0.05, show_default=True, metavar="RAD",
              help="The angle error the prediction counts as within.")
@click.option("--every", type=float, default=None, metavar="S",
              help="Also replay from starts every S seconds (each up to --horizon, default 5 s) "
                   "and report the median time within --tol.")
@click.option("--torque", type=click.Choice(["commanded", "measured"]), default="commanded",
              show_default=True, help="A DFKI log's torque to play (tau_con or tau_meas).")
@click.option("--force", is_flag=True, help="Overwrite existing output files.")
@click.option("--quiet", "-q", is_flag=True, help="Print nothing on success.")
def replay(log_file, plant_name, params_arg, out, start, horizon, tol, every, torque, force,
           quiet):
    """Replay LOG (dipc's log CSV, a run's trajectory.npz or DFKI's trajectory.csv, gzip
    allowed): its inputs played open loop into the plant from its logged state, the prediction
    compared with the log at the logged times (late periods integrated as they are)."""
    from . import replay as rp

    files = [("--out", out / n) for n in ("replay.csv", "replay.json", "replay.png")]
    _check_outputs([("--out", out)], files, force)
    sc = plant_from_dict({"plant": {"kind": plant_name}, "controller": {"kind": "constant"}})
    pl = sc.plant_object
    params = sc.with_overrides({"params": _params_table(params_arg, sc)}).model_params
    log = rp.read_log(_outdir.as_path(log_file, "LOG"), pl, torque)
    with _from_options("from", "horizon", "tol", "every"):
        rp.check_request(log, start, horizon, tol, every)
    res = rp.replay(log, pl, params, start, horizon, tol)
    summary = {"log": str(log_file), "plant": pl.name, "params": params_arg, "torque": torque,
               **res.summary()}
    if every is not None:
        summary["starts"] = rp.prediction_horizons(log, pl, params, every,
                                                   5.0 if horizon is None else horizon, tol)
    with _outdir.folder_lock(out, field="--out"):
        written = rp.write(res, summary, out, force)
    _say(quiet, f"dipc replay: {log_file} ({len(log)} samples, steps {1e3 * log.steps.min():.3g}"
                f"-{1e3 * log.steps.max():.3g} ms) on {pl.name} with --params {params_arg}")
    _say(quiet, f"  from {res.t[0]:.4g} s for {res.t[-1] - res.t[0]:.4g} s: within {tol:g} rad "
                f"for {res.within:.3f} s; largest angle error {summary['max_angle_error']:.3g} rad")
    if every is not None:
        st = summary["starts"]
        _say(quiet, f"  {len(st['starts'])} starts every {every:g} s: median time within "
                    f"{tol:g} rad {st['median_time_within_tol']:.3f} s")
    _say(quiet, "wrote " + ", ".join(str(p) for p in written))


from .benchmark import _command as _benchmark_command  # noqa: E402
from .studies.cli import study as _study_command  # noqa: E402

cli.add_command(_study_command)
cli.add_command(_benchmark_command())
refuse_empty_values(cli)


if __name__ == "__main__":  # pragma: no cover
    main()

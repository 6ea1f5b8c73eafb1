"""The command line: ``python -m pdflow run|scenes|show|plot|compare|doctor``.

PETSc options share the command line: every token that is not pdflow's own goes to
``petsc4py.init`` before the first PETSc import, so ``-log_view`` or ``-flow_ksp_type cg``
work as in any PETSc program. Put the scene name before PETSc options (a PETSc option's
value would otherwise swallow it).

``run --restart`` continues from OUTDIR/checkpoint.h5 (written every
``output.checkpoint_every`` steps and on a stop signal) with the same scene and ``--set``
options, at any MPI size, appending to OUTDIR's history.csv and fields.h5.

``plot RUN [RUN ...]`` draws a finished run's figures again, or several runs' histories on
shared axes; ``compare RUN_A RUN_B`` prints what differs between two runs and exits 0 if
their histories are equal to the tolerance, 1 if not.

Exit codes: 0 done, 2 bad input (scene, override, unstable dt, a checkpoint missing or of
another scene, a folder given as a run that is none), 3 the run went numerically unstable, 4 interrupted by SIGTERM, SIGINT or
SIGUSR1 (at the end of a step, checkpoint written: continue with --restart), 1 anything else.
"""

import argparse
import os
import sys

EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT, EXIT_UNSTABLE, EXIT_INTERRUPTED = 0, 1, 2, 3, 4
EXIT_DIFFERENT = 1          # compare: the runs differ beyond the tolerance

PLOTS_FOLDER = "pdflow-out/plots"

OPTIONS_WITH_VALUE = ("-o", "--output", "--set", "--dt", "--rtol", "--atol")
FLAGS = ("-h", "--help", "--restart")


def looks_like_number(token):
    try:
        float(token)
        return True
    except ValueError:
        return False


def is_option(token):
    return token.startswith("-") and not looks_like_number(token)


def split_petsc_options(tokens):
    """(pdflow's tokens, PETSc's tokens): a PETSc option takes the next token if it is a value."""
    ours, petsc = [], []
    k = 0
    while k < len(tokens):
        token = tokens[k]
        if token in OPTIONS_WITH_VALUE:
            ours += tokens[k:k + 2]
            k += 2
            continue
        if token in FLAGS or token.split("=")[0] in OPTIONS_WITH_VALUE or not is_option(token):
            ours.append(token)
        else:
            petsc.append(token)
            if k + 1 < len(tokens) and not is_option(tokens[k + 1]):
                petsc.append(tokens[k + 1])
                k += 1
        k += 1
    return ours, petsc


def parser():
    p = argparse.ArgumentParser(prog="python -m pdflow",
                                description="pdflow: hybrid FEM/peridynamic poroelasticity "
                                            "on PETSc. PETSc options may follow.")
    sub = p.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a scene")
    run.add_argument("scene", nargs="?", default=None,
                     help="built-in scene name or YAML file (default: the default scene)")
    run.add_argument("-o", "--output", default=None,
                     help="output folder (default: pdflow-out/<scene name>)")
    add_set_option(run)
    run.add_argument("--dt", default=None, metavar="SECONDS|auto",
                     help="time step, or auto: a safe fraction of the stable bound "
                          "(same as --set time.dt=...)")
    run.add_argument("--restart", action="store_true",
                     help="continue from OUTDIR/checkpoint.h5, appending to OUTDIR's outputs")
    sub.add_parser("scenes", help="list the built-in scenes")
    show = sub.add_parser("show", help="print a resolved scene as YAML")
    show.add_argument("scene", nargs="?", default=None)
    add_set_option(show)
    plot = sub.add_parser("plot", help="draw finished runs' figures: one run's again, or "
                                       "several runs' histories on shared axes")
    plot.add_argument("runs", nargs="+", metavar="RUN", help="a run's output folder")
    plot.add_argument("-o", "--output", default=None,
                      help="folder of the figures (default: the run's own folder; for several "
                           f"runs {PLOTS_FOLDER})")
    compare = sub.add_parser("compare", help="what differs between two finished runs; exit 0 "
                                             "if their histories are equal to the tolerance, "
                                             "1 if not")
    compare.add_argument("run_a", metavar="RUN_A", help="a run's output folder")
    compare.add_argument("run_b", metavar="RUN_B", help="another run's output folder")
    compare.add_argument("--rtol", type=float, default=None,
                         help="relative tolerance, of each column's largest |value| "
                              "(default 1e-10)")
    compare.add_argument("--atol", type=float, default=None,
                         help="absolute tolerance (default 0)")
    sub.add_parser("doctor", help="check the PETSc / MPI / HDF5 stack")
    return p


def add_set_option(p):
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene field by its dotted path, e.g. grid.dx=0.001")


def init_petsc(petsc_tokens):
    import petsc4py
    petsc4py.init([sys.argv[0]] + petsc_tokens)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    ours, petsc_tokens = split_petsc_options(argv)
    args = parser().parse_args(ours)
    init_petsc(petsc_tokens)
    from pdflow.errors import PdflowError
    try:
        return COMMANDS[args.command](args)
    except PdflowError as err:
        # an interruption is what the user asked for, not an error
        report(f"pdflow: {err}" if err.exit_code == EXIT_INTERRUPTED else f"pdflow: error: {err}")
        return err.exit_code


def report(text):
    from mpi4py import MPI
    if MPI.COMM_WORLD.rank == 0:
        print(text, file=sys.stderr, flush=True)


def scene_name(args):
    from pdflow.scene import DEFAULT_SCENE
    return args.scene or DEFAULT_SCENE


def command_run(args):
    from mpi4py import MPI
    from pdflow.scene import load_scene
    from pdflow.build import build
    comm = MPI.COMM_WORLD
    overrides = args.set + ([f"time.dt={args.dt}"] if args.dt else [])
    scene = load_scene(scene_name(args), overrides)
    simulation = build(scene, comm)
    outdir = args.output or os.path.join("pdflow-out", scene["name"])
    simulation.run(outdir, restart=args.restart)
    return EXIT_OK


def command_scenes(args):
    from pdflow.scene import builtin_names, read_raw
    for name in builtin_names():
        description = str(read_raw(name).get("description", "")).strip().splitlines()
        print(f"{name:<28s} {description[0] if description else ''}")
    return EXIT_OK


def command_show(args):
    from pdflow.scene import dump_scene, load_scene
    print(dump_scene(load_scene(scene_name(args), args.set)), end="")
    return EXIT_OK


def command_plot(args):
    from pdflow import parallel
    from pdflow.io import read_run
    from pdflow.run_figures import overlay, redraw
    runs = [read_run(path) for path in args.runs]
    if not parallel.on_root(parallel.world()):
        return EXIT_OK
    if len(runs) == 1:
        outdir = args.output or str(runs[0].path)
        drawn = redraw(runs[0], outdir)
    else:
        outdir = args.output or PLOTS_FOLDER
        drawn = overlay(runs, outdir)
    print(f"{outdir}: {', '.join(drawn)}" if drawn else f"{outdir}: no figures to draw")
    return EXIT_OK


def command_compare(args):
    from pdflow import parallel
    from pdflow.compare import DEFAULT_ATOL, DEFAULT_RTOL, compare_runs
    from pdflow.io import read_run
    rtol = DEFAULT_RTOL if args.rtol is None else args.rtol
    atol = DEFAULT_ATOL if args.atol is None else args.atol
    lines, equal = compare_runs(read_run(args.run_a), read_run(args.run_b), rtol, atol)
    if parallel.on_root(parallel.world()):
        print("\n".join(lines))
    return EXIT_OK if equal else EXIT_DIFFERENT


def command_doctor(args):
    from pdflow.doctor import doctor
    return doctor()


COMMANDS = {"run": command_run, "scenes": command_scenes, "show": command_show,
            "plot": command_plot, "compare": command_compare, "doctor": command_doctor}


def guarded_main():
    """main() with an MPI-wide abort on an unexpected error, so no rank is left waiting."""
    try:
        code = main()
    except SystemExit:
        raise
    except BaseException:
        import traceback
        traceback.print_exc()
        sys.stderr.flush()
        from mpi4py import MPI
        if MPI.COMM_WORLD.size > 1:
            MPI.COMM_WORLD.Abort(EXIT_FAILURE)
        code = EXIT_FAILURE
    sys.exit(code)

"""Command line of the continuum stage.

    python -m continuum run CASE.yaml [--out RESULT.h5] [--summary summary.json] [--set key=value ...]
    python -m continuum check CASE.yaml     validate a scene file and print the merged parameters
    python -m continuum figures RESULT.h5 OUT_DIR
"""

import argparse
import sys
from pathlib import Path

import yaml

from continuum.case import CaseError, load_case


def _overrides(pairs):
    out = {}
    for pair in pairs or []:
        key, _, value = pair.partition("=")
        out[key] = yaml.safe_load(value)
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m continuum", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a scene and write its HDF5 result and summary.json")
    run.add_argument("case")
    run.add_argument("--out", help="result file (default results/continuum/<scene>/<scene>.h5)")
    run.add_argument("--summary", help="summary file (default: summary.json beside the result)")
    run.add_argument("--set", action="append", metavar="KEY=VALUE",
                     help="override a case key, e.g. --set mesh.refinement=2")
    check = sub.add_parser("check", help="validate a scene file")
    check.add_argument("case")
    check.add_argument("--set", action="append", metavar="KEY=VALUE")
    fig = sub.add_parser("figures", help="draw a scene's figures from its result file")
    fig.add_argument("result")
    fig.add_argument("out_dir")
    args = parser.parse_args(argv)

    try:
        if args.command == "check":
            case = load_case(args.case, _overrides(args.set))
            print(yaml.safe_dump(case.params, sort_keys=False))
            return 0
        if args.command == "run":
            from continuum.run import run_scene
            case = load_case(args.case, _overrides(args.set))   # fail fast, before any import cost
            out = args.out or f"results/continuum/{case.name}/{case.name}.h5"
            summary = run_scene(args.case, out, args.summary, _overrides(args.set))
            for key, value in summary.items():
                print(f"{key:50s} {value}")
            return 0
        if args.command == "figures":
            from continuum.figures import plot_scene
            for path in plot_scene(args.result, args.out_dir):
                print(path)
            return 0
    except CaseError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 1


if __name__ == "__main__":
    sys.exit(main())

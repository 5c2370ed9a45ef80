"""The ``hqp`` command line: ``hqp solvers``, ``hqp list``, ``hqp run``, ``hqp bench``.

Each sub-command lives with the code it drives and registers itself through an
``add_parser(subparsers)`` function, declared in the ``hqp.commands`` entry-point group
(``pyproject.toml``): the core never imports the applications, and heavy imports happen only
when a command runs.
"""

from __future__ import annotations

import argparse
import sys
from importlib import metadata

from . import __version__
from .backends import PREFERRED_BACKENDS, available_backends
from .errors import HqpError

#: Entry-point group of the sub-commands the applications register (``add_parser(subparsers)``).
COMMAND_GROUP = "hqp.commands"

#: Distribution that ships each qpsolvers backend, for version reporting.
BACKEND_DISTRIBUTIONS = {
    "osqp": "osqp",
    "proxqp": "proxsuite",
    "daqp": "daqp",
    "quadprog": "quadprog",
    "clarabel": "clarabel",
    "piqp": "piqp",
    "highs": "highspy",
    "ecos": "ecos",
    "cvxopt": "cvxopt",
    "scs": "scs",
    "qpalm": "qpalm",
    "qpoases": "qpoases",
    "gurobi": "gurobipy",
    "mosek": "mosek",
    "hpipm": "hpipm_python",
    "kvxopt": "kvxopt",
    "sip": "sip_python",
    "qpax": "qpax",
    "jaxopt_osqp": "jaxopt",
    "pyqpmad": "pyqpmad",
    "qpswift": "qpSWIFT",
    "copt": "coptpy",
    "nppro": "nppro",
    "qtqp": "qtqp",
    "pdhcg": "pdhcg",
}


def backend_versions() -> dict[str, str]:
    """Installed backends and the version of the package that ships each."""
    versions = {}
    for name in available_backends():
        dist = BACKEND_DISTRIBUTIONS.get(name, name)
        try:
            versions[name] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            versions[name] = "unknown"
    return versions


def _solvers(args: argparse.Namespace) -> int:
    print(f"hqp {__version__}, qpsolvers {metadata.version('qpsolvers')}")
    print(f"{'backend':<12} {'version':<10} tested")
    for name, version in backend_versions().items():
        print(f"{name:<12} {version:<10} {'yes' if name in PREFERRED_BACKENDS else 'no'}")
    print("icat         (built in)")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hqp", description="Hierarchical task-priority control: cascaded QP and iCAT."
    )
    parser.add_argument("--version", action="version", version=f"hqp {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    p = sub.add_parser("solvers", help="list the installed QP backends and their versions")
    p.set_defaults(func=_solvers)
    for entry in sorted(metadata.entry_points(group=COMMAND_GROUP), key=lambda e: e.name):
        entry.load()(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    from .threads import limit_blas_threads

    limit_blas_threads()  # control-sized matrices: one BLAS thread (docs/performance.md)
    try:
        return int(args.func(args) or 0)
    except HqpError as exc:
        print(f"hqp: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # `hqp list | head`: the reader left, nothing is wrong
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())

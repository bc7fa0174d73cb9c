"""Command line of the benchmarks: `sph_bench {precision,throughput,stress,peers,container}`
(see __init__)."""
from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from sph_ros.options import ToolParser, parse_assignment, positive_int

# Wall time of each --quick plan, measured on the 2-core development machine while other runs
# shared it (load average about 8), so --help can say what to expect; an idle machine is faster.
QUICK_TIMES = "precision 3.8 min, throughput 8.2 min, stress 3.4 min"


def _floats(text: str) -> tuple:
    try:
        return tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}")


def _assignment(text: str) -> tuple:
    """'name=value' of a SimConfig field, its value allowed there (else a usage error)."""
    from ..core.config import check_field, field_spec
    name, value = parse_assignment(text)
    if name in ("dx", "solver"):
        raise argparse.ArgumentTypeError(f"{name} is set by each validation case")
    try:
        check_field(field_spec(name), value)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e))
    return name, value


def _rounds(text: str) -> int:
    try:
        k = int(text)
    except ValueError:
        k = 0
    if k < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return k


def parser() -> argparse.ArgumentParser:
    from . import __doc__ as overview
    ap = ToolParser(prog="sph_bench", description=overview,
                    formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--quick", action="store_true",
                        help=f"the reduced plan (measured on 2 cores shared with other runs: "
                             f"{QUICK_TIMES}); without it the full plan")
    common.add_argument("--out", type=Path, default=Path("bench_results"),
                        help="directory for the .md/.json (and .png) results (default: "
                             "%(default)s, which git ignores)")
    common.add_argument("--refresh-committed", action="store_true",
                        help="allow --out to be a folder of results under version control "
                             "(such as docs/results), replacing them")

    p = sub.add_parser("precision", parents=[common],
                       help="error vs wall time for every solver x kernel x resolution x "
                            "time-step policy: wall pressure vs Buchner's dam break, the first "
                            "sloshing period vs linear theory, the floor pressure at rest; the "
                            "Martin & Moyce front and the Buchner validation as tables")
    p.add_argument("--dx", type=_floats, help="comma-separated particle spacings [m] "
                   "(default: 0.1,0.05 quick; 0.08,0.04,0.02 full)")
    p.add_argument("--reference-dx", type=float,
                   help="dx of the self-convergence reference [m] (default 0.025 quick, 0.01 full)")
    p.add_argument("--validation-only", action="store_true",
                   help="only the dam break against Buchner's wall pressures (H/40 quick; H/40 "
                        "and H/80 full, both solvers); writes validation.md/.json/.png")
    p.add_argument("--set", dest="validation_config", action="append", default=[],
                   type=_assignment, metavar="NAME=VALUE",
                   help="a SimConfig field for the wall-impact validation runs, e.g. "
                        "divergence_tolerance=0.0003 (repeatable; checked before any run)")

    t = sub.add_parser("throughput", parents=[common],
                       help="ms/step and particle-steps/s vs N, optional terms on/off, JIT cold "
                            "and warm, node overhead (PointCloud2, rerun)")
    t.add_argument("--max-n", type=positive_int, help="largest particle count (default 256000)")

    s = sub.add_parser("stress", parents=[common],
                       help="stability: time-step sweep, random resizes, impacts, parameter "
                            "range ends, long soak, divergence guard")
    s.add_argument("--case", action="append", metavar="NAME",
                   help="run only cases whose name starts with NAME (repeatable)")

    r = sub.add_parser("peers", parents=[common],
                       help="DFSPH dam break against SPlisHSPlasH (pysplishsplash, in its own "
                            "Python) at matched spacing, dx 0.02 and 0.01 m (--quick: 0.02)")
    r.add_argument("--dx", type=_floats, help="comma-separated spacings [m]")
    r.add_argument("--peer-python", help="a Python that imports pysplishsplash (default: "
                   "$SPH_PEER_PYTHON, else this one)")
    r.add_argument("--t-end", type=float, default=0.62,
                   help="simulated seconds per run (default: %(default)s)")
    r.add_argument("--coarse-block", type=int, default=0,
                   help="also run sph_ros with the solves' coarse level of this block size in "
                        "every step (cells; 0: only the defaults, which take it only in a "
                        "slow liquid)")
    r.add_argument("--rounds", type=_rounds, default=None,
                   help="alternating rounds of peer and sph_ros runs per spacing, reported "
                        "each and as the median (default: 1 with --quick, else 3)")

    sub.add_parser("container", parents=[common],
                   help="a liquid in a moving container against analytic answers: rest, tilt, "
                        "steady acceleration, sloshing period, spin (quick ~1 min on 2 cores)")
    sub.add_parser("bodies", parents=[common],
                   help="rigid bodies against Archimedes and the liquid's momentum balance: "
                        "submerged, floating and sinking bodies, momentum, a paddle's drag, "
                        "the added-mass correction, cost (quick ~2 min on 2 cores)")
    return ap


def tracked_files(folder: Path) -> list[str]:
    """Files in `folder` that git tracks (none when git or a repository is not there)."""
    if not folder.is_dir():
        return []
    try:
        out = subprocess.run(["git", "ls-files", "--", "."], cwd=folder, capture_output=True,
                             text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return []
    return out.stdout.split() if out.returncode == 0 else []


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    committed = tracked_files(args.out)
    if committed and not args.refresh_committed:
        print(f"sph_bench: error: {args.out} holds committed results ({len(committed)} files "
              f"under version control); write elsewhere (default: bench_results) or add "
              "--refresh-committed to replace them", file=sys.stderr)
        return 2
    if args.command == "precision":
        from . import precision
        return precision.main(args.quick, args.out, args.dx, args.reference_dx,
                              args.validation_only, args.validation_config)
    if args.command == "container":
        from . import container
        return container.main(args.quick, args.out)
    if args.command == "bodies":
        from . import bodies
        return bodies.main(args.quick, args.out)
    if args.command == "throughput":
        from . import throughput
        return throughput.main(args.quick, args.out, args.max_n)
    if args.command == "peers":
        from . import peers
        rounds = args.rounds if args.rounds is not None else (1 if args.quick else 3)
        return peers.main(args.quick, args.out, args.dx, args.peer_python, args.t_end,
                          args.coarse_block, rounds)
    from . import stress
    return stress.main(args.quick, args.out, args.case)


if __name__ == "__main__":
    sys.exit(main())

"""hesa report: the study's figures from this twin (PNGs, a markdown page, report.rrd)."""

import sys

from ..cli_common import EXIT_OK

HELP = "regenerate the study's figures from this twin (PNG + markdown + .rrd; no graph)"


def add_arguments(parser):
    parser.add_argument('--output', required=True, metavar='DIR', help='folder to write')
    parser.add_argument('--params', default=None, help='twin parameter YAML (default: packaged)')
    parser.add_argument('--bags', default='bags', help='folder of sample bags to validate')
    parser.add_argument('--quick', action='store_true',
                        help='smaller optimizer budgets (about half the time)')


def main(args):
    from pathlib import Path
    from hesa_twin_pkg.core import load_parameters
    from hesa_viewer_pkg.core.figures import build_report
    from ..cli_common import fail
    out = Path(args.output)
    if out.exists() and not out.is_dir():   # before the minutes of work
        return fail('report', '--output %s is a file; the report is a folder' % out)
    page = build_report(args.output, load_parameters(args.params), quick=args.quick,
                        bags_dir=args.bags, log=lambda m: print(m, file=sys.stderr, flush=True))
    print('report: %s' % page)
    return EXIT_OK

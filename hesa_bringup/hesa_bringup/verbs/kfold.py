"""hesa kfold: k-fold swarm learning over the duty cycles (/hesa/optimizer/kfold_action)."""

from .optimize import add_job_arguments, run_job

HELP = 'k-fold swarm learning over the cycles (optimizer action; Ctrl-C cancels)'


def add_arguments(parser):
    parser.add_argument('--cycles', nargs='*', default=[], help='study cycles (default all)')
    parser.add_argument('--run-name', default='',
                        help='memory pool name (default: derived from the goal; the same goal '
                             'resumes its run)')
    add_job_arguments(parser)
    parser.add_argument('--rerun', metavar='FILE.rrd', default=None,
                        help='also log the result (cross-test matrix, chosen design, best eta '
                             'per group) to a Rerun recording')


def goal_msg(args):
    """Build the KFoldGoal of the command line."""
    from hesa_msgs.msg import KFoldGoal
    return KFoldGoal(cycles=args.cycles, method=args.method, particles=args.particles,
                     iterations=args.iterations, budget=args.budget, seed=args.seed,
                     run_name=args.run_name, objective=args.objective)


def main(args):
    if args.rerun:
        from hesa_viewer_pkg.core.recording import check_save_path, ViewerError
        from ..cli_common import fail
        try:
            check_save_path(args.rerun)   # before the job, not after its minutes
        except ViewerError as err:
            return fail('kfold', str(err))
    code, response = run_job(args, 'kfold', goal_msg(args))
    if args.rerun and response is not None and response.error_code == response.SUCCESS:
        from hesa_viewer_pkg.core.offline import log_kfold_message
        from hesa_viewer_pkg.core.recording import open_recording
        rec = open_recording(save=args.rerun)
        try:
            log_kfold_message(rec.stream, response.result)
        finally:
            rec.close()
        print('Rerun: k-fold result -> %s' % args.rerun)
    return code

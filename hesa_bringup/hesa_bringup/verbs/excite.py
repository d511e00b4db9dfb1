"""hesa excite: make the twin publish a design under a duty cycle (/hesa/twin/run_excitation)."""

from ..cli_common import add_call_arguments, add_cycle_arguments, add_design_arguments, \
    bounded, cycle_msg, design_msg, print_response, TWIN, UINT32_MAX
from ..client import RosClient
from ..format import evaluation_lines

HELP = 'make the twin publish a design under a duty cycle'


def add_arguments(parser):
    parser.description = 'Call %s/run_excitation; watch it with hesa echo.' % TWIN
    add_design_arguments(parser)
    add_cycle_arguments(parser)
    parser.add_argument('--periods', type=bounded(int, 0, UINT32_MAX), default=0,
                        help='periods to publish (0: until stop)')
    parser.add_argument('--real-time-factor', type=float, default=0.0,
                        help='1 = real time, 10 = ten times faster (0: the node parameter)')
    add_call_arguments(parser, 30.0)


def main(args):
    from hesa_msgs.srv import RunExcitation
    request = RunExcitation.Request(design=design_msg(args), duty_cycle=cycle_msg(args),
                                    periods=args.periods, real_time_factor=args.real_time_factor)
    with RosClient() as ros:
        response = ros.call(RunExcitation, TWIN + '/run_excitation', request,
                            timeout_s=args.timeout, discovery_timeout_s=args.wait)
    return print_response(args, response, lambda: [response.message]
                          + evaluation_lines(response.evaluation))

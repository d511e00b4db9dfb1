"""What the optimizer-node tests send: the node's namespace and a small, quick goal."""

from hesa_msgs.msg import DutyCycle, OptimizeGoal
from hesa_msgs.srv import Optimize

OPT = '/hesa/optimizer'
#: a goal small enough for a test: 6 particles, 4 iterations, a fixed seed
SMALL = {'particles': 6, 'iterations': 4, 'seed': 7}


def optimize_request(cycle='C2', method='hi_pso', **kw):
    """Return an Optimize request for a study cycle with the SMALL settings (``kw`` wins)."""
    goal = OptimizeGoal(duty_cycle=DutyCycle(name=cycle), method=method, **{**SMALL, **kw})
    return Optimize.Request(goal=goal)

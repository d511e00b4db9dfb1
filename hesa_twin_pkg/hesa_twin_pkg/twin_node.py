"""
The twin node: the HESA digital twin behind ROS interfaces.

A thin adapter over :mod:`hesa_twin_pkg.core`. Every model constant of the core's
``TwinParameters`` is a ROS parameter of the same name (SI units, described from the defaults
file, validated by the core when set), and the node serves:

* ``~/evaluate_design`` (hesa_msgs/srv/EvaluateDesign): design + duty cycle -> metrics at
  periodic steady state.
"""

from hesa_msgs.srv import EvaluateDesign
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node

from .conversions import design_from_msg, duty_cycle_from_msg, evaluation_to_msg, RequestError
from .core.batch import evaluate
from .core.parameters import load_parameters, parameter_sources, ParameterError
from .node_runner import run_node


def _ros_value(value):
    """Core parameter value -> a value rclpy can declare (tuples become lists)."""
    if isinstance(value, tuple):
        return [float(v) for v in value]
    return value


class TwinNode(Node):
    """Serves twin evaluations; parameters mirror the core's TwinParameters."""

    def __init__(self, **kwargs):
        super().__init__('twin', **kwargs)
        defaults = load_parameters()
        sources = parameter_sources()
        for name, value in defaults.as_dict().items():
            entry = sources.get(name, {})
            description = '%s [%s]; %s' % (entry.get('reason', name), entry.get('unit', '-'),
                                           entry.get('source', 'default'))
            self.declare_parameter(name, _ros_value(value),
                                   ParameterDescriptor(description=description))
        self._params = self._parameters_from_ros({})
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._service_group = ReentrantCallbackGroup()
        self.create_service(EvaluateDesign, '~/evaluate_design', self._evaluate_design,
                            callback_group=self._service_group)
        self.get_logger().info('twin ready: %s' % self.resolve_service_name('~/evaluate_design'))

    def _parameters_from_ros(self, changes):
        """Build validated core parameters from the node's parameters plus ``changes``."""
        values = {name: self.get_parameter(name).value for name in load_parameters().as_dict()}
        values.update(changes)
        return load_parameters(**{k: tuple(v) if isinstance(v, list) else v
                                  for k, v in values.items()})

    def _on_set_parameters(self, parameters):
        try:
            self._params = self._parameters_from_ros({p.name: p.value for p in parameters})
        except (ParameterError, TypeError, ValueError) as err:
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def _evaluate_design(self, request, response):
        params = self._params
        try:
            design = design_from_msg(request.design, params)
            name, cycle = duty_cycle_from_msg(request.duty_cycle)
        except RequestError as err:
            response.error_code = EvaluateDesign.Response.INVALID_REQUEST
            response.message = str(err)
            return response
        try:
            result = evaluate(params, design[None, :], [cycle])
        except Exception as err:  # a request never kills the node
            self.get_logger().error('evaluate_design failed: %r' % err)
            response.error_code = EvaluateDesign.Response.INTERNAL_ERROR
            response.message = 'twin evaluation failed: %s' % err
            return response
        response.error_code = EvaluateDesign.Response.SUCCESS
        response.evaluation = evaluation_to_msg(result)
        response.message = 'evaluated on %s' % name
        return response


def main(args=None):
    """Entry point of ``twin_node``."""
    return run_node(TwinNode, args)


if __name__ == '__main__':
    raise SystemExit(main())

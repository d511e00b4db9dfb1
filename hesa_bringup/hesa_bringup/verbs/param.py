"""hesa param: list, get or set a node's parameters (the rcl_interfaces parameter services)."""

from hesa_twin_pkg.cli_arguments import bounded

from ..cli_common import EXIT_OK, fail
from ..client import RosClient

HELP = "list, get or set a node's parameters"


def add_arguments(parser):
    parser.add_argument('action', choices=('list', 'get', 'set'))
    parser.add_argument('node', help='twin, optimizer, rig or a full node name')
    parser.add_argument('name', nargs='?', default='', help='parameter name')
    parser.add_argument('value', nargs='?', default=None, help='new value (YAML syntax)')
    parser.add_argument('--wait', type=bounded(float, 0.0), default=5.0,
                        help='wait for the node [s]')


def parameter_value(text, declared_type=None):
    """
    Convert a command-line value to a ParameterValue, typed as ROS reads YAML.

    For a parameter declared a double (``declared_type``, rcl_interfaces' ParameterType), a
    number YAML reads otherwise is sent as a double: ``25`` (an int) and ``1e-3`` (a string
    to YAML 1.1, which wants ``1.0e-3``), which the node would refuse for their type. For one
    declared an integer, a whole number written as a float (``4.0``, ``1e3``) is sent as an
    integer; ``2.5`` stays a double, and the node refuses it with its reason. Raises
    ValueError, with the reason, for a text no parameter can take (not YAML, null, a mapping,
    a date, a list of mixed types).
    """
    import yaml
    from hesa_twin_pkg.core.paths import yaml_error_reason
    from rcl_interfaces.msg import ParameterType
    from rclpy.parameter import Parameter
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ValueError('%r is %s' % (text, yaml_error_reason(err))) from None
    if value is None:
        raise ValueError('%r is no value (a declared parameter cannot be unset)' % text)
    if not _parameter_type_ok(value):
        raise ValueError('%r reads as a %s; a parameter value is a boolean, an integer, a '
                         'number, a string, or a list of values of one of these types' % (
                             text, type(value).__name__))
    arrays = (ParameterType.PARAMETER_BYTE_ARRAY, ParameterType.PARAMETER_BOOL_ARRAY,
              ParameterType.PARAMETER_INTEGER_ARRAY, ParameterType.PARAMETER_DOUBLE_ARRAY,
              ParameterType.PARAMETER_STRING_ARRAY)
    if value == [] and declared_type in arrays:     # rclpy would type it a byte array
        from rcl_interfaces.msg import ParameterValue
        return ParameterValue(type=declared_type)
    if value == [] and declared_type is not None:
        raise ValueError('[] is an empty list; the parameter holds one value, not a list')
    if (declared_type == ParameterType.PARAMETER_DOUBLE_ARRAY and isinstance(value, list)
            and all(isinstance(v, int) and not isinstance(v, bool) for v in value)):
        value = [float(v) for v in value]   # [1, 2] to a list of doubles, as 25 to a double
    if declared_type == ParameterType.PARAMETER_DOUBLE and not isinstance(value, bool):
        if isinstance(value, (int, str)):
            try:
                value = float(value)
            except ValueError:
                pass  # not a number: the node refuses it with its reason
    if declared_type == ParameterType.PARAMETER_INTEGER and not isinstance(value, bool):
        try:
            number = float(value) if isinstance(value, (float, str)) else None
        except ValueError:
            number = None   # not a number: the node refuses it with its reason
        if number is not None and number.is_integer():
            value = int(number)
    return Parameter('value', value=value).to_parameter_msg().value


def _parameter_type_ok(value):
    """Return True if rclpy can send ``value`` (a scalar, or a list of scalars of one type)."""
    scalars = (bool, int, float, str)
    if isinstance(value, list):
        return all(isinstance(v, scalars) for v in value) and len({type(v) for v in value}) <= 1
    return isinstance(value, scalars)


def main(args):
    from rcl_interfaces.msg import Parameter as ParameterMsg
    from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, \
        SetParameters
    from rclpy.parameter import parameter_value_to_python
    node = args.node if args.node.startswith('/') else '/hesa/' + args.node
    command = 'param ' + args.action
    if args.action == 'list' and args.name:
        return fail(command, 'takes no parameter name (it lists them all)')
    if args.action != 'list' and not args.name:
        return fail(command, 'give a parameter name (hesa param list %s lists them)' % args.node)
    if args.action == 'get' and args.value is not None:
        return fail(command, 'takes no value (hesa param set sets one)')
    if args.action == 'set' and args.value is not None:
        try:
            parameter_value(args.value)   # a value no parameter can take: before any node
        except ValueError as err:
            return fail(command, 'refused: %s' % err)
    undeclared = '%s has no parameter %r (hesa param list %s lists them)' % (
        node, args.name, args.node)
    with RosClient() as ros:
        if args.action == 'list':
            response = ros.call(ListParameters, node + '/list_parameters',
                                ListParameters.Request(), discovery_timeout_s=args.wait)
            names = sorted(response.result.names)
            described = ros.call(DescribeParameters, node + '/describe_parameters',
                                 DescribeParameters.Request(names=names),
                                 discovery_timeout_s=args.wait)
            for d in described.descriptors:
                print('%-40s %s' % (d.name, d.description))
            return EXIT_OK
        if args.action == 'get':
            response = ros.call(GetParameters, node + '/get_parameters',
                                GetParameters.Request(names=[args.name]),
                                discovery_timeout_s=args.wait)
            if not response.values:     # rclpy answers an undeclared name with no value
                return fail(command, undeclared)
            print(parameter_value_to_python(response.values[0]))
            return EXIT_OK
        if args.value is None:
            return fail(command, 'give a value')
        described = ros.call(DescribeParameters, node + '/describe_parameters',
                             DescribeParameters.Request(names=[args.name]),
                             discovery_timeout_s=args.wait)
        if not described.descriptors:   # (rclpy's own reason names no parameter)
            return fail(command, undeclared)
        declared = described.descriptors[0].type
        try:
            value = parameter_value(args.value, declared)
        except ValueError as err:
            return fail(command, 'refused: %s' % err)
        request = SetParameters.Request(parameters=[ParameterMsg(name=args.name, value=value)])
        response = ros.call(SetParameters, node + '/set_parameters', request,
                            discovery_timeout_s=args.wait)
    result = response.results[0]
    if not result.successful:
        return fail(command, 'refused: %s' % result.reason)
    print('set %s %s = %s' % (node, args.name, args.value))
    return EXIT_OK

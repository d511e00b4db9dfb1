"""The hesa verbs: every module is a well-formed verb and the parser is built from them."""

import argparse

from hesa_bringup.cli import build_parser
from hesa_bringup.verbs import verb_modules
import pytest

#: Every command the README documents (a verb module each).
COMMANDS = ('calibrate', 'demo', 'echo', 'evaluate', 'excite', 'import-csv', 'kfold', 'launch',
            'optimize', 'param', 'record', 'replay', 'report', 'reproduce', 'stop-excitation',
            'sweep', 'validate', 'view')


def test_every_verb_module_is_well_formed():
    verbs = verb_modules()
    assert list(verbs) == sorted(verbs)
    assert set(COMMANDS) <= set(verbs), set(COMMANDS) - set(verbs)
    for name, verb in verbs.items():
        assert isinstance(verb.HELP, str) and verb.HELP, name
        assert callable(verb.main), name
        if not getattr(verb, 'PASS_THROUGH', False):
            parser = argparse.ArgumentParser()
            verb.add_arguments(parser)


@pytest.mark.parametrize('name', COMMANDS)
def test_parser_has_the_verb(name, capsys):
    verb = verb_modules()[name]
    with pytest.raises(SystemExit) as done:
        if getattr(verb, 'PASS_THROUGH', False):
            verb.main(['--help'])
        else:
            build_parser().parse_args([name, '--help'])
    assert done.value.code == 0
    assert capsys.readouterr().out.startswith('usage:')


def test_param_values_take_the_type_the_node_declared():
    """As ROS reads YAML, but typed for the declared parameter (rclpy typed [] a byte array)."""
    from hesa_bringup.verbs.param import parameter_value
    from rcl_interfaces.msg import ParameterType as T
    assert parameter_value('25', T.PARAMETER_DOUBLE).double_value == 25.0
    assert parameter_value('2.0', T.PARAMETER_INTEGER).integer_value == 2
    empty = parameter_value('[]', T.PARAMETER_DOUBLE_ARRAY)
    assert empty.type == T.PARAMETER_DOUBLE_ARRAY and list(empty.double_array_value) == []
    ints = parameter_value('[1, 2]', T.PARAMETER_DOUBLE_ARRAY)
    assert ints.type == T.PARAMETER_DOUBLE_ARRAY and list(ints.double_array_value) == [1.0, 2.0]
    with pytest.raises(ValueError, match='empty list'):
        parameter_value('[]', T.PARAMETER_DOUBLE)
    for text, reason in (('[1,', 'not valid YAML'), ('{a: 1}', 'reads as a dict'),
                         ('null', 'cannot be unset'), ('[1, a]', 'reads as a list')):
        with pytest.raises(ValueError, match=reason):
            parameter_value(text, T.PARAMETER_DOUBLE)

"""What scripts/bootstrap.sh leaves behind: the interfaces built once, outside the clone.

The interfaces (hesa_msgs) are built into the environment's folder and shared by every
clone of the same interface files; the workspace overlays them. These tests check that
this session's Python sees them there, that the shared install holds no link back into a
clone (a clone can be deleted while others use it), and that the workspace holds no copy
of its own that would shadow it.
"""

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _msgs_prefix() -> Path:
    record = ROOT / 'install' / '.hesa-msgs-prefix'
    assert record.is_file(), 'run the tests through scripts/test.sh (it bootstraps)'
    return Path(record.read_text().strip())


def test_the_interfaces_come_from_the_shared_install_outside_the_clone():
    prefix = _msgs_prefix()
    assert (prefix.parent / '.hesa-msgs-complete').is_file()
    assert ROOT not in prefix.resolve().parents
    import hesa_msgs.msg
    module = Path(hesa_msgs.msg.__file__).resolve()
    assert prefix.resolve() in module.parents
    assert str(prefix / 'hesa_msgs') in os.environ['AMENT_PREFIX_PATH'].split(os.pathsep)


def test_the_shared_install_holds_no_link_outside_itself():
    prefix = _msgs_prefix().resolve()
    links = [p for p in prefix.rglob('*') if p.is_symlink()]
    outside = [p for p in links if prefix not in p.resolve().parents]
    assert not outside, outside[:5]


def test_the_workspace_has_no_interfaces_of_its_own_to_shadow_them():
    assert not (ROOT / 'install' / 'hesa_msgs').exists()
    assert not (ROOT / 'build' / 'hesa_msgs').exists()

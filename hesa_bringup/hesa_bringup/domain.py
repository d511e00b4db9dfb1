"""Private ROS domains for test and benchmark runs that share a machine."""

import fcntl
import os
from pathlib import Path
import tempfile

LOCK_DIR = Path(tempfile.gettempdir()) / 'hesa-ros-domains'
#: Fast DDS derives its ports from the domain ID; 1..101 keep them below 32768 on Linux.
DOMAIN_IDS = range(1, 102)
_held = []


def claim_domain_id():
    """
    Lock the first free ROS domain ID and return it.

    The lock (an flock on LOCK_DIR/domain-N.lock) lasts as long as this process, so two runs
    that both claim never share a domain, and a crashed run frees its ID.
    """
    LOCK_DIR.mkdir(exist_ok=True)
    start = os.getpid() % len(DOMAIN_IDS)
    for k in range(len(DOMAIN_IDS)):
        domain = DOMAIN_IDS[(start + k) % len(DOMAIN_IDS)]
        handle = open(LOCK_DIR / ('domain-%d.lock' % domain), 'w')
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            continue
        handle.write(str(os.getpid()))
        handle.flush()
        _held.append(handle)
        return domain
    raise RuntimeError('no free ROS domain ID in %s' % LOCK_DIR)


def isolate():
    """Put this process (and its children) on a private domain, discovery on localhost."""
    os.environ['ROS_DOMAIN_ID'] = str(claim_domain_id())
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    return int(os.environ['ROS_DOMAIN_ID'])

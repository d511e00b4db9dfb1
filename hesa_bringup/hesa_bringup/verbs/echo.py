"""hesa echo: print the messages of one of the graph's topics (QoS from hesa_twin_pkg.topics)."""

import json

from hesa_twin_pkg.topics import TOPICS
import yaml

from ..cli_common import bounded, EXIT_NO_ANSWER, EXIT_OK, fail, msg_to_dict
from ..client import RosClient

HELP = "print messages of one of the project's topics"


def add_arguments(parser):
    parser.add_argument('topic', help=', '.join(TOPICS))
    parser.add_argument('--count', type=bounded(int, 0), default=0,
                        help='stop after N messages (0: Ctrl-C)')
    parser.add_argument('--timeout', type=bounded(float, 0.0), default=None,
                        help='stop after this many seconds')
    parser.add_argument('--json', action='store_true',
                        help='one JSON object per line (default: YAML documents, as ros2 '
                             'topic echo prints them)')


def main(args):
    topic = TOPICS.get(args.topic)
    if topic is None:
        return fail('echo', "unknown topic %s; the project's topics are: %s"
                    % (args.topic, ', '.join(TOPICS)))

    def show(msg):
        # as ros2 topic echo prints it: each message a YAML document, then '---'
        data = msg_to_dict(msg)
        print(json.dumps(data) if args.json else
              yaml.safe_dump(data, sort_keys=False, width=100) + '---', flush=True)

    with RosClient() as ros:
        try:
            n = ros.echo(topic.msg_class(), topic.name, topic.qos, args.count, show,
                         timeout_s=args.timeout)
        except KeyboardInterrupt:
            return EXIT_OK
    if args.count and n < args.count:
        return fail('echo', '%d of %d messages within %.0f s' % (n, args.count, args.timeout),
                    EXIT_NO_ANSWER)
    return EXIT_OK

"""`paddy bag info BAG` and `paddy bag recover BAG`: what a bag holds, and the rebuild of a
bag whose recorder was cut off (`paddy.bag.recover`, what `ros2 bag reindex` does)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", required=True, metavar="ACTION")
    info = sub.add_parser("info", help="topics, types, message counts and times of a bag")
    info.add_argument("bag", type=Path, metavar="BAG", help="the bag's folder")
    recover = sub.add_parser("recover", help="rebuild a bag that was not closed (a crash)")
    recover.add_argument("bag", type=Path, metavar="BAG", help="the bag's folder")


def run(args: argparse.Namespace) -> int:
    if args.action == "recover":
        from paddy.bag.recover import recover

        found = recover(args.bag)
        rewritten = ", ".join(found.rewritten) or "none"
        print(f"{args.bag}: {found.messages} messages on {len(found.topics)} topics in "
              f"{found.files} files (rewritten: {rewritten}); metadata.yaml written")
        return 0
    from paddy.bag.reader import open_bag

    with open_bag(args.bag) as bag:
        span_s = (bag.end_ns - bag.start_ns) * 1e-9 if bag.message_count else 0.0
        print(f"bag {bag.path}: {bag.message_count} messages over {span_s:.3f} s")
        width = max((len(name) for name in bag.topics), default=0)
        for name, topic in sorted(bag.topics.items()):
            print(f"  {name:{width}s}  {topic.type:36s} {topic.count:9d}")
    return 0

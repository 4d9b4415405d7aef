"""python3 -m servobench collect --out DIR [--scenario poster] [--episodes 8] [--seed 1]
[--depth] [--shard-size 256] [--timeout S]: servobench.collect from the command line (the
expert: servobench.experts.point_ibvs). Prints the manifest's path and sample count.

python3 -m servobench bench [--cycles N] [--out FILE] (also `servobench bench --python`):
the module's costs, servobench/benchmark.py."""
import argparse
import sys

from .datasets import collect


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python3 -m servobench")
    commands = parser.add_subparsers(dest="command", required=True)
    c = commands.add_parser("collect", help="an expert's samples over sampled starts, into sharded .npz files")
    c.add_argument("--out", required=True)
    c.add_argument("--scenario", default="poster")
    c.add_argument("--episodes", type=int, default=8)
    c.add_argument("--seed", type=int, default=1)
    c.add_argument("--depth", action="store_true", help="save each sample's rendered depth (privileged)")
    c.add_argument("--shard-size", type=int, default=256)
    c.add_argument("--timeout", type=float, default=None, help="simulated seconds per episode")
    b = commands.add_parser("bench", help="time env.step, in-process laws and vector(2) (servobench/benchmark.py)")
    from . import benchmark

    benchmark.add_arguments(b)
    args = parser.parse_args(argv)
    if args.command == "bench":
        if args.cycles < 1 or args.rounds < 1:
            parser.error("--cycles and --rounds must be at least 1")
        benchmark.main(args)
        return 0
    if args.episodes < 1 or args.shard_size < 1:
        parser.error("--episodes and --shard-size must be at least 1")
    episode = {"timeout_s": args.timeout} if args.timeout else None
    try:
        manifest = collect(args.out, scenario=args.scenario, episodes=args.episodes, seed=args.seed, depth=args.depth,
                           shard_size=args.shard_size, episode=episode)
    except (ValueError, RuntimeError) as e:
        print(f"servobench collect: {e}", file=sys.stderr)
        return 2
    print(f"{args.out}/manifest.json: {manifest['samples']} samples in {len(manifest['shards'])} shards")
    return 0


if __name__ == "__main__":
    sys.exit(main())

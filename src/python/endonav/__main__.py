"""The ``endonav`` command (the same as the Rust binary's): ``python -m endonav ...``."""

import sys

from ._endonav import cli


def main() -> None:
    sys.exit(cli(["endonav", *sys.argv[1:]]))


if __name__ == "__main__":
    main()

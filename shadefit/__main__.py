"""``python -m shadefit``: the command line."""

from .cli import main

if __name__ == "__main__":  # not when a spawned figure worker imports it as __mp_main__
    raise SystemExit(main())

"""``python -m shadefit``: the command line."""

from .cli import main

raise SystemExit(main())

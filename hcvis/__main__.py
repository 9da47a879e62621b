"""``python -m hcvis`` is the ``hcvis`` command."""

from hcvis.cli import main

raise SystemExit(main())

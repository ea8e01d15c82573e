"""`python -m mission ...` runs the `mission` command line."""

from mission.cli import main

raise SystemExit(main())

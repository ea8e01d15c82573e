"""`python -m mission ...` runs the `mission` command line."""

from mission.cli.main import main

raise SystemExit(main())

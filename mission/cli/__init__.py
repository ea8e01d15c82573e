"""The `mission` command line (`mission.cli.main:main`): one module per subcommand (`leg`, `plan`,
`simulate`, `scenario`, `campaign`) and `common` for what they share. The library never imports
this package."""

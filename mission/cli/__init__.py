"""The `mission` command line (`mission.cli.main:main`): one module per subcommand (`leg`, `plan`,
`simulate`, `scenario`, `campaign`, `store`), `common` for what they share and `interrupts` for
Ctrl-C and SIGTERM. The library never imports this package."""

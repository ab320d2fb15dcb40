"""The bench report of a run, in steps that each have a module: ``parse`` reads what the run
left (the daemons' logs, the recordings, the HIL's files, its clock map), ``forensics`` finds
the slips and their causes, ``judge`` compares the run with the offline simulation and
builds the ``record.BenchReport`` it writes as report.json, load.json and report.md, and
``render`` gives that record as text and markdown. ``acceptance`` holds what a reference run
must show; ``engagement`` and ``setpoints`` time the engage and every setpoint on the tick
grid."""

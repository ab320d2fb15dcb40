"""The machine's conduct during a bench run, and whether a miss was the bench's or its own.

Modules: ``load`` (CPU per process, pressure and steal, and the cause of a slip),
``probe`` (the freeze probe), ``clockmap`` (scenario time against wall time), ``pace`` (how
slowly an emulated machine must run the bench), ``jitwatch`` (qemu's code cache),
``settle`` (wait for a calm machine) and ``retry`` (run again what the machine spoiled).

The vocabulary, used by every report and test:

- **slip**: a deadline the bench missed: a daemon's tick late or skipped, an HIL slot
  published late, a gap in a channel's frames. An observation; it names no cause.
- **hiccup**: a slip large enough to explain a timeout (the report's HICCUP_* bounds).
- **freeze**: a stop the freeze probe saw: a (virtual) CPU ran nothing at all.
- **steal** ("the host took the CPUs"): the hypervisor ran something else on our CPUs.
- **platform stall**: a slip whose cause is a freeze or steal (``load.PLATFORM``): the
  machine's doing, which the bench cannot cause.
- **overload**: a slip whose cause is load on the CPUs: the bench's own processes (a bench
  overload, a failure of the bench) or another program's.
- **spoiled run**: a run with a platform stall and nothing else its judge counts; it is
  discarded and made again (``retry``), after the machine settled (``settle``). A run in
  which the bench starved its own daemons is never spoiled: it failed.
"""

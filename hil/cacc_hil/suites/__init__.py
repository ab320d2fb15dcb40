"""Suites of bench runs: the fault catalogue (``catalogue``), the real-SocketCAN stage on
kernel vcan (``vcan_stage``) and the VM that gives it a kernel with AF_CAN (``vm``)."""

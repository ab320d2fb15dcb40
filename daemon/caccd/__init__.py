"""caccd: the CACC controller daemon (asyncio on python-can, a timerfd-driven tick)."""

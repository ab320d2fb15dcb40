"""cacc_hil: the hardware-in-the-loop bench (emulated vehicles, V2V radio, drive-by-wire)."""

"""The bench's CAN: the relay (one process holding every channel, ``relay``), its python-can
interface ``cacc-relay`` (``relaybus``) and wire format (``wire``), the channels a run gets
(``buses``: native vcan where the kernel has it, else the relay), the recorder, and the
earlier python-can-remote design (``busserver``)."""
